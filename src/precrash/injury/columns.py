"""The injury columns of the outcome table: masses, delta-v, impact type and the risk of each severity per run.

One post-processing step after the engine (it reads only outcome columns and the case set):
:func:`case_masses_of` takes each case's masses from its attributes (``ego_mass_kg``,
``opponent_mass_kg``, which the openPASS and trajectory-table readers fill) or the documented
default of its kind (:mod:`precrash.injury.masses`), and :func:`injury_columns` computes, per
run, the columns :data:`precrash.schema.INJURY_COLUMNS` declares: both participants' delta-v
(plastic impact, docs/injury.md), PDOF, impact type, risk population and the MAIS2+, MAIS3+ and fatal risk
from a registry (the project's, or a study's choice in it; NaN where the slot is empty). A kind without a default mass (motorcycle,
truck, other) and no mass given leaves that run's delta-v and risk NaN rather than failing the
simulation.
"""

from __future__ import annotations

import weakref

import numpy as np
import pandas as pd

from ..schema import IMPACT_TYPE_DTYPE, INJURY_COLUMNS, POPULATION_DTYPE
from .delta_v import PLASTIC_RESTITUTION, delta_v
from .masses import DEFAULT_MASS_KG
from .published import default_registry
from .risk import POPULATIONS, RiskFunction, RiskRegistry, RiskSlot

#: Impact types in the columns ``impact_ego`` / ``impact_opp``: the driver's view for a car
#: (frontal, near_side, far_side, rear), the body's sector for any other kind (frontal, left,
#: right, rear).
IMPACT_TYPES = ("frontal", "near_side", "far_side", "rear", "left", "right")
#: Risk populations in ``population_ego`` / ``population_opp`` (:data:`precrash.injury.risk.POPULATIONS`).
POPULATION_NAMES = ("car_occupant", "car_occupant_vs_cyclist", "cyclist")
#: Role names in the case attributes (the readers write ``<role>_mass_kg``).
_ATTRIBUTE_ROLE = {"ego": "ego", "opp": "opponent"}
#: The columns :func:`injury_columns` returns, in the schema's order.
_COLUMN_ORDER = tuple(c.name for c in INJURY_COLUMNS)


def case_masses_of(cases) -> pd.DataFrame:
    """Per case of a :class:`~precrash.cases.caseset.CaseSet`: kinds, masses [kg], where each
    mass comes from and whether a default filled one (columns ``ego_kind, opp_kind, ego_mass_kg,
    opp_mass_kg, ego_mass_source, opp_mass_source, mass_defaulted``). A mass is NaN for a kind
    without a default and no mass given; its source then reads "none"."""
    from ..cases.model import PARTICIPANT_KINDS

    n = len(cases)
    source = cases.cases if len(cases.cases) == n else [None] * n
    ego_kind = np.array([c.ego.kind if c is not None else "car" for c in source], dtype=object)
    opp_kind = np.array([PARTICIPANT_KINDS[k] for k in cases.opp_kind], dtype=object)
    frame = pd.DataFrame({"case_id": cases.case_ids.astype(str), "ego_kind": ego_kind, "opp_kind": opp_kind})
    defaulted = np.zeros(n, dtype=bool)
    for who, kinds in (("ego", ego_kind), ("opp", opp_kind)):
        given = np.array([_given_mass(c, _ATTRIBUTE_ROLE[who]) for c in source], dtype=np.float64)
        missing = ~np.isfinite(given)
        fallback = np.array([DEFAULT_MASS_KG.get(k, np.nan) for k in kinds], dtype=np.float64)
        frame[f"{who}_mass_kg"] = np.where(missing, fallback, given)
        frame[f"{who}_mass_source"] = [
            _mass_source(c, _ATTRIBUTE_ROLE[who]) if not m else (f"default {k}" if np.isfinite(f) else "none")
            for c, m, k, f in zip(source, missing, kinds, fallback)]
        defaulted |= missing & np.isfinite(fallback)
    frame["mass_defaulted"] = defaulted
    return frame


