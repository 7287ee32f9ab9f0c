"""The report's benefit section: persons spared per year by configuration, with intervals.

From the outcome table's injury columns (:mod:`precrash.injury.columns`) and the case weights
(crashes per year in the population they stand for), :func:`benefit_table` gives one row per
configuration, severity (MAIS2+, MAIS3+, fatal) and population (car occupants of both cars in
car-to-car crashes; cyclists): the avoided share and the crashes avoided a year, the expected
persons a year without and with the system, the persons spared and its two parts -- by the
crashes avoided and by the lower impact speeds of the crashes that remain --, each with a 95 %
interval from one seeded bootstrap over cases (:func:`precrash.injury.benefit.yearly_benefit`),
the functions that count them and the case set. The baseline is the run without a system
(``none``): the study's own ``none`` configuration, or, when the study has none, a ``none`` run
of the same case set made here (it takes about a second).

:func:`write_benefit` writes ``benefit/benefit.csv`` and ``benefit/benefit.parquet`` (every
number), ``benefit/benefit.md`` (a table per severity), a figure per severity
(``benefit-mais2``, ``benefit-mais3``, ``benefit-fatal``) and the registered curves over the
simulated stimuli (``risk-curves``; PNG and SVG), and the section's HTML
(``benefit/section.html``), which :func:`benefit_section` reads back for the report. The report
writer makes the numbers with :func:`submit_benefit`, which hands the figures to its drawing pool,
and writes the files with :func:`finish_benefit`.
"""

from __future__ import annotations

import html
import io
import textwrap
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from ..figure_files import figure_formats_bytes, new_figure
from ..files import write_atomic
from ..injury.benefit import yearly_benefit
from ..injury.bootstrap import DEFAULT_N_BOOT, DEFAULT_SEED
from ..injury.columns import RISK_COLUMN_SEVERITIES, case_masses_of, injury_columns, run_casualties
from ..injury.published import registry_for
from ..injury.risk import POPULATIONS, RiskRegistry, RiskSlot
from ..schema import INJURY_COLUMNS, write_parquet
from ..study.casespec import study_cases
from .figures import save_figures
from .tables import rounded

if TYPE_CHECKING:  # matplotlib is imported where a figure is drawn (figure_files.new_figure)
    from matplotlib.figure import Figure

SECTION_ID = "benefit"
SECTION_TITLE = "Benefit in persons per year"
SECTION_FILE = "section.html"
#: The populations the section counts, and how it names them.
COUNTED = {"car_occupant": "car occupants (both cars, car-to-car crashes)", "cyclist": "cyclists"}
#: Severity -> (measure prefix of :func:`run_casualties`, how the section names the persons).
SEVERITY_NAMES = {"MAIS2+": "MAIS2+ injured", "MAIS3+": "MAIS3+ injured", "fatal": "deaths"}
#: The severity's figure (file name without extension).
SEVERITY_FIGURE = {"MAIS2+": "benefit-mais2", "MAIS3+": "benefit-mais3", "fatal": "benefit-fatal"}
#: The name of the synthetic default set next to every person count.
DEFAULT_SET = "synthetic default set, not GIDAS"
#: The configuration id given to a ``none`` run made for this section.
MADE_BASELINE = -1
_FIGURE_CONFIGS = (("aeb", None), ("v2x", 2.0), ("two-stage", 2.0))
#: The persons columns of the table (each but ``persons_without`` with ``_lo`` and ``_hi``).
PERSONS = ("persons_with", "spared", "spared_avoided", "spared_mitigated")


def case_set_name(source: str) -> str:
    """How tables and figures name the case set: the synthetic default set is never shown as GIDAS."""
    return DEFAULT_SET if str(source) == "default" else f"case source {source}"


def study_registry(results) -> RiskRegistry:
    """The project's registry with the study's choices (``injury`` of the study file)."""
    return registry_for(dict(results.study.injury))


