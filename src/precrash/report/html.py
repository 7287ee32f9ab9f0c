"""The study report: one self-contained HTML page (figures embedded as base64 PNG, no URLs).

The page is a list of :class:`Section` objects, each a ``<section id=...>`` with a heading, and a
navigation bar linking them. :func:`study_sections` builds the standard sections from a study's
results; callers add their own with ``extra_sections`` (placed after the figures), e.g. case
pictures. Section ids in the standard report: ``overview``, ``overall``, ``causes``, ``axes``
(one part per swept parameter, when the study sweeps any), ``other-configurations``,
``figures``, ``summary``, ``study-file``, ``rejected``, ``manifest``; tables have ids
``table-NAME`` and figures ``figure-NAME``.

Layout: the page uses the window's width (up to 1600 px); table headers wrap and each cell puts
its interval on a second line, so that the tables fit a 1366 px laptop window; long parts (the
summary per configuration, the cause tables along an axis, long lists) are collapsible
``<details>``.
"""

from __future__ import annotations

import base64
import html
import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from .tables import Table

_STYLE = """
body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; margin: 0; color: #1b1b1b; }
header, main { max-width: 1600px; margin: 0 auto; padding: 0 1.2rem; box-sizing: border-box; }
header { padding-top: 1.2rem; }
nav { position: sticky; top: 0; background: #fff; border-bottom: 1px solid #ddd; padding: .4rem 1.2rem; z-index: 1;
      display: flex; flex-wrap: wrap; gap: .15rem .9rem; }
nav a { color: #1f4e79; text-decoration: none; font-size: .85rem; white-space: nowrap; }
section { margin: 1.6rem 0; }
.notice { border-left: 4px solid #c60; background: #fff6ec; padding: 0.5rem 1rem; }
tr.target td { background: #eef6ff; }
h1 { font-size: 1.5rem; margin: 0 0 .3rem; }
h2 { font-size: 1.25rem; border-bottom: 2px solid #1f4e79; padding-bottom: .2rem; }
h3 { font-size: 1.02rem; margin-top: 1.3rem; }
table { border-collapse: collapse; margin: .4rem 0 .9rem; font-size: .8rem; }
th, td { border: 1px solid #ccc; padding: .2rem .4rem; text-align: center; }
thead th { background: #eef3f8; white-space: normal; max-width: 8.5rem; vertical-align: bottom; }
tbody th { text-align: left; background: #f8f8f8; font-weight: 600; max-width: 22rem; }
td { white-space: nowrap; }
td .ci { color: #666; font-size: .72rem; }
.table-scroll { overflow-x: auto; max-width: 100%; }
.overlap { color: #555; font-style: italic; }
.note, .table-heading { font-size: .82rem; color: #444; max-width: 62rem; }
.table-heading { font-weight: 600; margin-bottom: 0; }
figure { margin: .8rem 0 1.6rem; }
figure img { width: 100%; max-width: 1000px; height: auto; border: 1px solid #eee; }
.figure-grid { display: grid; grid-template-columns: repeat(auto-fill, minmax(560px, 1fr)); gap: 0 1.2rem; }
.figure-grid figure img { max-width: 100%; }
figcaption { font-size: .82rem; color: #444; max-width: 62rem; }
details { margin: .6rem 0; }
summary { cursor: pointer; color: #1f4e79; font-weight: 600; font-size: .9rem; }
pre { background: #f6f8fa; padding: .8rem; overflow-x: auto; font-size: .78rem; }
dl { display: grid; grid-template-columns: max-content auto; gap: .2rem 1rem; font-size: .88rem; }
dt { font-weight: 600; }
"""
#: Lists longer than this many rows are collapsed into <details>.
LONG_TABLE_ROWS = 12


@dataclass(frozen=True)
class Section:
    """One section of the report: ``id`` (HTML id), ``title`` and ``body`` (HTML)."""

    id: str
    title: str
    body: str


def figure_html(png: str | Path, name: str, caption: str) -> str:
    """A ``<figure>`` with the PNG embedded as base64."""
    data = base64.b64encode(Path(png).read_bytes()).decode("ascii")
    return (
        f"<figure id='figure-{html.escape(name)}'><img alt='{html.escape(caption)}' src='data:image/png;base64,{data}'>"
        f"<figcaption>{html.escape(caption)}</figcaption></figure>"
    )


def table_html(table: Table, level: int = 3) -> str:
    return f"<div id='table-{html.escape(table.name)}'><h{level}>{html.escape(table.title)}</h{level}>{table.to_html()}</div>"


def details_html(summary: str, body: str, open_: bool = False) -> str:
    """A collapsible block: ``summary`` (text) is the line that opens ``body`` (HTML)."""
    return f"<details{' open' if open_ else ''}><summary>{html.escape(summary)}</summary>{body}</details>"


def _text(value, float_format: str) -> str:
    if value is None or (isinstance(value, float) and value != value):
        return "–"
    return float_format.format(value) if isinstance(value, float) else str(value)