def _mass_source(case, role: str) -> str:
    """Where a reader found a participant's mass (the case attribute ``<role>_mass_source``)."""
    return str(case.attributes.get(f"{role}_mass_source", "case attributes")) if case is not None else "case attributes"


def _given_mass(case, role: str) -> float:
    value = None if case is None else case.attributes.get(f"{role}_mass_kg")
    try:
        mass = float(value) if value is not None else np.nan
    except (TypeError, ValueError):
        return np.nan
    return mass if mass > 0 else np.nan


#: Codes of the participant kinds in the vectorised computation (any other kind: -1).
_KIND_CODES = {"car": 0, "bicycle": 1}
#: Sector codes from the PDOF (:func:`precrash.injury.delta_v.impact_sector`): frontal, left, right, rear.
_FRONTAL, _LEFT, _RIGHT, _REAR = 0, 1, 2, 3
#: Severities with a risk column (``risk_<name>_ego``, ``risk_<name>_opp``) in the outcome table.
RISK_COLUMN_SEVERITIES = (("MAIS2+", "mais2"), ("MAIS3+", "mais3"), ("fatal", "killed"))


class _PerCase:
    """The arrays :func:`injury_columns` needs from a masses table, made once per table."""

    def __init__(self, masses: pd.DataFrame) -> None:
        self.case_ids = masses["case_id"].to_numpy().astype(str)
        self.m1 = masses["ego_mass_kg"].to_numpy(float)
        self.m2 = masses["opp_mass_kg"].to_numpy(float)
        self.defaulted = masses["mass_defaulted"].to_numpy(bool)
        self.kind = {who: np.select([masses[f"{who}_kind"].to_numpy(object) == k for k in _KIND_CODES],
                                    list(_KIND_CODES.values()), -1) for who in ("ego", "opp")}


#: id(masses table) -> (weak reference to it, its arrays): a table reused for every
#: configuration of a simulation is read once (the entry goes when the table does).
_PER_CASE: dict[int, tuple[weakref.ref, _PerCase]] = {}


def _per_case(masses: pd.DataFrame) -> _PerCase:
    key = id(masses)
    entry = _PER_CASE.get(key)
    if entry is not None and entry[0]() is masses:
        return entry[1]
    prepared = _PerCase(masses)
    _PER_CASE[key] = (weakref.ref(masses, lambda _: _PER_CASE.pop(key, None)), prepared)
    return prepared


def _case_positions(case_ids: np.ndarray, known: np.ndarray) -> np.ndarray:
    """Row of the masses table for each run's case (KeyError naming a case without masses)."""
    if len(case_ids) == len(known) and np.array_equal(case_ids, known):
        return np.arange(len(known))  # simulate_configurations: one run per case, in the case order
    positions = pd.Index(known).get_indexer(case_ids)
    if (positions < 0).any():
        raise KeyError(f"no masses for case {case_ids[np.flatnonzero(positions < 0)[0]]!r}")
    return positions


def _sector_codes(pdof_deg: np.ndarray) -> np.ndarray:
    """Sector code per PDOF (-1 without impulse); the split of :func:`impact_sector`."""
    a = np.abs(pdof_deg)
    code = np.where(a <= 45.0, _FRONTAL, np.where(a > 135.0, _REAR, np.where(pdof_deg > 0.0, _LEFT, _RIGHT)))
    return np.where(np.isfinite(pdof_deg), code, -1)


