"""Drawing the report's figures and case pictures in a pool of processes that is set up once.

A :class:`Drawer` runs drawing jobs: a module-level function and its arguments that return the
bytes of the files to write (the main process writes them, so that every file of a stage goes
through the stage's commit). With one worker the jobs run in this process, each when its result
is asked for; with more, in a pool of processes that start from a forkserver which imported
matplotlib and precrash's drawing modules once (:mod:`.drawing_preload`; :func:`start_server` starts it early, while the
cases load, so that the pool is ready when the outcomes are). Jobs of several stages are
submitted at once, so the pool keeps drawing while the main process writes tables or waits for
the first stage's figures. A job drawn before on the same inputs is read from the drawing cache
(:mod:`.drawing_cache`) instead.

Matplotlib is set up once per worker (fonts found and cached when the first figure is drawn);
the figures use :class:`matplotlib.figure.Figure` directly, never pyplot's state.
"""

from __future__ import annotations

import signal
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from ..errors import PrecrashError
from ..parallel import children_quiet, die_with_parent, process_context

#: Modules the forkserver imports before it forks the first worker: matplotlib and the drawing
#: modules, and the study's executors (the same forkserver serves the study's process pool). This
#: module itself imports none of them, so that starting the server costs the caller nothing.
PRELOAD = ("precrash.report.drawing_preload", "precrash.study.executors")


def start_server() -> None:
    """Start the forkserver of the drawing pool now, in the background (a no-op where the
    platform has no forkserver); it imports :data:`PRELOAD` while this process goes on."""
    context = process_context(PRELOAD)
    if context.get_start_method() != "forkserver":
        return
    from multiprocessing import forkserver

    with children_quiet():  # the server, and every worker it forks, leave Ctrl-C to this process
        forkserver.ensure_running()  # returns at once: the server imports PRELOAD on its own


def _init_worker() -> None:
    die_with_parent()
    # Ctrl-C is the parent's to handle: it stops, and the next run draws what is missing.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class _Later:
    """A job run in this process when its result is first asked for (a :class:`Future`'s ``result``)."""

    def __init__(self, function: Callable[..., Any], args: tuple):
        self._function, self._args = function, args
        self._done = False
        self._value: Any = None

    def result(self) -> Any:
        if not self._done:
            self._value = self._function(*self._args)
            self._done, self._args = True, ()
        return self._value


class Drawer:
    """Runs drawing jobs in this process (``workers`` 1) or in a pool of ``workers`` processes.

    Use as a context manager; leaving it cancels the jobs not started and waits for the running ones.
    """

    def __init__(self, workers: int = 1):
        self.workers = max(1, int(workers))
        self._pool: ProcessPoolExecutor | None = None

    def __enter__(self) -> Drawer:
        if self.workers > 1:
            self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=process_context(PRELOAD), initializer=_init_worker)
        return self

    def __exit__(self, *exc) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def submit(self, function: Callable[..., Any], *args: Any) -> _Pooled | _Later | _Cached:
        """Run ``function(*args)``; the returned object's ``result()`` gives its value (or raises its error).

        A job drawn before on the same inputs is taken from :mod:`.drawing_cache` instead, and a
        new one is kept there once it is done."""
        from . import drawing_cache

        key = drawing_cache.job_key(function, args) if drawing_cache.cache_folder() is not None else None
        if key is not None:
            found, value = drawing_cache.load(key)
            if found:
                return _Cached(value)
        job: _Pooled | _Later = _Later(function, args) if self._pool is None else _Pooled(self._pool.submit(function, *args))
        return job if key is None else _Cached(job, key)


class _Cached:
    """A drawing taken from the cache, or a job whose value the cache keeps when it is first asked for."""

    def __init__(self, value: Any, key: str | None = None):
        self._value, self._key = value, key

    def result(self) -> Any:
        if self._key is not None:  # still a job: its value, kept
            from . import drawing_cache

            self._value = self._value.result()
            drawing_cache.store(self._key, self._value)
            self._key = None
        return self._value


class _Pooled:
    """A job in the pool; a worker that died (killed, out of memory) is one line, not a traceback."""

    def __init__(self, future: Future):
        self._future = future

    def result(self) -> Any:
        try:
            return self._future.result()
        except BrokenProcessPool as error:
            raise PrecrashError(f"a drawing process died ({error}); run again to draw what is missing") from None
