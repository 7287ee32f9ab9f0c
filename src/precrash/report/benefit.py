"""The report's benefit section: persons spared per year by configuration, with intervals.

From the outcome table's injury columns (:mod:`precrash.injury.columns`) and the case weights
(crashes per year in the population they stand for), :func:`benefit_table` gives, per
configuration, the avoided share and the crashes avoided a year, and the expected car-occupant
deaths a year with and without the system and spared, each with a 95 % interval from one seeded
bootstrap over cases (:func:`precrash.injury.benefit.yearly_benefit`). The baseline is the run
without a system (``none``): the study's own ``none`` configuration, or, when the study has none,
a ``none`` run of the same case set made here (it takes well under a second).

Only populations with a registered risk function are counted: car occupants in car-to-car
crashes (fatal, Joksch 1993). Every other slot is empty (docs/injury.md) and the section says so.

:func:`write_benefit` writes ``benefit/benefit.csv`` (every number), ``benefit/benefit.md``,
two figures (``benefit-per-year``, ``risk-curves``; PNG and SVG) and the section's HTML
(``benefit/section.html``), which :func:`benefit_section` reads back for the report. The report
writer makes the numbers with :func:`submit_benefit`, which hands the figures to its drawing pool,
and writes the files with :func:`finish_benefit`.
"""

from __future__ import annotations

import html
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from ..figure_files import figure_formats_bytes, new_figure
from ..files import write_atomic
from ..injury.benefit import yearly_benefit
from ..injury.bootstrap import DEFAULT_N_BOOT, DEFAULT_SEED
from ..injury.columns import POPULATION_NAMES, case_masses_of, injury_columns, run_casualties
from ..injury.risk import SEVERITIES, default_registry
from ..schema import INJURY_COLUMNS
from ..study.casespec import study_cases
from .figures import save_figures
from .tables import rounded

if TYPE_CHECKING:  # matplotlib is imported where a figure is drawn (figure_files.new_figure)
    from matplotlib.artist import Artist
    from matplotlib.figure import Figure

SECTION_ID = "benefit"
SECTION_TITLE = "Benefit in persons per year"
SECTION_FILE = "section.html"
#: The measure the table counts: the only population with a registered function.
MEASURE = "killed_car_occupant"
#: The configuration id given to a ``none`` run made for this section.
MADE_BASELINE = -1
_FIGURE_CONFIGS = (("aeb", None), ("v2x", 2.0), ("two-stage", 2.0))


def benefit_runs(results) -> tuple[pd.DataFrame, int, str]:
    """(runs with injury columns and labels, the baseline's config id, how the baseline was made)."""
    outcomes = results.outcomes
    cases = None
    if not all(c.name in outcomes.columns for c in INJURY_COLUMNS):
        cases = study_cases(results)
        extra = injury_columns(outcomes, case_masses_of(cases))
        outcomes = pd.concat([outcomes.drop(columns=[c for c in extra.columns if c in outcomes.columns]), extra], axis=1)
    none = outcomes.loc[outcomes["system"].astype(str) == "none", "config"]
    if len(none):
        baseline = int(none.iloc[0])
        return outcomes, baseline, f"the study's configuration {baseline} (no system)"
    from ..simulation import simulate_configurations
    from ..systems.brakes import configure

    cases = cases if cases is not None else study_cases(results)
    config = configure("none", "1R1V", settings=results.study.parameters)
    made = simulate_configurations(cases, [config], progress=False, causes=False)
    made["config"] = MADE_BASELINE
    made["label"] = "none (no system)"
    made = made[[c for c in made.columns if c in outcomes.columns]]
    runs = pd.concat([outcomes, made], ignore_index=True)
    return runs, MADE_BASELINE, "a run without a system (none) of the same cases, made for this section"


def benefit_table(runs: pd.DataFrame, baseline: int, n_boot: int = DEFAULT_N_BOOT, seed: int = DEFAULT_SEED) -> pd.DataFrame:
    """One row per configuration (the baseline first): label, system, the avoided share and
    crashes avoided a year, and car-occupant deaths a year with / spared, with 95 % intervals."""
    casualties = run_casualties(runs)
    measures = [f"killed_{p}" for p in POPULATION_NAMES]
    yearly = yearly_benefit(casualties, baseline, n_boot=n_boot, seed=seed, measures=measures)
    labels = runs.drop_duplicates("config").set_index("config")
    yearly.insert(1, "label", labels.loc[yearly["config"], "label"].to_numpy())
    yearly.insert(2, "system", labels.loc[yearly["config"], "system"].astype(str).to_numpy())
    order = [baseline] + sorted(c for c in yearly["config"] if c != baseline)
    return yearly.set_index("config").loc[order].reset_index()


