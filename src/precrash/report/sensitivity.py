"""The deliverables of a sensitivity analysis: ranked tables, figures and "What this result depends on".

From the long-form indices of :func:`precrash.study.indices.sensitivity_indices`:

- ``tables/sensitivity.csv``: every index of every output (avoided share and each cause share,
  unweighted and weighted) of every base configuration; ``tables/sensitivity.md``: per base
  configuration the factors ranked by what they do to the avoided share (unweighted; the
  weighted ranking where it differs), and per cause share its three strongest factors;
  ``tables/sensitivity_points.csv``: every point of the design, its configuration and shares;
- ``figures/sensitivity-SLUG.png/.svg`` per base configuration: a tornado chart of the avoided
  share (one at a time: the share at each factor's low and high value, around the base's), the
  first-order and total Sobol' indices with their intervals, or Morris's mu* (with its
  interval) against sigma;
- the report section "What this result depends on": the ranked tables and the figures.
"""

from __future__ import annotations

import html
from pathlib import Path

import numpy as np
import pandas as pd

from ..figure_files import new_figure, save_figure_formats
from ..vocabulary import cause_label
from .figures import slug
from .html import Section, figure_html, frame_html

#: What each method's indices are called in the tables.
_MEASURE_WORDS = {
    "oat": "swing = largest minus smallest avoided share of low, base and high [percentage points]",
    "sobol": "ST = total Sobol' index (share of the output's variance that involves the factor); S1 = first-order index",
    "morris": "mu* = mean absolute elementary effect [percentage points over the factor's range low to high]; sigma = their spread",
}
#: Causes per table of the strongest factors of each cause share.
TOP_FACTORS = 3


def _output_label(output: str) -> str:
    return "Avoided" if output == "avoided" else cause_label(output)


def _fmt(value: float, digits: int = 2) -> str:
    return "–" if value != value else f"{value:.{digits}f}"


def ranked(indices: pd.DataFrame, method: str, config: int, output: str = "avoided", weighted: bool = False) -> pd.DataFrame:
    """The factors of one base configuration that apply to its system, ranked for one output: a display frame."""
    rows = indices[(indices["config"] == config) & (indices["output"] == output) & (indices["weighted"] == weighted)
                   & indices["applies"]]
    columns = ["rank", "factor", "range"] + {"oat": ["at low [%]", "at high [%]", "swing [pp]"], "sobol": ["ST", "S1"]}.get(
        method, ["mu* [pp]", "mu [pp]", "sigma [pp]"])
    shown = []
    for r in rows.sort_values(["rank", "factor"]).itertuples(index=False):
        row = {"rank": r.rank, "factor": r.factor, "range": f"{r.low:g} to {r.high:g}"}
        if method == "oat":
            row |= {"at low [%]": _fmt(r.value_low, 1), "at high [%]": _fmt(r.value_high, 1), "swing [pp]": _fmt(r.swing, 1)}
        elif method == "sobol":
            row |= {"ST": f"{r.ST:.3f} ± {r.ST_conf:.3f}", "S1": f"{r.S1:.3f} ± {r.S1_conf:.3f}"}
        else:
            row |= {"mu* [pp]": f"{r.mu_star:.2f} ± {r.mu_star_conf:.2f}", "mu [pp]": _fmt(r.mu), "sigma [pp]": _fmt(r.sigma)}
        shown.append(row)
    return pd.DataFrame(shown, columns=columns)  # no rows where no factor applies to the system


def _markdown(frame: pd.DataFrame) -> str:
    head = "| " + " | ".join(map(str, frame.columns)) + " |\n|" + "---|" * len(frame.columns) + "\n"
    return head + "".join("| " + " | ".join(str(v) for v in row) + " |\n" for row in frame.itertuples(index=False))


def not_applying(indices: pd.DataFrame, config: int) -> list[str]:
    """The factors none of whose settings the base configuration's system uses."""
    rows = indices[(indices["config"] == config) & ~indices["applies"]]
    return list(dict.fromkeys(rows["factor"]))


