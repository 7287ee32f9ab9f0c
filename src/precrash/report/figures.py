"""The paper's figures from a study's outcome table (matplotlib, PNG and SVG).

- :func:`cause_chart`: the crash causes of one configuration in two panels. Left, the *primary*
  causes (exclusive; the numbers are those of the cause tables), drawn like the paper's figures
  as bands of the cumulative share of cases, so that primary causes and Avoided stack to 100 %;
  for the 2-stage brake the categories are the largest cause pairs (AEB cause & partial-brake
  cause) and "other". Right, the *flags* Friction, Steering and Opponent acceleration (a crash
  may carry several, whatever its primary cause), in % of all cases: they do not add up.
- :func:`avoidance_vs_ttc`: avoided share against the V2X TTC threshold per system and sensor
  set, with 95 % Wilson bands; the AEB alone (no threshold) as a horizontal line and band.
- :func:`avoidance_along_axis`: avoided share against any swept parameter, one panel per
  system, one line with its 95 % band per group of configurations (:mod:`precrash.report.axes`).
- :func:`impact_speed`: cumulative distribution of the ego impact speed without a system (the
  recorded speed at first contact) and with each system (avoided crashes at 0 km/h); curves that
  coincide stay visible through line styles and widths.
- :func:`saved_chart`: the counterfactual causes (docs/causes.md): per removal, the share of each
  configuration's crashes it saves, with 95 % intervals.

Figures are built on :class:`matplotlib.figure.Figure` directly (no pyplot state), so they can
be drawn from any thread or process.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from ..analysis.metrics import share
from ..figure_files import figure_formats_bytes, new_figure, save_figure_formats
from ..schema import config_rows
from ..vocabulary import (
    AVOIDED,
    AVOIDED_COLOUR,
    CAUSE_COLOURS,
    CAUSE_LABELS,
    SENSOR_SET_LABELS,
    SENSOR_SET_STYLES,
    SYSTEM_COLOURS,
    SYSTEM_LABELS,
    cause_label,
)
from .counterfactual import REMOVAL_LABELS, saved_chart_data
from .tables import CAUSE_COLUMNS, OTHER, STAGE_OF, TTC, TWO_STAGE_PAIRS, cause_labels, configurations

if TYPE_CHECKING:  # matplotlib is imported where a figure is drawn (figure_files.new_figure)
    from matplotlib.figure import Figure

LABELS = CAUSE_LABELS
#: Colours of the paper's figures (RGB 0-255), per displayed category.
COLOURS = {**{cause_label(key): colour for key, colour in CAUSE_COLOURS.items()}, AVOIDED: AVOIDED_COLOUR}
SECONDARY = tuple((key, CAUSE_LABELS[key]) for key in ("fri", "ste", "opp_a"))
KMH_PER_MPS = 3.6
CURVE_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#17becf")
LINE_STYLES = ("-", "--", ":", "-.")
#: Most lines (or curves) in one panel; more are left to the tables.
MAX_LINES = 6


def _rgb(colour) -> tuple[float, float, float]:
    return tuple(c / 255 for c in colour)


@dataclass(frozen=True)
class Band:
    """A band of cumulative share [%] drawn on one category's bar."""

    category: str
    lo: float
    hi: float


@dataclass(frozen=True)
class CauseBands:
    """The bands of a cause chart, the categories in order and the share of each (primary causes)."""

    categories: list[str]
    bands: list[Band]
    shares: dict[str, float]
    n: int


def cause_bands(rows: pd.DataFrame) -> CauseBands:
    """The bands of one configuration's primary-cause panel (shares of all its cases, unweighted).

    Every category is one band; the bands follow each other, so that they stack to 100 %.
    """
    system = rows["system"].iloc[0]
    n = len(rows)
    cause = cause_labels(rows)
    avoided = rows["avoided"].to_numpy(dtype=bool)
    if system in STAGE_OF:
        categories = [*CAUSE_COLUMNS, AVOIDED]
    else:
        counts = pd.Series(cause[~avoided]).value_counts()
        ordered = sorted(counts.index, key=lambda label: (-counts[label], label))
        if system == "two-stage" and len(ordered) > TWO_STAGE_PAIRS + 1:
            ordered = [*ordered[:TWO_STAGE_PAIRS], OTHER]
        categories = [*ordered, AVOIDED]
    named = set(categories) - {OTHER, AVOIDED}
    masks = {c: cause == c for c in named}
    if OTHER in categories:
        masks[OTHER] = ~avoided & ~np.isin(cause, list(named))
    masks[AVOIDED] = avoided
    bands, shares, level = [], {}, 0.0
    for category in categories:
        height = 100.0 * float(np.count_nonzero(masks[category])) / n
        shares[category] = height
        if height > 0:
            bands.append(Band(category, level, level + height))
            level += height
    return CauseBands(categories, bands, shares, n)


