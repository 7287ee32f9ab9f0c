"""The report writer: a study's deliverables, made from its stored outcomes, one committed stage each.

Stages, in order (their files, relative to the results folder):

- ``summary``   ``summary.csv``: one row per configuration, avoided share with 95 % intervals;
- ``tables``    ``tables/NAME.md`` and ``.csv``: the paper's tables this study has the configurations for,
  and ``tables/benefit/``: persons spared per year, its figures and section (:mod:`precrash.report.benefit`);
- ``figures``   ``figures/NAME.png`` and ``.svg``;
- ``pictures``  ``cases/``: one picture per crash cause of the paper's figure configurations, each
  case's animated page, and ``gallery.html`` (the report's section, kept so that the report can
  be made again without drawing the pictures again);
- ``report``    ``report.html``: one self-contained page.

With a :class:`~precrash.study.store.ResultsStore`, a stage whose files verify and whose inputs
(the outcome parts; for the report, the other stages) are unchanged is skipped; any other is made
in ``.staging/`` and then moved into place and recorded (:mod:`precrash.study.store`). The report
shows only what does not change from run to run (no timings, no executor), so a resumed or
repeated run writes the same bytes.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import shutil
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from ..files import fsync_path, sha256_file, write_atomic
from ..study.casespec import study_cases
from .benefit import benefit_section, finish_benefit, submit_benefit, write_benefit
from .html import Section, render_report, study_sections
from .tables import rounded

#: Crash causes per configuration that the report's gallery shows (the most frequent).
GALLERY_CAUSES = 6
#: The configurations of the paper's crash-cause figures: (system, sensor set, V2X TTC).
_PAPER_FIGURES = (("aeb", "1R1V", None), ("v2x", "1R1V", 2.0), ("two-stage", "1R1V", 2.0))
GALLERY_FILE = "gallery.html"
#: The benefit section's files (:mod:`precrash.report.benefit`), inside ``tables/``.
BENEFIT_FOLDER = "benefit"
#: Manifest entries the report shows (the run's identity and provenance, nothing that varies between sessions).
REPORT_MANIFEST_KEYS = ("study_name", "study_hash", "cases_fingerprint", "chunk_size", "n_chunks", "precrash_version",
                        "swept_parameters", "seed", "n_configurations", "n_runs", "cases")  # fmt: skip


def _gallery_configurations(planned, present) -> list:
    """Of the planned configurations with outcomes (``present``: config indices), those of the
    paper's figures (1R/1V preferred, any sensor set for the V2X brake alone), else the first three."""
    available = [p for p in planned if p.index in present]
    chosen = []
    for system, sensor_set, ttc in _PAPER_FIGURES:
        matches = [p for p in available if p.variant == "" and p.configuration.system == system
                   and (ttc is None or p.configuration.pb.ttc_threshold_s == ttc)]
        preferred = [p for p in matches if p.configuration.sensor_set == sensor_set]
        if preferred or (matches and not matches[0].configuration.has_aeb):
            chosen.append((preferred or matches)[0])
    return chosen or available[:3]


class _TablesOnce:
    """``results`` with each of its tables made once: the tables stage and the report show the
    same summary, tables and comparison (and the figures stage and the report the same figures)."""

    def __init__(self, results):
        self._results = results
        self._made: dict[str, Any] = {}

    def __getattr__(self, name: str) -> Any:
        return getattr(self._results, name)

    def _once(self, name: str, make: Callable[[], Any]) -> Any:
        if name not in self._made:
            self._made[name] = make()
        return self._made[name]

    def summary(self):
        return self._once("summary", self._results.summary)

    def tables(self):
        return self._once("tables", self._results.tables)

    def axis_tables(self):
        return self._once("axis_tables", self._results.axis_tables)

    def paper_comparison(self):
        return self._once("paper_comparison", self._results.paper_comparison)

    def figure_jobs(self):
        from .figures import figure_jobs

        return self._once("figure_jobs", lambda: figure_jobs(self._results.outcomes, tuple(self._results.parameters)))


# -- the pieces ----------------------------------------------------------------------------------
def write_summary(results, directory: Path) -> list[Path]:
    path = Path(directory) / "summary.csv"
    write_atomic(path, rounded(results.summary()).to_csv(index=False).encode("utf-8"))
    return [path]


def write_tables(results, folder: Path) -> None:
    """The paper's tables, the tables along each swept axis and "paper vs this run"."""
    for table in results.tables().values():
        table.write(folder)
    for group in results.axis_tables().values():
        for table in group:
            table.write(folder)
    comparison = results.paper_comparison()
    if comparison is not None:
        comparison.write(folder)


def submit_pictures(results, drawer, *, max_per_configuration: int = GALLERY_CAUSES):
    """Tell the stories of the gallery's cases (the kernel's recording, here) and hand their
    pictures to ``drawer``; :func:`finish_pictures` writes them."""
    from ..analysis.story import gallery_stories
    from ..study.sweep import plan_configurations
    from .gallery import PendingGallery

    planned = plan_configurations(results.study)
    chosen = _gallery_configurations(planned, set(results.outcomes["config"].unique()))
    rows = results.outcomes[results.outcomes["config"].isin([p.index for p in chosen])]
    cases = study_cases(results) if chosen else None
    choices = []
    for p in chosen:
        assert cases is not None  # loaded above whenever a configuration is chosen
        outcomes = rows[rows["config"] == p.index].reset_index(drop=True)
        choices += gallery_stories(outcomes, cases, [p.configuration], max_per_config=max_per_configuration)
    return PendingGallery(choices, drawer, "png", 90, pages=True)


