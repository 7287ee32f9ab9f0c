"""Shared fixtures: the default case set, varied random cases, configurations."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

sys.path.insert(0, os.path.dirname(__file__))
# Every drawing is drawn: the tests check what drawing gives (test_drawing_cache.py turns the
# cache on where it is the subject). Set before anything starts, so subprocesses inherit it.
os.environ["PRECRASH_DRAWING_CACHE"] = "off"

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