def benefit_runs(results) -> tuple[pd.DataFrame, int, str]:
    """(runs with injury columns and labels, the baseline's config id, how the baseline was made)."""
    outcomes = results.outcomes
    registry = study_registry(results)
    cases = None
    if not all(c.name in outcomes.columns for c in INJURY_COLUMNS):  # parts written before a column was added
        cases = study_cases(results)
        extra = injury_columns(outcomes, case_masses_of(cases), registry)
        outcomes = pd.concat([outcomes.drop(columns=[c for c in extra.columns if c in outcomes.columns]), extra], axis=1)
    none = outcomes.loc[outcomes["system"].astype(str) == "none", "config"]
    if len(none):
        baseline = int(none.iloc[0])
        return outcomes, baseline, f"the study's configuration {baseline} (no system)"
    from ..simulation import simulate_configurations
    from ..systems.brakes import configure

    cases = cases if cases is not None else study_cases(results)
    config = configure("none", "1R1V", settings=results.study.parameters)
    made = simulate_configurations(cases, [config], progress=False, causes=False, injury=registry)
    made["config"] = MADE_BASELINE
    made["label"] = "none (no system)"
    made = made[[c for c in made.columns if c in outcomes.columns]]
    runs = pd.concat([outcomes, made], ignore_index=True)
    return runs, MADE_BASELINE, "a run without a system (none) of the same cases, made for this section"


def functions_text(registry: RiskRegistry, population: str, severity: str) -> str:
    """Which functions count a population at a severity, by the labels they carry in their slots."""
    by_label: dict[str, list[str]] = {}
    for impact in POPULATIONS[population]:
        label = registry.label(RiskSlot(population, impact, severity)) or "no function registered"
        by_label.setdefault(label, []).append(impact.replace("_", " "))
    if len(by_label) == 1:
        return next(iter(by_label))
    return "; ".join(f"{' and '.join(impacts)} impacts: {label}" for label, impacts in by_label.items())


def benefit_table(runs: pd.DataFrame, baseline: int, n_boot: int = DEFAULT_N_BOOT, seed: int = DEFAULT_SEED, *,
                  case_set: str = DEFAULT_SET, registry: RiskRegistry | None = None) -> pd.DataFrame:
    """One row per configuration (the baseline first), severity and counted population: label,
    system, the avoided share and crashes avoided a year, persons a year without / with the
    system, spared, spared by the crashes avoided and by the lower impact speeds, with 95 %
    intervals; ``functions`` names the risk functions and ``case_set`` the case set."""
    registry = registry if registry is not None else registry_for()
    measures = [f"{name}_{p}" for _, name in RISK_COLUMN_SEVERITIES for p in COUNTED]
    yearly = yearly_benefit(run_casualties(runs), baseline, n_boot=n_boot, seed=seed, measures=measures)
    labels = runs.drop_duplicates("config").set_index("config")
    order = [baseline] + sorted(c for c in yearly["config"] if c != baseline)
    yearly = yearly.set_index("config").loc[order].reset_index()
    common = ["config", "n_cases", "weight_total", "avoided_share", "avoided_share_lo", "avoided_share_hi",
              "avoided_per_year", "avoided_per_year_lo", "avoided_per_year_hi"]
    parts = []
    for severity, name in RISK_COLUMN_SEVERITIES:
        for population in COUNTED:
            measure = f"{name}_{population}"
            part = yearly[common].copy()
            part.insert(1, "label", labels.loc[part["config"], "label"].to_numpy())
            part.insert(2, "system", labels.loc[part["config"], "system"].astype(str).to_numpy())
            part.insert(3, "severity", severity)
            part.insert(4, "population", population)
            part["persons_without"] = yearly[f"{measure}_without"]
            for column in PERSONS:
                source = f"{measure}_{column.removeprefix('persons_')}"
                for suffix in ("", "_lo", "_hi"):
                    part[column + suffix] = yearly[source + suffix]
            part["functions"] = functions_text(registry, population, severity)
            part["case_set"] = case_set
            parts.append(part)
    return pd.concat(parts, ignore_index=True)


def _interval(value: float, lo: float, hi: float, digits: int) -> str:
    if not np.isfinite(value):
        return "–"
    if not (np.isfinite(lo) and np.isfinite(hi)):
        return f"{value:,.{digits}f}"
    return f"{value:,.{digits}f} ({lo:,.{digits}f}–{hi:,.{digits}f})"