def finish_pictures(pending, folder: Path) -> Section:
    """Write the pictures of :func:`submit_pictures` as they are drawn: each case's page in
    ``folder`` and the gallery section (also ``folder/gallery.html``)."""
    from .gallery import gallery_html

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    items = pending.items(pages_dir=folder)
    items = [dataclasses.replace(item, page=f"{folder.name}/{item.page}") if item.page else item for item in items]
    body = gallery_html(items)
    write_atomic(folder / GALLERY_FILE, body.encode("utf-8"))
    return Section("case-pictures", "Cases, one per crash cause", body)


def write_pictures(results, folder: Path, *, max_per_configuration: int = GALLERY_CAUSES, workers: int = 1) -> Section:
    """The gallery section (also written as ``folder/gallery.html``) and each case's page in
    ``folder``; ``workers`` > 1 draws the pictures in that many processes."""
    from .drawing import Drawer

    with Drawer(workers) as drawer:
        return finish_pictures(submit_pictures(results, drawer, max_per_configuration=max_per_configuration), folder)


def pictures_section(folder: Path) -> Section:
    """The gallery section as written by :func:`write_pictures`."""
    return Section("case-pictures", "Cases, one per crash cause", (Path(folder) / GALLERY_FILE).read_text(encoding="utf-8"))


def report_sections(results, *, figures: dict[str, list[Path]], extra_sections: Iterable[Section] = ()) -> list[Section]:
    """The report's sections: overview, tables, figures, ``extra_sections``, summary, study file,
    rejected cases, manifest (its stable part)."""
    from .figures import slug
    from .paper_comparison import synthetic_notice
    from .tables import configurations

    tables = results.tables()
    comparison = results.paper_comparison()
    labels = {f"causes-{slug(label)}": label for label in configurations(results.outcomes)["label"]}
    m = results.manifest
    cases = m.get("cases", {})
    overview = {
        "study": results.study.name,
        "cases": f"{cases.get('n_cases', '?')} simulated, {cases.get('n_rejected', '?')} rejected (source {results.study.cases.source!r})",
        "configurations": m.get("n_configurations", results.outcomes["config"].nunique()),
        "runs (case x configuration)": len(results.outcomes),
        "precrash": str(m.get("precrash_version", "?")),
        "study hash": m.get("study_hash", ""),
        "seed": results.study.seed,
    }
    return study_sections(
        overview=overview,
        description=results.study.description,
        tables=tables,
        axis_tables=results.axis_tables(),
        figures=figures,
        figure_labels=labels,
        summary=results.summary(),
        study_toml=results.study.to_toml(),
        rejected=m.get("rejected", []),
        manifest={k: m[k] for k in REPORT_MANIFEST_KEYS if k in m},
        extra_sections=extra_sections,
        notice=synthetic_notice() if results.on_default_set else "",
        paper_comparison=Section("paper-comparison", "Paper vs this run", comparison.to_html()) if comparison is not None else None,
    )


def write_report(results, path: str | Path, *, figures: dict[str, list[Path]] | None = None, extra_sections: Iterable[Section] = ()) -> Path:
    """The self-contained HTML report at ``path``; ``extra_sections`` come after the figures.

    Figures already in ``results.directory/figures`` are used; missing ones are drawn next to ``path``.
    """
    from .figures import draw_and_save, figure_jobs

    path = Path(path)
    if figures is None:
        figures = {}
        for name, job in figure_jobs(results.outcomes, tuple(results.parameters)).items():
            existing = [results.directory / "figures" / f"{name}.{kind}" for kind in ("png", "svg")] if results.directory else []
            figures[name] = existing if existing and all(p.is_file() for p in existing) else draw_and_save(job, path.parent / "figures", name)
    page = render_report(f"precrash study {results.study.name!r}", report_sections(results, figures=figures, extra_sections=extra_sections))
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(path, page.encode("utf-8"))
    return path


def _figure_files(results, folder: Path) -> dict[str, list[Path]]:
    from .figures import figure_jobs

    jobs = results.figure_jobs() if isinstance(results, _TablesOnce) else figure_jobs(results.outcomes, tuple(results.parameters))
    return {name: [folder / f"{name}.png", folder / f"{name}.svg"] for name in jobs}


# -- stages ------------------------------------------------------------------------------------------
def _swap_in(staged: Path, target: Path) -> None:
    """Move a made folder (or file) into place; the stage's record is already removed."""
    for path in sorted(staged.rglob("*")) if staged.is_dir() else [staged]:
        if path.is_file():
            fsync_path(path)
    if target.is_dir() and not target.is_symlink():
        shutil.rmtree(target)
    elif target.exists() or target.is_symlink():
        target.unlink()
    os.replace(staged, target)
    fsync_path(target.parent)


