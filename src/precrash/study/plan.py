"""The configurations a study simulates: its sweeps, or for a study with a ``[sensitivity]``
table, every point of the design for every base configuration.

The base configurations are the sweeps' (:func:`precrash.study.sweep.plan_configurations`). Each
point of the design (:mod:`precrash.study.design`) sets the factors' settings that apply to a
base's system on top of that base; points that make the same configuration (a factor that does
not apply, or a one-at-a-time point at the base's own value) are simulated once. The list starts
with the base configurations, in the sweeps' order, then each base's points in the design's
order; :class:`SamplePlan` maps every point back to its configuration, which the estimators
(:mod:`precrash.study.indices`) need. The plan depends only on the study (the design is seeded),
so a results folder is planned again, identically, when it is resumed or read back.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigurationError
from ..systems.brakes import Configuration, configure
from .design import design_points
from .model import MAX_CONFIGURATIONS, Study
from .sweep import PlannedConfiguration, plan_configurations


@dataclass(frozen=True)
class BasePoints:
    """The design points of one base configuration.

    Attributes:
        base: the base configuration (its ``index`` is its ``config``).
        values: one row per point, one column per factor (the factor's value; NaN one at a
            time for the factors a point leaves at the base's value).
        configs: the ``config`` index each point is simulated as.
        names: per point, its words: "sobol 17", or "evasion.lat_accel_mps2 low" one at a time.
    """

    base: PlannedConfiguration
    values: np.ndarray
    configs: np.ndarray
    names: tuple[str, ...]


@dataclass(frozen=True)
class SamplePlan:
    """Every configuration of a sensitivity study and, per base configuration, its points."""

    planned: list[PlannedConfiguration]
    bases: list[BasePoints]


def _value(name: str, value: float, base: Configuration) -> float | int:
    """A factor's value as the setting takes it (an integer setting rounded)."""
    return int(round(value)) if isinstance(base.value(name), int) and not isinstance(base.value(name), bool) else float(value)


def plan_samples(study: Study) -> SamplePlan:
    """The sample plan of a study with a ``[sensitivity]`` table (see the module docstring)."""
    sensitivity = study.sensitivity
    if sensitivity is None:
        raise ConfigurationError(f"study {study.name!r} has no [sensitivity] table")
    bases = plan_configurations(study)
    values, names = design_points(sensitivity)
    total = len(bases) * (1 + len(values))
    if total > MAX_CONFIGURATIONS:
        raise ConfigurationError(
            f"the sensitivity design makes {len(bases)} base configurations x {len(values)} points = {total} "
            f"configurations, more than {MAX_CONFIGURATIONS}; fewer samples, factors or base configurations"
        )
    planned = list(bases)
    points: list[BasePoints] = []
    for base in bases:
        index: dict[Configuration, int] = {base.configuration: base.index}
        configs = np.empty(len(values), dtype=np.int64)
        common = dict(study.parameters) | dict(base.parameters)
        for j, row in enumerate(values):
            chosen = {name: _value(name, v, base.configuration)
                      for factor, v in zip(sensitivity.factor, row) for name in factor.settings
                      if not np.isnan(v) and base.configuration.applies(name)}
            config = configure(base.system, base.sensor_set, settings={**common, **chosen})
            if config not in index:
                index[config] = len(planned)
                label = f"{base.label} · {names[j]}"
                parameters = tuple(base.parameters) + tuple(chosen.items())
                planned.append(PlannedConfiguration(len(planned), base.sweep, config, parameters, names[j], label))
            configs[j] = index[config]
        points.append(BasePoints(base, values, configs, tuple(names)))
    return SamplePlan(planned, points)


def planned_configurations(study: Study) -> list[PlannedConfiguration]:
    """What a study simulates: its sweeps' configurations, or its sample plan's."""
    if study.sensitivity is None:
        return plan_configurations(study)
    return plan_samples(study).planned
