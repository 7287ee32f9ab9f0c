"""The outcome table, declared once: every column's name, dtype, unit and meaning.

:data:`OUTCOME_COLUMNS` is the table :func:`precrash.simulate` returns (one row per case and
configuration) and a study stores in its Parquet parts; :func:`conform` gives a frame these
dtypes and this order, :func:`write_parquet` writes it with the matching Arrow schema (booleans
as booleans, system, sensor set and causes as dictionary-encoded categoricals).

Causes are stored as *keys* (``fri``, ``ttc``, ``ego_a``; the 2-stage pair as ``fri&ttc``; see
:mod:`precrash.vocabulary`); display labels are made only in reports. The configuration's
settings are not repeated on every row: they are in the configurations table, joined on
``config``.

The injury columns (:data:`INJURY_COLUMNS`: masses, delta-v, PDOF, impact type, risk
population and the MAIS2+, MAIS3+ and fatal risk per participant) are computed after the engine from the outcome
columns (:mod:`precrash.injury.columns`, docs/injury.md).

Adding an output column: declare it here (name, dtype, unit, doc) and fill it where the row
is made (:mod:`precrash.simulation`, or the engine for a new run quantity).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np
import pandas as pd

from .vocabulary import ALL_CAUSE_KEYS, CAUSE_KEYS, SENSOR_SET_LABELS, SYSTEM_LABELS


@dataclass(frozen=True)
class Column:
    """One column: name, pandas dtype, unit ('' for none) and meaning."""

    name: str
    dtype: Any
    unit: str
    doc: str


SYSTEM_DTYPE = pd.CategoricalDtype(list(SYSTEM_LABELS))
SENSOR_SET_DTYPE = pd.CategoricalDtype(list(SENSOR_SET_LABELS))
STAGE_CAUSE_DTYPE = pd.CategoricalDtype(list(CAUSE_KEYS))
CAUSE_DTYPE = pd.CategoricalDtype(list(ALL_CAUSE_KEYS))

#: The brake stages, in the order of their columns.
STAGES: tuple[str, ...] = ("pb", "aeb")
#: The cause summary of a stage (columns ``{stage}_{field}``; MODEL.md section 6, step 1).
STAGE_SUMMARY: tuple[Column, ...] = (
    Column("t_star_s", "float64", "s", "theoretical TTB threshold t*: first time a crash is predicted with TTB <= 0"),
    Column("t_det_s", "float64", "s", "first time at or after t* that the opponent is known to the stage"),
    Column("t_tte_s", "float64", "s", "first time at or after t* that there is no time to evade (stages with TTE)"),
    Column("t_ttc_s", "float64", "s", "first time at or after t* that the TTC threshold holds"),
    Column("t_ego_a_s", "float64", "s", "first time at or after t* that the ego-acceleration condition holds"),
    Column("t_known_s", "float64", "s", "first time that the opponent is known to the stage (at any time)"),
    Column("steering", "boolean", "", "Steering: a heading changed by more than the threshold within the TTC window before impact"),
    Column("opp_accel", "boolean", "", "Opponent acceleration: |a| above the threshold while the opponent was known"),
)
#: Flags reported per stage (columns ``flag_{stage}_{flag}``).
FLAGS: tuple[str, ...] = ("det", "tte", "ttc", "ego_a", "fri", "ste", "opp_a")

OUTCOME_COLUMNS: tuple[Column, ...] = (
    Column("case_id", "string", "", "the case"),
    Column("config", "int64", "", "the configuration: row of the configurations table"),
    Column("system", SYSTEM_DTYPE, "", "braking system: none, aeb, v2x, two-stage"),
    Column("sensor_set", SENSOR_SET_DTYPE, "", "the onboard sensor-set preset the configuration starts from"),
    Column("avoided", "bool", "", "no contact until the end of the run"),
    Column("t_impact_s", "float64", "s", "time of the first contact (NaN when avoided)"),
    Column("ego_impact_speed_mps", "float64", "m/s", "ego speed at impact (0 when avoided)"),
    Column("opp_impact_speed_mps", "float64", "m/s", "opponent speed at impact (0 when avoided)"),
    Column("rel_impact_speed_mps", "float64", "m/s", "relative speed at impact (0 when avoided)"),
    Column("impact_angle_deg", "float64", "deg", "opponent heading relative to the ego's at impact"),
    Column("t_pb_s", "float64", "s", "activation time of the partial brake (NaN: never)"),
    Column("t_aeb_s", "float64", "s", "activation time of the AEB (NaN: never)"),
    Column("ego_speed_at_tc_mps", "float64", "m/s", "recorded ego speed at the first contact of the recording"),
    Column("speed_reduction_mps", "float64", "m/s", "recorded speed at first contact minus the impact speed"),
    Column("weight", "float64", "", "the case's expansion weight"),
    *(Column(f"{stage}_{c.name}", c.dtype, c.unit, f"{stage}: {c.doc}") for stage in STAGES for c in STAGE_SUMMARY),
    Column("cause", CAUSE_DTYPE, "", "crash cause key of the system: the stage's cause, the 2-stage pair 'aeb&pb', or no_system"),
    Column("cause_aeb", STAGE_CAUSE_DTYPE, "", "primary crash cause key of the AEB stage"),
    Column("cause_pb", STAGE_CAUSE_DTYPE, "", "primary crash cause key of the partial-brake stage"),
    *(Column(f"flag_{stage}_{flag}", "bool", "", f"{stage}: cause flag {flag} holds")
      for stage in ("aeb", "pb") for flag in FLAGS),
)
#: Categories of the injury columns (:mod:`precrash.injury.columns`).
IMPACT_TYPE_DTYPE = pd.CategoricalDtype(["frontal", "near_side", "far_side", "rear", "left", "right"])
POPULATION_DTYPE = pd.CategoricalDtype(["car_occupant", "car_occupant_vs_cyclist", "cyclist"])
#: The injury columns, computed after the engine from the impact speeds, the angle and the
#: masses (docs/injury.md); ``_ego`` is the ego's driver, ``_opp`` the opponent (its driver or rider).
INJURY_COLUMNS: tuple[Column, ...] = (
    Column("ego_mass_kg", "float64", "kg", "ego mass with its driver: from the case, else the default of its kind"),
    Column("opp_mass_kg", "float64", "kg", "opponent mass with driver or rider: from the case, else the default of its kind (NaN: none)"),
    Column("mass_defaulted", "bool", "", "a default mass stood in for a mass the case does not give"),
    *(c for who, whom in (("ego", "ego"), ("opp", "opponent")) for c in (
        Column(f"delta_v_{who}_mps", "float64", "m/s", f"{whom}'s change of velocity in the impact (plastic, momentum conserved; 0 when avoided)"),
        Column(f"pdof_{who}_deg", "float64", "deg", f"{whom}'s principal direction of force in its own frame: 0 ahead, +90 left (NaN when avoided)"),
        Column(f"impact_{who}", IMPACT_TYPE_DTYPE, "", f"{whom}'s impact type: for a car the driver's (frontal, near_side, far_side, rear), else the sector"),
        Column(f"population_{who}", POPULATION_DTYPE, "", f"{whom}'s injury-risk population (precrash.injury.risk)"),
        *(Column(f"risk_{name}_{who}", "float64", "", f"{whom}: expected {what} (one person) from the risk function serving "
                 "the slot (docs/injury.md); 0 when avoided, NaN where the slot is empty")
          for name, what in (("mais2", "MAIS2+ injured"), ("mais3", "MAIS3+ injured"), ("killed", "fatalities"))),
    )),
)
#: The counterfactual removals (:data:`precrash.analysis.counterfactual.REMOVALS`, named here so that the
#: schema stays at the base of the layers; a test holds the two equal).
COUNTERFACTUAL_REMOVALS: tuple[str, ...] = ("det", "tte", "ttc", "ego_a", "fri_known", "fri_1", "ste", "opp_a")
#: The counterfactual columns (``causes.counterfactual = true``; docs/causes.md): missing for avoided
#: runs and for configurations without the option.
COUNTERFACTUAL_COLUMNS: tuple[Column, ...] = (
    Column("cf_runs", "Int64", "", "counterfactual re-simulations made for this crash"),
    *(Column(f"cf_saved_{name}", "boolean", "", f"the crash is avoided with {name} removed (missing: the removal cannot change the run)")
      for name in COUNTERFACTUAL_REMOVALS),
    *(Column(f"cf_replay_crash_{name}", "boolean", "", f"the case with {name} removed still crashes without any system (missing: not replayed)")
      for name in ("ste", "opp_a")),
    Column("cf_order", "Int64", "", "size of the smallest set of removals that avoids the crash (1 to 3; missing: none within the bound)"),
    Column("cf_sets", "string", "", "every smallest set of removals that avoids the crash: '+' within a set, '|' between sets"),
)
OUTCOME_COLUMNS = OUTCOME_COLUMNS + INJURY_COLUMNS + COUNTERFACTUAL_COLUMNS
#: Columns a study adds to each run.
STUDY_COLUMNS: tuple[Column, ...] = (Column("case_index", "int64", "", "position of the case in the study's case set"),)

_BY_NAME: dict[str, Column] = {c.name: c for c in (*OUTCOME_COLUMNS, *STUDY_COLUMNS)}


def column(name: str) -> Column:
    return _BY_NAME[name]


def names() -> tuple[str, ...]:
    return tuple(c.name for c in OUTCOME_COLUMNS)


def conform(frame: pd.DataFrame) -> pd.DataFrame:
    """The frame with every declared column in its dtype; declared columns first, in order
    (``case_index`` after ``config``), any other columns after them."""
    order = [c.name for c in OUTCOME_COLUMNS if c.name in frame.columns]
    if "case_index" in frame.columns:
        order.insert(order.index("config") + 1 if "config" in order else 0, "case_index")
    rest = [c for c in frame.columns if c not in order]
    out = frame[order + rest].copy()
    for name in order:
        dtype = _BY_NAME[name].dtype
        if str(out[name].dtype) != str(dtype) or isinstance(dtype, pd.CategoricalDtype):
            out[name] = out[name].astype(dtype)
    return out


def config_rows(outcomes: pd.DataFrame, config: int) -> pd.DataFrame:
    """The rows of configuration ``config`` (``outcomes["config"] == config``), in their order.

    A study's outcome table is sorted by configuration: there the rows are one slice, found by
    bisection, which takes about a sixth of the time of a boolean mask over every column (a
    report selects a configuration's rows some 100 times); any other table is masked."""
    values = outcomes["config"].to_numpy()
    if values.dtype.kind in "iu" and bool((values[1:] >= values[:-1]).all()):
        start, stop = np.searchsorted(values, config, side="left"), np.searchsorted(values, config, side="right")
        return outcomes.iloc[start:stop]
    return outcomes[outcomes["config"] == config]


def setting_dtype(kind: type) -> str:
    """Nullable dtype of a setting column of the configurations table (missing: does not apply)."""
    return {bool: "boolean", int: "Int64", float: "Float64", str: "string"}[kind]


def write_parquet(frame: pd.DataFrame, path: str | Path | IO[bytes]) -> None:
    """Write a table with the Arrow types of its pandas dtypes (categoricals as dictionaries)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(frame, preserve_index=False)
    pq.write_table(table, path)
