"""From runs to people: delta-v per participant, expected casualties, and the yearly benefit.

Input is an outcome-like DataFrame, one row per run (case x configuration) with the columns
``case_id, config, avoided, ego_impact_speed_mps, opp_impact_speed_mps, impact_angle_deg,
weight``, and per-case masses and kinds from :func:`precrash.injury.masses.case_masses`.

- :func:`participant_table`: one row per run and participant (ego, opponent): delta-v [m/s and
  km/h], the principal direction of force, the impact type, the risk-function population and
  the stimuli (delta-v, the car's impact speed, the closing speed).
- :func:`expected_casualties`: the risk of each severity per participant from a registry
  (:mod:`precrash.injury.risk`); an avoided crash counts 0; an empty slot gives NaN, never a
  made-up number. One person per participant (the driver of a car, the rider of a bicycle).
- :func:`case_casualties`: expected injured (MAIS2+, MAIS3+) and killed persons per run.
- :func:`case_benefit` and :func:`yearly_benefit`: without (the baseline configuration, e.g.
  ``none``) and with each system, per case and weighted per year, with seeded bootstrap
  intervals over cases, also for the avoided shares; the persons spared split into the part
  of the crashes avoided and the part of the crashes mitigated (lower impact speeds).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..errors import InputError
from .bootstrap import DEFAULT_N_BOOT, DEFAULT_SEED, LEVEL_95, CaseBootstrap, percentile_interval, weighted_share
from .delta_v import PLASTIC_RESTITUTION, delta_v, impact_sector, occupant_impact
from .risk import POPULATIONS, SEVERITIES, RiskRegistry, RiskSlot

OUTCOME_COLUMNS = ("case_id", "config", "avoided", "ego_impact_speed_mps", "opp_impact_speed_mps",
                   "impact_angle_deg", "weight")
MASS_COLUMNS = ("case_id", "ego_kind", "opp_kind", "ego_mass_kg", "opp_mass_kg", "mass_defaulted")
#: Column name per severity in the casualty tables.
SEVERITY_COLUMN = {"MAIS2+": "mais2", "MAIS3+": "mais3", "fatal": "killed"}
MPS_TO_KMH = 3.6


def _require(frame: pd.DataFrame, columns, table: str) -> None:
    for column in columns:
        if column not in frame.columns:
            raise InputError("column missing", table=table, column=column)


def participant_table(outcomes: pd.DataFrame, masses: pd.DataFrame, restitution: float = PLASTIC_RESTITUTION,
                      driver_side: str = "left") -> pd.DataFrame:
    """One row per run and participant with delta-v and what the risk functions need (see module)."""
    _require(outcomes, OUTCOME_COLUMNS, "outcomes")
    _require(masses, MASS_COLUMNS, "masses")
    runs = outcomes.loc[:, list(OUTCOME_COLUMNS)].copy()
    runs["case_id"] = runs["case_id"].astype(str)
    m = masses.loc[:, list(MASS_COLUMNS) + [c for c in ("ego_mass_defaulted", "opp_mass_defaulted") if c in masses]].copy()
    m["case_id"] = m["case_id"].astype(str)
    if m["case_id"].duplicated().any():
        raise InputError(f"case {m.loc[m['case_id'].duplicated(), 'case_id'].iloc[0]} appears twice", table="masses", column="case_id")
    runs = runs.merge(m, on="case_id", how="left", validate="many_to_one")
    lost = runs["ego_mass_kg"].isna() | runs["opp_mass_kg"].isna()
    if lost.any():
        row = int(np.flatnonzero(lost.to_numpy())[0])
        raise InputError("no masses for this case", table="masses", case=runs["case_id"].iloc[row], column="case_id")
    avoided = runs["avoided"].to_numpy(dtype=bool)
    speeds = runs[["ego_impact_speed_mps", "opp_impact_speed_mps", "impact_angle_deg"]].to_numpy(dtype=np.float64)
    bad = ~avoided & ~np.all(np.isfinite(speeds), axis=1)
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        column = OUTCOME_COLUMNS[3 + int(np.flatnonzero(~np.isfinite(speeds[row]))[0])]
        raise InputError("a crash run needs finite impact speeds and angle", table="outcomes",
                         case=runs["case_id"].iloc[row], column=column, row=row)
    speeds = np.where(avoided[:, None], 0.0, speeds)
    dv = delta_v(speeds[:, 0], speeds[:, 1], speeds[:, 2], runs["ego_mass_kg"].to_numpy(float),
                 runs["opp_mass_kg"].to_numpy(float), restitution)
    angle = np.radians(speeds[:, 2])
    closing = np.hypot(speeds[:, 0] - speeds[:, 1] * np.cos(angle), speeds[:, 1] * np.sin(angle))  # |v_ego - v_opp|
    common = {
        "case_id": runs["case_id"].to_numpy(), "config": runs["config"].to_numpy(), "avoided": avoided,
        "weight": runs["weight"].to_numpy(float), "ego_impact_speed_mps": speeds[:, 0],
        "opp_impact_speed_mps": speeds[:, 1], "impact_angle_deg": np.where(avoided, np.nan, speeds[:, 2]),
        "closing_speed_kmh": closing * MPS_TO_KMH,
    }
    ego_kind, opp_kind = runs["ego_kind"].to_numpy(object), runs["opp_kind"].to_numpy(object)
    frames = []
    for who, kind, partner, dv_mps, pdof, mass, defaulted, own_speed, partner_speed in (
        ("ego", ego_kind, opp_kind, dv.ego_mps, dv.pdof_ego_deg, runs["ego_mass_kg"], runs.get("ego_mass_defaulted", runs["mass_defaulted"]), speeds[:, 0], speeds[:, 1]),
        ("opponent", opp_kind, ego_kind, dv.opp_mps, dv.pdof_opp_deg, runs["opp_mass_kg"], runs.get("opp_mass_defaulted", runs["mass_defaulted"]), speeds[:, 1], speeds[:, 0]),
    ):
        sector = impact_sector(pdof)
        population, impact = _population(kind, partner, occupant_impact(sector, driver_side))
        car_speed = np.where(kind == "car", own_speed, np.where(partner == "car", partner_speed, np.nan))
        frames.append(pd.DataFrame({
            **common, "participant": who, "kind": kind, "partner_kind": partner,
            "mass_kg": mass.to_numpy(float), "mass_defaulted": defaulted.to_numpy(bool),
            "delta_v_mps": dv_mps, "delta_v_kmh": dv_mps * MPS_TO_KMH, "pdof_deg": pdof, "sector": sector,
            "population": population, "impact": impact, "car_impact_speed_kmh": car_speed * MPS_TO_KMH,
        }))
    out = pd.concat(frames, ignore_index=True)
    return out.sort_values(["config", "case_id", "participant"], kind="stable", ignore_index=True)


def _population(kind: np.ndarray, partner: np.ndarray, occupant: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    population = np.full(kind.shape, "", dtype=object)
    impact = np.full(kind.shape, "", dtype=object)
    car_car = (kind == "car") & (partner == "car")
    population[car_car] = "car_occupant"
    impact[car_car] = occupant[car_car]
    car_bike = (kind == "car") & (partner == "bicycle")
    population[car_bike] = "car_occupant_vs_cyclist"
    impact[car_bike] = "any"
    bike = (kind == "bicycle") & (partner == "car")
    population[bike] = "cyclist"
    impact[bike] = "any"
    return population, impact


def expected_casualties(participants: pd.DataFrame, registry: RiskRegistry) -> pd.DataFrame:
    """Adds ``risk_mais2, risk_mais3, risk_killed`` (expected persons, one per participant).

    0 for an avoided run; NaN where the participant's slot is empty or it has no slot (a kind
    without a population, an impact without a direction); ``slot_<severity>`` names the slot.
    """
    out = participants.copy()
    avoided = out["avoided"].to_numpy(bool)
    for severity in SEVERITIES:
        name = SEVERITY_COLUMN[severity]
        risk = np.full(len(out), np.nan)
        slot_keys = np.full(len(out), "", dtype=object)
        for (population, impact), index in out.groupby(["population", "impact"], sort=False).groups.items():
            rows = out.index.get_indexer(index)
            if not population or not impact:
                continue
            slot = RiskSlot(population, impact, severity)
            slot_keys[rows] = slot.key
            function = registry.function(slot)
            if function is not None:
                risk[rows] = function(out[function.stimulus].to_numpy(float)[rows])
        risk[avoided] = 0.0
        out[f"risk_{name}"] = risk
        out[f"slot_{name}"] = slot_keys
    return out


def measure_name(severity_column: str, population: str) -> str:
    """Column of the expected persons of one severity in one population, e.g. ``killed_car_occupant``."""
    return f"{severity_column}_{population}"


#: Every per-population measure that :func:`case_casualties` makes.
POPULATION_MEASURES = tuple(measure_name(SEVERITY_COLUMN[s], p) for s in SEVERITIES for p in POPULATIONS)


def case_casualties(expected: pd.DataFrame) -> pd.DataFrame:
    """Expected injured (MAIS2+, MAIS3+) and killed persons per run (case x configuration).

    ``mais2, mais3, killed``: all participants; NaN when any participant's risk is NaN (an empty
    slot). ``<severity>_<population>`` (:data:`POPULATION_MEASURES`, e.g. ``killed_car_occupant``):
    only the participants of that population, 0 in a run without one, NaN when one of them has
    an empty slot -- so a filled population is counted even where another one is empty.
    """
    names = [SEVERITY_COLUMN[s] for s in SEVERITIES]
    risks = [f"risk_{n}" for n in names]
    keys = ["config", "case_id"]
    by_run = [expected[k] for k in keys]
    grouped = expected.groupby(keys, sort=False)
    table = grouped[risks].sum()
    has_nan = expected[risks].isna().groupby(by_run, sort=False).any()
    table = table.where(~has_nan.loc[table.index].to_numpy(), np.nan)
    table.columns = names
    parts = [table]
    for population in POPULATIONS:
        member = (expected["population"] == population).to_numpy()
        for name, risk in zip(names, risks):
            values = np.where(member, expected[risk].to_numpy(float), 0.0)  # NaN stays NaN for members
            part = pd.Series(values, index=expected.index).groupby(by_run, sort=False).sum(min_count=1)
            unknown = pd.Series(member & np.isnan(values), index=expected.index).groupby(by_run, sort=False).any()
            parts.append(part.where(~unknown, np.nan).loc[table.index].rename(measure_name(name, population)))
    first = grouped[["avoided", "weight"]].first()
    return pd.concat([first, *parts], axis=1).reset_index()


def case_benefit(cases: pd.DataFrame, baseline_config, measures=None) -> pd.DataFrame:
    """Per case and configuration: expected persons without (baseline) and with the system,
    spared, and the spared split into ``_spared_avoided`` (the case's whole baseline risk where
    the system avoids the crash) and ``_spared_mitigated`` (the rest).

    ``measures``: the casualty columns to compare (default ``mais2, mais3, killed``).
    """
    base = cases[cases["config"] == baseline_config]
    if base.empty:
        raise InputError(f"no runs of the baseline configuration {baseline_config!r}", table="outcomes", column="config")
    names = list(measures) if measures is not None else [SEVERITY_COLUMN[s] for s in SEVERITIES]
    b = base.set_index("case_id")[names + ["avoided"]].add_suffix("_without")
    out = cases.join(b, on="case_id")
    newly_avoided = out["avoided"].to_numpy(bool) & ~out["avoided_without"].to_numpy(bool)
    for n in names:
        out[f"{n}_with"] = out.pop(n)
        out[f"{n}_spared"] = out[f"{n}_without"] - out[f"{n}_with"]
        out[f"{n}_spared_avoided"] = np.where(newly_avoided, out[f"{n}_without"], 0.0 * out[f"{n}_without"])
        out[f"{n}_spared_mitigated"] = out[f"{n}_spared"] - out[f"{n}_spared_avoided"]
    return out


def yearly_benefit(cases: pd.DataFrame, baseline_config, n_boot: int = DEFAULT_N_BOOT, seed: int = DEFAULT_SEED,
                   level: float = LEVEL_95, measures=None) -> pd.DataFrame:
    """Weighted yearly persons without / with each configuration and spared, with intervals.

    The weights stand for crashes per year in the population (the default set's sum to the
    yearly number of such crashes), so sum(w x) is persons per year. The intervals come from
    one seeded bootstrap over cases shared by every configuration (paired differences).
    Every configuration must hold exactly the baseline's cases. ``measures``: the casualty
    columns (default ``mais2, mais3, killed``; e.g. ``killed_car_occupant``). Besides the
    avoided share, ``avoided_per_year`` is the weighted number of crashes avoided a year.

    ``<measure>_spared`` splits into ``_spared_avoided`` (the whole baseline risk of the cases
    the system avoids and the baseline does not) and ``_spared_mitigated`` (the rest: the
    crashes that still happen, at a lower -- or, rarely, higher -- impact speed); each part has
    its interval from the same resamples.
    """
    names = list(measures) if measures is not None else [SEVERITY_COLUMN[s] for s in SEVERITIES]
    base = cases[cases["config"] == baseline_config].set_index("case_id")
    if base.empty:
        raise InputError(f"no runs of the baseline configuration {baseline_config!r}", table="outcomes", column="config")
    order = base.index.to_numpy()
    weights = base["weight"].to_numpy(float)
    base_avoided = base["avoided"].to_numpy(bool)
    boot = CaseBootstrap.create(len(order), n_boot, seed)
    weight_totals = boot.totals(weights)  # the avoided shares' denominators, shared by every configuration
    # per-case weighted vectors, bootstrapped in one product
    rows: list[dict] = []
    columns: list[np.ndarray] = []
    targets: list[tuple[int, str]] = []
    for config, group in cases.groupby("config", sort=False):
        g = group.set_index("case_id")
        if not g.index.equals(base.index):  # a study's rows are in the same case order in every configuration
            if len(g) != len(order) or not g.index.isin(order).all():
                raise InputError(f"configuration {config!r} does not hold the baseline's {len(order)} cases",
                                 table="outcomes", column="case_id")
            g = g.loc[order]
        row = {"config": config, "n_cases": len(order), "weight_total": float(weights.sum())}
        avoided = g["avoided"].to_numpy(bool)
        share = weighted_share(avoided, weights, boot, level, weight_totals=weight_totals)
        row["avoided_share"], row["avoided_share_lo"], row["avoided_share_hi"] = share
        row["avoided_per_year"] = float(weights[avoided].sum())
        columns.append(np.where(avoided, weights, 0.0))
        targets.append((len(rows), "avoided_per_year"))
        # a crash the system avoids spares its whole baseline risk; the rest of what is spared
        # comes from the crashes it does not avoid (lower impact speeds, or higher ones)
        newly_avoided = avoided & ~base_avoided
        for n in names:
            without = weights * base[n].to_numpy(float)
            with_ = weights * g[n].to_numpy(float)
            spared = without - with_
            by_avoiding = np.where(newly_avoided, without, 0.0 * without)  # an unknown risk stays unknown
            parts = {"with": with_, "spared": spared, "spared_avoided": by_avoiding, "spared_mitigated": spared - by_avoiding}
            row[f"{n}_without"] = float(without.sum())
            for part, values in parts.items():
                row[f"{n}_{part}"] = float(values.sum())
                columns.append(values)
                targets.append((len(rows), f"{n}_{part}"))
        rows.append(row)
    samples = boot.counts @ np.column_stack(columns)  # (n_boot, number of statistics)
    for j, (i, name) in enumerate(targets):
        rows[i][f"{name}_lo"], rows[i][f"{name}_hi"] = percentile_interval(samples[:, j], level)
    columns_out = ["config", "n_cases", "weight_total", "avoided_share", "avoided_share_lo", "avoided_share_hi",
                   "avoided_per_year", "avoided_per_year_lo", "avoided_per_year_hi"]
    columns_out += [f"{n}_{k}" for n in names for k in ("without", "with", "with_lo", "with_hi", "spared", "spared_lo",
                                                        "spared_hi", "spared_avoided", "spared_avoided_lo",
                                                        "spared_avoided_hi", "spared_mitigated", "spared_mitigated_lo",
                                                        "spared_mitigated_hi")]
    return pd.DataFrame(rows)[columns_out]