def flag_shares(rows: pd.DataFrame) -> dict[str, dict[str, float]]:
    """Share of all cases [%] flagged Friction, Steering and Opponent acceleration, per stage fitted."""
    system = rows["system"].iloc[0]
    stages = {"aeb": ["aeb"], "v2x": ["pb"], "two-stage": ["aeb", "pb"]}.get(system, [])
    return {stage: {label: 100.0 * float(rows[f"flag_{stage}_{key}"].mean()) for key, label in SECONDARY} for stage in stages}


def cause_chart_columns(rows: pd.DataFrame) -> pd.DataFrame:
    """The columns of a configuration's rows that :func:`cause_chart` reads: its drawing job
    gets these alone, so that the drawing cache's key digests (and a pool pickles) a few columns
    instead of all ~60 (a fifth of the time)."""
    flags = [f"flag_{stage}_{key}" for stage in ("aeb", "pb") for key, _ in SECONDARY]
    return rows[[c for c in ("system", "cause", "avoided", *flags) if c in rows.columns]]


def _colour_of(category: str):
    first = category.split(" & ")[0].removesuffix(" x2")
    return _rgb(COLOURS.get(category, COLOURS.get(first, (127, 127, 127))))


STAGE_NAMES = {"aeb": "AEB stage", "pb": "partial-brake stage"}


def cause_chart(rows: pd.DataFrame, title: str | None = None) -> Figure:
    """The crash-cause chart of one configuration's outcome rows (see the module docstring)."""
    data = cause_bands(rows)
    flags = flag_shares(rows)
    x = {c: i for i, c in enumerate(data.categories)}
    figure = new_figure(figsize=(9.0, 3.6), layout="constrained")
    causes_axes, flags_axes = figure.subplots(1, 2, width_ratios=[3.2, 1] if flags else [1, 0.01])
    width = 0.8
    causes_axes.bar(range(len(x)), [100] * len(x), width=width, color="0.5", alpha=0.25, zorder=0)
    for band in data.bands:
        causes_axes.bar(x[band.category], band.hi - band.lo, bottom=band.lo, width=width, color=_colour_of(band.category), zorder=2)
    for level in sorted({round(b.hi, 9) for b in data.bands})[:-1]:
        causes_axes.axhline(level, color="black", alpha=0.35, linewidth=0.6, zorder=1)
    for category, i in x.items():
        causes_axes.text(i, 101, f"{data.shares[category]:.1f}%", ha="center", va="bottom", fontsize=7)
    two_stage = rows["system"].iloc[0] == "two-stage"
    causes_axes.set_xticks(range(len(x)), data.categories, rotation=30 if len(x) > 9 or two_stage else 0,
                           ha="right" if two_stage else "center", fontsize=8)
    causes_axes.set_ylim(0, 108)
    causes_axes.set_xlim(-0.6, len(x) - 0.4)
    causes_axes.set_xlabel("Primary cause (stacks to 100 %)")
    causes_axes.set_ylabel(f"Cases in % of n={data.n}")
    if flags:
        labels = [label for _, label in SECONDARY]
        step = 0.8 / len(flags)
        for j, (stage, values) in enumerate(flags.items()):
            positions = np.arange(len(labels)) - 0.4 + step * (j + 0.5)
            bars = flags_axes.bar(positions, [values[label] for label in labels], width=step * 0.9,
                                  color=[_colour_of(label) for label in labels], alpha=1.0 if j == 0 else 0.55,
                                  label=STAGE_NAMES[stage] if len(flags) > 1 else None)
            for bar, label in zip(bars, labels):
                flags_axes.text(bar.get_x() + bar.get_width() / 2, bar.get_height(), f"{values[label]:.1f}%",
                                ha="center", va="bottom", fontsize=7)
        flags_axes.set_xticks(range(len(labels)), labels, fontsize=8)
        top = max(max(v.values()) for v in flags.values())
        flags_axes.set_ylim(0, max(5.0, 1.25 * top))
        flags_axes.set_xlabel("Flagged (may overlap)")
        flags_axes.set_ylabel("Cases in %")
        if len(flags) > 1:
            flags_axes.legend(fontsize=6, loc="upper left", frameon=False)
    else:
        flags_axes.set_axis_off()
    if title:
        figure.suptitle(title, fontsize=10)
    return figure