def _impact_codes(sector: np.ndarray, is_car: np.ndarray, driver_side: str) -> tuple[np.ndarray, np.ndarray]:
    """Codes into :data:`IMPACT_TYPES` (a car's driver view, else the sector; -1 none) and, for a
    car, the occupant impact as a code into ``POPULATIONS['car_occupant']`` (-1 none)."""
    if driver_side not in ("left", "right"):
        raise ValueError("driver_side must be 'left' or 'right'")
    near, far = (_LEFT, _RIGHT) if driver_side == "left" else (_RIGHT, _LEFT)
    occupant = np.full(sector.shape, -1)
    occupant[sector == _FRONTAL] = 0
    occupant[sector == near] = 1  # near_side
    occupant[sector == far] = 2  # far_side
    occupant[sector == _REAR] = 3
    body = np.array([0, 4, 5, 3])[np.maximum(sector, 0)]  # frontal, left, right, rear
    impact = np.where(is_car, occupant, np.where(sector >= 0, body, -1))
    return impact, occupant


def _slot_functions(registry: RiskRegistry, severity: str) -> dict[tuple[int, int], RiskFunction]:
    """(population code, impact code) -> the registered function of that slot, for ``severity``
    (impact code: into the population's impact types; filled slots only)."""
    out = {}
    for p, population in enumerate(POPULATION_NAMES):
        for i, impact in enumerate(POPULATIONS[population]):
            function = registry.function(RiskSlot(population, impact, severity))
            if function is not None:
                out[(p, i)] = function
    return out


def _stimulus(name: str, delta_v_mps: np.ndarray, closing_mps: np.ndarray, own_mps: np.ndarray,
              partner_mps: np.ndarray, is_car: np.ndarray, partner_car: np.ndarray) -> np.ndarray:
    """A risk function's stimulus [km/h] (:data:`precrash.injury.risk.STIMULI`) for one participant."""
    if name == "delta_v_kmh":
        return delta_v_mps * 3.6
    if name == "closing_speed_kmh":
        return closing_mps * 3.6
    if name == "car_impact_speed_kmh":  # the car's own speed, or its partner's where that is the car
        return np.where(is_car, own_mps, np.where(partner_car, partner_mps, np.nan)) * 3.6
    raise ValueError(f"unknown stimulus {name!r}")


_DEFAULT_REGISTRY: list[RiskRegistry] = []


def _default_registry() -> RiskRegistry:
    if not _DEFAULT_REGISTRY:
        _DEFAULT_REGISTRY.append(default_registry())
    return _DEFAULT_REGISTRY[0]


