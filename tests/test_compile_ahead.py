"""Compiling the kernel in a second process while the study loads its cases (precrash.engine.compile_ahead)."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import numpy as np
import pytest

from precrash.engine import compile_ahead
from precrash.engine.compile_ahead import Compilation
from precrash.engine.kernel import record_pair, run_kernel
from precrash.systems.brakes import configure


class FakeProcess:
    """Stands for the compiling process: remembers its command line, ends when asked."""

    def __init__(self, args, **_options):
        self.args, self.ended = args, False

    def poll(self):
        return 0 if self.ended else None

    def wait(self, timeout=None):
        self.ended = True
        return 0

    def kill(self):
        self.ended = True


@pytest.fixture
def empty_cache(monkeypatch):
    """numba's cache holds none of the kernels; processes are not really started."""
    monkeypatch.setattr(compile_ahead, "cached", lambda name: False)
    monkeypatch.setattr(compile_ahead.subprocess, "Popen", FakeProcess)


def test_the_test_session_cache_holds_every_kernel_so_nothing_starts():
    # the conftest compiled both modes for cv and for the sampled models before the tests started
    assert compile_ahead.needed(["cv", "route", "ctrv"], recording=True) == []
    assert compile_ahead.start(["cv", "route"], recording=True) is None


def test_the_batch_kernels_compile_in_the_other_process_and_the_recording_modes_here(empty_cache):
    compilation = compile_ahead.start(["cv", "route", "cv"], recording=True)
    assert compilation.process.args == [sys.executable, "-m", "precrash.engine.compile_ahead", str(os.getpid()),
                                        "batch:cv", "batch:sampled"]
    assert compilation.here == ["record:cv", "record:sampled"]


def test_a_study_without_report_compiles_only_the_batch_kernel_of_its_models(empty_cache):
    compilation = compile_ahead.start(["cv"], recording=False)
    assert compilation.elsewhere == ["batch:cv"] and compilation.here == []


def test_where_only_the_recording_mode_is_missing_the_other_process_compiles_it(empty_cache, monkeypatch):
    monkeypatch.setattr(compile_ahead, "cached", lambda name: name.startswith("batch:"))
    compilation = compile_ahead.start(["ctrv"], recording=True)
    assert compilation.elsewhere == ["record:sampled"] and compilation.here == []


def test_finish_compiles_this_process_share_on_the_loaded_cases_then_waits(default_cases, monkeypatch):
    compiled = []
    monkeypatch.setattr(compile_ahead, "compile_kernel", lambda name, cases: compiled.append((name, len(cases))))
    process = FakeProcess([])
    Compilation(process, ["batch:cv"], ["record:cv"]).finish(default_cases.subset([0, 1]))
    assert compiled == [("record:cv", 2)] and process.ended


def test_without_an_interpreter_to_start_nothing_is_compiled_ahead(monkeypatch):
    monkeypatch.setattr(compile_ahead, "cached", lambda name: False)

    def no_interpreter(*args, **options):
        raise FileNotFoundError(sys.executable)

    monkeypatch.setattr(compile_ahead.subprocess, "Popen", no_interpreter)
    assert compile_ahead.start(["cv"], recording=True) is None


def test_finish_ends_a_process_that_outlasts_the_wait_limit(default_cases, monkeypatch):
    monkeypatch.setattr(compile_ahead, "WAIT_LIMIT_S", 0.2)
    process = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    started = time.perf_counter()
    Compilation(process, ["batch:cv"], []).finish(default_cases)
    assert process.poll() is not None and time.perf_counter() - started < 30


