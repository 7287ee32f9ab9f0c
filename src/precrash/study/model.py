"""Study files: what to simulate, as a TOML file validated by pydantic.

A study names a case source and one or more *sweeps*; each sweep is the product of its axes
(systems x sensor sets x V2X TTC thresholds x options x model parameters). Example::

    name = "ttc-sweep"
    description = "AEB TTC threshold"
    seed = 0

    [cases]
    source = "default"          # any source precrash.load_cases knows; paths are relative to this file
    paper_filter = true
    # via = "esmini"            # play an .xosc source in esmini first (esmini = "PATH" or $PRECRASH_ESMINI)

    [[sweep]]
    label = "aeb-ttc"
    systems = ["aeb", "two-stage"]
    sensor_sets = ["1R1V"]
    [sweep.parameters]                      # any setting by its flat name (precrash settings)
    pb.ttc_threshold_s = [2.0, 1.5]         # a list, or a range {start, stop, step} / {start, stop, num}
    aeb.ttc_threshold_s = {start = 1.0, stop = 1.5, step = 0.25}
    onboard.delay_s = 0.25
    plant.friction_known = false            # true, false, or [false, true]

    [injury]                                # optional: which risk function serves a slot (docs/injury.md)
    "car_occupant/frontal/fatal" = "joksch1993"

The sweep keys ``v2x_ttc_s``, ``friction_known`` and ``tte`` are the convenience spellings of
``pb.ttc_threshold_s``, ``plant.friction_known`` and ``aeb.use_tte`` (as in
:func:`precrash.simulate`); the resolved study lists them under ``parameters``. A key that is not
part of the schema is an error naming the key and the allowed ones; a setting name that is not
one gets "did you mean".
:func:`load_study` reads a file, :func:`preset` a shipped preset; :meth:`Study.resolved`
is the study with every default and range written out, as stored in each results folder.
"""

from __future__ import annotations

import hashlib
import json
import math
import tomllib
import types
import typing
from importlib import resources
from pathlib import Path
from typing import Any, Union

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from ..errors import ConfigurationError, InputError, shown
from ..files import check_input, load_toml
from ..injury.published import registry_for
from ..injury.risk import RiskSlot
from ..systems import parameters as settings
from ..systems.brakes import system_name
from ..systems.sensors import sensor_set_name
from .sensitivity import Sensitivity

#: Decimal places kept for range values (so that 0.1 + 0.2 is 0.3).
_RANGE_DECIMALS = 10


#: Limits of a study file, checked before anything is allocated for it.
MAX_RANGE_VALUES = 10_000
MAX_CONFIGURATIONS = 100_000
MAX_NESTING = 32
MAX_STUDY_FILE_BYTES = 10_000_000


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Range(_Strict):
    """Evenly spaced values from ``start`` to ``stop`` (inclusive): by ``step`` or ``num`` values."""

    start: float
    stop: float
    step: float | None = None
    num: int | None = None

    @model_validator(mode="after")
    def _check(self) -> Range:
        if (self.step is None) == (self.num is None):
            raise ValueError("a range needs exactly one of step and num")
        if self.stop < self.start:
            raise ValueError(f"range stop {self.stop} is below its start {self.start}")
        if self.step is not None and not self.step > 0:
            raise ValueError(f"range step must be positive, got {self.step}")
        if self.num is not None and self.num < 1:
            raise ValueError(f"range num must be at least 1, got {self.num}")
        for name in ("start", "stop", "step"):
            value = getattr(self, name)
            if value is not None and not math.isfinite(value):
                raise ValueError(f"range {name} must be a finite number, got {value}")
        if self.count() > MAX_RANGE_VALUES:
            raise ValueError(f"a range of more than {MAX_RANGE_VALUES} values is surely a mistake")
        return self

    def count(self) -> int:
        """How many values the range has (computed without making them)."""
        if self.num is not None:
            return self.num
        assert self.step is not None  # _check requires exactly one of step and num
        span = (self.stop - self.start) / self.step
        return int(math.floor(span + 1e-9)) + 1 if math.isfinite(span) and span < 1e15 else 10**15

    def values(self) -> list[float]:
        if self.num is not None:
            if self.num == 1:
                return [self.start]
            step = (self.stop - self.start) / (self.num - 1)
            count = self.num
        else:
            assert self.step is not None  # _check requires exactly one of step and num
            step = self.step
            count = int(math.floor((self.stop - self.start) / step + 1e-9)) + 1
        return [round(self.start + i * step, _RANGE_DECIMALS) for i in range(count)]