def display_table(table: pd.DataFrame, baseline: int, severity: str) -> pd.DataFrame:
    """The table of one severity as the report shows it: one row per configuration, text cells
    with intervals; every persons column names the case set."""
    rows = table[table["severity"] == severity]
    case_set = str(rows["case_set"].iloc[0])
    persons = SEVERITY_NAMES[severity]
    out: dict[str, list[str]] = {}
    for config, group in rows.groupby("config", sort=False):
        by = group.set_index("population")
        first = group.iloc[0]
        is_base = config == baseline
        out.setdefault("#", []).append("baseline" if is_base else str(config))
        out.setdefault("Configuration", []).append(str(first["label"]))
        out.setdefault("Avoided % (95 %)", []).append(
            _interval(100 * first["avoided_share"], 100 * first["avoided_share_lo"], 100 * first["avoided_share_hi"], 1))
        for population, name in (("car_occupant", "Car occupants"), ("cyclist", "Cyclists")):
            r = by.loc[population]
            head = f"{name}, {persons} / year, {case_set}"
            out.setdefault(f"{head} (95 %)", []).append(_interval(r["persons_with"], r["persons_with_lo"], r["persons_with_hi"], 1))
            for column, what in (("spared", "spared"), ("spared_avoided", "spared by avoided crashes"),
                                 ("spared_mitigated", "spared by lower impact speeds")):
                cell = "–" if is_base else _interval(r[column], r[f"{column}_lo"], r[f"{column}_hi"], 1)
                out.setdefault(f"{name}: {what} / year (95 %)", []).append(cell)
    return pd.DataFrame(out)


def _markdown(frame: pd.DataFrame) -> str:
    head = "| " + " | ".join(frame.columns) + " |\n|" + "---|" * len(frame.columns) + "\n"
    return head + "".join("| " + " | ".join(str(v) for v in row) + " |\n" for row in frame.itertuples(index=False))


def severity_figure(table: pd.DataFrame, baseline: int, severity: str) -> Figure:
    """Persons of one severity spared a year per configuration, split into the part of the
    crashes avoided and the part of the lower impact speeds, with the 95 % interval of the whole,
    for car occupants and cyclists."""
    rows = table[(table["severity"] == severity) & (table["config"] != baseline)]
    configs = list(dict.fromkeys(rows["config"]))
    case_set = str(table["case_set"].iloc[0])
    figure = new_figure(figsize=(10.0, 0.32 * len(configs) + 2.6))
    panels = figure.subplots(1, len(COUNTED), sharey=True)
    y = np.arange(len(configs))[::-1]
    handles: list = []  # the legend entries, from the first panel with bars
    for axes, population in zip(panels, COUNTED):
        part = rows[rows["population"] == population].set_index("config").loc[configs]
        base = table[(table["severity"] == severity) & (table["population"] == population) & (table["config"] == baseline)]
        functions = textwrap.fill(str(part["functions"].iloc[0]) if len(part) else "", 62)
        axes.set_title(f"{COUNTED[population]}\n{functions}", fontsize=7, y=1.0)
        spared = part["spared"].to_numpy(float)
        if not np.isfinite(spared).any():
            axes.text(0.5, 0.5, "no function registered\n(docs/injury.md)", transform=axes.transAxes, ha="center",
                      va="center", fontsize=8)
            axes.set_xticks([])
        else:
            avoided = part["spared_avoided"].to_numpy(float)
            mitigated = part["spared_mitigated"].to_numpy(float)
            bars = axes.barh(y, avoided, height=0.6, color="#1f4e79", label="spared by the crashes avoided")
            slower = axes.barh(y, mitigated, left=avoided, height=0.6, color="#8fb3d9",
                               label="spared by lower impact speeds")
            lo, hi = part["spared_lo"].to_numpy(float), part["spared_hi"].to_numpy(float)
            whole = axes.errorbar(spared, y, xerr=[spared - lo, hi - spared], fmt="o", color="#222", ms=3, capsize=3,
                                  label="spared in all, 95 % bootstrap interval")
            handles = handles or [bars, slower, whole]
            total = float(base["persons_without"].iloc[0]) if len(base) else float("nan")
            if np.isfinite(total):
                axes.axvline(total, color="#777", linestyle="--", linewidth=1.0)
                axes.text(total, y[0] + 0.6, f" {total:,.1f} a year\n without a system", fontsize=7, va="bottom",
                          ha="right", color="#555")
            right = max(float(np.nanmax(hi)), total if np.isfinite(total) else 0.0)
            axes.set_xlim(min(0.0, float(np.nanmin(lo))), 1.12 * right if right > 0 else 1.0)  # nothing spared: a unit axis
            axes.grid(axis="x", alpha=0.3)
        axes.set_xlabel(f"{SEVERITY_NAMES[severity]} spared per year ({case_set})", fontsize=7)
        axes.set_ylim(-0.8, len(configs) + 0.6)
    panels[0].set_yticks(y, rows.drop_duplicates("config").set_index("config").loc[configs, "label"].tolist(), fontsize=7)
    if handles:
        figure.legend(handles, [h.get_label() for h in handles], loc="lower center", ncol=3, fontsize=7, frameon=False)
    figure.tight_layout(rect=(0.0, 0.04, 1.0, 1.0))
    return figure