def _band(axes, x, values, lo, hi, colour, line, marker, label) -> None:
    """A line with markers and its 95 % interval as a shaded band."""
    axes.fill_between(x, lo, hi, color=colour, alpha=0.15, linewidth=0)
    axes.plot(x, values, color=colour, linestyle=line, marker=marker, label=label, linewidth=1.2, markersize=5)


def avoidance_vs_ttc(outcomes: pd.DataFrame) -> Figure:
    """Avoided share against the V2X TTC threshold, per system and sensor set (plain configurations)."""
    configs = configurations(outcomes)
    plain = configs[configs["variant"] == ""]
    figure = new_figure(figsize=(6.4, 4.6), layout="constrained")
    axes = figure.add_subplot()
    ttcs = sorted(plain[TTC].dropna().astype(float).unique())
    span = (min(ttcs) - 0.1, max(ttcs) + 0.1) if ttcs else (0.9, 2.1)
    # Sensor sets often give equal shares (the V2X brake does not use them): dodge them apart.
    sensor_sets = [s for s in SENSOR_SET_STYLES if s in set(plain["sensor_set"])]
    dodge = {s: 0.012 * (i - (len(sensor_sets) - 1) / 2) for i, s in enumerate(sensor_sets)}
    for (system, sensor_set), group in plain.groupby(["system", "sensor_set"], sort=False):
        marker, line = SENSOR_SET_STYLES.get(sensor_set, ("o", "-"))
        label = f"{SYSTEM_LABELS[system]} {SENSOR_SET_LABELS[sensor_set]}"
        shares = [_avoided_share(outcomes, c) for c in group["config"]]
        values = np.array([s.pct for s in shares])
        lo, hi = np.array([s.lo_pct for s in shares]), np.array([s.hi_pct for s in shares])
        colour = SYSTEM_COLOURS.get(system, "black")
        if group[TTC].isna().all():
            _band(axes, np.array(span), np.full(2, values[0]), np.full(2, lo[0]), np.full(2, hi[0]), colour, line, None, label)
            continue
        order = np.argsort(group[TTC].to_numpy())
        x = group[TTC].to_numpy()[order] + dodge.get(sensor_set, 0.0)
        _band(axes, x, values[order], lo[order], hi[order], colour, line, marker, label)
    axes.set_xlim(*span)
    axes.set_ylim(0, 102)
    axes.set_xlabel("V2X TTC threshold [s]")
    axes.set_ylabel("Avoided crashes [% of cases]")
    axes.grid(alpha=0.3)
    figure.legend(*axes.get_legend_handles_labels(), fontsize=7, ncols=3, loc="outside lower center", frameon=False)
    return figure


