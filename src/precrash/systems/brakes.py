"""The braking systems and one simulation configuration: a system composed of its components.

Systems (MODEL.md section 5): ``none`` (replay), ``aeb`` (onboard-sensor AEB alone), ``v2x``
(V2X-triggered partial brake alone) and ``two-stage`` (both stages, each evaluated on its own
every step; the plant takes the larger command).

A :class:`Configuration` holds the system, the sensor set it started from and one component of
each group of :data:`~precrash.systems.components.GROUPS`. Settings are read and changed by
their flat names (``config.value("pb.ttc_threshold_s")``, :meth:`Configuration.with_settings`);
:meth:`Configuration.applies` says which of them the system uses.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from ..errors import ConfigurationError, shown
from ..vocabulary import SENSOR_SET_LABELS, SETTING_WORDS, SYSTEM_LABELS, format_value, setting_label
from . import parameters as P
from .components import (
    BrakeStage,
    CauseThresholds,
    Component,
    Evasion,
    OnboardSensor,
    PartialBrake,
    Plant,
    Prediction,
    V2XLink,
)
from .sensors import SENSOR_SETS, sensor_set_name

SYSTEMS: tuple[str, ...] = ("none", "aeb", "v2x", "two-stage")
_SYSTEM_ALIASES = {"2-stage": "two-stage", "two_stage": "two-stage", "twostage": "two-stage", "pb": "v2x"}
#: Settings named in every configuration's label and summary line (when they apply).
HEADLINE: tuple[str, ...] = ("pb.ttc_threshold_s", "plant.friction_known", "aeb.use_tte")
#: Plant settings that apply to a replay without a system too.
_ALWAYS = ("plant.dt_s", "plant.post_crash_s")


def system_name(name: str) -> str:
    canonical = _SYSTEM_ALIASES.get(name, name)
    if canonical not in SYSTEMS:
        raise ConfigurationError(f"unknown system {name!r}; known: {', '.join(SYSTEMS)}")
    return canonical


@dataclass(frozen=True)
class Configuration:
    """One configuration to simulate every case with: a system and its components."""

    system: str
    sensor_set: str
    pb: PartialBrake = dataclasses.field(default_factory=PartialBrake)
    aeb: BrakeStage = dataclasses.field(default_factory=BrakeStage)
    onboard: OnboardSensor = dataclasses.field(default_factory=OnboardSensor)
    v2x: V2XLink = dataclasses.field(default_factory=V2XLink)
    prediction: Prediction = dataclasses.field(default_factory=Prediction)
    evasion: Evasion = dataclasses.field(default_factory=Evasion)
    plant: Plant = dataclasses.field(default_factory=Plant)
    causes: CauseThresholds = dataclasses.field(default_factory=CauseThresholds)

    @property
    def has_pb(self) -> bool:
        """Whether the V2X partial-brake stage is fitted."""
        return self.system in ("v2x", "two-stage")

    @property
    def has_aeb(self) -> bool:
        """Whether the AEB stage is fitted."""
        return self.system in ("aeb", "two-stage")

    def components(self) -> dict[str, Component]:
        """Group name -> component."""
        return {group: getattr(self, group) for group in P.GROUPS}

    # -- settings by flat name ----------------------------------------------------------------
    def value(self, name: str) -> Any:
        """The value of a setting by its flat name, e.g. ``pb.ttc_threshold_s``."""
        spec = P.setting(name)
        return getattr(getattr(self, spec.group), spec.field)

    def settings(self) -> dict[str, Any]:
        """Every setting: flat name -> value."""
        return {name: self.value(name) for name in P.SETTINGS}

    def with_settings(self, values: Mapping[str, Any]) -> Configuration:
        """A copy with some settings changed (flat names), validated by their components."""
        by_group: dict[str, dict[str, Any]] = {}
        for name, value in values.items():
            spec = P.setting(name)
            by_group.setdefault(spec.group, {})[spec.field] = value
        # Any: each group holds its own component class (pb: PartialBrake, aeb: BrakeStage, ...)
        changes: dict[str, Any] = {group: P.build(group, fields, getattr(self, group)) for group, fields in by_group.items()}
        return dataclasses.replace(self, **changes)

    def applies(self, name: str) -> bool:
        """Whether the system uses the setting ``name`` (a replay uses only the time grid)."""
        spec = P.setting(name)
        if name in _ALWAYS:
            return True
        braking = self.has_pb or self.has_aeb
        if spec.group == "pb" or spec.group == "v2x":
            return self.has_pb
        if spec.group == "aeb":
            return self.has_aeb
        if spec.group == "onboard":
            return self.has_aeb or (self.has_pb and self.pb.detect == "v2x+onboard")
        if spec.group == "evasion":
            return (self.has_aeb and self.aeb.use_tte) or (self.has_pb and self.pb.use_tte)
        return braking

    def differences(self) -> dict[str, Any]:
        """The settings that apply and differ from the system's defaults with its sensor-set preset."""
        plain = configure(self.system, self.sensor_set)
        return {name: value for name, value in self.settings().items()
                if self.applies(name) and value != plain.value(name)}

    # -- words --------------------------------------------------------------------------------
    def variant(self, named: Iterable[str] = (), ignore: Iterable[str] = ()) -> str:
        """What differs from the plain configuration: words for :data:`~precrash.vocabulary.SETTING_WORDS`
        settings that differ, ``NAME=VALUE`` for the other differences and for every setting in
        ``named`` that applies (a sweep's parameters); '' for a plain configuration. The V2X TTC
        threshold is part of the plain grid and not a variant; settings in ``ignore`` (a study's
        common parameters) are not words of any one configuration."""
        ignored = set(ignore)
        differences = {n: v for n, v in self.differences().items() if n not in ignored}
        parts = [words[0] if self.value(name) else words[1]
                 for name, words in SETTING_WORDS.items() if name in differences]
        listed = [n for n in named if n not in SETTING_WORDS and self.applies(n)]
        listed += [n for n in differences if n not in SETTING_WORDS and n not in listed]
        parts += [f"{n}={format_value(self.value(n))}" for n in listed if n != "pb.ttc_threshold_s"]
        return ", ".join(parts)

    def label(self, named: Iterable[str] = (), ignore: Iterable[str] = ()) -> str:
        """E.g. "2-stage brake 1R/1V, V2X TTC 2 s" or "AEB 1V (known friction, no TTE)"."""
        text = f"{SYSTEM_LABELS[self.system]} {SENSOR_SET_LABELS[self.sensor_set]}"
        if self.has_pb:
            text += f", {setting_label('pb.ttc_threshold_s')} {format_value(self.pb.ttc_threshold_s)} s"
        variant = self.variant(named, ignore)
        return f"{text} ({variant})" if variant else text

    def summary_line(self) -> str:
        """The system and the settings that apply to it and identify it, e.g.
        ``aeb 1R1V aeb.use_tte=true plant.friction_known=false onboard.fov_deg=240``."""
        shown = [n for n in HEADLINE if self.applies(n)]
        shown += [n for n in self.differences() if n not in shown]
        return " ".join([self.system, self.sensor_set] + [f"{n}={format_value(self.value(n))}" for n in shown])

    def describe(self) -> dict[str, Any]:
        """The configuration's identifying columns: system, sensor set and the headline
        settings (None where one does not apply)."""
        return {"system": self.system, "sensor_set": self.sensor_set,
                **{n: (self.value(n) if self.applies(n) else None) for n in HEADLINE}}