def _not_applying_words(indices: pd.DataFrame, config: int) -> str:
    names = not_applying(indices, config)
    return f"Not used by this system (every index 0): {', '.join(names)}." if names else ""


def _bases(indices: pd.DataFrame) -> list[tuple[int, str]]:
    first = indices.drop_duplicates("config")
    return list(zip(first["config"].astype(int), first["label"]))


def strongest_by_cause(indices: pd.DataFrame, method: str, config: int, weighted: bool = False) -> pd.DataFrame:
    """Per cause share of a base configuration: its value and its :data:`TOP_FACTORS` strongest factors."""
    from ..study.indices import MEASURE

    measure = MEASURE[method]
    rows = indices[(indices["config"] == config) & (indices["weighted"] == weighted) & (indices["output"] != "avoided")
                   & indices["applies"]]
    shown = []
    for output, group in rows.groupby("output", sort=True):
        top = group.sort_values(["rank", "factor"]).head(TOP_FACTORS)
        factors = ", ".join(f"{t.factor} ({getattr(t, measure):.2f})" for t in top.itertuples() if getattr(t, measure) > 0)
        shown.append({"cause": _output_label(str(output)), "share at base [%]": _fmt(group["value"].iloc[0], 1),
                      f"strongest factors ({measure})": factors or "none moves it"})
    return pd.DataFrame(shown)


def sensitivity_markdown(indices: pd.DataFrame, method: str, heading: str) -> str:
    """``tables/sensitivity.md``: per base configuration, the ranked factors of the avoided share
    (the weighted ranking too where it differs), and the strongest factors of each cause share."""
    parts = [f"# {heading}\n", f"Method: {method}. {_MEASURE_WORDS[method]}.\n"]
    for config, label in _bases(indices):
        rows = indices[(indices["config"] == config) & (indices["output"] == "avoided")]
        value = rows["value"].iloc[0] if len(rows) else float("nan")
        parts.append(f"## {label}\n\nAvoided share at the base configuration: {_fmt(value, 1)} %.\n")
        unweighted = ranked(indices, method, config)
        if len(unweighted):
            parts.append(_markdown(unweighted))
        if _not_applying_words(indices, config):
            parts.append(_not_applying_words(indices, config) + "\n")
        weighted = ranked(indices, method, config, weighted=True)
        if list(weighted["factor"]) != list(unweighted["factor"]):
            parts.append("\nWeighted by the case weights (the ranking differs):\n\n" + _markdown(weighted))
        causes = strongest_by_cause(indices, method, config)
        if len(causes):
            parts.append("\nCause shares (unweighted) and the factors that move them most:\n\n" + _markdown(causes))
    return "\n".join(parts)


# -- figures -------------------------------------------------------------------------------------
def _tick(row) -> str:
    return f"{row.factor}\n{row.low:g} to {row.high:g}"


def _factor_axes(figure, n: int):
    axes = figure.subplots()
    axes.set_yticks(np.arange(n))
    axes.invert_yaxis()
    axes.grid(axis="x", alpha=0.3)
    return axes


def tornado_chart(rows: pd.DataFrame, title: str):
    """One at a time: the avoided share at each factor's low and high value around the base's."""
    rows = rows.sort_values(["rank", "factor"])
    figure = new_figure(figsize=(8.0, 0.45 * len(rows) + 1.4), layout="constrained")
    axes = _factor_axes(figure, len(rows))
    base = float(rows["value"].iloc[0])
    y = np.arange(len(rows))
    axes.barh(y, rows["value_low"] - base, left=base, color="#4a7ebb", label="at low")
    axes.barh(y, rows["value_high"] - base, left=base, color="#d9822b", alpha=0.85, label="at high")
    axes.axvline(base, color="black", linewidth=1)
    axes.set_yticklabels([_tick(r) for r in rows.itertuples()], fontsize=8)
    axes.margins(x=0.08)
    axes.set_xlabel("avoided share [%] (line: base configuration)")
    axes.set_title(title, fontsize=10)
    axes.legend(loc="lower right", fontsize=8)
    return figure