def frame_html(frame: pd.DataFrame, float_format: str = "{:.2f}") -> str:
    """A plain HTML table of a DataFrame (escaped); columns that are empty or all NaN are left out,
    a missing value in a row is '–'."""
    keep = [c for c in frame.columns if not frame[c].isna().all() and not (frame[c].astype(str) == "").all()]
    frame = frame[keep]
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in frame.columns)
    rows = []
    for values in frame.itertuples(index=False):
        cells = "".join(f"<td>{html.escape(_text(value, float_format))}</td>" for value in values)
        rows.append(f"<tr>{cells}</tr>")
    return f"<div class='table-scroll'><table><thead><tr>{head}</tr></thead><tbody>{''.join(rows)}</tbody></table></div>"


def _interval(pct: float, lo: float, hi: float) -> str:
    return "–" if pct != pct else f"{pct:.1f} ({lo:.1f}–{hi:.1f})"


def summary_display(summary: pd.DataFrame) -> pd.DataFrame:
    """The summary per configuration as the report shows it: the label says what the configuration
    is; the weighted share only where the weights move some share outside its interval (the CSV
    has every column)."""
    weighted = bool(((summary["avoided_weighted_pct"] < summary["avoided_lo_pct"] - 1e-9)
                     | (summary["avoided_weighted_pct"] > summary["avoided_hi_pct"] + 1e-9)).any())
    frame = pd.DataFrame({
        "#": summary["config"],
        "Configuration": summary["label"],
        "Sweep": summary["sweep"] if "sweep" in summary and summary["sweep"].nunique() > 1 else "",
        "Cases": summary["n_cases"],
        "Avoided": summary["n_avoided"],
        "Avoided % (95 %)": [_interval(*v) for v in summary[["avoided_pct", "avoided_lo_pct", "avoided_hi_pct"]].to_numpy()],
    })
    if weighted:
        frame["Weighted % (95 %)"] = [
            _interval(*v) for v in summary[["avoided_weighted_pct", "avoided_weighted_lo_pct", "avoided_weighted_hi_pct"]].to_numpy()
        ]
        frame["n_eff"] = summary["n_eff"].round(0)
    frame["Mean impact speed [km/h]"] = (3.6 * summary["mean_ego_impact_speed_mps"]).round(1)
    frame["Mean speed reduction [km/h]"] = (3.6 * summary["mean_speed_reduction_mps"]).round(1)
    return frame


def _definitions(items: Mapping[str, Any]) -> str:
    return "<dl>" + "".join(f"<dt>{html.escape(k)}</dt><dd>{html.escape(str(v))}</dd>" for k, v in items.items()) + "</dl>"


def _figure_caption(name: str, labels: Mapping[str, str]) -> str:
    if name == "avoidance-vs-v2x-ttc":
        return ("Avoided crashes against the V2X TTC threshold per system and sensor set; shaded: 95 % Wilson "
                "intervals (the AEB has no V2X threshold: a horizontal line and band).")
    if name == "impact-speed":
        return ("Ego impact speed without and with each system (avoided crashes at 0 km/h); coinciding curves are "
                "drawn wider underneath and dashed on top.")
    if name == "counterfactual-saved":
        return ("Crashes avoided when one cause is removed and the crash simulated again (docs/causes.md), in % of each "
                "configuration's crashes, with 95 % Wilson intervals; a crash may be saved by several removals.")
    if name.startswith("along-"):
        return f"Avoided crashes against {labels.get(name, name)}, per system; shaded: 95 % Wilson intervals."
    return (f"Crash causes: {labels.get(name, name)}. Left: primary causes, as counted in the tables; they and "
            "Avoided stack to 100 %. Right: cases flagged Friction, Steering or Opponent acceleration, whatever "
            "their primary cause; a case may carry several flags, so these do not add up.")


def _table_block(table: Table) -> str:
    block = table_html(table)
    if len(table.rows) > LONG_TABLE_ROWS:
        return details_html(f"{table.title} ({len(table.rows)} rows)", block)
    return block


def axes_section(axis_tables: Mapping[str, Sequence[Table]], figures: Mapping[str, Sequence[Path]],
                 labels: Mapping[str, str]) -> Section | None:
    """One part per swept axis: the figure of avoidance against it, the avoided table and
    (collapsed) the cause tables of each system."""
    if not axis_tables:
        return None
    from .axes import axis_name
    from .figures import slug

    parts = []
    for axis, tables in axis_tables.items():
        name = f"along-{slug(axis)}"
        parts.append(f"<h3 id='axis-{html.escape(slug(axis))}'>Along {html.escape(axis_name(axis))}</h3>")
        if name in figures:
            parts.append(figure_html(figures[name][0], name, _figure_caption(name, {name: axis_name(axis)})))
        avoided, *causes = tables
        parts.append(_table_block(avoided))
        if causes:
            body = "".join(table_html(t, level=4) for t in causes)
            parts.append(details_html(f"Crash causes by {axis_name(axis)} ({len(causes)} tables)", body))
    return Section("axes", "Along each swept parameter", "".join(parts))