def test_the_compiling_process_compiles_its_kernels_and_ignores_what_it_cannot_do():
    started = time.perf_counter()
    # the session's cache holds the kernels: loading them is quick; a name it does not know only costs the head start
    result = subprocess.run([sys.executable, "-m", "precrash.engine.compile_ahead", str(os.getpid()), "batch:cv", "no:such"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert time.perf_counter() - started < 60


def test_the_compiling_process_ends_when_its_parent_has_ended():
    # a parent pid that is not this process's parent: the process ends at once, compiling nothing
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True).stdout.strip()
    result = subprocess.run([sys.executable, "-m", "precrash.engine.compile_ahead", dead, "batch:cv"],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 1


def test_a_compiled_recording_kernel_records_the_pair_as_the_batch_kernel_runs_it(default_cases):
    compile_ahead.compile_kernel("record:cv", default_cases)  # on the loaded cases: as finish() does
    config = configure("two-stage", "1R1V")
    row, _ = record_pair(default_cases, 3, config)
    batch = run_kernel(default_cases, [config], np.array([3]), np.array([0]))
    np.testing.assert_array_equal(row, batch[0])


@pytest.mark.slow
def test_a_study_on_an_empty_numba_cache_gives_the_warm_outcomes_and_leaves_every_kernel_cached(tmp_path, default_cases):
    """A fresh install: `precrash run` with its report; the cache then holds the batch and the
    recording kernels, and the outcomes are those of the session's warm kernel."""
    import pandas as pd

    import precrash

    study = tmp_path / "study.toml"
    study.write_text('name = "cold"\n[cases]\nsource = "default"\ncase_ids = ["SYN0001", "SYN0004", "SYN0016"]\n'
                     '[[sweep]]\nlabel = "cold"\nsystems = ["aeb", "two-stage"]\nsensor_sets = ["1R1V"]\n')
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba-cache"))
    out = tmp_path / "out"
    result = subprocess.run([sys.executable, "-m", "precrash", "run", str(study), "--out", str(out)],
                            env=env, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    check = subprocess.run([sys.executable, "-c", "from precrash.engine import compile_ahead as c; "
                            "print(c.needed(['cv'], recording=True))"], env=env, capture_output=True, text=True)
    assert check.stdout.strip() == "[]"
    warm = precrash.run_study(study, out=None, progress=False).outcomes
    cold = precrash.load_results(out).outcomes
    pd.testing.assert_frame_equal(cold.reset_index(drop=True), warm.reset_index(drop=True))


def _study(tmp_path, source: str):
    path = tmp_path / "study.toml"
    path.write_text(f'name = "ahead"\n[cases]\nsource = "{source}"\ncase_ids = ["SYN0001", "SYN0004"]\n'
                    '[[sweep]]\nlabel = "ahead"\nsystems = ["aeb"]\nsensor_sets = ["1R1V"]\n')
    return path


def _sleeping_compilation(monkeypatch, seconds: float) -> list[subprocess.Popen]:
    """The runner's compile_ahead.start gives a process that sleeps ``seconds``; returns the
    list of the processes started."""
    from precrash.study import runner

    processes: list[subprocess.Popen] = []

    def start(models, recording):
        processes.append(subprocess.Popen([sys.executable, "-c", f"import time; time.sleep({seconds})"]))
        return Compilation(processes[-1], ["batch:cv"], [])

    monkeypatch.setattr(runner.compile_ahead, "start", start)
    return processes


def test_the_study_waits_for_the_compiling_process_before_it_simulates(tmp_path, monkeypatch):
    from precrash.study.runner import simulate_study

    processes = _sleeping_compilation(monkeypatch, 1)
    run, _ = simulate_study(_study(tmp_path, "default"), progress=False)
    assert len(run.outcomes) == 2 and processes[0].returncode == 0  # waited for, not killed


def test_the_compiling_process_is_ended_when_the_cases_fail_to_load(tmp_path, monkeypatch):
    from precrash.errors import PrecrashError
    from precrash.study.runner import simulate_study

    processes = _sleeping_compilation(monkeypatch, 60)
    with pytest.raises(PrecrashError):
        simulate_study(_study(tmp_path, str(tmp_path / "missing.npz")), progress=False)
    assert processes[0].poll() is not None
