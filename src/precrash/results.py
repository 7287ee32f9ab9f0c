"""The results of a study with their deliverables, and ``precrash.run_study``.

The API layer composes the study layer and the report writer: :func:`run_study` holds the
results folder's lock from start to end, verifies what the folder holds, simulates the missing
chunks (:func:`precrash.study.runner.simulate_study`), makes the missing or damaged deliverables
(:func:`precrash.report.writer.write_deliverables`) and marks the run complete; a finished study
run again in place verifies every file and changes nothing. :class:`StudyResults` is a
:class:`~precrash.study.results.StudyRun` that also makes the report layer's tables;
:func:`load_results` reads a results folder back, every recorded file verified.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from .errors import PrecrashError
from .files import DISK_FULL, disk_full_message
from .report.html import Section
from .report.paper_comparison import PaperComparison, paper_comparison
from .report.tables import Table, paper_tables, summary_table
from .study.executors import Chunk, one_thread
from .study.guard import check_main_guard_early
from .study.model import Study, as_study
from .study.plan import SamplePlan
from .study.results import StudyRun, read_run
from .study.runner import simulate_study
from .study.store import ResultsStore


class StudyResults(StudyRun):
    """A study's results (see :class:`~precrash.study.results.StudyRun` for the attributes)."""

    @classmethod
    def of(cls, run: StudyRun) -> StudyResults:
        results = cls(run.runs, run.study, run.manifest, run.directory, configurations=run.configurations())
        results.chunks_run = run.chunks_run
        return results

    def summary(self) -> pd.DataFrame:
        """One row per configuration with the avoided share and its 95 % intervals."""
        return summary_table(self.outcomes, self.parameters)

    def tables(self) -> dict[str, Table]:
        """The paper's tables that this study has the configurations for, then the counterfactual
        cause tables of the configurations with ``causes.counterfactual`` (docs/causes.md), by name."""
        from .report.counterfactual import counterfactual_tables

        tables = paper_tables(self.outcomes)
        tables.update((table.name, table) for table in counterfactual_tables(self.outcomes))
        return tables

    def axis_tables(self) -> dict[str, list[Table]]:
        """Per swept axis (V2X TTC, friction known, TTE, other settings): its avoided table and
        cause tables (:mod:`precrash.report.axes`)."""
        from .report.axes import axis_tables

        return axis_tables(self.outcomes, self.parameters)

    def benefit(self, n_boot: int = 2000, seed: int = 16) -> pd.DataFrame:
        """One row per configuration (the baseline, ``none``, first), severity (MAIS2+, MAIS3+,
        fatal) and population (car occupants of both cars; cyclists): the avoided share and
        crashes avoided a year, persons a year without and with the system, spared, spared by the
        crashes avoided and by lower impact speeds, with 95 % bootstrap intervals over cases, the
        functions that count them and the case set (:func:`precrash.report.benefit.benefit_table`,
        docs/injury.md). A study without a ``none`` configuration gets a ``none`` run of its cases
        as the baseline; the study's ``injury`` choices pick the functions."""
        from .report.benefit import benefit_runs, benefit_table, case_set_name, study_registry

        runs, baseline, _ = benefit_runs(self)
        return benefit_table(runs, baseline, n_boot=n_boot, seed=seed, case_set=case_set_name(self.study.cases.source),
                             registry=study_registry(self))

    @property
    def on_default_set(self) -> bool:
        """Whether the study ran on the synthetic default case set (calibrated on the paper)."""
        return self.study.cases.source == "default"

    def paper_comparison(self) -> PaperComparison | None:
        """The table "paper vs this run" (targets and held-out numbers marked on the default set)."""
        return paper_comparison(self.outcomes, calibrated=self.on_default_set)

    # -- writing (the report writer's, :mod:`precrash.report.writer`) -----------------------------
    def write_outputs(self, directory: str | Path | None = None, *, extra_sections: Iterable[Section] = (),
                      workers: int = 1, gallery: bool = True) -> dict[str, float]:
        """Write ``summary.csv``, ``tables/``, ``figures/``, ``cases/`` and ``report.html`` into
        ``directory`` (default: the results folder); returns timings [s]. See
        :func:`precrash.report.writer.write_deliverables`."""
        from .report.writer import write_deliverables

        target = self
        if directory is not None:
            target = StudyResults(self.runs, self.study, self.manifest, Path(directory), configurations=self.configurations())
        return write_deliverables(target, workers=workers, gallery=gallery, extra_sections=extra_sections)

    def write_report(self, path: str | Path, *, figures: dict[str, list[Path]] | None = None,
                     extra_sections: Iterable[Section] = ()) -> Path:
        """The self-contained HTML report (see :func:`precrash.report.writer.write_report`)."""
        from .report.writer import write_report

        return write_report(self, path, figures=figures, extra_sections=extra_sections)