def study_sections(
    *,
    overview: Mapping[str, Any],
    description: str,
    tables: Mapping[str, Table],
    figures: Mapping[str, Sequence[Path]],
    figure_labels: Mapping[str, str],
    summary: pd.DataFrame,
    study_toml: str,
    rejected: Sequence[Mapping[str, str]],
    manifest: Mapping[str, Any],
    extra_sections: Iterable[Section] = (),
    notice: str = "",
    paper_comparison: Section | None = None,
    axis_tables: Mapping[str, Sequence[Table]] | None = None,
) -> list[Section]:
    """The standard sections of a study report (see the module docstring).

    ``notice`` (HTML) opens the overview, on the report's first screen (the statement that the
    default case set is synthetic); ``paper_comparison`` follows the crash-cause tables.
    """
    notice_html = f"<div class='notice'>{notice}</div>" if notice else ""
    sections = [Section("overview", "Overview", notice_html + f"<p>{html.escape(description)}</p>" + _definitions(overview))]
    if "overall" in tables:
        sections.append(Section("overall", tables["overall"].title, tables["overall"].to_html()))
    causes = [tables[name] for name in ("causes_v2x", "causes_two_stage", "aeb_friction") if name in tables]
    if causes:
        sections.append(Section("causes", "Crash causes", "".join(table_html(t) for t in causes)))
    counterfactual = [t for name, t in tables.items() if name.startswith("counterfactual_")]
    if counterfactual:
        body = "".join(_table_block(t) for t in counterfactual)
        body += "".join(figure_html(figures[n][0], n, _figure_caption(n, figure_labels)) for n in figures if n.startswith("counterfactual-"))
        sections.append(Section("counterfactual-causes", "Counterfactual crash causes", body))
    if paper_comparison is not None:
        sections.append(paper_comparison)
    axes = axes_section(axis_tables or {}, figures, figure_labels)
    if axes is not None:
        sections.append(axes)
    if "other_configurations" in tables:
        table = tables["other_configurations"]
        body = table.to_html()
        if len(table.rows) > LONG_TABLE_ROWS:
            body = details_html(f"Avoided share of each of the {len(table.rows)} configurations", body)
        sections.append(Section("other-configurations", table.title, body))
    study_figures = [n for n in figures if not n.startswith(("along-", "causes-", "counterfactual-"))]
    cause_figures = [n for n in figures if n.startswith("causes-")]
    body = "".join(figure_html(figures[n][0], n, _figure_caption(n, figure_labels)) for n in study_figures)
    if cause_figures:
        grid = "".join(figure_html(figures[n][0], n, _figure_caption(n, figure_labels)) for n in cause_figures)
        body += f"<h3>Crash causes of each configuration</h3><div class='figure-grid'>{grid}</div>"
    sections.append(Section("figures", "Figures", body or "<p>No figures.</p>"))
    sections.extend(extra_sections)
    display = summary_display(summary) if len(summary) else summary
    sections.append(Section(
        "summary", "Summary per configuration",
        "<p class='note'>Every column, with the swept parameters and the weighted shares, is in summary.csv.</p>"
        + details_html(f"Show the {len(summary)} configurations", frame_html(display, "{:.1f}"), open_=len(summary) <= LONG_TABLE_ROWS),
    ))
    sections.append(Section("study-file", "Study file", details_html("Show the study file (TOML)", f"<pre>{html.escape(study_toml)}</pre>")))
    if rejected:
        frame = pd.DataFrame(list(rejected), columns=["case_id", "source", "reason"])
        body = f"<p>{len(frame)} cases were not simulated:</p>" + frame_html(frame)
        if len(frame) > LONG_TABLE_ROWS:
            body = details_html(f"{len(frame)} cases were not simulated", frame_html(frame))
    else:
        body = "<p>No case was rejected.</p>"
    sections.append(Section("rejected", "Rejected cases", body))
    sections.append(Section("manifest", "Manifest", details_html(
        "Show the manifest (JSON)", f"<pre>{html.escape(json.dumps(manifest, indent=2, default=str))}</pre>")))
    return sections


def render_report(title: str, sections: Sequence[Section]) -> str:
    """The whole page for ``sections``."""
    ids = [s.id for s in sections]
    doubled = sorted({i for i in ids if ids.count(i) > 1})
    if doubled:
        raise ValueError(f"report section id used twice: {', '.join(doubled)}")
    nav = "".join(f"<a href='#{html.escape(s.id)}'>{html.escape(s.title)}</a>" for s in sections)
    body = "\n".join(
        f"<section id='{html.escape(s.id)}'><h2>{html.escape(s.title)}</h2>\n{s.body}\n</section>" for s in sections
    )
    return (
        "<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
        "<meta name='viewport' content='width=device-width, initial-scale=1'>"
        f"<title>{html.escape(title)}</title><style>{_STYLE}</style></head>\n<body>"
        f"<header><h1>{html.escape(title)}</h1></header><nav>{nav}</nav><main>\n{body}\n</main></body></html>\n"
    )


def write_report(path: str | Path, title: str, sections: Sequence[Section]) -> Path:
    """Render and write the page."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(render_report(title, sections), encoding="utf-8")
    return path
