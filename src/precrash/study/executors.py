"""Chunks of (case x configuration) runs and the executors that compute them.

A study's runs form a grid: configurations x cases. :func:`plan_chunks` tiles it into chunks
(a block of configurations x a block of consecutive cases); :func:`compute_chunk` simulates one
chunk and returns its rows, each of which depends only on its (case, configuration): the engine
simulates every pair on its own, so results are bit-identical whatever the chunking and the
executor.

Executors yield ``(chunk, rows)`` as chunks finish:

- :class:`SerialExecutor`: in this process, one numba thread (``workers=1``);
- :class:`ThreadedExecutor`: in this process, the kernel on ``workers`` numba threads (the
  default, one thread per core). Chunks are simulated together in batches of adjacent chunks
  (:func:`plan_batches`, a few thousand runs each), so that both threads keep busy and the
  outcome table of a batch is built once, then cut into its chunks;
- :class:`ProcessExecutor`: a local pool of processes, one numba thread each (``executor=
  "processes"``, or ``local`` with more workers than cores); each process gets the case set
  once, when it starts;
- :class:`DaskExecutor`: Dask distributed (the optional extra ``precrash[dask]``), on an
  existing cluster (``scheduler``) or a local one it starts (``workers``). Each worker loads the
  case set once; the source must be readable on every worker.
"""

from __future__ import annotations

import functools
import os
import threading
from collections.abc import Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from ..cases.caseset import CaseSet
from ..errors import ConfigurationError, PrecrashError, require_extra
from ..injury.published import registry_for
from ..injury.risk import RiskRegistry
from ..parallel import die_with_parent, process_context
from ..simulation import simulate_configurations
from ..systems.brakes import Configuration
from .casespec import CASES, CaseSpec

#: Default (case x configuration) runs per chunk: large enough to keep the kernel busy, small
#: enough for a smooth progress bar and little lost work when a run is interrupted.
DEFAULT_CHUNK_SIZE = 1000
#: Default runs per chunk of a sensitivity study (:func:`plan_case_chunks`): each chunk builds
#: its outcome table once per configuration (a few ms each), so it holds many cases.
DEFAULT_SENSITIVITY_CHUNK_SIZE = 100_000

# numba's default threading layer (workqueue) must not be entered by two threads at once; a
# threaded Dask worker runs its tasks one after the other through this lock.
_ENGINE_LOCK = threading.Lock()


@dataclass(frozen=True)
class Chunk:
    """Configurations ``configs`` x cases ``case_start:case_stop`` (rows in that order)."""

    index: int
    configs: tuple[int, ...]
    case_start: int
    case_stop: int

    @property
    def n_runs(self) -> int:
        return len(self.configs) * (self.case_stop - self.case_start)