def _interval(value: float, lo: float, hi: float, digits: int) -> str:
    if not np.isfinite(value):
        return "–"
    if not (np.isfinite(lo) and np.isfinite(hi)):
        return f"{value:,.{digits}f}"
    return f"{value:,.{digits}f} ({lo:,.{digits}f}–{hi:,.{digits}f})"


def display_table(table: pd.DataFrame, baseline: int) -> pd.DataFrame:
    """The table as the report shows it (text cells with intervals)."""
    base = float(table.loc[table["config"] == baseline, f"{MEASURE}_without"].iloc[0])
    rows = []
    for r in table.itertuples(index=False):
        d = r._asdict()
        is_base = r.config == baseline
        rows.append({
            "#": "baseline" if is_base else str(r.config),
            "Configuration": r.label,
            "Avoided % (95 %)": _interval(100 * r.avoided_share, 100 * r.avoided_share_lo, 100 * r.avoided_share_hi, 1),
            "Crashes avoided / year (95 %)": _interval(r.avoided_per_year, r.avoided_per_year_lo, r.avoided_per_year_hi, 0),
            "Car-occupant deaths / year (95 %)": _interval(d[f"{MEASURE}_with"], d[f"{MEASURE}_with_lo"], d[f"{MEASURE}_with_hi"], 1),
            "Deaths spared / year (95 %)": "–" if is_base else _interval(
                d[f"{MEASURE}_spared"], d[f"{MEASURE}_spared_lo"], d[f"{MEASURE}_spared_hi"], 1),
            "Spared % of baseline": "–" if is_base or base <= 0 else f"{100 * d[f'{MEASURE}_spared'] / base:.1f}",
        })
    return pd.DataFrame(rows)


def _markdown(frame: pd.DataFrame) -> str:
    head = "| " + " | ".join(frame.columns) + " |\n|" + "---|" * len(frame.columns) + "\n"
    return head + "".join("| " + " | ".join(str(v) for v in row) + " |\n" for row in frame.itertuples(index=False))


def _figure_rows(table: pd.DataFrame, baseline: int) -> pd.DataFrame:
    return table[table["config"] != baseline].reset_index(drop=True)


def benefit_figure(table: pd.DataFrame, baseline: int) -> Figure:
    """Deaths spared a year and the avoided share per configuration, with 95 % intervals."""
    rows = _figure_rows(table, baseline)
    figure = new_figure(figsize=(10.0, 0.32 * len(rows) + 1.6))
    left, right = figure.subplots(1, 2, sharey=True)
    y = np.arange(len(rows))[::-1]
    for axes, value, unit, colour in ((left, MEASURE + "_spared", 1.0, "#1f4e79"), (right, "avoided_share", 100.0, "#c05a00")):
        centre = rows[value].to_numpy(float) * unit
        lo = rows[f"{value}_lo"].to_numpy(float) * unit
        hi = rows[f"{value}_hi"].to_numpy(float) * unit
        axes.errorbar(centre, y, xerr=[centre - lo, hi - centre], fmt="o", color=colour, ecolor=colour, capsize=3, ms=4)
        axes.grid(axis="x", alpha=0.3)
        axes.set_xlim(left=0.0)
    base = float(table.loc[table["config"] == baseline, f"{MEASURE}_without"].iloc[0])
    left.axvline(base, color="#777", linestyle="--", linewidth=1.0)
    left.text(base, y[0] + 0.6, f" all {base:.0f} a year\n without a system", fontsize=7, va="bottom", ha="right", color="#555")
    left.set_ylim(-0.8, len(rows) + 0.6)
    left.set_yticks(y, rows["label"].tolist(), fontsize=7)
    left.set_xlabel("car-occupant deaths spared per year (Joksch 1993)")
    right.set_xlabel("crashes avoided [%, weighted]")
    left.set_title("persons spared per year, 95 % bootstrap interval", fontsize=9, y=1.0)
    right.set_title("avoided share, 95 % bootstrap interval", fontsize=9, y=1.0)
    figure.tight_layout()
    return figure


