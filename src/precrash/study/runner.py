"""Running a study's simulation: plan, simulate chunk by chunk, store (resuming what a folder holds).

:func:`simulate_study` is the study layer's part of ``precrash.run_study`` (:mod:`precrash.results`):
it plans the configurations and chunks, simulates the chunks a results folder does not hold yet
and stores them (:mod:`precrash.study.store`). The deliverables (summary, tables, figures,
pictures, report) are :mod:`precrash.report.writer`'s.
"""

from __future__ import annotations

import datetime as dt
import os
import platform
import socket
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pandas as pd

from ..engine import compile_ahead
from ..errors import ConfigurationError, PrecrashError
from ..progress import progress_bar
from ..schema import conform
from ..version import __version__
from .casespec import CASES, CaseSpec, fingerprint
from .executors import (
    DEFAULT_CHUNK_SIZE,
    DEFAULT_SENSITIVITY_CHUNK_SIZE,
    Chunk,
    Job,
    cores,
    make_executor,
    one_thread,
    plan_case_chunks,
    plan_chunks,
    warm_up,
)
from .guard import check_main_guard
from .model import Study, as_study
from .plan import planned_configurations
from .results import StudyRun
from .store import ResultsStore, sort_outcomes
from .sweep import configurations_frame, swept_parameters


