"""Analysis along any swept axis of a study: avoided shares and cause shares by the axis' values.

An *axis* is a column of the configurations that takes more than one value within a group of
configurations that agree on everything else: the V2X TTC threshold, friction known, TTE or any
model parameter a sweep sets. For each axis :func:`axis_analyses` finds these groups (one per
system, sensor set and value of every other axis) and :func:`axis_tables` builds

- ``by_AXIS``: avoided share [% of cases, 95 % Wilson interval], a row per group, a column per
  value of the axis;
- ``causes_by_AXIS_SYSTEM``: primary-cause shares per group and value, one table per system (for
  the 2-stage brake the largest cause pairs, as :func:`precrash.report.tables.two_stage_causes_table`).

The figure of avoidance against each axis is :func:`precrash.report.figures.avoidance_along_axis`.
An axis whose every group is a plain configuration of the paper's grid (the V2X TTC threshold of
the ``paper`` preset) is left out: the overall and cause tables show it already.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..schema import config_rows
from .tables import (
    AVOIDED,
    CAUSE_COLUMNS,
    OTHER,
    SENSOR_SET_LABELS,
    STAGE_OF,
    SYSTEM_LABELS,
    SYSTEM_ORDER,
    TTC,
    Table,
    _cell,
    _long,
    configurations,
    largest_pairs,
    single_stage_masks,
    two_stage_masks,
)

#: The headline settings every outcome table has (other settings come from the study's sweeps).
OPTION_AXES = (TTC, "plant.friction_known", "aeb.use_tte")
#: Words for the headline axes (other settings are named by their flat names, as in the study file).
AXIS_NAMES = {TTC: "V2X TTC threshold [s]", "plant.friction_known": "friction known", "aeb.use_tte": "TTE",
              "prediction.model": "prediction model"}
_SHORT_NAMES = {TTC: "V2X TTC", "plant.friction_known": "friction known", "aeb.use_tte": "TTE", "prediction.model": "prediction"}


def axis_name(axis: str) -> str:
    """The words for an axis in titles and figure labels."""
    return AXIS_NAMES.get(axis, axis)


def format_value(value) -> str:
    """A value of an axis as it appears in a column header or a row label."""
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, str):  # a choice, e.g. a prediction model
        return value
    return f"{float(value):g}"


def _sort_key(value) -> tuple:
    """Order of group keys: not applicable first, then numbers and flags, strings by name."""
    if value is None:
        return (0, 0.0, "")
    return (1, 0.0, value) if isinstance(value, str) else (1, float(value), "")


def _ordered(axis: str, values) -> list:
    """An axis' values in order: numbers and flags ascending, a choice's values in the order of its
    choices (``prediction.model``: cv, ca, ctrv, route, intent)."""
    values = list(values)
    if any(isinstance(v, str) for v in values):
        from ..systems.parameters import setting

        try:
            choices = list(setting(axis).choices or ())
        except Exception:  # not a setting: alphabetical
            choices = []
        return sorted(values, key=lambda v: (choices.index(v) if v in choices else len(choices), str(v)))
    return sorted(values)


@dataclass(frozen=True)
class AxisGroup:
    """Configurations that differ only in one axis: ``values`` -> config index, in value order."""

    label: str
    system: str
    sensor_set: str
    configs: dict[float | bool | str, int]


@dataclass(frozen=True)
class AxisAnalysis:
    """One swept axis: its name, its values (sorted) and its groups of configurations."""

    axis: str
    values: list
    groups: list[AxisGroup]


def _config_table(outcomes: pd.DataFrame, parameters: list[str]) -> pd.DataFrame:
    configs = configurations(outcomes)
    first = outcomes.drop_duplicates("config").set_index("config")
    for name in parameters:
        if name in first.columns:
            configs[name] = first.loc[configs["config"], name].to_numpy()
    return configs


def _key(value):
    """A hashable, NaN-safe form of a configuration value."""
    if isinstance(value, float) and math.isnan(value):
        return None
    return value.item() if isinstance(value, np.generic) else value


def axis_analyses(outcomes: pd.DataFrame, parameters: Sequence[str] = ()) -> list[AxisAnalysis]:
    """Every swept axis of the study, with its groups (see the module docstring)."""
    configs = _config_table(outcomes, list(parameters))
    axes = [a for a in dict.fromkeys((*OPTION_AXES, *parameters)) if a in configs.columns]
    analyses = []
    for axis in axes:
        others = [a for a in axes if a != axis]
        applicable = configs[configs[axis].notna()]
        grouped: dict[tuple, dict] = {}
        for row in applicable.to_dict("records"):  # flat names have dots: records, not tuples
            key = (row["system"], row["sensor_set"], *(_key(row[a]) for a in others))
            grouped.setdefault(key, {})[_key(row[axis])] = int(row["config"])
        swept = {k: v for k, v in grouped.items() if len(v) > 1}
        if not swept:
            continue
        members = configs[configs["config"].isin([c for v in swept.values() for c in v.values()])]
        if axis == TTC and (members["variant"] == "").all():
            continue  # the paper's plain grid: the overall and cause tables show it
        # Other axes that vary between the groups name them; constant ones would only add words.
        varying = [a for i, a in enumerate(others) if len({k[2 + i] for k in swept}) > 1]
        groups = []
        order = sorted(swept, key=lambda k: (SYSTEM_ORDER.index(k[0]), list(SENSOR_SET_LABELS).index(k[1]) if k[1] in SENSOR_SET_LABELS else 9,
                                             [_sort_key(v) for v in k[2:]]))
        for key in order:
            words = [f"{SYSTEM_LABELS[key[0]]} {SENSOR_SET_LABELS.get(key[1], key[1])}"]
            for a in varying:
                value = key[2 + others.index(a)]
                if value is not None:
                    words.append(f"{_short(a)} {format_value(value)}")
            values = {v: swept[key][v] for v in _ordered(axis, swept[key])}
            groups.append(AxisGroup(", ".join(words), key[0], key[1], values))
        axis_values = _ordered(axis, {v for g in groups for v in g.configs})
        analyses.append(AxisAnalysis(axis, axis_values, groups))
    return analyses


def _short(axis: str) -> str:
    return _SHORT_NAMES.get(axis, axis)


def avoided_by_axis(outcomes: pd.DataFrame, analysis: AxisAnalysis) -> Table:
    """Avoided share per group (rows) and value of the axis (columns)."""
    records = []
    columns = [format_value(v) for v in analysis.values]
    for group in analysis.groups:
        for value, config in group.configs.items():
            rows = config_rows(outcomes, config)
            records.append(_cell(group.label, format_value(value), "share", config,
                                 rows["avoided"].to_numpy(dtype=bool), rows["weight"].to_numpy()))
    return Table(
        name=f"by_{analysis.axis.replace('.', '_')}",
        title=f"Avoided crashes by {axis_name(analysis.axis)}",
        note=f"Avoided crashes in % of the cases for each value of {axis_name(analysis.axis)} (columns), per "
        "system, sensor set and value of the other swept parameters (rows); '' where a row does not have that value.",
        frame=_long(records),
        rows=[g.label for g in analysis.groups],
        columns=columns,
        row_header="Configuration",
    )


def causes_by_axis(outcomes: pd.DataFrame, analysis: AxisAnalysis, system: str) -> Table | None:
    """Primary-cause shares of one system per group and value of the axis (rows)."""
    groups = [g for g in analysis.groups if g.system == system]
    if not groups or system == "none":
        return None
    configs = pd.DataFrame({"config": [c for g in groups for c in g.configs.values()]})
    pairs = largest_pairs(outcomes, configs) if system == "two-stage" else ()
    records, order = [], []
    for group in groups:
        for value, config in group.configs.items():
            rows = config_rows(outcomes, config)
            row = f"{group.label}; {_short(analysis.axis)} {format_value(value)}"
            order.append(row)
            weights = rows["weight"].to_numpy()
            masks = two_stage_masks(rows, pairs) if pairs else single_stage_masks(rows, STAGE_OF[system])[0]
            records += [_cell(row, c, "share", config, m, weights) for c, m in masks.items()]
    columns = [*pairs, OTHER, AVOIDED] if pairs else [*CAUSE_COLUMNS, AVOIDED]
    what = (f"the {len(pairs)} most frequent cause pairs (AEB & partial brake) and 'other'" if pairs
            else "primary causes")
    return Table(
        name=f"causes_by_{analysis.axis.replace('.', '_')}_{system}",
        title=f"Crash causes of the {SYSTEM_LABELS[system]} by {axis_name(analysis.axis)}",
        note=f"Shares in % of the cases: {what}; a row adds up to 100 %.",
        frame=_long(records),
        rows=order,
        columns=columns,
        row_header="Configuration",
    )


def axis_tables(outcomes: pd.DataFrame, parameters: Sequence[str] = ()) -> dict[str, list[Table]]:
    """Per swept axis: the avoided table, then the cause table of each system; by axis name."""
    result = {}
    for analysis in axis_analyses(outcomes, parameters):
        tables = [avoided_by_axis(outcomes, analysis)]
        systems = [s for s in SYSTEM_ORDER if any(g.system == s for g in analysis.groups)]
        tables += [t for t in (causes_by_axis(outcomes, analysis, s) for s in systems) if t is not None]
        result[analysis.axis] = tables
    return result


__all__ = ["AxisAnalysis", "AxisGroup", "avoided_by_axis", "axis_analyses", "axis_name", "axis_tables", "causes_by_axis"]