def _range_values(key: str, raw: dict) -> list[float]:
    """The values of a range table, with errors that name the key."""
    try:
        return Range.model_validate(raw).values()
    except ValidationError as error:
        problems = []
        for problem in error.errors():
            if problem["type"] == "extra_forbidden":
                problems.append(f"unknown key {problem['loc'][-1]!r} in a range; allowed keys: {', '.join(Range.model_fields)}")
            else:
                where = ".".join(str(step) for step in problem["loc"])
                message = problem["msg"].removeprefix("Value error, ")
                problems.append(f"range {where}: {message}" if where else message)
        raise ValueError((f"{key}: " if key else "") + "; ".join(problems)) from None


def _number(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{name} expects numbers, got {shown(value)}")
    if not math.isfinite(value):
        raise ValueError(f"{name} expects finite numbers, got {shown(value)}")
    return float(value)


class CaseSource(_Strict):
    """Where the cases come from (see :func:`precrash.load_cases`)."""

    source: str = "default"
    paper_filter: bool = False
    case_ids: list[str] | None = None
    #: ``"esmini"``: play the .xosc source in esmini and read its log (default: precrash's readers).
    via: typing.Literal["esmini"] | None = None
    #: The esmini binary for ``via = "esmini"`` (default: ``$PRECRASH_ESMINI``, else on the PATH).
    esmini: str | None = None


class Sweep(_Strict):
    """One product of axes (systems x sensor sets x each setting); every combination is one configuration."""

    label: str = Field(min_length=1)
    systems: list[str] = Field(min_length=1)
    sensor_sets: list[str] = Field(default_factory=lambda: ["1R1V"], min_length=1)
    parameters: dict[str, Any] = Field(default_factory=dict)

    @model_validator(mode="before")
    @classmethod
    def _convenience_keys(cls, data: Any) -> Any:
        """``v2x_ttc_s``, ``friction_known`` and ``tte`` become their settings, first in ``parameters``."""
        if not isinstance(data, dict) or not any(key in data for key in settings.CONVENIENCE):
            return data
        data = dict(data)
        raw = data.get("parameters", {})
        given = settings.flatten(raw) if isinstance(raw, dict) else raw
        moved: dict[str, Any] = {}
        for key, name in settings.CONVENIENCE.items():
            if key in data:
                if isinstance(given, dict) and name in given:
                    raise ValueError(f"the sweep key {key!r} and parameters.{name} set the same setting; give one")
                moved[name] = data.pop(key)
        data["parameters"] = {**moved, **given} if isinstance(given, dict) else given
        return data

    @field_validator("systems", "sensor_sets", mode="before")
    @classmethod
    def _listify(cls, value: Any) -> Any:
        return value if isinstance(value, list) else [value]

    @field_validator("systems")
    @classmethod
    def _systems(cls, value: list[str]) -> list[str]:
        return _unique([_checked(system_name, v) for v in value], "systems")

    @field_validator("sensor_sets")
    @classmethod
    def _sensor_sets(cls, value: list[str]) -> list[str]:
        return _unique([_checked(sensor_set_name, v) for v in value], "sensor_sets")

    @field_validator("parameters", mode="before")
    @classmethod
    def _parameters(cls, value: Any) -> Any:
        return _settings_table(value, single=False)

    def parameter_axes(self) -> dict[str, list]:
        """Each setting's values as a list (a scalar is one value), in the order of the file."""
        return {name: (value if isinstance(value, list) else [value]) for name, value in self.parameters.items()}


def _settings_table(value: Any, *, single: bool) -> dict[str, Any]:
    """A ``parameters`` table checked setting by setting: flat names, values typed and in range;
    ``single``: the study's own table, one value per setting (sweeps belong in a ``[[sweep]]``)."""
    if not isinstance(value, dict):
        raise ValueError("parameters must be a table of NAME = value")
    checked: dict[str, Any] = {}
    for name, raw in settings.flatten(value).items():
        if single and isinstance(raw, (list, dict)):
            raise ValueError(f"the study's parameters are single values; sweep {name} inside a [[sweep]]")
        try:
            settings.setting(name)
        except ConfigurationError as error:
            raise ValueError(str(error)) from None
        checked[name] = _parameter_axis(name, raw)
    return checked


def _parameter_axis(name: str, raw: Any) -> Any:
    """A setting's value(s): a scalar, a list or a range, typed and checked by its component."""
    spec = settings.setting(name)
    if isinstance(raw, dict):
        if spec.kind is not float and spec.kind is not int:
            raise ValueError(f"{name} is {'true or false' if spec.kind is bool else 'a choice'}; a range makes no sense")
        raw = _range_values(name, raw)
    values = raw if isinstance(raw, list) else [raw]
    if not values:
        raise ValueError(f"{name}: an empty list")
    checked = []
    for v in values:
        if spec.kind is bool and not isinstance(v, bool):
            raise ValueError(f"{name} expects true or false, got {shown(v)}")
        if spec.kind in (float, int) and (isinstance(v, bool) or not isinstance(v, (int, float))):
            raise ValueError(f"{name} expects numbers, got {shown(v)}")
        try:
            checked.append(settings.validated(name, v))
        except ConfigurationError as error:
            raise ValueError(str(error)) from None
    _unique(checked, name)
    return checked if isinstance(raw, list) else checked[0]


def _checked(function, value: str) -> str:
    try:
        return function(value)
    except ConfigurationError as error:
        raise ValueError(str(error)) from None


def _unique(values: list[str], key: str) -> list[str]:
    if len(set(values)) != len(values):
        raise ValueError(f"{key} lists a value twice: {values}")
    return values


def _injury_choices(value: Any) -> dict[str, str]:
    """A study's ``injury`` table as {slot key: function id}, checked against the project's
    registry. A slot is written ``"car_occupant/frontal/fatal" = "joksch1993"`` or nested
    (``injury.car_occupant.frontal.fatal = "joksch1993"``; severity ``mais2``, ``mais3``, ``fatal``)."""
    if not isinstance(value, dict):
        raise ValueError('injury must be a table of "population/impact/severity" = "function id"')
    flat: dict[str, Any] = {}
    stack: list[tuple[tuple[str, ...], dict]] = [((), value)]
    while stack:
        prefix, table = stack.pop()
        for key, inner in table.items():
            path = (*prefix, *str(key).split("/"))
            if isinstance(inner, dict):
                stack.append((path, inner))
            else:
                flat["/".join(path)] = inner
    choices: dict[str, str] = {}
    for key, function_id in flat.items():
        if not isinstance(function_id, str):
            raise ValueError(f"injury.{key} names a function by its id (a string), not {function_id!r}")
        try:
            slot = RiskSlot.parse(key)
        except ValueError as error:
            raise ValueError(f"injury.{key}: {error}") from None
        if slot.key in choices:
            raise ValueError(f"injury: the slot {slot.key} is chosen twice")
        choices[slot.key] = function_id
    try:
        registry_for(choices)
    except ValueError as error:
        raise ValueError(f"injury.{error}") from None
    return dict(sorted(choices.items()))


def _sweep_size(sweep: Sweep) -> int:
    """An upper bound of a sweep's configurations (the product of its axes)."""
    size = len(sweep.systems) * len(sweep.sensor_sets)
    for values in sweep.parameter_axes().values():
        size *= len(values)
    return size


class Study(_Strict):
    """A whole study: case source, sweeps and a seed (see the module docstring)."""

    name: str = Field(min_length=1)
    description: str = ""
    seed: int = 0
    cases: CaseSource = Field(default_factory=CaseSource)
    #: Model parameters of every configuration of every sweep (scalars; a sweep's own
    #: parameters override them). They do not appear in the configurations' labels.
    parameters: dict[str, Any] = Field(default_factory=dict)
    #: Which registered injury risk function serves a slot, where the registry holds more than
    #: one (slot key ``population/impact/severity`` -> function id, docs/injury.md); the slots
    #: not named keep the registry's order. The same for every configuration.
    injury: dict[str, str] = Field(default_factory=dict)
    sweep: list[Sweep] = Field(min_length=1)
    #: A sensitivity analysis over the sweeps' configurations (:mod:`precrash.study.sensitivity`);
    #: such a study runs with ``precrash sensitivity``.
    sensitivity: Sensitivity | None = None

    @field_validator("parameters", mode="before")
    @classmethod
    def _base_parameters(cls, value: Any) -> Any:
        return _settings_table(value, single=True)

    @field_validator("injury", mode="before")
    @classmethod
    def _injury(cls, value: Any) -> Any:
        return _injury_choices(value)

    @model_validator(mode="after")
    def _labels(self) -> Study:
        configurations = sum(_sweep_size(s) for s in self.sweep)
        if configurations > MAX_CONFIGURATIONS:
            raise ValueError(f"the sweeps make up to {configurations:.3g} configurations, more than {MAX_CONFIGURATIONS}; split the study")
        labels = [s.label for s in self.sweep]
        doubled = sorted({label for label in labels if labels.count(label) > 1})
        if doubled:
            raise ValueError(f"sweep label {', '.join(map(repr, doubled))} is used more than once")
        if self.sensitivity is not None:
            factors = self.sensitivity.settings_of()
            for sweep in self.sweep:
                swept = sorted(factors & set(sweep.parameters))
                if swept:
                    raise ValueError(f"sensitivity: {', '.join(swept)} is swept by sweep {sweep.label!r}; "
                                     "a factor ranges a setting that the sweeps leave alone")
            points = configurations * (1 + self.sensitivity.n_points())
            if points > MAX_CONFIGURATIONS:
                raise ValueError(f"sensitivity: {configurations} base configurations x {self.sensitivity.n_points()} points "
                                 f"make up to {points:.3g} configurations, more than {MAX_CONFIGURATIONS}; use fewer samples or factors")
        return self

    def with_axis(self, name: str, values: list[Any]) -> Study:
        """This study with the setting ``name`` swept over ``values`` in every sweep (replacing
        a sweep's own values of it), e.g. ``precrash run --prediction cv --prediction route``."""
        data = self.resolved()
        for sweep in data["sweep"]:
            sweep["parameters"] = {**sweep.get("parameters", {}), name: list(values)}
        data.get("parameters", {}).pop(name, None)
        try:
            return Study.model_validate(data)
        except ValidationError as error:
            raise ConfigurationError(f"{name} = {values!r}: {error.errors()[0]['msg']}") from None

    def with_sensitivity(self, *, method: str | None = None, samples: int | None = None) -> Study:
        """This study with its sensitivity analysis's method and/or samples replaced (one at a
        time takes no samples: a method ``oat`` drops them), e.g. ``precrash sensitivity
        assumptions --method oat``."""
        data = self.resolved()
        table = dict(data.get("sensitivity", {}))
        if method is not None:
            table["method"] = method
            if method == "oat":
                table.pop("samples", None)
        if samples is not None:
            table["samples"] = samples
        data["sensitivity"] = table
        try:
            return Study.model_validate(data)
        except ValidationError as error:
            raise ConfigurationError(_explain(error)) from None

    # -- the resolved form ------------------------------------------------------------------
    def resolved(self) -> dict[str, Any]:
        """The study with every default filled in and every range written out as a list."""
        sweeps = [s.model_dump() for s in self.sweep]
        cases: dict[str, Any] = {"source": self.cases.source, "paper_filter": self.cases.paper_filter}
        if self.cases.case_ids is not None:
            cases["case_ids"] = list(self.cases.case_ids)
        for key in ("via", "esmini"):  # only when set: the hash of a study without them is unchanged
            if getattr(self.cases, key) is not None:
                cases[key] = getattr(self.cases, key)
        out = {"name": self.name, "description": self.description, "seed": self.seed, "cases": cases}
        if self.parameters:  # only when set, so that the hash of a study without them is unchanged
            out["parameters"] = dict(self.parameters)
        if self.injury:  # likewise: the risk columns of the runs depend on it
            out["injury"] = dict(self.injury)
        out["sweep"] = sweeps
        if self.sensitivity is not None:  # likewise
            out["sensitivity"] = self.sensitivity.model_dump(exclude_none=True)
        return out

    def to_toml(self) -> str:
        """The resolved study as TOML (loads back to an equal study)."""
        import tomli_w

        header = "# Resolved study file written by precrash: every default and range written out.\n"
        return header + tomli_w.dumps(self.resolved())

    def study_hash(self) -> str:
        """SHA-256 of the resolved study (canonical JSON), the identity of a run's inputs."""
        text = json.dumps(self.resolved(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()


# -- reading ------------------------------------------------------------------------------------
def _model_of(annotation: Any) -> type[BaseModel] | None:
    """The pydantic model inside an annotation such as ``list[Sweep]`` or ``CaseSource | None``."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    origin = typing.get_origin(annotation)
    if origin in (list, Union, types.UnionType) or origin is not None:
        for arg in typing.get_args(annotation):
            found = _model_of(arg)
            if found is not None:
                return found
    return None


def _allowed_keys(loc: tuple) -> tuple[type[BaseModel] | None, list[str]]:
    """The model at ``loc`` (a pydantic error location without the bad key) and its keys."""
    model: type[BaseModel] | None = Study
    for step in loc:
        if model is None:
            break
        if isinstance(step, int):
            continue
        field = model.model_fields.get(step)
        model = _model_of(field.annotation) if field is not None else None
    return model, (list(model.model_fields) if model is not None else [])


def _where(loc: tuple) -> str:
    parts: list[str] = []
    for step in loc:
        if isinstance(step, int):
            parts[-1] = f"{parts[-1]}[{step + 1}]"
        else:
            parts.append(str(step))
    return ".".join(parts)


def _explain(error: ValidationError) -> str:
    """One line per problem, naming the key (and for a typo, the allowed keys)."""
    lines = []
    # Typos first: they are the likely cause of a "Field required" next to them.
    problems = sorted(error.errors(), key=lambda problem: problem["type"] != "extra_forbidden")
    for problem in problems:
        loc = tuple(problem["loc"])
        if problem["type"] == "extra_forbidden":
            _, allowed = _allowed_keys(loc[:-1])
            where = _where(loc[:-1])
            section = f" in {where}" if where else ""
            lines.append(f"unknown key {loc[-1]!r}{section}; allowed keys: {', '.join(allowed)}")
            continue
        message = problem["msg"].removeprefix("Value error, ")
        where = _where(loc)
        lines.append(f"{where}: {message}" if where else message)
    return "; ".join(lines)


def _check_nesting(data: Any, file: str | None) -> None:
    """Refuse values nested deeper than :data:`MAX_NESTING` (walked without recursion)."""
    stack = [(data, 0)]
    while stack:
        value, depth = stack.pop()
        if depth > MAX_NESTING:
            raise InputError(f"values nested more than {MAX_NESTING} levels deep; a study file needs a few", file=file)
        if isinstance(value, dict):
            stack.extend((v, depth + 1) for v in value.values())
        elif isinstance(value, list):
            stack.extend((v, depth + 1) for v in value)


def study_from_dict(data: dict[str, Any], *, file: str | None = None) -> Study:
    """Validate a study given as a dict (as read from TOML)."""
    if not isinstance(data, dict):
        raise InputError(f"a study is a table of keys, not a {type(data).__name__}", file=file)
    _check_nesting(data, file)
    try:
        return Study.model_validate(data)
    except ValidationError as error:
        raise InputError(_explain(error), file=file) from None


def _resolve_source(data: dict[str, Any], folder: Path) -> dict[str, Any]:
    """A file source named relative to the study file becomes an absolute path (also one that does
    not exist, so that the error about it names the path that was looked for)."""
    cases = data.get("cases")
    if isinstance(cases, dict) and isinstance(cases.get("source"), str):
        source = cases["source"]
        if source != "default" and not source.startswith("ncap:") and not Path(source).is_absolute():
            try:
                resolved = str((folder / source).resolve())
            except (OSError, ValueError):  # a name too long for a path, or one with a NUL: left as it is
                resolved = source
            data = {**data, "cases": {**cases, "source": resolved}}
    return data


def load_study(path: str | Path) -> Study:
    """Read and validate a study file (TOML)."""
    path = Path(path)
    check_input(path)  # a FIFO, socket or device is refused before it is opened
    if not path.is_file():
        raise InputError("no such study file", file=str(path))
    data = load_toml(path, MAX_STUDY_FILE_BYTES, "study file")
    return study_from_dict(_resolve_source(data, path.parent), file=str(path))


# -- presets ------------------------------------------------------------------------------------
def _presets_folder():
    return resources.files("precrash") / "study" / "presets"


def preset_names() -> list[str]:
    """Names of the studies shipped with precrash."""
    return sorted(p.name[: -len(".toml")] for p in _presets_folder().iterdir() if p.name.endswith(".toml"))


def preset(name: str) -> Study:
    """A study shipped with precrash, e.g. ``paper``."""
    resource = _presets_folder() / f"{name}.toml"
    if not resource.is_file():
        raise ConfigurationError(f"unknown preset {name!r}; presets: {', '.join(preset_names())}")
    data = tomllib.loads(resource.read_text(encoding="utf-8"))
    return study_from_dict(data, file=f"preset {name}")


def as_study(study: Study | str | Path) -> Study:
    """A :class:`Study` from a study object, a study file path or a preset name."""
    if isinstance(study, Study):
        return study
    if isinstance(study, (str, Path)):
        text = str(study)
        if text.endswith(".toml") or Path(text).exists():
            return load_study(text)
        return preset(text)
    raise ConfigurationError(f"a study is a Study, a study file or a preset name, not a {type(study).__name__}")