def _host() -> dict[str, Any]:
    return {
        "name": socket.gethostname(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "cpu_count": os.cpu_count(),
    }


def _now() -> str:
    return dt.datetime.now(dt.UTC).isoformat(timespec="seconds")


def _chunk_size(previous: dict | None, requested: int | None, default: int = DEFAULT_CHUNK_SIZE) -> int:
    if previous is not None:
        stored = int(previous["chunk_size"])
        if requested is not None and requested != stored:
            raise ConfigurationError(
                f"the results folder was started with chunk size {stored}; resume with the same chunk size "
                "(or leave it out), or pass --restart"
            )
        return stored
    return int(requested or default)


def _runs_per_s(runs: int, seconds: float) -> float | None:
    return runs / seconds if runs and seconds > 0 else None


def simulate_study(
    study: Study | str | Path,
    *,
    store: ResultsStore | None = None,
    workers: int | None = None,
    executor="local",
    scheduler: str | None = None,
    chunk_size: int | None = None,
    progress: bool | None = None,
    on_chunk: Callable[[Chunk], None] | None = None,
    recording: bool = False,
) -> tuple[StudyRun, Any]:
    """Plan a study, simulate what ``store`` does not hold yet, and store it.

    Args:
        study: a :class:`Study`, a study file (TOML) or a preset name.
        store: an opened (locked) results folder, or None to keep the outcomes in memory. Its
            plan and parts are verified first; damaged or missing ones are written again.
        workers, executor, scheduler, chunk_size, progress, on_chunk: as for
            :func:`precrash.run_study`.
        recording: the report will record runs (its case pictures): where numba's cache lacks
            the kernels, their recording mode is compiled too (:mod:`precrash.engine.compile_ahead`).

    Returns the runs and the executor that ran them. The outcome rows are identical whatever
    the executor, the number of workers and the chunk size.
    """
    wall_started = time.perf_counter()
    started = _now()
    study = as_study(study)
    planned = planned_configurations(study)  # the sweeps', or a sensitivity design's points
    steps = {p.configuration.plant.dt_s for p in planned}
    if len(steps) > 1:
        raise ConfigurationError(f"all configurations of a study must share plant.dt_s; this one has {sorted(steps)}")
    spec = CaseSpec(
        study.cases.source,
        study.cases.paper_filter,
        tuple(study.cases.case_ids) if study.cases.case_ids is not None else None,
        steps.pop(),
        study.cases.via,
        study.cases.esmini,
    )
    # On a fresh install another core compiles the batch kernel while this one loads the cases
    # (not where the study was asked to keep to one thread).
    compiling = None
    if not one_thread(workers, executor) and cores() > 1:
        compiling = compile_ahead.start((p.configuration.prediction.model for p in planned), recording)
    loading = time.perf_counter()
    try:
        cases = spec.load()
        load_s = time.perf_counter() - loading
        rejected = [{"case_id": r.case_id, "source": r.source, "reason": r.reason} for r in cases.rejected]
        if len(cases) == 0:
            reasons = "; ".join(f"{r['case_id']}: {r['reason']}" for r in rejected[:5])
            raise PrecrashError(f"no usable case in {study.cases.source!r}" + (f" ({reasons})" if reasons else ""))
    except BaseException:
        if compiling is not None:
            compiling.cancel()
        raise
    cases_fingerprint = fingerprint(cases)
    CASES.prime(spec, cases, cases_fingerprint)

    previous = store.read_manifest(rebuild=True) if store is not None else None
    # a sensitivity study's chunks hold every sample of their cases, so that one kernel call runs them
    by_case = study.sensitivity is not None
    size = _chunk_size(previous, chunk_size, DEFAULT_SENSITIVITY_CHUNK_SIZE if by_case else DEFAULT_CHUNK_SIZE)
    chunks = (plan_case_chunks if by_case else plan_chunks)(len(cases), len(planned), size)
    identity = {
        "study_hash": study.study_hash(),
        "cases_fingerprint": cases_fingerprint,
        "chunk_size": size,
        "n_chunks": len(chunks),
        "precrash_version": __version__,
    }
    runner = make_executor(executor, workers, scheduler, cases)
    configurations = configurations_frame(planned)
    manifest: dict[str, Any] = {
        "study_name": study.name,
        **identity,
        "swept_parameters": swept_parameters(planned),
        "seed": study.seed,
        "n_configurations": len(planned),
        "n_runs": len(cases) * len(planned),
        "cases": {"source": study.cases.source, "paper_filter": study.cases.paper_filter, "n_cases": len(cases), "n_rejected": len(rejected)},
        "executor": runner.describe(),
        "host": _host(),
        "status": "running",
        "sessions": [],
        "rejected": rejected,
    }
    done: set[int] = set()
    if store is not None:
        store.begin(identity, manifest)
        manifest = store.manifest
        store.ensure_plan(study.to_toml(), configurations)
        done = store.finished(chunks)
    todo = [c for c in chunks if c.index not in done]

    frames: dict[int, pd.DataFrame] = {}
    session = {"started": started, "chunks_run": 0, "chunks_skipped": len(done), "executor": runner.describe()}
    simulating = time.perf_counter()
    runs_done = sum(c.n_runs for c in chunks if c.index in done)
    description = f"{len(cases)} cases x {len(planned)} configurations"
    job = Job(spec, cases_fingerprint, tuple(p.configuration for p in planned), tuple(study.injury.items()), case_major=by_case)
    if compiling is not None and todo:
        compiling.finish(cases)
    elif compiling is not None:
        compiling.cancel()
    if todo:
        check_main_guard(runner)
        if getattr(runner, "kind", "") in ("local", "dask"):  # executors whose workers are other processes
            warm_up(job)
    try:
        with progress_bar(manifest["n_runs"], description, unit="runs", enabled=progress and bool(todo), initial=runs_done) as bar:
            for chunk, frame in runner.run(job, todo):
                if store is not None:
                    store.write_part(chunk.index, frame)
                frames[chunk.index] = frame
                session["chunks_run"] += 1
                bar.advance(chunk.n_runs)
                if on_chunk is not None:
                    on_chunk(chunk)
    except BaseException:
        if store is not None and todo:
            session.update(finished=_now(), status="interrupted")
            manifest["sessions"].append(session)
            manifest["status"] = "interrupted"
            try:
                store.write_manifest()
            except OSError:  # a full disk: the ledger on disk is still true, only the session is lost
                pass
        raise
    simulate_s = time.perf_counter() - simulating
    runs_now = sum(c.n_runs for c in todo)
    if store is not None:
        store.complete_parts(len(chunks))
    if store is not None and done:  # parts of earlier sessions: every part as stored, verified
        outcomes = store.read_outcomes()
    else:  # every part made now: the rows in memory are those that reading the parts back gives
        outcomes = sort_outcomes(conform(pd.concat([frames[i] for i in sorted(frames)], ignore_index=True)))
    if todo or store is None:
        session.update(finished=_now(), status="complete", simulate_s=simulate_s, runs=runs_now,
                       runs_per_s=_runs_per_s(runs_now, simulate_s))
        manifest["sessions"].append(session)
        manifest["timings"] = {
            "load_cases_s": load_s,
            "simulate_s": simulate_s,
            "runs_per_s": session["runs_per_s"],
            "wall_s": time.perf_counter() - wall_started,
        }
        if store is not None:
            store.write_manifest()
    results = StudyRun(outcomes, study, manifest, store.directory if store is not None else None, configurations=configurations)
    results.chunks_run = len(todo)
    return results, runner