def _figure_workers(runner) -> int:
    """Processes that draw the figures: one for an in-process run, else this machine's cores (at
    most as many as the run's local workers)."""
    if getattr(runner, "kind", "") == "serial":
        return 1
    cores = os.cpu_count() or 1
    return min(cores, getattr(runner, "workers", None) or cores)


def run_study(
    study: Study | str | Path,
    *,
    out: str | Path | None = None,
    workers: int | None = None,
    executor="local",
    scheduler: str | None = None,
    chunk_size: int | None = None,
    restart: bool = False,
    progress: bool | None = None,
    report: bool = True,
    on_chunk: Callable[[Chunk], None] | None = None,
) -> StudyResults:
    """Run a whole study and return its results.

    Args:
        study: a :class:`Study`, a study file (TOML) or a preset name (``"paper"``).
        out: results folder (:mod:`precrash.study.store`); written as the run goes, so that a run
            started again with the same folder verifies what is there and does only what is
            missing or damaged. None keeps the results in memory only.
        workers: numba threads in this process (``local``; more than the cores: processes),
            processes (``processes``) or Dask workers of a local cluster; default: all cores.
            ``workers=1`` runs on one thread. The figures and case pictures are drawn in as
            many processes (at most one per core).
        executor: ``local`` (this process), ``processes`` (a local process pool), ``dask``,
            or an executor object (:mod:`precrash.study.executors`).
        scheduler: address of a running Dask scheduler (implies ``executor="dask"``).
        chunk_size: (case x configuration) runs per chunk; a resumed run keeps the first one.
        restart: discard the results already in ``out`` (under the folder's lock).
        progress: show a progress bar (default: when a terminal is attached).
        report: write summary, tables, figures, case pictures and ``report.html`` into ``out``.
        on_chunk: called with each chunk once its rows are stored.

    The outcome rows are identical whatever the executor, the number of workers and the chunk
    size; the report files are identical whatever the run was interrupted by.
    """
    from .report.writer import write_deliverables

    if not isinstance(study, Study):
        study = as_study(study)
    if study.sensitivity is not None:
        raise PrecrashError(f"study {study.name!r} has a [sensitivity] table: run it with `precrash sensitivity` "
                            "(precrash.run_sensitivity), or remove the table to run its sweeps alone")
    check_main_guard_early(executor, workers, scheduler)
    if scheduler is not None:
        from .study.executors import check_scheduler

        check_scheduler(scheduler)
    options = dict(workers=workers, executor=executor, scheduler=scheduler, chunk_size=chunk_size, progress=progress, on_chunk=on_chunk)
    if out is None:
        run, _ = simulate_study(study, **options)
        return StudyResults.of(run)
    wall_started = time.perf_counter()
    draw_in_processes = report and not one_thread(workers, executor)
    if draw_in_processes:
        check_main_guard_early("local", None, None)  # the drawing pool starts processes, whichever executor simulates
    store = ResultsStore(out)
    try:
        with store.opened(restart=restart):
            previous = store.read_manifest(rebuild=True) if not restart else None
            if draw_in_processes and (previous is None or previous.get("status") != "complete"):
                from .report.drawing import start_server

                start_server()  # the drawing pool's forkserver imports matplotlib while the cases load
            run, runner = simulate_study(study, store=store, recording=report, **options)
            results = StudyResults.of(run)
            if report:
                timings = write_deliverables(results, store, workers=_figure_workers(runner))
                if any(timings.values()):
                    store.manifest.setdefault("timings", {}).update(timings)
                    store.write_manifest()
            if store.manifest.get("status") != "complete":  # a run that did nothing writes nothing
                store.manifest["status"] = "complete"
                store.manifest.setdefault("timings", {})["wall_s"] = time.perf_counter() - wall_started
                store.write_manifest()
            results.manifest = store.manifest
            results.repaired = list(store.repaired)
    except OSError as error:
        if error.errno in DISK_FULL:
            raise PrecrashError(disk_full_message(error, f"study results in {out}")) from None
        raise
    return results