def risk_curve_figure(runs: pd.DataFrame, baseline: int) -> Figure:
    """The registered risk curve with the simulated delta-v of car occupants drawn over it
    (without a system and with the paper's figure configurations), and the cyclists' delta-v
    (no registered function)."""
    registry = default_registry()
    figure = new_figure(figsize=(10.0, 4.6))
    occupants, cyclists = figure.subplots(1, 2)
    handles: dict[str, Artist] = {}
    groups = [("none", runs[runs["config"] == baseline])]
    for system, ttc in _FIGURE_CONFIGS:
        chosen = runs[(runs["system"].astype(str) == system) & (runs["config"] != baseline)]
        if ttc is not None and "pb.ttc_threshold_s" in chosen:
            chosen = chosen[np.isclose(chosen["pb.ttc_threshold_s"].astype(float), ttc)]
        if "sensor_set" in chosen and (chosen["sensor_set"].astype(str) == "1R1V").any():
            chosen = chosen[chosen["sensor_set"].astype(str) == "1R1V"]
        if len(chosen):
            config = chosen["config"].iloc[0]
            groups.append((str(chosen["label"].iloc[0]), chosen[chosen["config"] == config]))
    bins = np.linspace(0.0, 120.0, 41)
    for axes, population, title in ((occupants, "car_occupant", "car occupants, car-to-car crashes"),
                                    (cyclists, "cyclist", "cyclists (struck by a car)")):
        density = axes.twinx()
        for index, ((label, rows), style) in enumerate(zip(groups, ("-", "--", ":", "-."))):
            values, weights = [], []
            for who in ("ego", "opp"):
                member = (rows[f"population_{who}"].astype(object) == population) & ~rows["avoided"]
                values.append(3.6 * rows.loc[member, f"delta_v_{who}_mps"].to_numpy(float))
                weights.append(rows.loc[member, "weight"].to_numpy(float))
            v, w = np.concatenate(values), np.concatenate(weights)
            if len(v):
                patches = density.hist(v, bins=bins, weights=w, histtype="step", linestyle=style, linewidth=1.2,
                                       color=f"C{index}")[2]
                handles.setdefault(label, patches[0])
        density.set_ylabel("persons in crashes per year (weighted), per 3 km/h", fontsize=7)
        function = registry.function(f"{population}/{'frontal' if population == 'car_occupant' else 'any'}/fatal")
        x = np.linspace(0.0, 120.0, 241)
        if function is not None:
            handles["fatal risk of a car occupant, Joksch 1993: (Δv / 114 km/h)^4"] = axes.plot(
                x, function(x), color="#b00000", linewidth=2.0)[0]
        else:
            axes.text(0.97, 0.93, "no registered risk function\n(docs/injury.md)", transform=axes.transAxes,
                      fontsize=8, ha="right", va="top")
        axes.set_ylim(0.0, 1.0)
        axes.set_xlim(0.0, 120.0)
        axes.set_xlabel("delta-v [km/h]")
        axes.set_ylabel("risk")
        axes.set_title(title, fontsize=9, y=1.0)  # y given: not re-placed at each draw (no tick labels on top)
    figure.legend(list(handles.values()), list(handles), loc="lower center", ncol=2, fontsize=7, frameon=False)
    figure.tight_layout(rect=(0.0, 0.16, 1.0, 1.0))
    return figure


def _case_set_notice(results) -> str:
    source = results.study.cases.source
    if source == "default":
        return ("Case set: the synthetic default set of precrash (source <code>default</code>). It is <b>not GIDAS</b> "
                "and not any real crash sample: its expansion weights stand for about 9,600 injury crashes a year in "
                "Germany as the paper describes them, so the persons per year below show how the method works, not "
                "Germany's real benefit.")
    return (f"Case set: source <code>{html.escape(str(source))}</code>; persons per year are the case weights (crashes "
            "a year in the population they stand for) times the expected casualties.")


def _slots_note() -> str:
    registry = default_registry()
    filled = [slot.key for slot in registry.filled()]
    empty_severities = [s for s in SEVERITIES if not any(slot.severity == s for slot in registry.filled())]
    counted = ("deaths of car occupants in car-to-car crashes (Joksch 1993, one curve for every impact direction; "
               "the driver of each car)" if all(k.startswith("car_occupant/") and k.endswith("/fatal") for k in filled)
               else "the filled slots " + ", ".join(filled))
    return (f"Counted: {counted}. Not counted, because no published function with readable coefficients was found: "
            f"{' and '.join(empty_severities)} of anyone, cyclist deaths, and the driver of a car struck by a bicycle "
            "(docs/injury.md lists what was found).")


def masses_note(runs: pd.DataFrame, baseline: int, source: str) -> str:
    """Where the masses of the delta-v came from, counted on the baseline's runs (one per case)."""
    base = runs[runs["config"] == baseline]
    n, defaulted = len(base), int(base["mass_defaulted"].sum())
    own = ("drawn from the documented car-fleet and bicycle distributions" if source == "default"
           else "given by the case source")
    if defaulted == 0:
        return f"Masses: every case's own ({own}; docs/injury.md)."
    return (f"Masses: {n - defaulted:,} of {n:,} cases give both ({own}); {defaulted:,} use the documented default "
            "of their kind for a missing one (docs/injury.md).")