def avoidance_along_axis(outcomes: pd.DataFrame, axis: str, parameters: tuple[str, ...] = ()) -> Figure:
    """Avoided share against one swept axis, a panel per system, a line and 95 % band per group."""
    from .axes import axis_analyses, axis_name, format_value

    analysis = next(a for a in axis_analyses(outcomes, list(parameters)) if a.axis == axis)
    systems = [s for s in ("none", "aeb", "v2x", "two-stage") if any(g.system == s for g in analysis.groups)]
    numeric = all(isinstance(v, (int, float, np.number)) and not isinstance(v, (bool, np.bool_)) for v in analysis.values)
    positions = {v: (float(v) if numeric else i) for i, v in enumerate(analysis.values)}  # choices: evenly, in order
    figure = new_figure(figsize=(4.2 * len(systems), 3.9), layout="constrained")
    axes_list = figure.subplots(1, len(systems), sharey=True, squeeze=False)[0]
    for axes, system in zip(axes_list, systems):
        groups = [g for g in analysis.groups if g.system == system]
        title = SYSTEM_LABELS[system]
        if len(groups) > MAX_LINES:  # keep a panel readable: the reference sensor set (the tables have all)
            sensor_set = "1R1V" if any(g.sensor_set == "1R1V" for g in groups) else groups[0].sensor_set
            shown = [g for g in groups if g.sensor_set == sensor_set][:MAX_LINES]
            title += f" ({SENSOR_SET_LABELS.get(sensor_set, sensor_set)}: {len(shown)} of {len(groups)} lines)"
            groups = shown
        for i, group in enumerate(groups):
            values = list(group.configs)
            shares = [_avoided_share(outcomes, group.configs[v]) for v in values]
            x = np.array([positions[v] for v in values])
            _band(axes, x, np.array([s.pct for s in shares]), np.array([s.lo_pct for s in shares]),
                  np.array([s.hi_pct for s in shares]), CURVE_COLOURS[i % len(CURVE_COLOURS)],
                  LINE_STYLES[(i // len(CURVE_COLOURS)) % len(LINE_STYLES)], "osd^v<>p"[i % 8],
                  group.label.removeprefix(SYSTEM_LABELS[system]).strip(" ,") or SYSTEM_LABELS[system])
        axes.set_title(title, fontsize=10, y=1.0)  # y given: not re-placed at each draw (no tick labels on top)
        axes.set_xlabel(axis_name(axis))
        if not numeric:
            axes.set_xticks(list(positions.values()), [format_value(v) for v in analysis.values])
        axes.grid(alpha=0.3)
        axes.legend(fontsize=6, loc="best", ncols=1 if len(groups) <= 6 else 2)
    axes_list[0].set_ylabel("Avoided crashes [% of cases, 95 % band]")
    axes_list[0].set_ylim(0, 102)
    return figure


def _avoided_share(outcomes: pd.DataFrame, config: int):
    rows = config_rows(outcomes, config)
    return share(rows["avoided"].to_numpy(dtype=bool), rows["weight"].to_numpy())


def _ecdf(values_kmh: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    x = np.sort(values_kmh)
    return np.concatenate([[0.0], x]), np.concatenate([[0.0], 100.0 * np.arange(1, x.size + 1) / x.size])


def impact_speed(outcomes: pd.DataFrame) -> Figure:
    """Cumulative distributions of the ego impact speed without and with each system."""
    configs = configurations(outcomes)
    systems = [s for s in ("aeb", "v2x", "two-stage") if s in set(configs["system"])]
    figure = new_figure(figsize=(4.0 * max(1, len(systems)), 3.6), layout="constrained")
    axes_list = figure.subplots(1, max(1, len(systems)), sharey=True, squeeze=False)[0]
    for axes, system in zip(axes_list, systems):
        mine = configs[configs["system"] == system]
        present = set(mine["sensor_set"])
        sensor_set = "1R1V" if "1R1V" in present else mine["sensor_set"].iloc[0]
        mine = mine[mine["sensor_set"] == sensor_set]
        title = f"{SYSTEM_LABELS[system]} {SENSOR_SET_LABELS[sensor_set]}"
        if len(mine) > MAX_LINES:
            title += f" (first {MAX_LINES} of {len(mine)} configurations)"
            mine = mine.iloc[:MAX_LINES]
        first = config_rows(outcomes, mine["config"].iloc[0])
        axes.step(*_ecdf(first["ego_speed_at_tc_mps"].to_numpy() * KMH_PER_MPS), where="post", color="black",
                  linewidth=1.6, zorder=1, label="without system (recorded)")
        # Curves may coincide over long stretches (a variant that changes only fast cases): the
        # earlier ones are drawn wider and underneath, each with its own dash pattern.
        count = len(mine)
        for i, config in enumerate(mine.itertuples(index=False)):
            rows = config_rows(outcomes, config.config)
            speeds = np.where(rows["avoided"].to_numpy(dtype=bool), 0.0, rows["ego_impact_speed_mps"].to_numpy()) * KMH_PER_MPS
            name = config.label.removeprefix(f"{SYSTEM_LABELS[system]} {SENSOR_SET_LABELS[sensor_set]}").strip(" ,()")
            axes.step(*_ecdf(speeds), where="post", color=CURVE_COLOURS[i % len(CURVE_COLOURS)],
                      linewidth=1.1 + 1.1 * (count - 1 - i), linestyle=LINE_STYLES[i % len(LINE_STYLES)],
                      zorder=2 + i, label=f"with system{': ' + name if name else ''}")
        axes.set_title(title, fontsize=9, y=1.0)  # y given: not re-placed at each draw (no tick labels on top)
        axes.set_xlabel("Ego impact speed [km/h]")
        axes.set_xlim(left=0)
        axes.grid(alpha=0.3)
        axes.legend(fontsize=7, loc="lower right")
    axes_list[0].set_ylabel("Cases with impact speed ≤ v [%]")
    axes_list[0].set_ylim(0, 101)
    return figure


def saved_chart(data: pd.DataFrame) -> Figure:
    """Horizontal bars: per removal, the share of each configuration's crashes it saves, with 95 % intervals."""
    removals = list(REMOVAL_LABELS.values())
    configs = list(dict.fromkeys(data["row"]))
    figure = new_figure(figsize=(7.5, 1.4 + 0.18 * len(removals) * max(1, len(configs))), layout="constrained")
    axes = figure.subplots()
    height = 0.8 / max(1, len(configs))
    y = np.arange(len(removals))
    for i, config in enumerate(configs):
        cells = data[data["row"] == config].set_index("column").reindex(removals)
        pct = cells["pct"].to_numpy(dtype=float)
        errors = np.vstack([pct - cells["lo_pct"].to_numpy(dtype=float), cells["hi_pct"].to_numpy(dtype=float) - pct])
        axes.barh(y + (i - (len(configs) - 1) / 2) * height, pct, height=height, xerr=errors, capsize=2,
                  color=CURVE_COLOURS[i % len(CURVE_COLOURS)], label=config, error_kw={"linewidth": 0.8})
    axes.set_yticks(y, removals, fontsize=8)
    axes.invert_yaxis()
    axes.set_xlabel("Crashes avoided with the cause removed [% of the configuration's crashes]")
    axes.set_xlim(0, 100)
    axes.grid(axis="x", alpha=0.3)
    axes.legend(fontsize=7, loc="upper right")
    axes.set_title("Counterfactual causes: one cause removed at a time", fontsize=9, y=1.0)
    return figure


def slug(text: str) -> str:
    """A file-name-safe form of a label."""
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")


#: A figure to draw: (function, its arguments); module-level functions, so that a process pool can draw it.
FigureJob = tuple[Callable[..., "Figure"], tuple]


def figure_jobs(outcomes: pd.DataFrame, parameters: tuple[str, ...] = ()) -> dict[str, FigureJob]:
    """Every figure of a study, by file name (without extension), as a job to draw it.

    ``parameters``: the swept model parameters (each gets an ``along-NAME`` figure, as does
    every other swept axis, :mod:`precrash.report.axes`).
    """
    from .axes import axis_analyses

    configs = configurations(outcomes)
    jobs: dict[str, FigureJob] = {}
    if configs.empty:
        return jobs
    if (configs["variant"] == "").any():
        jobs["avoidance-vs-v2x-ttc"] = (avoidance_vs_ttc, (outcomes,))
    if any(s in set(configs["system"]) for s in ("aeb", "v2x", "two-stage")):
        jobs["impact-speed"] = (impact_speed, (outcomes,))
    for analysis in axis_analyses(outcomes, list(parameters)):
        jobs[f"along-{slug(analysis.axis)}"] = (avoidance_along_axis, (outcomes, analysis.axis, tuple(parameters)))
    for config in configs.itertuples(index=False):
        rows = config_rows(outcomes, config.config)
        jobs[f"causes-{slug(config.label)}"] = (cause_chart, (cause_chart_columns(rows), config.label))
    saved = saved_chart_data(outcomes)
    if saved is not None:
        jobs["counterfactual-saved"] = (saved_chart, (saved,))
    return jobs


def draw_and_save(job: FigureJob, directory: str | Path, name: str) -> list[Path]:
    """Draw one figure and write it as PNG and SVG."""
    function, args = job
    return save_figure_formats(function(*args), directory, name)


def render_figure(job: FigureJob, name: str) -> dict[str, bytes]:
    """Draw one figure: its PNG and SVG bytes (a drawing job, :mod:`precrash.report.drawing`)."""
    function, args = job
    return figure_formats_bytes(function(*args), name)


def submit_figures(drawer, jobs: dict[str, FigureJob]) -> dict[str, object]:
    """Hand every figure to ``drawer`` (:class:`~precrash.report.drawing.Drawer`); name -> pending result."""
    return {name: drawer.submit(render_figure, job, name) for name, job in jobs.items()}


def save_figures(pending: dict[str, object], directory: str | Path) -> dict[str, list[Path]]:
    """Write the figures of :func:`submit_figures` as they are done; returns name -> [png, svg]."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    written: dict[str, list[Path]] = {}
    for name, result in pending.items():
        written[name] = []
        for fmt, data in result.result().items():  # type: ignore[attr-defined]  # a Future or drawing._Later
            path = directory / f"{name}.{fmt}"
            path.write_bytes(data)
            written[name].append(path)
    return written


def write_figures(
    outcomes: pd.DataFrame, directory: str | Path, workers: int = 1, parameters: tuple[str, ...] = ()
) -> dict[str, list[Path]]:
    """Draw and write every figure of a study; returns name -> [png, svg].

    ``workers`` > 1 draws them in a pool of that many processes.
    """
    from .drawing import Drawer

    jobs = figure_jobs(outcomes, tuple(parameters))
    with Drawer(workers if len(jobs) >= 4 else 1) as drawer:
        return save_figures(submit_figures(drawer, jobs), directory)