def load_results(directory: str | Path, *, partial: bool = False) -> StudyResults:
    """Results of an earlier run, read from its folder, every recorded file verified first.

    A missing, damaged (content hash), extra or duplicated file is an error naming the file. A
    run that did not finish is an error, unless ``partial`` (then the outcomes hold the chunks
    that were done).
    """
    runs, study, manifest, configurations = read_run(directory, partial=partial)
    return StudyResults(runs, study, manifest, directory, configurations=configurations)


@dataclass
class SensitivityResults:
    """A sensitivity analysis: its runs (a :class:`~precrash.study.results.StudyRun` whose
    configurations are the design's points), the sample plan and the indices, long form
    (:func:`precrash.study.indices.sensitivity_indices`)."""

    run: StudyRun
    plan: SamplePlan
    indices: pd.DataFrame

    def ranked(self, config: int | None = None, output: str = "avoided", weighted: bool = False) -> pd.DataFrame:
        """The factors ranked for one output of one base configuration (default: the first)."""
        rows = self.indices[(self.indices["output"] == output) & (self.indices["weighted"] == weighted)]
        chosen = int(rows["config"].iloc[0]) if config is None else config
        return rows[rows["config"] == chosen].sort_values(["rank", "factor"]).reset_index(drop=True)


def run_sensitivity(
    study: Study | str | Path,
    *,
    out: str | Path | None = None,
    workers: int | None = None,
    executor="local",
    scheduler: str | None = None,
    chunk_size: int | None = None,
    restart: bool = False,
    progress: bool | None = None,
    on_chunk: Callable[[Chunk], None] | None = None,
) -> SensitivityResults:
    """Run the sensitivity analysis of a study with a ``[sensitivity]`` table (docs/sensitivity.md).

    Every point of the design is a configuration of the study machinery
    (:func:`precrash.study.runner.simulate_study`): resumable in ``out``, on every executor, the
    same rows whatever the executor and chunking. With ``out``, writes ``tables/sensitivity.md``,
    ``.csv``, ``tables/sensitivity_points.csv``, ``figures/sensitivity-*`` and ``report.html``.
    The arguments are those of :func:`run_study`, except ``chunk_size``: a chunk is every
    configuration x whole cases, about ``chunk_size`` runs (default 100,000), so that the samples
    of a case run in one kernel call.
    """
    from .report.sensitivity_writer import write_sensitivity
    from .study.indices import sensitivity_indices
    from .study.plan import plan_samples

    study = as_study(study)
    if study.sensitivity is None:
        raise PrecrashError(f"study {study.name!r} has no [sensitivity] table (docs/sensitivity.md); run it with `precrash run`")
    plan = plan_samples(study)
    check_main_guard_early(executor, workers, scheduler)
    options = dict(workers=workers, executor=executor, scheduler=scheduler, chunk_size=chunk_size, progress=progress, on_chunk=on_chunk)
    if out is None:
        run, _ = simulate_study(study, **options)
        return SensitivityResults(run, plan, sensitivity_indices(plan, study.sensitivity, run.runs))
    wall_started = time.perf_counter()
    store = ResultsStore(out)
    try:
        with store.opened(restart=restart):
            run, _ = simulate_study(study, store=store, **options)
            indices = sensitivity_indices(plan, study.sensitivity, run.runs)
            write_sensitivity(run, plan, indices, store)
            if store.manifest.get("status") != "complete":
                store.manifest["status"] = "complete"
                store.manifest.setdefault("timings", {})["wall_s"] = time.perf_counter() - wall_started
                store.write_manifest()
            run.manifest = store.manifest
    except OSError as error:
        if error.errno in DISK_FULL:
            raise PrecrashError(disk_full_message(error, f"sensitivity results in {out}")) from None
        raise
    return SensitivityResults(run, plan, indices)


def load_sensitivity(directory: str | Path) -> SensitivityResults:
    """A sensitivity analysis read back from its folder (every recorded file verified first);
    its indices are estimated again from the stored outcomes (the same as ``tables/sensitivity.csv``)."""
    from .study.indices import sensitivity_indices
    from .study.plan import plan_samples

    runs, study, manifest, configurations = read_run(directory)
    if study.sensitivity is None:
        raise PrecrashError(f"{directory}: a study without a [sensitivity] table; read it with load_results")
    plan = plan_samples(study)
    run = StudyRun(runs, study, manifest, directory, configurations=configurations)
    return SensitivityResults(run, plan, sensitivity_indices(plan, study.sensitivity, runs))