def risk_curve_figure(runs: pd.DataFrame, baseline: int, registry: RiskRegistry) -> Figure:
    """The functions serving the slots, with the simulated stimuli drawn under them: the car
    occupants' delta-v (car-to-car crashes) and the car's impact speed in the cyclists' crashes,
    without a system and with the paper's figure configurations (weighted histograms)."""
    figure = new_figure(figsize=(10.0, 6.4))
    occupants, cyclists = figure.subplots(1, 2)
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
    x = np.linspace(0.0, 120.0, 241)
    colours = {"MAIS2+": "#2a7f62", "MAIS3+": "#c05a00", "fatal": "#b00000"}
    for axes, population, stimulus, title in (
            (occupants, "car_occupant", "delta-v [km/h]", "car occupants, car-to-car crashes"),
            (cyclists, "cyclist", "car impact speed [km/h]", "cyclists (struck by a car)")):
        density = axes.twinx()
        for index, ((label, rows), style) in enumerate(zip(groups, ("-", "--", ":", "-."))):
            values, weights = [], []
            for who, other in (("ego", "opp"), ("opp", "ego")):
                member = (rows[f"population_{who}"].astype(object) == population) & ~rows["avoided"]
                if population == "car_occupant":
                    values.append(3.6 * rows.loc[member, f"delta_v_{who}_mps"].to_numpy(float))
                else:  # the car is the other participant
                    values.append(3.6 * rows.loc[member, f"{other}_impact_speed_mps"].to_numpy(float))
                weights.append(rows.loc[member, "weight"].to_numpy(float))
            v, w = np.concatenate(values), np.concatenate(weights)
            if len(v):
                density.hist(v, bins=bins, weights=w, histtype="step", linestyle=style, linewidth=1.0,
                             color=f"C{index}", label=label)
        density.set_ylabel("persons in crashes per year (weighted), per 3 km/h", fontsize=7)
        drawn = 0
        for severity, colour in colours.items():
            seen: set[str] = set()
            for impact, style in zip(POPULATIONS[population], ("-", "--", "--", ":")):
                slot = RiskSlot(population, impact, severity)
                function, label = registry.function(slot), registry.label(slot)
                if function is None or label in seen:
                    continue
                seen.add(label)
                axes.plot(x, function(x), color=colour, linestyle=style, linewidth=1.6, label=f"{severity}: {label}")
                drawn += 1
        if not drawn:
            axes.text(0.97, 0.93, "no registered risk function\n(docs/injury.md)", transform=axes.transAxes,
                      fontsize=8, ha="right", va="top")
        lines, names = axes.get_legend_handles_labels()
        steps, groups_named = density.get_legend_handles_labels()
        axes.legend(lines + steps, names + [f"stimuli: {g}" for g in groups_named], fontsize=6, loc="upper center",
                    bbox_to_anchor=(0.5, -0.16), frameon=False)
        axes.set_ylim(0.0, 1.0)
        axes.set_xlim(0.0, 120.0)
        axes.set_xlabel(stimulus)
        axes.set_ylabel("risk")
        axes.set_title(title, fontsize=9, y=1.0)  # y given: not re-placed at each draw (no tick labels on top)
    figure.subplots_adjust(left=0.07, right=0.93, top=0.93, bottom=0.42, wspace=0.38)
    return figure


