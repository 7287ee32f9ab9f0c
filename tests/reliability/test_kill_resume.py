"""kill -9 at every stage of a study (report on), then resume: the same outcomes and report files, byte for byte."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from precrash import load_results, run_study
from precrash.errors import InputError

from .conftest import folder_digest

#: pytest-xdist (make test: --dist loadgroup): the session's clean run (reliability/conftest.py) is made once, on one worker.
pytestmark = pytest.mark.xdist_group("clean-run")

KILLER = Path(__file__).with_name("killer.py")
#: Kill points in the order a run reaches them: each run of the chain resumes the folder the
#: previous one was killed in and is killed at the next point.
CHAIN = [
    "before-replace:manifest.json",   # the very first write: only the lock and a temporary file
    "after:plan",
    "part:2",
    "before-replace:part-00003.parquet",
    "after:parts",
    "after-swap:summary.csv",
    "after:tables",
    "before-swap:figures",
    "after-swap:figures",
    "before-swap:cases",
    "before-replace:report.html",
    "after-swap:report.html",
]  # fmt: skip


def killed_run(study_file: Path, out: Path, point: str, workers: int = 1) -> None:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(KILLER.parent), os.environ.get("PYTHONPATH", "")])}
    done = subprocess.run([sys.executable, str(KILLER), str(study_file), str(out), point, str(workers)],
                          capture_output=True, text=True, env=env, timeout=300)
    assert done.returncode == -signal.SIGKILL, f"{point}: {done.returncode} {done.stderr[-2000:]}"


#: The chain of the default test run: one point in the plan, the simulation and three deliverables.
SHORT_CHAIN = ["before-replace:manifest.json", "part:2", "after-swap:summary.csv", "before-swap:cases", "before-replace:report.html"]


@pytest.mark.parametrize("chain", [pytest.param(SHORT_CHAIN, id="short"), pytest.param(CHAIN, id="every-point", marks=pytest.mark.slow)])
def test_a_chain_of_kills_at_every_stage_resumes_to_the_clean_run(tmp_path, study_file, clean_run, chain):
    clean_folder, clean_results, clean_digest = clean_run
    out = tmp_path / "run"
    for point in chain:
        killed_run(study_file, out, point)
        if (out / "manifest.json").is_file():
            with pytest.raises(InputError):
                load_results(out)  # never "complete" after a kill
    resumed = run_study(study_file, out=out, workers=1, chunk_size=3, progress=False)
    assert folder_digest(out) == clean_digest  # every file byte for byte, and no stray file
    pd.testing.assert_frame_equal(load_results(out).outcomes, clean_results.outcomes, check_exact=True)
    assert resumed.manifest["status"] == "complete"
    manifest = json.loads((out / "manifest.json").read_text())
    assert set(manifest["stages"]) == {"plan", "parts", "summary", "tables", "figures", "pictures", "report"}


def test_a_finished_study_run_again_changes_nothing(tmp_path, clean_run, study_file):
    folder = clean_run[0]
    before = {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in folder.rglob("*") if p.is_file() and p.name not in (".lock", ".lock-holder")}
    again = run_study(study_file, out=folder, workers=1, progress=False)
    assert again.chunks_run == 0
    assert {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in folder.rglob("*") if p.is_file() and p.name not in (".lock", ".lock-holder")} == before


def test_the_cli_on_a_finished_study_exits_0_and_changes_nothing(tmp_path, study_file, clean_run, capsys):
    import shutil

    from precrash.cli import main

    out = tmp_path / "cli"
    shutil.copytree(clean_run[0], out)
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file() and p.name not in (".lock", ".lock-holder")}
    with pytest.raises(SystemExit) as exit_:
        main(["run", str(study_file), "--out", str(out), "--workers", "2"])
    assert exit_.value.code in (0, None)
    assert "already simulated" in capsys.readouterr().out
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file() and p.name not in (".lock", ".lock-holder")} == before


@pytest.mark.slow
@pytest.mark.parametrize("point", CHAIN)
def test_a_kill_at_one_point_of_a_fresh_run_resumes_to_the_clean_run(tmp_path, study_file, clean_run, point):
    out = tmp_path / "run"
    killed_run(study_file, out, point)
    run_study(study_file, out=out, workers=1, chunk_size=3, progress=False)
    assert folder_digest(out) == clean_run[2]


@pytest.mark.slow
def test_a_pool_run_killed_in_its_simulation_resumes_serially_to_the_clean_run(tmp_path, study_file, clean_run):
    out = tmp_path / "run"
    killed_run(study_file, out, "part:3", workers=2)
    run_study(study_file, out=out, workers=1, chunk_size=3, progress=False)
    assert folder_digest(out) == clean_run[2]