def plan_chunks(n_cases: int, n_configs: int, chunk_size: int = DEFAULT_CHUNK_SIZE) -> list[Chunk]:
    """Tile configurations x cases into chunks of about ``chunk_size`` runs.

    Case blocks hold ``min(n_cases, chunk_size)`` cases; when one block holds every case,
    several configurations share a chunk. Chunks are ordered configuration-major, so their rows
    concatenated in chunk order are sorted by (configuration, case).
    """
    if chunk_size < 1:
        raise ConfigurationError(f"chunk size must be at least 1, got {chunk_size}")
    if n_cases < 1 or n_configs < 1:
        return []
    block = min(n_cases, chunk_size)
    per_chunk = max(1, chunk_size // block) if block == n_cases else 1
    chunks: list[Chunk] = []
    for first in range(0, n_configs, per_chunk):
        configs = tuple(range(first, min(first + per_chunk, n_configs)))
        for start in range(0, n_cases, block):
            chunks.append(Chunk(len(chunks), configs, start, min(start + block, n_cases)))
    return chunks


def plan_case_chunks(n_cases: int, n_configs: int, chunk_size: int = DEFAULT_SENSITIVITY_CHUNK_SIZE) -> list[Chunk]:
    """Tile configurations x cases into chunks of every configuration x a block of
    ``max(1, chunk_size // n_configs)`` consecutive cases (a sensitivity study: the samples of a
    case run in one chunk, and so in one kernel call). The outcome table of a chunk is built per
    configuration, so its case blocks are kept large: its default is
    :data:`DEFAULT_SENSITIVITY_CHUNK_SIZE` runs."""
    if chunk_size < 1:
        raise ConfigurationError(f"chunk size must be at least 1, got {chunk_size}")
    if n_cases == 0 or n_configs == 0:
        return []
    block = max(1, chunk_size // n_configs)
    configs = tuple(range(n_configs))
    return [Chunk(k, configs, start, min(start + block, n_cases)) for k, start in enumerate(range(0, n_cases, block))]


@dataclass(frozen=True)
class Job:
    """What a worker needs besides the chunk: the case set, the configurations and the study's
    choice of injury risk functions (slot key, function id; docs/injury.md)."""

    cases: CaseSpec
    fingerprint: str
    configurations: tuple[Configuration, ...]
    injury: tuple[tuple[str, str], ...] = ()
    #: the kernel runs every configuration of a case in one call (a sensitivity study's samples)
    case_major: bool = False


@functools.lru_cache(maxsize=8)
def _registry(injury: tuple[tuple[str, str], ...]) -> RiskRegistry | None:
    """The injury registry of a study's choices (None: the project's registry as it is)."""
    return registry_for(dict(injury)) if injury else None


def compute_block(job: Job, configs: Sequence[int], case_start: int, case_stop: int) -> pd.DataFrame:
    """The outcome rows of configurations ``configs`` (the study's indices) x cases
    ``case_start:case_stop``, configuration-major; ``config`` is the study's configuration index,
    ``case_index`` the case's position in the study's case set."""
    cases = CASES.block(job.cases, job.fingerprint, case_start, case_stop)
    chosen = [job.configurations[c] for c in configs]
    with _ENGINE_LOCK:
        frame = simulate_configurations(cases, chosen, progress=False, injury=_registry(job.injury), case_major=job.case_major)
    frame["config"] = np.asarray(configs, dtype=np.int64)[frame["config"].to_numpy()]  # the study's index
    frame.insert(frame.columns.get_loc("config") + 1, "case_index",
                 np.tile(np.arange(case_start, case_stop, dtype=np.int64), len(chosen)))
    return frame


def compute_chunk(job: Job, chunk: Chunk) -> pd.DataFrame:
    """The outcome rows of one chunk (see :func:`compute_block`)."""
    return compute_block(job, chunk.configs, chunk.case_start, chunk.case_stop)


@dataclass(frozen=True)
class Batch:
    """Adjacent chunks that one call of the engine simulates together: configurations
    ``configs`` x cases ``case_start:case_stop``, exactly the union of ``chunks``."""

    chunks: tuple[Chunk, ...]
    configs: tuple[int, ...]
    case_start: int
    case_stop: int

    @property
    def n_runs(self) -> int:
        return len(self.configs) * (self.case_stop - self.case_start)


def plan_batches(chunks: Sequence[Chunk], max_runs: int) -> list[Batch]:
    """Group chunks, in their order, into rectangular batches of at most ``max_runs`` runs (a
    larger chunk is a batch of its own).

    Consecutive chunks with the same configurations whose case blocks follow each other join
    along the cases; consecutive groups over the same cases then join along the configurations.
    A batch's chunks stay in the given order, and a chunk that is not in ``chunks`` (done
    already) is never simulated again.
    """
    rows: list[Batch] = []
    for chunk in chunks:
        last = rows[-1] if rows else None
        if (last is not None and last.configs == chunk.configs and last.case_stop == chunk.case_start
                and last.n_runs + chunk.n_runs <= max_runs):
            rows[-1] = Batch((*last.chunks, chunk), last.configs, last.case_start, chunk.case_stop)
        else:
            rows.append(Batch((chunk,), chunk.configs, chunk.case_start, chunk.case_stop))
    batches: list[Batch] = []
    for row in rows:
        last = batches[-1] if batches else None
        if (last is not None and (last.case_start, last.case_stop) == (row.case_start, row.case_stop)
                and not set(last.configs) & set(row.configs) and last.n_runs + row.n_runs <= max_runs):
            batches[-1] = Batch((*last.chunks, *row.chunks), (*last.configs, *row.configs), row.case_start, row.case_stop)
        else:
            batches.append(row)
    return batches


def cut_batch(rows: pd.DataFrame, chunk: Chunk) -> pd.DataFrame:
    """The rows of ``chunk`` from the rows of the batch holding it (as :func:`compute_chunk` gives them)."""
    cases = rows["case_index"].to_numpy()
    mask = np.isin(rows["config"].to_numpy(), chunk.configs) & (cases >= chunk.case_start) & (cases < chunk.case_stop)
    return rows[mask].reset_index(drop=True)


def warm_up(job: Job) -> None:
    """Simulate one run here, so that numba compiles (or loads) the kernel once and writes its
    cache before workers start; otherwise, on a fresh install, every worker compiles it at once."""
    with _numba_threads(1):
        compute_chunk(job, Chunk(-1, (0,), 0, 1))


@contextmanager
def _numba_threads(n: int):
    """numba's thread count for this thread (numba keeps one per thread) while the block runs."""
    import numba

    before = numba.get_num_threads()
    numba.set_num_threads(max(1, min(n, numba.config.NUMBA_NUM_THREADS)))  # type: ignore[attr-defined]  # numba.config sets its attributes at import
    try:
        yield
    finally:
        numba.set_num_threads(before)


def one_thread(workers: int | None, executor: Any) -> bool:
    """Whether a run was asked to keep to one thread (``workers=1`` or the serial executor, by
    name or as an object): then it starts no process of its own besides the simulation's."""
    return workers == 1 or getattr(executor, "kind", executor) == "serial"


def cores() -> int:
    """The cores this process may run on (its CPU affinity where the platform tells it)."""
    try:
        return len(os.sched_getaffinity(0)) or 1
    except AttributeError:  # pragma: no cover - macOS, Windows
        return os.cpu_count() or 1


# -- in this process ----------------------------------------------------------------------------
class SerialExecutor:
    """Every chunk in this process, one after the other, on one numba thread."""

    kind = "serial"
    workers = 1

    def describe(self) -> dict:
        return {"kind": self.kind, "workers": 1}

    def run(self, job: Job, chunks: Sequence[Chunk]) -> Iterator[tuple[Chunk, pd.DataFrame]]:
        with _numba_threads(1):
            for chunk in chunks:
                yield chunk, compute_chunk(job, chunk)


#: Runs per numba thread in one batch of :class:`ThreadedExecutor`: a few kernel calls of
#: :data:`precrash.simulation.CHUNK_PAIRS` pairs (every thread busy to the end of each), and about
#: half a second of work, so that Ctrl-C or a kill loses little.
BATCH_RUNS_PER_THREAD = 4096


class ThreadedExecutor:
    """Every chunk in this process, the kernel on ``workers`` numba threads (default: one per core).

    Adjacent chunks are simulated together (:func:`plan_batches`) and then cut apart; a chunk's
    rows are the same as :func:`compute_chunk` gives (the engine simulates each pair on its own).
    """

    kind = "threads"

    def __init__(self, workers: int | None = None):
        self.workers = int(workers or cores())
        if self.workers < 1:
            raise ConfigurationError(f"workers must be at least 1, got {workers}")

    def describe(self) -> dict:
        return {"kind": self.kind, "workers": self.workers}

    def run(self, job: Job, chunks: Sequence[Chunk]) -> Iterator[tuple[Chunk, pd.DataFrame]]:
        with _numba_threads(self.workers):
            for batch in plan_batches(chunks, BATCH_RUNS_PER_THREAD * self.workers):
                rows = compute_block(job, batch.configs, batch.case_start, batch.case_stop)
                if len(batch.chunks) == 1:
                    yield batch.chunks[0], rows
                    continue
                for chunk in batch.chunks:
                    yield chunk, cut_batch(rows, chunk)


# -- local process pool -------------------------------------------------------------------------
_WORKER_JOB: Job | None = None


def _init_worker(job: Job, cases: CaseSet | None) -> None:
    import signal

    import numba

    global _WORKER_JOB
    die_with_parent()
    # Ctrl-C is the parent's to handle: it stops submitting, lets running chunks end, and keeps
    # every stored part for the next run.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    numba.set_num_threads(1)
    _WORKER_JOB = job
    if cases is not None:
        CASES.prime(job.cases, cases, job.fingerprint)
    CASES.get(job.cases, job.fingerprint)  # load (or check) once, before the first chunk


def _compute_in_worker(chunk: Chunk) -> pd.DataFrame:
    assert _WORKER_JOB is not None  # set by _init_worker, the pool's initializer
    return compute_chunk(_WORKER_JOB, chunk)


class ProcessExecutor:
    """A pool of local processes, one numba thread each (``executor="processes"``).

    ``cases``, when given, is sent to each worker (pickled) instead of being loaded there again.
    """

    kind = "local"

    def __init__(self, workers: int | None = None, cases: CaseSet | None = None):
        self.workers = int(workers or os.cpu_count() or 1)
        if self.workers < 1:
            raise ConfigurationError(f"workers must be at least 1, got {workers}")
        self.cases = cases

    def describe(self) -> dict:
        return {"kind": self.kind, "workers": self.workers}

    def run(self, job: Job, chunks: Sequence[Chunk]) -> Iterator[tuple[Chunk, pd.DataFrame]]:
        if not chunks:
            return
        workers = min(self.workers, len(chunks))
        pool = ProcessPoolExecutor(
            max_workers=workers, mp_context=process_context(), initializer=_init_worker, initargs=(job, self.cases)
        )
        try:
            pending = {pool.submit(_compute_in_worker, chunk): chunk for chunk in chunks}
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in sorted(done, key=lambda f: pending[f].index):
                    chunk = pending.pop(future)
                    try:
                        rows = future.result()
                    except BrokenProcessPool as error:
                        raise PrecrashError(f"a worker process died ({error}); run again to resume") from None
                    yield chunk, rows
        finally:
            pool.shutdown(wait=True, cancel_futures=True)


# -- Dask ---------------------------------------------------------------------------------------
def _compute_on_dask(job: Job, chunk: Chunk) -> pd.DataFrame:
    with _numba_threads(1):
        return compute_chunk(job, chunk)


class DaskExecutor:
    """Dask distributed: an existing cluster (``scheduler`` address) or a local one, whose worker
    processes end with this process (:mod:`.dask_workers`)."""

    kind = "dask"

    def __init__(self, workers: int | None = None, scheduler: str | None = None, processes: bool = True):
        require_extra("distributed", "the Dask executor", "dask")
        if workers is not None and workers < 1:
            raise ConfigurationError(f"workers must be at least 1, got {workers}")
        self.scheduler = scheduler
        self.workers = workers
        self.processes = processes

    def describe(self) -> dict:
        return {"kind": self.kind, "workers": self.workers, "scheduler": self.scheduler or "local cluster"}

    @contextmanager
    def _client(self):
        from distributed import Client, LocalCluster

        if self.scheduler:
            with Client(self.scheduler) as client:
                yield client
            return
        workers = self.workers or os.cpu_count() or 1
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=self.processes, dashboard_address=None) as cluster:
            with Client(cluster) as client:
                if self.processes:  # worker processes of this process: they end when it ends (kill -9 included)
                    from .dask_workers import tie_workers_to_this_process

                    tie_workers_to_this_process(client)
                yield client

    def run(self, job: Job, chunks: Sequence[Chunk]) -> Iterator[tuple[Chunk, pd.DataFrame]]:
        if not chunks:
            return
        from distributed import as_completed

        with self._client() as client:
            [shared_job] = client.scatter([job], broadcast=True)
            futures = {client.submit(_compute_on_dask, shared_job, chunk, pure=False): chunk for chunk in chunks}
            try:
                for future in as_completed(futures):
                    yield futures[future], future.result()
            finally:
                client.cancel(list(futures))


def check_scheduler(address: str, timeout_s: float = 5.0) -> None:
    """Raise :class:`ConfigurationError` (one line) unless a Dask scheduler's address can be
    reached: before any folder is made or any case is read, instead of Dask's retries for 30 s."""
    import socket
    from urllib.parse import urlsplit

    shown = address if len(address) <= 200 else f"{address[:200]}... ({len(address)} characters)"
    try:
        parts = urlsplit(address if "://" in address else f"tcp://{address}")
        host, port = parts.hostname, parts.port
    except ValueError as error:
        raise ConfigurationError(f"--scheduler {shown!r} is not an address like tcp://host:8786 ({error})") from None
    if parts.scheme not in ("tcp", "tls") or not host or port is None:
        if parts.scheme in ("tcp", "tls"):
            raise ConfigurationError(f"--scheduler {shown!r} is not an address like tcp://host:8786 (host and port)")
        return  # another transport (inproc, ucx): left to Dask
    try:
        socket.create_connection((host, port), timeout=timeout_s).close()
    except OSError as error:
        reason = error.strerror or type(error).__name__
        raise ConfigurationError(f"--scheduler {shown}: no Dask scheduler reachable there ({reason}); start it, or leave out --scheduler") from None


def make_executor(executor: str = "local", workers: int | None = None, scheduler: str | None = None, cases: CaseSet | None = None):
    """An executor by name.

    - ``local`` (default): this process, on ``workers`` numba threads (default: one per core;
      ``workers=1``: :class:`SerialExecutor`); more workers than cores: the process pool;
    - ``processes``: a pool of ``workers`` local processes (default: one per core);
    - ``serial``: this process, one thread;
    - ``dask``: :class:`DaskExecutor`.

    ``cases`` (the loaded case set) is handed to local worker processes; Dask workers load their own.
    An executor object (anything with ``run`` and ``describe``) is returned as it is.
    """
    if not isinstance(executor, str):
        return executor
    if scheduler is not None and executor == "local":
        executor = "dask"
    if executor in ("local", "processes") and workers is not None and workers < 1:
        raise ConfigurationError(f"workers must be at least 1, got {workers}")
    if executor == "local":
        if workers == 1:
            return SerialExecutor()
        return ThreadedExecutor(workers) if (workers or 0) <= cores() else ProcessExecutor(workers, cases)
    if executor == "processes":
        return ProcessExecutor(workers, cases)
    if executor == "serial":
        return SerialExecutor()
    if executor == "dask":
        return DaskExecutor(workers=workers, scheduler=scheduler)
    raise ConfigurationError(f"unknown executor {executor!r}; executors: local, processes, dask")
