"""A run killed part-way and started again ends with the results of an uninterrupted run."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import textwrap

import pandas as pd
import pytest
import tomli_w

from precrash import load_results, run_study
from precrash.errors import InputError, PrecrashError
from precrash.study.executors import plan_chunks

from .conftest import CASE_IDS, small_study

CHUNK_SIZE = 6
KILL_AFTER = 3

#: Runs the study in a fresh interpreter and kills itself (SIGKILL: no clean-up of any kind)
#: right after the third chunk has been stored.
_KILLED_RUN = textwrap.dedent(
    """
    import os, signal, sys
    from precrash import run_study

    stored = []

    def kill_after_some(chunk):
        stored.append(chunk.index)
        if len(stored) == {kill_after}:
            os.kill(os.getpid(), signal.SIGKILL)

    run_study(sys.argv[1], out=sys.argv[2], workers=1, chunk_size={chunk_size}, on_chunk=kill_after_some, progress=False)
    """
)


@pytest.fixture()
def study_file(tmp_path, case_store):
    path = tmp_path / "small.toml"
    path.write_text(tomli_w.dumps(small_study(case_store)))
    return path


def parts(folder):
    return sorted((folder / "outcomes").glob("part-*.parquet"))


def test_a_killed_run_resumes_to_the_results_of_a_clean_run(tmp_path, study_file):
    interrupted, clean = tmp_path / "interrupted", tmp_path / "clean"
    script = _KILLED_RUN.format(kill_after=KILL_AFTER, chunk_size=CHUNK_SIZE)
    done = subprocess.run([sys.executable, "-c", script, str(study_file), str(interrupted)], capture_output=True, text=True)
    assert done.returncode == -signal.SIGKILL, done.stderr
    n_chunks = len(plan_chunks(len(CASE_IDS), 4, CHUNK_SIZE))
    assert len(parts(interrupted)) == KILL_AFTER < n_chunks
    assert json.loads((interrupted / "manifest.json").read_text())["status"] == "running"
    with pytest.raises(InputError, match="did not finish"):
        load_results(interrupted)
    assert len(load_results(interrupted, partial=True).outcomes) == sum(c.n_runs for c in plan_chunks(len(CASE_IDS), 4, CHUNK_SIZE)[:KILL_AFTER])

    resumed = run_study(study_file, out=interrupted, workers=1, progress=False, report=False)
    session = resumed.manifest["sessions"][-1]
    assert (session["chunks_skipped"], session["chunks_run"]) == (KILL_AFTER, n_chunks - KILL_AFTER)
    assert resumed.manifest["status"] == "complete"

    run_study(study_file, out=clean, workers=1, chunk_size=CHUNK_SIZE, progress=False, report=False)
    pd.testing.assert_frame_equal(load_results(interrupted).outcomes, load_results(clean).outcomes, check_exact=True)
    # Byte for byte: each part of the resumed run is the part of the clean run.
    assert [p.name for p in parts(interrupted)] == [p.name for p in parts(clean)]
    for mine, theirs in zip(parts(interrupted), parts(clean)):
        assert mine.read_bytes() == theirs.read_bytes()


def test_a_finished_run_started_again_simulates_nothing_and_writes_nothing(tmp_path, study_file):
    first = run_study(study_file, out=tmp_path / "run", workers=1, progress=False, report=False)
    before = {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in (tmp_path / "run").rglob("*") if p.is_file() and p.name not in (".lock", ".lock-holder")}
    again = run_study(study_file, out=tmp_path / "run", workers=1, progress=False, report=False)
    assert again.chunks_run == 0
    assert len(again.manifest["sessions"]) == 1
    assert {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in (tmp_path / "run").rglob("*") if p.is_file() and p.name not in (".lock", ".lock-holder")} == before
    pd.testing.assert_frame_equal(again.outcomes, first.outcomes, check_exact=True)


def test_a_folder_of_another_study_is_refused_unless_restarted(tmp_path, study_file, case_store):
    run_study(study_file, out=tmp_path / "run", workers=1, progress=False, report=False)
    other = tmp_path / "other.toml"
    other.write_text(tomli_w.dumps(small_study(case_store, seed=7)))
    with pytest.raises(PrecrashError, match="holds a run with another study_hash.*--restart"):
        run_study(other, out=tmp_path / "run", workers=1, progress=False, report=False)
    with pytest.raises(PrecrashError, match="chunk size"):
        run_study(study_file, out=tmp_path / "run", workers=1, chunk_size=3, progress=False, report=False)
    restarted = run_study(other, out=tmp_path / "run", workers=1, restart=True, progress=False, report=False)
    assert restarted.manifest["seed"] == 7 and len(restarted.manifest["sessions"]) == 1


def test_a_folder_that_is_not_a_results_folder_is_left_alone(tmp_path, study_file):
    (tmp_path / "mine.txt").write_text("precious")
    with pytest.raises(PrecrashError, match="holds files that are not a precrash run"):
        run_study(study_file, out=tmp_path, workers=1, progress=False)
    with pytest.raises(PrecrashError, match="holds files that are not a precrash run"):
        run_study(study_file, out=tmp_path, workers=1, restart=True, progress=False)
    assert (tmp_path / "mine.txt").read_text() == "precious"


def test_the_resolved_study_file_of_a_results_folder_repeats_the_run(tmp_path, study_file):
    from precrash.study import load_study

    first = run_study(study_file, out=tmp_path / "first", workers=1, progress=False, report=False)
    resolved = load_study(tmp_path / "first" / "study.toml")
    assert resolved.study_hash() == first.manifest["study_hash"]
    again = run_study(tmp_path / "first" / "study.toml", workers=1, progress=False)
    pd.testing.assert_frame_equal(again.outcomes, first.outcomes, check_exact=True)
