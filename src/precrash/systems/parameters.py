"""Flat names of the settings, generated from the components: the edges' one spelling.

Every field of every component (:mod:`precrash.systems.components`) has one flat name,
``<group>.<field>`` (``aeb.max_decel_mps2``, ``pb.ttc_threshold_s``, ``onboard.fov_deg``), used
alike by ``--set NAME=VALUE``, the ``parameters`` of study files and the columns of the
configurations table. :data:`SETTINGS` describes them (kind, default, unit, range, doc, where
the default comes from); a
name that is not one gets "did you mean".

Python keywords cannot hold a dot, so :func:`precrash.simulate` and :func:`configure` take
``<keyword prefix><field>`` (``aeb_max_decel_mps2``, ``horizon_s``) and the convenience keywords
of :data:`CONVENIENCE` (``v2x_ttc_s``, ``friction_known``, ``tte``); :func:`keyword_setting` maps
them, in this one place.

There is no flat view of a configuration: the engines, the analysis and the reports read the
components (``config.pb.ttc_threshold_s``).
"""

from __future__ import annotations

import difflib
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

from pydantic import ValidationError

from ..errors import ConfigurationError, shown
from .components import GROUPS, SOURCES, Component


@dataclass(frozen=True)
class Setting:
    """One setting of a component, under its flat name."""

    name: str  #: flat name, e.g. ``aeb.max_decel_mps2``
    group: str  #: component group, e.g. ``aeb``
    field: str  #: field of the component, e.g. ``max_decel_mps2``
    keyword: str  #: Python keyword and flat-view attribute, e.g. ``aeb_max_decel_mps2``
    kind: type  #: float, int, bool or str
    default: Any
    unit: str
    doc: str
    minimum: float | None
    maximum: float | None
    choices: tuple[str, ...] | None  #: the allowed values of a categorical setting
    source: str  #: where the default comes from: a key of :data:`~precrash.systems.components.SOURCES`

    @property
    def origin(self) -> str:
        """Where the default comes from, in words, e.g. "paper" or
        "calibration (synthetic default set, synthetic_calibration.json)"."""
        return SOURCES[self.source]


def _kind_and_choices(annotation) -> tuple[type, tuple[str, ...] | None]:
    if typing.get_origin(annotation) is Literal:
        return str, tuple(typing.get_args(annotation))
    if annotation in (bool, int, float, str):
        return annotation, None
    # StrictBool and friends are Annotated[bool, ...]
    base = typing.get_args(annotation)[0] if typing.get_args(annotation) else annotation
    return base, None


def _bounds(info) -> tuple[float | None, float | None]:
    low = high = None
    for item in info.metadata:
        low = getattr(item, "ge", low)
        high = getattr(item, "le", high)
    return low, high


def _generate() -> dict[str, Setting]:
    settings: dict[str, Setting] = {}
    for group, (model, legacy_prefix) in GROUPS.items():
        for field, info in model.model_fields.items():
            raw_extra = info.json_schema_extra or {}
            if not isinstance(raw_extra, dict):  # components.setting always gives a dict
                raise TypeError(f"{group}.{field}: json_schema_extra must be a dict, got {raw_extra!r}")
            extra: dict[str, Any] = raw_extra
            kind, choices = _kind_and_choices(info.annotation)
            if "choices" in extra:
                choices = tuple(extra["choices"])
            low, high = _bounds(info)
            settings[f"{group}.{field}"] = Setting(
                name=f"{group}.{field}", group=group, field=field,
                keyword=extra.get("legacy", f"{legacy_prefix}{field}"), kind=kind, default=info.default,
                unit=extra.get("unit", ""), doc=info.description or "", minimum=low, maximum=high, choices=choices,
                source=extra["source"],
            )
    return settings


#: Every setting by flat name, in component order.
SETTINGS: dict[str, Setting] = _generate()
#: Python keyword -> flat name.
KEYWORDS: dict[str, str] = {s.keyword: s.name for s in SETTINGS.values()}
#: Convenience keywords of ``precrash.simulate`` / ``configure`` (and study-file sweep keys) -> flat name.
CONVENIENCE: dict[str, str] = {"v2x_ttc_s": "pb.ttc_threshold_s", "friction_known": "plant.friction_known", "tte": "aeb.use_tte"}
#: Keyword whose value is translated: ``pb_detect_onboard=True`` is ``pb.detect = "v2x+onboard"``.
_DETECT_FLAG = "pb_detect_onboard"


def names() -> tuple[str, ...]:
    """Every flat name, in component order."""
    return tuple(SETTINGS)


def unknown_setting(name: str, *, what: str = "setting") -> ConfigurationError:
    """The error for a name that is no setting, with the nearest names ("did you mean").

    ``what="parameter"`` is for Python keywords: the guesses are then keywords too.
    """
    if what == "parameter":
        known = [*KEYWORDS, *CONVENIENCE]
        guesses = difflib.get_close_matches(name, known, n=3, cutoff=0.6)
    else:
        by_keyword = {**KEYWORDS, **CONVENIENCE}
        if name in by_keyword:  # the Python spelling of a setting
            guesses = [by_keyword[name]]
        else:
            guesses = difflib.get_close_matches(name, list(SETTINGS), n=3, cutoff=0.6)
            guesses = guesses or [by_keyword[g] for g in difflib.get_close_matches(name, list(by_keyword), n=2, cutoff=0.6)]
    hint = f"; did you mean {' or '.join(dict.fromkeys(guesses))}?" if guesses else "; `precrash settings` lists them"
    return ConfigurationError(f"unknown {what} {name!r}{hint}")