def _case_set_notice(results) -> str:
    source = results.study.cases.source
    if source == "default":
        return ("Case set: the <b>synthetic default set</b> of precrash (source <code>default</code>). It is <b>not "
                "GIDAS</b> and not any real crash sample: its expansion weights stand for about 9,600 injury crashes "
                "a year in Germany as the paper describes them, so every person count below shows how the method "
                "works, not Germany's real benefit.")
    return (f"Case set: source <code>{html.escape(str(source))}</code>; persons per year are the case weights (crashes "
            "a year in the population they stand for) times the expected casualties.")


def short_citation(function) -> str:
    """``Wang (2022)``, ``Rosén and Sander (2009)``: the surnames of a function's authors and its year."""
    surnames = [name.split()[0] for name in function.citation.authors.split(", ") if name.strip()]
    who = surnames[0] if len(surnames) == 1 else (" and ".join(surnames) if len(surnames) == 2 else f"{surnames[0]} et al.")
    return f"{who} ({function.citation.year})"


def functions_note(registry: RiskRegistry) -> str:
    """What serves each counted population and severity, with the provenance the report must state."""
    parts = []
    for population, name in COUNTED.items():
        by_text: dict[str, list[str]] = {}
        for severity in SEVERITY_NAMES:
            by_text.setdefault(functions_text(registry, population, severity), []).append(severity)
        for text, severities in by_text.items():
            named = severities[0] if len(severities) == 1 else f"{', '.join(severities[:-1])} and {severities[-1]}"
            parts.append(f"{name}, {named}: {text}")
    serving = {short_citation(f): f for f in (registry.function(s) for s in registry.filled()) if f is not None}
    quoted = sorted(k for k, f in serving.items() if "public implementations" in f.provenance)
    own = "".join(f" {k}: {f.provenance}." for k, f in sorted(serving.items()) if k not in quoted)
    others: dict[tuple[str, ...], list[str]] = {}  # the functions that do not serve, by the slots holding them
    for slot in registry.filled():
        entry = registry.entry(slot)
        rest = tuple(i for i in entry.ids if i != entry.serving.id) if entry.serving is not None else ()
        if rest:
            others.setdefault(rest, []).append(slot.key)
    alternatives = "".join(f" The registry also holds {', '.join(ids)} for {', '.join(slots)} (a study chooses with "
                           "injury.<slot> = \"<id>\")." for ids, slots in others.items())
    return ("Risk functions: " + "; ".join(parts) + ". Coefficients as quoted by public implementations of "
            + ", ".join(quoted) + " (not read in the source's own tables; docs/injury.md)." + own + alternatives
            + " Not counted: the driver of a car in a crash with a bicycle (no function). One person per car (the "
            "driver) and per bicycle.")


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


def render_benefit_figure(name: str, data: pd.DataFrame, baseline: int, registry: RiskRegistry) -> dict[str, bytes]:
    """One of the section's figures drawn from ``data`` (the table for a severity's figure, the
    runs for ``risk-curves``): its PNG and SVG bytes (a drawing job, :mod:`precrash.report.drawing`)."""
    if name == "risk-curves":
        return figure_formats_bytes(risk_curve_figure(data, baseline, registry), name)
    severity = next(s for s, figure in SEVERITY_FIGURE.items() if figure == name)
    return figure_formats_bytes(severity_figure(data, baseline, severity), name)


#: The section's figures.
FIGURES = (*SEVERITY_FIGURE.values(), "risk-curves")


