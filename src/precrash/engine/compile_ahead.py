"""Compiling the kernel in a second process while the first loads the cases (a fresh install).

On a fresh install numba compiles the batch kernel on its first call (about 13 s of one core) and
the recording mode that a report's case pictures use on theirs (about 9 s). A study that has two
cores splits the work: :func:`start` starts a process (``python -m precrash.engine.compile_ahead``)
that compiles the batch kernels the study's configurations need and writes numba's cache, while
this process loads the cases and then compiles the recording mode (:meth:`Compilation.finish`,
which then waits for the other process). The simulation then loads the batch kernel from the
cache. Where only the recording mode is missing, the other process compiles that instead.

The batch kernel is compiled on an empty case set: a specialisation depends only on the types of
the arguments, and :func:`~.kernel.run_kernel` converts every case set to the same ones. The
recording mode is compiled on one recorded pair. A process that fails or is killed only loses the
head start: whatever it did not cache is compiled where it is first called, as without it.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Iterable
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..cases.caseset import CaseSet

#: The kernels by name (the batch kernel or the recording mode, for cv or for the sampled
#: prediction models): their function in :mod:`.kernel`.
KERNELS = {"batch:cv": "_run_batch", "batch:sampled": "_run_batch_sampled", "record:cv": "_record_one",
           "record:sampled": "_record_one_sampled"}
#: How long :meth:`Compilation.finish` waits for the other process at most [s] (a compilation
#: takes seconds to a minute); past it, the process is ended and the first call compiles.
WAIT_LIMIT_S = 600.0


def _dispatcher(name: str):
    from . import kernel

    return getattr(kernel, KERNELS[name])


def cached(name: str) -> bool:
    """Whether numba's cache holds a compiled version of the kernel ``name`` for this source (its
    index is there and current; a version compiled for other types would not count, but every
    call converts its arguments to the same types). Unknown (another numba): False."""
    try:
        return bool(_dispatcher(name)._cache._cache_file._load_index())
    except Exception:  # noqa: BLE001 - numba's cache internals: without them, compile as usual
        return False


def needed(models: Iterable[str], recording: bool) -> list[str]:
    """The kernels a study with these prediction models uses (the recording modes when its report
    records runs) that numba's cache does not hold."""
    kinds = {"cv" if model == "cv" else "sampled" for model in models}
    names = [f"batch:{kind}" for kind in sorted(kinds)] + ([f"record:{kind}" for kind in sorted(kinds)] if recording else [])
    return [name for name in names if not cached(name)]


class Compilation:
    """Kernels compiling in another process, and the share left to this one (``here``)."""

    def __init__(self, process: subprocess.Popen, elsewhere: list[str], here: list[str]):
        self.process, self.elsewhere, self.here = process, elsewhere, here

    def finish(self, cases: CaseSet) -> None:
        """Compile this process's share on the loaded ``cases`` (a :class:`~precrash.cases.caseset.CaseSet`;
        without a case, the share is left to the first call), then wait until the other process
        has ended (at most :data:`WAIT_LIMIT_S`)."""
        if len(cases):
            for name in self.here:
                compile_kernel(name, cases)
        try:
            self.process.wait(timeout=WAIT_LIMIT_S)
        except subprocess.TimeoutExpired:
            self.cancel()

    def cancel(self) -> None:
        """End the other process now (nothing is left to simulate, the cases failed to load, or it
        took too long)."""
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()


def start(models: Iterable[str], recording: bool) -> Compilation | None:
    """Start compiling what the study needs and the cache lacks in another process, or None
    where nothing is missing. The batch kernels go there; the recording modes stay here, unless
    they are all that is missing."""
    missing = needed(models, recording)
    if not missing:
        return None
    elsewhere = [name for name in missing if name.startswith("batch:")] or missing
    here = [name for name in missing if name not in elsewhere]
    from ..parallel import sigint_blocked

    try:
        with sigint_blocked():  # Ctrl-C is this process's: the compiling one ends with it
            process = subprocess.Popen(
                [sys.executable, "-m", __name__, str(os.getpid()), *elsewhere],
                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            )
    except OSError:  # no interpreter to start (an embedded Python): every kernel compiles where it is first called
        return None
    return Compilation(process, elsewhere, here)


def compile_kernel(name: str, cases: CaseSet | None = None) -> None:
    """Compile the kernel ``name`` (or load it from numba's cache): a batch kernel on an empty case
    set, a recording mode on the first of ``cases`` (default: the first embedded default case)."""
    import numpy as np

    from ..cases.caseset import CaseSet
    from ..systems.brakes import configure
    from .kernel import record_pair, run_kernel

    mode, kind = name.split(":")
    config = configure("two-stage", "1R1V", settings={"prediction.model": "cv" if kind == "cv" else "route"})
    if mode == "batch":
        none = np.zeros(0, dtype=np.int64)
        run_kernel(CaseSet.from_cases([], dt=config.plant.dt_s), [config], none, none)
        return
    if cases is None or abs(cases.dt - config.plant.dt_s) > 1e-12:
        from ..cases.sources import default_cases

        cases = CaseSet.from_cases(default_cases()[:1], dt=config.plant.dt_s)
    record_pair(cases, 0, config)


def main(argv: list[str]) -> None:
    """``python -m precrash.engine.compile_ahead PARENT_PID KERNEL...``: compile each kernel, in
    order; end with the parent process."""
    import signal

    from ..parallel import end_with_parent

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's; this process ends with it
    end_with_parent(int(argv[0]))
    for name in argv[1:]:
        try:
            compile_kernel(name)
        except Exception:  # noqa: BLE001 - only a head start: the first call compiles what this did not
            pass


if __name__ == "__main__":
    main(sys.argv[1:])