def _files_of(root: Path, target: Path) -> dict[str, str]:
    paths = sorted(p for p in target.rglob("*") if p.is_file()) if target.is_dir() else [target]
    return {p.relative_to(root).as_posix(): sha256_file(p) for p in paths}


def _key(*parts: Any) -> str:
    return hashlib.sha256(json.dumps(parts, sort_keys=True, default=str).encode()).hexdigest()


def write_deliverables(results, store=None, *, workers: int = 1, gallery: bool = True,
                       extra_sections: Iterable[Section] = ()) -> dict[str, float]:
    """Make summary, tables, figures, pictures and report; returns timings [s].

    ``store`` (an opened :class:`~precrash.study.store.ResultsStore`): skip the stages that
    verify, record each one made. Without a store, everything is written into ``results.directory``.
    ``workers`` > 1 draws the figures, the benefit section's figures and the pictures in that many processes
    (:mod:`precrash.report.drawing`): every drawing job of the stages to make is handed to them
    first, so they draw while this process writes the summary and the tables; each stage then
    writes its files as they come and is committed in the order of :data:`~precrash.study.store.STAGES`.
    A stage's time is the time this process spent on it (drawing that overlapped other stages not counted twice).
    """
    from .drawing import Drawer
    from .figures import save_figures, submit_figures

    results = _TablesOnce(results)
    directory = Path(store.directory if store is not None else results.directory)
    if directory is None:
        raise ValueError("results kept in memory need a directory to write to")
    extra_sections = list(extra_sections)
    parts = store.recorded("parts")["files"] if store is not None else None
    inputs = _key(parts, gallery, [(s.id, s.title, s.body) for s in extra_sections])
    staging = directory / ".staging"
    timings = {"tables_s": 0.0, "figures_s": 0.0, "gallery_s": 0.0, "report_s": 0.0}

    def stage_inputs(stage: str) -> str:
        if stage != "report":
            return inputs
        return _key(inputs, [store.recorded(s) for s in ("summary", "tables", "figures", "pictures")] if store else None)

    def up_to_date(stage: str) -> bool:
        if store is None:
            return False
        record = store.recorded(stage)
        return record is not None and record.get("inputs") == stage_inputs(stage) and store.problem(stage) is None

    drawing = [stage for stage in ("figures", "pictures") if not up_to_date(stage) and (stage == "figures" or gallery)]
    pending: dict[str, Any] = {}

    def make_summary(target: Path) -> None:
        write_summary(results, target.parent)

    def make_tables(target: Path) -> None:
        write_tables(results, target)
        if "benefit" in pending:
            finish_benefit(pending.pop("benefit"), target / BENEFIT_FOLDER)
        else:
            write_benefit(results, target / BENEFIT_FOLDER)

    def make_figures(target: Path) -> None:
        save_figures(pending.pop("figures"), target)

    def make_pictures(target: Path) -> None:
        if gallery:
            finish_pictures(pending.pop("pictures"), target)
        else:
            target.mkdir(parents=True)
            write_atomic(target / GALLERY_FILE, b"")

    def make_report(target: Path) -> None:
        extra = list(extra_sections)
        if gallery:
            extra.insert(0, pictures_section(directory / "cases"))
        extra.insert(0, benefit_section(directory / "tables" / BENEFIT_FOLDER))
        write_report(results, target, figures=_figure_files(results, directory / "figures"), extra_sections=extra)

    stages: list[tuple[str, str, str, Callable[[Path], None]]] = [
        ("summary", "summary.csv", "tables_s", make_summary),
        ("tables", "tables", "tables_s", make_tables),
        ("figures", "figures", "figures_s", make_figures),
        ("pictures", "cases", "gallery_s", make_pictures),
        ("report", "report.html", "report_s", make_report),
    ]
    try:
        with Drawer(workers if drawing else 1) as drawer:
            if "figures" in drawing:
                started = time.perf_counter()
                pending["figures"] = submit_figures(drawer, results.figure_jobs())
                timings["figures_s"] += time.perf_counter() - started
            if drawing and not up_to_date("tables"):  # the benefit numbers made here, its figures drawn by the pool
                started = time.perf_counter()
                pending["benefit"] = submit_benefit(results, drawer)
                timings["tables_s"] += time.perf_counter() - started
            if "pictures" in drawing:  # the stories are told here (the kernel's recording), drawn by the pool
                started = time.perf_counter()
                pending["pictures"] = submit_pictures(results, drawer)
                timings["gallery_s"] += time.perf_counter() - started
            for stage, name, timing, make in stages:
                if up_to_date(stage):
                    continue
                started = time.perf_counter()
                target = directory / name
                if store is not None:
                    store.invalidate(stage)
                shutil.rmtree(staging, ignore_errors=True)
                staging.mkdir()
                staged = staging / name
                make(staged)
                _swap_in(staged, target)
                if store is not None:
                    store.commit(stage, _files_of(directory, target), inputs=stage_inputs(stage))
                timings[timing] += time.perf_counter() - started
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return timings