def sobol_chart(rows: pd.DataFrame, title: str):
    """First-order and total Sobol' indices of the avoided share, with their intervals."""
    rows = rows.sort_values(["rank", "factor"])
    figure = new_figure(figsize=(8.0, 0.5 * len(rows) + 1.4), layout="constrained")
    axes = _factor_axes(figure, len(rows))
    y = np.arange(len(rows))
    axes.barh(y - 0.2, rows["ST"], height=0.38, xerr=rows["ST_conf"], color="#1f4e79", label="ST (total)", capsize=2)
    axes.barh(y + 0.2, rows["S1"], height=0.38, xerr=rows["S1_conf"], color="#8fb3d9", label="S1 (first order)", capsize=2)
    axes.set_yticklabels([_tick(r) for r in rows.itertuples()], fontsize=8)
    axes.set_xlabel("Sobol' index of the avoided share (bars: confidence interval)")
    axes.set_title(title, fontsize=10)
    axes.legend(loc="lower right", fontsize=8)
    return figure


def morris_chart(rows: pd.DataFrame, title: str):
    """Morris screening of the avoided share: mu* (with its interval) against sigma."""
    figure = new_figure(figsize=(7.0, 5.0), layout="constrained")
    axes = figure.subplots()
    axes.errorbar(rows["mu_star"], rows["sigma"], xerr=rows["mu_star_conf"], fmt="o", color="#1f4e79", capsize=2)
    for r in rows.itertuples():
        if r.mu_star > 0 or r.sigma > 0:
            axes.annotate(r.factor, (r.mu_star, r.sigma), fontsize=7, xytext=(3, 3), textcoords="offset points")
    axes.set_xlabel("mu* [percentage points over the factor's range]")
    axes.set_ylabel("sigma")
    axes.grid(alpha=0.3)
    axes.set_title(title, fontsize=10)
    return figure


_CHARTS = {"oat": tornado_chart, "sobol": sobol_chart, "morris": morris_chart}


def write_sensitivity_figures(indices: pd.DataFrame, method: str, folder: Path) -> dict[str, list[Path]]:
    """One figure per base configuration (``sensitivity-SLUG``), of its avoided share."""
    written = {}
    for config, label in _bases(indices):
        rows = indices[(indices["config"] == config) & (indices["output"] == "avoided") & ~indices["weighted"] & indices["applies"]]
        if rows.empty:
            continue
        name = f"sensitivity-{slug(label)}"
        written[name] = save_figure_formats(_CHARTS[method](rows, label), folder, name, dpi=110)
    return written


# -- the report section -------------------------------------------------------------------------
def depends_on_section(indices: pd.DataFrame, method: str, figures: dict[str, list[Path]], case_set: str) -> Section:
    """The report's section "What this result depends on": per base configuration, the factors
    ranked by what they do to its avoided share, its figure and the strongest factors of each cause."""
    body = [f"<p>Case set: {html.escape(case_set)}. Method: {html.escape(method)}; {html.escape(_MEASURE_WORDS[method])}. "
            "Every index of every output (each cause share, weighted too) is in <code>tables/sensitivity.csv</code>.</p>"]
    for config, label in _bases(indices):
        rows = indices[(indices["config"] == config) & (indices["output"] == "avoided")]
        value = rows["value"].iloc[0] if len(rows) else float("nan")
        body.append(f"<h3>{html.escape(label)}</h3><p>Avoided share at the base configuration: {_fmt(value, 1)} %.</p>")
        body.append(frame_html(ranked(indices, method, config)))
        if _not_applying_words(indices, config):
            body.append(f"<p>{html.escape(_not_applying_words(indices, config))}</p>")
        name = f"sensitivity-{slug(label)}"
        if name in figures:
            body.append(figure_html(figures[name][0], name, f"{label}: what moves the avoided share"))
        causes = strongest_by_cause(indices, method, config)
        if len(causes):
            body.append("<p>Cause shares and the factors that move them most:</p>" + frame_html(causes))
    return Section("depends-on", "What this result depends on", "\n".join(body))