#: The section's figures: file name -> the function that draws it from (the table or the runs, the baseline).
FIGURES = {"benefit-per-year": benefit_figure, "risk-curves": risk_curve_figure}


def render_benefit_figure(name: str, data: pd.DataFrame, baseline: int) -> dict[str, bytes]:
    """One of :data:`FIGURES` drawn from ``data`` (the table for ``benefit-per-year``, the runs for
    ``risk-curves``): its PNG and SVG bytes (a drawing job, :mod:`precrash.report.drawing`)."""
    return figure_formats_bytes(FIGURES[name](data, baseline), name)


class PendingBenefit:
    """The benefit section's numbers, made here, and its figures (name -> pending drawing), handed to a drawer."""

    def __init__(self, results, drawer, n_boot: int, seed: int):
        self.runs, self.baseline, self.how = benefit_runs(results)
        self.table = benefit_table(self.runs, self.baseline, n_boot=n_boot, seed=seed)
        self.n_boot, self.seed = n_boot, seed
        self.source = str(results.study.cases.source)
        self.notice = _case_set_notice(results)
        # the risk curves read only these columns: the rest of the runs need not go to the drawing process
        columns = [c for c in self.runs.columns if c in ("config", "system", "label", "sensor_set", "pb.ttc_threshold_s", "avoided", "weight")
                   or c.startswith(("population_", "delta_v_"))]
        data = {"benefit-per-year": self.table, "risk-curves": self.runs[columns]}
        self.figures = {name: drawer.submit(render_benefit_figure, name, data[name], self.baseline) for name in FIGURES}


def submit_benefit(results, drawer, *, n_boot: int = DEFAULT_N_BOOT, seed: int = DEFAULT_SEED) -> PendingBenefit:
    """Make the benefit table and hand its figures to ``drawer`` (:class:`~precrash.report.drawing.Drawer`);
    :func:`finish_benefit` writes the files."""
    return PendingBenefit(results, drawer, n_boot, seed)


def write_benefit(results, folder: str | Path, *, n_boot: int = DEFAULT_N_BOOT, seed: int = DEFAULT_SEED) -> Path:
    """Write the benefit files into ``folder`` (see the module docstring), the figures drawn in this
    process; returns the section file."""
    from .drawing import Drawer

    with Drawer(1) as inline:
        return finish_benefit(submit_benefit(results, inline, n_boot=n_boot, seed=seed), folder)


def finish_benefit(pending: PendingBenefit, folder: str | Path) -> Path:
    """Write the files of :func:`submit_benefit` into ``folder`` as its figures come; returns the section file."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    runs, baseline, how, table = pending.runs, pending.baseline, pending.how, pending.table
    n_boot, seed = pending.n_boot, pending.seed
    shown = display_table(table, baseline)
    write_atomic(folder / "benefit.csv", rounded(table).to_csv(index=False).encode("utf-8"))
    write_atomic(folder / "benefit.md", _markdown(shown).encode("utf-8"))
    from .html import figure_html, frame_html

    pngs = {name: paths[0] for name, paths in save_figures(pending.figures, folder).items()}
    base = table.iloc[0]
    body = (
        f"<div class='notice'>{pending.notice}</div>"
        f"<p class='note'>Baseline: {html.escape(how)}: {base[f'{MEASURE}_with']:,.1f} expected car-occupant deaths "
        f"a year in {base['weight_total']:,.0f} crashes a year. {html.escape(_slots_note())} "
        f"{html.escape(masses_note(runs, baseline, pending.source))} Intervals: 95 % "
        f"percentile intervals of {n_boot:,} seeded bootstrap resamples of the cases (seed {seed}), paired across "
        "configurations; they cover the sampling of cases, not the risk function or the model.</p>"
        + frame_html(shown)
        + figure_html(pngs["benefit-per-year"], "benefit-per-year",
                      "Car-occupant deaths spared per year and the avoided share, per configuration, with 95 % bootstrap intervals.")
        + figure_html(pngs["risk-curves"], "risk-curves",
                      "Left: the registered fatal risk of a car occupant by delta-v, with the simulated delta-v of the car "
                      "occupants in car-to-car crashes drawn over it (weighted histograms, without a system and with the "
                      "paper's figure configurations). Right: the cyclists' delta-v; no function is registered for them.")
    )
    path = folder / SECTION_FILE
    write_atomic(path, body.encode("utf-8"))
    return path


def benefit_section(folder: str | Path):
    """The section written by :func:`write_benefit` (a :class:`precrash.report.html.Section`)."""
    from .html import Section

    return Section(SECTION_ID, SECTION_TITLE, (Path(folder) / SECTION_FILE).read_text(encoding="utf-8"))
