"""Shared fixtures: the default case set, varied random cases, configurations."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile

import pytest

sys.path.insert(0, os.path.dirname(__file__))
# One drawing cache for the session, empty when it starts (never the user's own): every drawing
# of distinct inputs is drawn once, and the many runs that repeat a study (resumed, killed,
# concurrent, second runs) read it back. The tests whose subject is that two drawings agree ask
# for `drawing_cache_off`; test_drawing_cache.py gives each test a folder of its own. Made in
# the process pytest starts in, before anything runs: xdist's workers and every subprocess
# inherit it.
if "PYTEST_XDIST_WORKER" not in os.environ:
    os.environ["PRECRASH_DRAWING_CACHE"] = _SESSION_DRAWINGS = tempfile.mkdtemp(prefix="precrash-test-drawings-")

import precrash  # noqa: E402
from factories import varied_cases  # noqa: E402
from precrash.cases.caseset import CaseSet  # noqa: E402
from precrash.systems.brakes import configure  # noqa: E402

#: The ``chromium`` fixture of the browser tests.
pytest_plugins = ["browser_support"]


def pytest_configure(config):
    """In pytest-xdist's controller, before the workers start: compile the kernel (or load it from
    numba's cache) in two processes at once, batch and recording mode (compile_kernels.py), so
    that on a fresh checkout the workers do not both compile the same code at the same time."""
    if hasattr(config, "workerinput") or not getattr(config.option, "numprocesses", None):
        return
    script = os.path.join(os.path.dirname(__file__), "compile_kernels.py")
    parts = [subprocess.Popen([sys.executable, script, part]) for part in ("batch", "record")]
    for part in parts:
        if part.wait() != 0:  # the tests that run the kernel will show why
            print(f"compile_kernels.py {part.args[-1]} exited with code {part.returncode}", file=sys.stderr)


def pytest_unconfigure(config):
    if "PYTEST_XDIST_WORKER" not in os.environ:
        shutil.rmtree(_SESSION_DRAWINGS, ignore_errors=True)


@pytest.fixture
def drawing_cache_off(monkeypatch):
    """Every drawing of the test is drawn (for the tests that compare two drawings of one job)."""
    monkeypatch.setenv("PRECRASH_DRAWING_CACHE", "off")


@pytest.fixture(scope="session")
def default_cases() -> CaseSet:
    return precrash.load_cases("default")


@pytest.fixture(scope="session")
def varied() -> CaseSet:
    """200 random cases of every kind (see factories.py)."""
    return CaseSet.from_cases(varied_cases(200, seed=7), strict=True)


@pytest.fixture(scope="session")
def paper_configs():
    return {name: configure(name, "1R1V", v2x_ttc_s=2.0) for name in ("none", "aeb", "v2x", "two-stage")}


@pytest.fixture(scope="session")
def paper_preset():
    """The paper preset run on the whole default set, in memory (about 23,000 runs: once per
    session and worker; its tests share the xdist group "paper-preset")."""
    return precrash.run_study("paper", workers=1, progress=False)
