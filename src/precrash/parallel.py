"""Process pools that are safe with numba, and workers that end with the process that started them
(pool workers: :func:`die_with_parent`; Dask's local workers: :func:`end_with_parent`).

Every pool (the drawing pool, the process executor) starts its workers by :func:`start_method`:
``forkserver`` where the platform has it, else ``spawn`` (the only one on Windows, the default on
macOS); ``PRECRASH_START_METHOD=spawn`` forces spawn anywhere. ``fork`` is never used: forking a
process that ran numba's threads is unsafe. Children are started with SIGINT blocked
(:func:`sigint_blocked`), which they keep: Ctrl-C is the parent's to handle (it stops the pool),
so no child prints a ``KeyboardInterrupt`` traceback of its own, even one still starting up.
"""

from __future__ import annotations

import logging
import multiprocessing
import multiprocessing.context
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

from .errors import ConfigurationError

log = logging.getLogger(__name__)
#: prctl option: the signal this process gets when its parent ends (Linux).
_PR_SET_PDEATHSIG = 1
#: The environment variable that chooses the start method of every pool (``spawn`` or ``forkserver``).
START_METHOD_VARIABLE = "PRECRASH_START_METHOD"
_START_METHODS = ("forkserver", "spawn")


def start_method() -> str:
    """``forkserver`` where the platform has it, else ``spawn``; :data:`START_METHOD_VARIABLE`
    chooses one of them (an unknown or unavailable one is a one-line error)."""
    available = [m for m in _START_METHODS if m in multiprocessing.get_all_start_methods()]
    wanted = os.environ.get(START_METHOD_VARIABLE, "").strip().lower()
    if not wanted:
        return available[0]
    if wanted not in available:
        raise ConfigurationError(f"{START_METHOD_VARIABLE}={wanted} is not a start method precrash can use here (use {' or '.join(available)})")
    return wanted


@contextmanager
def sigint_blocked() -> Iterator[None]:
    """Block SIGINT in this thread while a child process starts: the child inherits the blocked
    signal (through fork and exec) and never sees the terminal's Ctrl-C. A Ctrl-C meanwhile reaches
    this process as usual (another thread, or this one once the block ends). A no-op without
    POSIX signal masks (Windows)."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


@contextmanager
def children_quiet() -> Iterator[None]:
    """:func:`sigint_blocked` for multiprocessing's children: its resource tracker is started
    first (starting it unblocks SIGINT in the thread that does; it ignores SIGINT itself)."""
    if hasattr(signal, "pthread_sigmask"):
        from multiprocessing import resource_tracker

        resource_tracker.ensure_running()
    with sigint_blocked():
        yield


class _QuietSpawnProcess(multiprocessing.context.SpawnProcess):
    """A spawned process that starts with SIGINT blocked (:func:`children_quiet`)."""

    @staticmethod
    def _Popen(process_obj):
        with children_quiet():
            return multiprocessing.context.SpawnProcess._Popen(process_obj)


class _QuietSpawnContext(multiprocessing.context.SpawnContext):
    Process = _QuietSpawnProcess


_CONTEXTS: dict[str, multiprocessing.context.BaseContext] = {"spawn": _QuietSpawnContext()}
if hasattr(multiprocessing.context, "ForkServerContext"):  # POSIX

    class _QuietForkServerProcess(multiprocessing.context.ForkServerProcess):
        """A process forked by the forkserver, started (and the server too) with SIGINT blocked."""

        @staticmethod
        def _Popen(process_obj):
            with children_quiet():
                return multiprocessing.context.ForkServerProcess._Popen(process_obj)

    class _QuietForkServerContext(multiprocessing.context.ForkServerContext):
        Process = _QuietForkServerProcess

    _CONTEXTS["forkserver"] = _QuietForkServerContext()


def process_context(preload: tuple[str, ...] = ("precrash.study.executors",)):
    """The multiprocessing context of a pool (:func:`start_method`; children start with SIGINT blocked).

    A forkserver imports ``preload`` once and forks every worker from itself, a process that never
    ran numba's threads; workers start fast. The forkserver ends by itself when the process that
    started it ends (its pipe closes). Spawned workers import what they use themselves.
    """
    context = _CONTEXTS[start_method()]
    log.debug("pools start their processes by %s", context.get_start_method())
    if context.get_start_method() == "forkserver":
        context.set_forkserver_preload(list(preload))
    return context


#: How often a watchdog of :func:`end_with_parent` looks at this process's parent [s].
PARENT_POLL_S = 0.5


def _watch_parent(sentinel: int) -> None:
    from multiprocessing.connection import wait

    wait([sentinel])  # readable once the parent has ended (its end of the pipe closed)
    os._exit(1)


def _kill_me_with_parent() -> None:
    """Linux: SIGKILL this process when the thread that started it ends (``PR_SET_PDEATHSIG``).

    Unlike a watchdog thread, the signal needs no Python (it works while a task holds the GIL).
    """
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    except (OSError, AttributeError):  # pragma: no cover - a libc without prctl
        pass


def _watch_parent_pid(parent_pid: int) -> None:
    while os.getppid() == parent_pid:
        time.sleep(PARENT_POLL_S)
    os._exit(1)  # re-parented: the parent has ended


def end_with_parent(parent_pid: int) -> bool:
    """Make this process end as soon as its parent, the process ``parent_pid``, ends.

    For processes that this package does not start itself (Dask's local workers, started by a
    nanny inside the precrash process): ``PR_SET_PDEATHSIG`` on Linux, and everywhere a daemon
    thread that polls the parent's pid every :data:`PARENT_POLL_S` seconds and exits once this
    process has been re-parented. A parent that has already ended ends this process now. Returns
    False, and ties nothing, when ``parent_pid`` is alive but not this process's parent (a worker
    started some other way, e.g. by ``dask worker`` on another host).
    """
    if os.getppid() != parent_pid:
        if sys.platform == "win32":  # os.kill(pid, 0) would end the process there, not probe it
            return False
        try:
            os.kill(parent_pid, 0)
        except ProcessLookupError:
            os._exit(1)  # the parent ended before this process was tied to it
        except PermissionError:  # alive, someone else's: not our parent
            pass
        return False
    _kill_me_with_parent()
    if os.getppid() != parent_pid:  # the parent ended between the first check and the prctl
        os._exit(1)
    threading.Thread(target=_watch_parent_pid, args=(parent_pid,), name="precrash-parent-pid-watch", daemon=True).start()
    return True


def die_with_parent() -> None:
    """Make this worker process end as soon as the process that started the pool ends.

    Two mechanisms, so that a parent killed with ``kill -9`` or SIGTERM leaves no worker behind
    (workers hold the parent's stdout: ``precrash run ... | tee`` would never end): on Linux,
    ``PR_SET_PDEATHSIG`` (SIGKILL when the forking process, the forkserver, ends); everywhere, a
    daemon thread that waits on the pipe from the process that asked for the worker and exits
    when it closes.
    """
    _kill_me_with_parent()
    parent = multiprocessing.parent_process()
    if parent is None:
        return
    if not parent.is_alive():
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent.sentinel,), name="precrash-parent-watch", daemon=True).start()