def configure(
    system: str = "two-stage",
    sensor_set: str = "1R1V",
    *,
    v2x_ttc_s: float | None = None,
    friction_known: bool | None = None,
    tte: bool | None = None,
    settings: Mapping[str, Any] | None = None,
    **keywords: Any,
) -> Configuration:
    """Build a configuration: the sensor-set preset first, then the options, then the settings.

    ``v2x_ttc_s`` sets the partial brake's TTC threshold (``pb.ttc_threshold_s``), ``tte``
    whether the AEB waits for "no time to evade" (``aeb.use_tte``), ``friction_known``
    ``plant.friction_known``; ``settings`` takes flat names (``{"aeb.delay_s": 0.2}``) and the
    other keywords the Python spelling of any setting (``aeb_delay_s=0.2``, see
    :mod:`precrash.systems.parameters`). The same setting given twice with different values is an
    error naming both.
    """
    system = system_name(system)
    sensor_set = sensor_set_name(sensor_set)
    given: dict[str, tuple[str, Any]] = {}

    def give(name: str, source: str, value: Any) -> None:
        if name in given and given[name][1] != value:
            raise ConfigurationError(f"{given[name][0]} and {source} both set {name} ({shown(given[name][1])} and {shown(value)}); give one")
        given[name] = (source, value)

    for keyword, value in (("v2x_ttc_s", v2x_ttc_s), ("friction_known", friction_known), ("tte", tte)):
        if value is not None:
            give(P.CONVENIENCE[keyword], keyword, value if keyword == "v2x_ttc_s" else bool(value))
    for keyword, value in keywords.items():
        name, value = P.keyword_setting(keyword, value)
        give(name, keyword, value)
    for name, value in (settings or {}).items():
        P.setting(name)
        give(name, name, value)
    base = Configuration(system=system, sensor_set=sensor_set, onboard=SENSOR_SETS[sensor_set])
    return base.with_settings({name: value for name, (_, value) in given.items()}) if given else base