def injury_columns(outcomes: pd.DataFrame, masses: pd.DataFrame, registry: RiskRegistry | None = None,
                   restitution: float = PLASTIC_RESTITUTION, driver_side: str = "left") -> pd.DataFrame:
    """The injury columns for the rows of ``outcomes`` (same index), from the impact speeds and
    angle and the per-case ``masses`` of :func:`case_masses_of`. Avoided runs: delta-v 0, risk 0,
    PDOF and impact type missing.

    Vectorised: kinds, sectors, impact types and populations are integer codes, each filled
    slot's function is evaluated once on its rows, and the categorical columns are made from
    their codes (about 1 ms for 1,000 runs, docs/injury.md).
    """
    registry = registry if registry is not None else _default_registry()
    per_case = _per_case(masses)
    pos = _case_positions(outcomes["case_id"].to_numpy().astype(str), per_case.case_ids)
    avoided = outcomes["avoided"].to_numpy(bool)
    v1 = np.where(avoided, 0.0, outcomes["ego_impact_speed_mps"].to_numpy(float))
    v2 = np.where(avoided, 0.0, outcomes["opp_impact_speed_mps"].to_numpy(float))
    angle = np.where(avoided, 0.0, outcomes["impact_angle_deg"].to_numpy(float))
    m1, m2 = per_case.m1[pos], per_case.m2[pos]
    # an avoided run has no impulse whatever the masses; a crash needs both masses and finite speeds
    known = avoided | (np.isfinite(m1) & np.isfinite(m2) & np.isfinite(v1) & np.isfinite(v2) & np.isfinite(angle))
    dv = delta_v(v1, v2, angle, np.where(np.isfinite(m1), m1, 1.0), np.where(np.isfinite(m2), m2, 1.0), restitution)
    kind_code = {who: codes[pos] for who, codes in per_case.kind.items()}
    radians = np.radians(angle)
    closing = np.hypot(v1 - v2 * np.cos(radians), v2 * np.sin(radians))
    out = {"ego_mass_kg": m1, "opp_mass_kg": m2, "mass_defaulted": per_case.defaulted[pos]}
    functions = {severity: _slot_functions(registry, severity) for severity, _ in RISK_COLUMN_SEVERITIES}
    for who, partner, dv_mps, pdof, own, other in (
        ("ego", "opp", dv.ego_mps, dv.pdof_ego_deg, v1, v2),
        ("opp", "ego", dv.opp_mps, dv.pdof_opp_deg, v2, v1),
    ):
        is_car, partner_car = kind_code[who] == 0, kind_code[partner] == 0
        sector = _sector_codes(pdof)
        impact, occupant = _impact_codes(sector, is_car, driver_side)
        # populations (codes into POPULATION_NAMES) and the slot's impact (code into its impact types)
        population = np.select([is_car & partner_car, is_car & (kind_code[partner] == 1), (kind_code[who] == 1) & partner_car],
                               [0, 1, 2], -1)
        slot_impact = np.where(population == 0, occupant, np.where(population > 0, 0, -1))
        stimuli: dict[str, np.ndarray] = {}  # computed when a filled slot needs one
        for severity, name in RISK_COLUMN_SEVERITIES:
            risk = np.full(len(outcomes), np.nan)
            for (p, i), function in functions[severity].items():
                rows = (population == p) & (slot_impact == i)
                if rows.any():
                    if function.stimulus not in stimuli:
                        stimuli[function.stimulus] = _stimulus(function.stimulus, dv_mps, closing, own, other,
                                                               is_car, partner_car)
                    risk[rows] = function(stimuli[function.stimulus][rows])
            risk[~known] = np.nan
            risk[avoided] = 0.0
            out[f"risk_{name}_{who}"] = risk
        out[f"delta_v_{who}_mps"] = np.where(known, dv_mps, np.nan)
        out[f"pdof_{who}_deg"] = np.where(known & ~avoided, pdof, np.nan)
        out[f"impact_{who}"] = pd.Categorical.from_codes(np.where(known, impact, -1), dtype=IMPACT_TYPE_DTYPE)
        out[f"population_{who}"] = pd.Categorical.from_codes(population, dtype=POPULATION_DTYPE)
    return pd.DataFrame({name: out[name] for name in _COLUMN_ORDER}, index=outcomes.index, copy=False)


def run_casualties(outcomes: pd.DataFrame) -> pd.DataFrame:
    """Expected persons per run from the injury columns, one measure per severity and population:
    ``<severity>_<population>`` (``mais2``, ``mais3``, ``killed``; :data:`POPULATION_NAMES`, e.g.
    ``mais3_car_occupant``) sums ``risk_<severity>_ego`` and ``risk_<severity>_opp`` over the
    participants of that population; 0 in a run without one, NaN where one of them has an empty
    slot. Columns ``config, case_id, avoided, weight`` and the measures, in the input's row order
    (the input of :func:`precrash.injury.benefit.yearly_benefit`)."""
    out = outcomes[["config", "case_id", "avoided", "weight"]].copy()
    out["case_id"] = out["case_id"].astype(str)
    members = {who: outcomes[f"population_{who}"].astype(object).to_numpy() for who in ("ego", "opp")}
    for _, name in RISK_COLUMN_SEVERITIES:
        for population in POPULATION_NAMES:
            total = np.zeros(len(outcomes))
            for who in ("ego", "opp"):
                member = members[who] == population
                total = total + np.where(member, outcomes[f"risk_{name}_{who}"].to_numpy(float), 0.0)
            out[f"{name}_{population}"] = total
    return out.reset_index(drop=True)