class PendingBenefit:
    """The benefit section's numbers, made here, and its figures (name -> pending drawing), handed to a drawer."""

    def __init__(self, results, drawer, n_boot: int, seed: int):
        self.runs, self.baseline, self.how = benefit_runs(results)
        self.registry = study_registry(results)
        self.source = str(results.study.cases.source)
        self.table = benefit_table(self.runs, self.baseline, n_boot=n_boot, seed=seed,
                                   case_set=case_set_name(self.source), registry=self.registry)
        self.n_boot, self.seed = n_boot, seed
        self.notice = _case_set_notice(results)
        # the risk curves read only these columns: the rest of the runs need not go to the drawing process
        columns = [c for c in self.runs.columns if c in ("config", "system", "label", "sensor_set", "pb.ttc_threshold_s",
                                                         "avoided", "weight", "ego_impact_speed_mps", "opp_impact_speed_mps")
                   or c.startswith(("population_", "delta_v_"))]
        self.figures = {name: drawer.submit(render_benefit_figure, name,
                                            self.runs[columns] if name == "risk-curves" else self.table,
                                            self.baseline, self.registry) for name in FIGURES}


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
    from .html import figure_html, frame_html

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    runs, baseline, how, table = pending.runs, pending.baseline, pending.how, pending.table
    n_boot, seed = pending.n_boot, pending.seed
    write_atomic(folder / "benefit.csv", rounded(table).to_csv(index=False).encode("utf-8"))
    write_atomic(folder / "benefit.parquet", _parquet_bytes(table))
    shown = {severity: display_table(table, baseline, severity) for severity in SEVERITY_NAMES}
    case_set = str(table["case_set"].iloc[0])
    markdown = "".join(f"## {SEVERITY_NAMES[s]} per year ({case_set})\n\n{_markdown(frame)}\n" for s, frame in shown.items())
    write_atomic(folder / "benefit.md", markdown.encode("utf-8"))
    pngs = {name: paths[0] for name, paths in save_figures(pending.figures, folder).items()}
    base = table[table["config"] == baseline].set_index(["severity", "population"])
    occupants = ", ".join(f"{base.loc[(s, 'car_occupant'), 'persons_without']:,.1f} {SEVERITY_NAMES[s]}"
                          for s in SEVERITY_NAMES)
    cyclists = base.loc[("fatal", "cyclist"), "persons_without"]
    body = (
        f"<div class='notice'>{pending.notice}</div>"
        f"<p class='note'>Baseline: {html.escape(how)}: car occupants {html.escape(occupants)}; cyclists "
        f"{cyclists:,.1f} deaths; a year, in {base['weight_total'].iloc[0]:,.0f} crashes a year ({html.escape(case_set)}). "
        f"{html.escape(functions_note(pending.registry))} {html.escape(masses_note(runs, baseline, pending.source))} "
        "Spared persons are split into the part of the crashes the system avoids (their whole risk without it) and the "
        "part of the crashes that still happen at a lower impact speed (which can be negative where a slower ego is met "
        f"harder). Intervals: 95 % percentile intervals of {n_boot:,} seeded bootstrap resamples of the cases (seed "
        f"{seed}), paired across configurations; they cover the sampling of cases, not the risk functions or the "
        "model.</p>"
    )
    for severity, frame in shown.items():
        name = SEVERITY_FIGURE[severity]
        body += (f"<h3>{html.escape(SEVERITY_NAMES[severity])} per year ({html.escape(case_set)})</h3>" + frame_html(frame)
                 + figure_html(pngs[name], name, f"{SEVERITY_NAMES[severity]} spared per year on the {case_set}, per "
                               "configuration: by the crashes avoided and by lower impact speeds, with the 95 % "
                               "bootstrap interval of the whole."))
    body += figure_html(pngs["risk-curves"], "risk-curves",
                        "The functions serving each slot (left: car occupants by delta-v; right: cyclists by the car's "
                        "impact speed), with the simulated stimuli drawn under them (weighted histograms, without a "
                        f"system and with the paper's figure configurations; {case_set}).")
    path = folder / SECTION_FILE
    write_atomic(path, body.encode("utf-8"))
    return path


def _parquet_bytes(table: pd.DataFrame) -> bytes:
    """The benefit table as Parquet (:func:`precrash.schema.write_parquet`)."""
    buffer = io.BytesIO()
    write_parquet(table, buffer)
    return buffer.getvalue()


def benefit_section(folder: str | Path):
    """The section written by :func:`write_benefit` (a :class:`precrash.report.html.Section`)."""
    from .html import Section

    return Section(SECTION_ID, SECTION_TITLE, (Path(folder) / SECTION_FILE).read_text(encoding="utf-8"))
