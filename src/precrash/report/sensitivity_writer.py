"""Writing a sensitivity analysis into its results folder, one committed stage each.

The stages are the study's ``tables`` (``tables/sensitivity.md``, ``.csv`` and
``sensitivity_points.csv``), ``figures`` (one chart per base configuration) and ``report``
(``report.html``: the overview, "What this result depends on", the factors, the study file and the
rejected cases). As in :mod:`precrash.report.writer`, a stage whose files verify and whose inputs
(the outcome parts) are unchanged is skipped, any other made in ``.staging/``, moved into place
and recorded; the files depend only on the outcomes, so a resumed run writes the same bytes.
"""

from __future__ import annotations

import html
import shutil
from pathlib import Path

import numpy as np
import pandas as pd

from ..files import write_atomic
from .html import Section, details_html, frame_html, render_report
from .sensitivity import depends_on_section, sensitivity_markdown, write_sensitivity_figures
from .writer import _files_of, _key, _swap_in


def points_frame(plan, sensitivity, indices_runs: pd.DataFrame) -> pd.DataFrame:
    """Every point of the design: base configuration, point, its ``config`` and the value of each
    factor (empty one at a time where the point leaves it at the base's value), and the avoided share of its configuration (unweighted and weighted, %)."""
    from ..study.indices import AVOIDED, output_shares

    shares = output_shares(indices_runs)
    rows = []
    for points in plan.bases:
        factors = points.values
        for j, (name, config) in enumerate(zip(points.names, points.configs)):
            row = {"base_config": points.base.index, "base": points.base.label, "point": name, "config": int(config)}
            row |= {f.label: (None if np.isnan(v) else float(v)) for f, v in zip(sensitivity.factor, factors[j])}
            row |= {"avoided_pct": float(shares.loc[config, (AVOIDED, False)]),
                    "avoided_weighted_pct": float(shares.loc[config, (AVOIDED, True)])}
            rows.append(row)
    return pd.DataFrame(rows)


def case_set_words(run) -> str:
    source = run.study.cases.source
    cases = run.manifest.get("cases", {})
    words = f"{source!r}, {cases.get('n_cases', '?')} cases"
    if source == "default":
        words += " (the synthetic default set, not GIDAS)"
    return words


def _factors_html(sensitivity) -> str:
    rows = [{"factor": f.label, "settings": ", ".join(f.settings), "low": f.low, "high": f.high,
             "distribution": f.distribution + (f" (mean {f.mean:g}, sd {f.sd:g})" if f.distribution == "normal" else "")
             + (f" (mode {f.mode:g})" if f.distribution == "triangular" else ""), "why": f.why} for f in sensitivity.factor]
    return frame_html(pd.DataFrame(rows), float_format="{:g}")


def report_sections(run, indices: pd.DataFrame, figures: dict[str, list[Path]]) -> list[Section]:
    from .paper_comparison import synthetic_notice

    sensitivity = run.study.sensitivity
    m = run.manifest
    overview = {
        "study": run.study.name,
        "case set": case_set_words(run),
        "method": sensitivity.method + (f", samples {sensitivity.n_samples}" if sensitivity.n_samples else ""),
        "factors": len(sensitivity.factor),
        "base configurations": indices["config"].nunique() if len(indices) else 0,
        "configurations simulated": m.get("n_configurations"),
        "runs (case x configuration)": m.get("n_runs"),
        "precrash": m.get("precrash_version"),
        "study hash": m.get("study_hash"),
    }
    items = "".join(f"<dt>{html.escape(str(k))}</dt><dd>{html.escape(str(v))}</dd>" for k, v in overview.items())
    notice = synthetic_notice() if run.study.cases.source == "default" else ""
    rejected = pd.DataFrame(m.get("rejected", []), columns=["case_id", "source", "reason"])
    return [
        Section("overview", "Overview", notice + f"<p>{html.escape(run.study.description)}</p><dl>{items}</dl>"),
        depends_on_section(indices, sensitivity.method, figures, case_set_words(run)),
        Section("factors", "Factors and their ranges", _factors_html(sensitivity)),
        Section("study-file", "Study file", details_html("the resolved study", f"<pre>{html.escape(run.study.to_toml())}</pre>")),
        Section("rejected", "Rejected cases", details_html(f"{len(rejected)} cases", frame_html(rejected)) if len(rejected) else "<p>none</p>"),
    ]


def write_sensitivity(run, plan, indices: pd.DataFrame, store=None) -> None:
    """Write the tables, figures and report of a sensitivity run into its folder (see the module docstring)."""
    directory = Path(store.directory if store is not None else run.directory)
    method = run.study.sensitivity.method
    parts = store.recorded("parts")["files"] if store is not None else None
    inputs = _key("sensitivity", parts)
    staging = directory / ".staging"

    def up_to_date(stage: str) -> bool:
        if store is None:
            return False
        record = store.recorded(stage)
        return record is not None and record.get("inputs") == inputs and store.problem(stage) is None

    def make_tables(target: Path) -> None:
        target.mkdir(parents=True)
        heading = f"What the results of {run.study.name!r} depend on ({case_set_words(run)})"
        write_atomic(target / "sensitivity.md", sensitivity_markdown(indices, method, heading).encode("utf-8"))
        write_atomic(target / "sensitivity.csv", indices.to_csv(index=False).encode("utf-8"))
        write_atomic(target / "sensitivity_points.csv", points_frame(plan, run.study.sensitivity, run.runs).to_csv(index=False).encode("utf-8"))

    def make_figures(target: Path) -> None:
        target.mkdir(parents=True)
        write_sensitivity_figures(indices, method, target)

    def make_report(target: Path) -> None:
        figures_folder = directory / "figures"
        figures = {p.stem: [p] for p in sorted(figures_folder.glob("sensitivity-*.png"))}
        page = render_report(f"precrash sensitivity {run.study.name!r}", report_sections(run, indices, figures))
        write_atomic(target, page.encode("utf-8"))

    try:
        for stage, name, make in (("tables", "tables", make_tables), ("figures", "figures", make_figures),
                                  ("report", "report.html", make_report)):
            if up_to_date(stage):
                continue
            if store is not None:
                store.invalidate(stage)
            shutil.rmtree(staging, ignore_errors=True)
            staging.mkdir()
            staged = staging / name
            make(staged)
            _swap_in(staged, directory / name)
            if store is not None:
                store.commit(stage, _files_of(directory, directory / name), inputs=inputs)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