def setting(name: str) -> Setting:
    """The setting of a flat name; an unknown name is an error with "did you mean"."""
    try:
        return SETTINGS[name]
    except KeyError:
        raise unknown_setting(name) from None


def keyword_setting(keyword: str, value: Any) -> tuple[str, Any]:
    """A Python keyword (``aeb_ttc_threshold_s``, ``v2x_ttc_s``, ...) and its value as (flat name, value)."""
    if keyword == _DETECT_FLAG:
        return "pb.detect", "v2x+onboard" if value else "v2x"
    if keyword in CONVENIENCE:
        return CONVENIENCE[keyword], value
    if keyword in KEYWORDS:
        return KEYWORDS[keyword], value
    raise unknown_setting(keyword, what="parameter")


def validated(name: str, value: Any) -> Any:
    """``value`` checked (and coerced) by the component that owns ``name``; errors name the setting."""
    spec = setting(name)
    model = GROUPS[spec.group][0]
    try:
        return getattr(model(**{spec.field: value}), spec.field)
    except ValidationError as error:
        raise ConfigurationError(_message(name, error)) from None


def _range(name: str) -> str:
    """' (range 0 to 60 s)' for a setting with both bounds."""
    spec = SETTINGS.get(name)
    if spec is None or spec.minimum is None or spec.maximum is None:
        return ""
    return f" (range {spec.minimum:g} to {spec.maximum:g}{' ' + spec.unit if spec.unit not in ('', '-') else ''})"


def _message(name: str, error: ValidationError) -> str:
    """One line for the first problem of a component's validation, naming the setting."""
    problem = error.errors()[0]
    value, context = problem.get("input"), problem.get("ctx") or {}
    if problem["type"] in ("greater_than_equal", "greater_than"):
        return f"{name} = {shown(value)} is below its minimum {context.get('ge', context.get('gt'))}{_range(name)}"
    if problem["type"] in ("less_than_equal", "less_than"):
        return f"{name} = {shown(value)} is above its maximum {context.get('le', context.get('lt'))}{_range(name)}"
    if problem["type"].startswith("bool"):
        return f"{name} expects true or false, got {shown(value)}"
    if problem["type"] == "literal_error":
        return f"{name} expects one of {context.get('expected')}, got {shown(value)}"
    message = problem["msg"].removeprefix("Value error, ")
    return f"{name}: {message}" if "got" in message else f"{name}: {message}, got {shown(value)}"


def build(group: str, values: Mapping[str, Any], base: Component | None = None) -> Component:
    """A component of ``group`` from ``base`` (or the defaults) with the fields ``values`` changed."""
    model = GROUPS[group][0]
    data = {**(base.model_dump() if base is not None else {}), **values}
    try:
        return model(**data)
    except ValidationError as error:
        loc = error.errors()[0]["loc"]
        raise ConfigurationError(_message(f"{group}.{loc[0]}" if loc else group, error)) from None


def parse_value(name: str, raw: str) -> Any:
    """A setting's value from text (as in ``--set``), typed by the setting and checked."""
    spec = setting(name)
    text = raw.strip()
    if spec.kind is bool:
        lowered = text.lower()
        if lowered in ("1", "true", "yes", "on"):
            return True
        if lowered in ("0", "false", "no", "off"):
            return False
        raise ConfigurationError(f"{name} expects true or false, got {raw!r}")
    if spec.kind is str:
        return validated(name, text)
    try:
        number = float(text)
    except ValueError:
        raise ConfigurationError(f"{name} expects a number, got {raw!r}") from None
    return validated(name, int(number) if spec.kind is int and number.is_integer() else number)


def parse_override(text: str) -> tuple[str, Any]:
    """``NAME=VALUE`` (as in ``--set``) as (flat name, typed value)."""
    if "=" not in text:
        raise ConfigurationError(f"--set expects NAME=VALUE, got {text!r}")
    name, raw = (part.strip() for part in text.split("=", 1))
    setting(name)
    return name, parse_value(name, raw)


def flatten(table: Mapping[str, Any]) -> dict[str, Any]:
    """Flat names from a study file's table: ``aeb.ttc_threshold_s = 1`` in TOML is the nested
    table ``{"aeb": {"ttc_threshold_s": 1}}``; both forms give ``{"aeb.ttc_threshold_s": 1}``."""
    flat: dict[str, Any] = {}
    for key, value in table.items():
        if key in GROUPS and isinstance(value, Mapping):
            for field, inner in value.items():
                flat[f"{key}.{field}"] = inner
        else:
            flat[key] = value
    return flat


def describe() -> dict[str, str]:
    """Flat name -> 'doc [unit]'."""
    return {s.name: f"{s.doc} [{s.unit}]" if s.unit else s.doc for s in SETTINGS.values()}
