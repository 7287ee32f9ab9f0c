"""Two runs on one folder: the second is refused in one line (``--restart`` too) while the first runs."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import time

import pytest

from precrash import load_results, run_study
from precrash.errors import PrecrashError

from .conftest import folder_digest, outcome_digest

#: pytest-xdist (make test: --dist loadgroup): the session's clean run (reliability/conftest.py) is made once, on one worker.
pytestmark = pytest.mark.xdist_group("clean-run")

#: A run that stores a chunk every half second (so that it is surely still running when the test acts).
_SLOW_RUN = textwrap.dedent(
    """
    import sys, time
    from precrash import run_study

    def slowly(chunk):
        print("stored", chunk.index, flush=True)
        time.sleep(0.5)

    run_study(sys.argv[1], out=sys.argv[2], workers=1, chunk_size=3, on_chunk=slowly, progress=False, report=False)
    """
)


def test_a_second_run_on_a_live_folder_is_refused_and_the_first_finishes(tmp_path, study_file, clean_run):
    out = tmp_path / "run"
    first = subprocess.Popen([sys.executable, "-c", _SLOW_RUN, str(study_file), str(out)], stdout=subprocess.PIPE, text=True)
    try:
        assert first.stdout.readline().startswith("stored")
        for restart in (False, True):
            with pytest.raises(PrecrashError, match="being written by another precrash run") as error:
                run_study(study_file, out=out, workers=1, chunk_size=3, restart=restart, progress=False, report=False)
            assert f"pid {first.pid}" in str(error.value) and "\n" not in str(error.value)
        assert first.wait(timeout=300) == 0
    finally:
        first.kill()
    assert folder_digest(out) == outcome_digest(clean_run[0])
    load_results(out)


@pytest.mark.slow  # the kill chain of test_kill_resume.py takes a killed run's lock each time
def test_the_lock_is_released_when_its_holder_is_killed(tmp_path, study_file, clean_run):
    out = tmp_path / "run"
    first = subprocess.Popen([sys.executable, "-c", _SLOW_RUN, str(study_file), str(out)], stdout=subprocess.PIPE, text=True)
    assert first.stdout.readline().startswith("stored")
    first.kill()
    first.wait()
    started = time.perf_counter()
    run_study(study_file, out=out, workers=1, chunk_size=3, progress=False, report=False)
    assert time.perf_counter() - started < 120
    assert folder_digest(out) == outcome_digest(clean_run[0])
    assert os.path.exists(out / ".lock")
