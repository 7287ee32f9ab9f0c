"""The ``[sensitivity]`` table of a study file: which settings vary, over what, and by which method.

::

    [sensitivity]
    method = "sobol"          # "oat" (one at a time), "sobol" (Saltelli design, Sobol' indices), "morris"
    samples = 64              # sobol: N, a power of 2 (N (k + 2) points); morris: trajectories (r (k + 1) points)
    levels = 4                # morris: grid levels
    seed = 2026               # of the design (and of the bootstrap of the intervals)

    [[sensitivity.factor]]
    settings = "evasion.lat_accel_mps2"     # a setting's flat name, or a list moved together
    low = 2.0                               # every distribution is bounded by low and high
    high = 6.0
    distribution = "uniform"                # "uniform", "normal" (mean, sd; cut at low/high), "triangular" (mode)
    why = "the paper does not state it; 3 is the calibration's value"

Each sample point of the design is one configuration per *base configuration* (each
configuration of the study's sweeps) with the factors' values set; :mod:`precrash.study.plan`
makes them, :mod:`precrash.study.indices` estimates the indices (SALib does both the designs and
the estimators). One-at-a-time runs each factor at ``low`` and ``high`` with every other setting
at the base configuration's value.
"""

from __future__ import annotations

import math
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from ..errors import ConfigurationError
from ..systems import parameters as settings

#: Default ``samples`` per method: Saltelli's N (a power of 2) and Morris trajectories.
DEFAULT_SAMPLES = {"sobol": 64, "morris": 10}
#: At most this many factors (a design of more is a screening job for several studies).
MAX_FACTORS = 64


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def _finite(name: str, value: float | None) -> None:
    if value is not None and not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value}")


class Factor(_Strict):
    """One uncertain input: one setting, or several set to the same value (e.g. both brake delays)."""

    settings: list[str] = Field(min_length=1)
    name: str = ""
    low: float
    high: float
    distribution: Literal["uniform", "normal", "triangular"] = "uniform"
    mean: float | None = None
    sd: float | None = None
    mode: float | None = None
    why: str = ""

    @field_validator("settings", mode="before")
    @classmethod
    def _listify(cls, value: Any) -> Any:
        return [value] if isinstance(value, str) else value

    @field_validator("settings")
    @classmethod
    def _known(cls, value: list[str]) -> list[str]:
        for name in value:
            try:
                spec = settings.setting(name)
            except ConfigurationError as error:
                raise ValueError(str(error)) from None
            if spec.kind not in (float, int):
                raise ValueError(f"{name} is {'true or false' if spec.kind is bool else 'a choice'}; a factor ranges a number")
        if len(set(value)) != len(value):
            raise ValueError(f"settings lists a setting twice: {value}")
        return value

    @model_validator(mode="after")
    def _check(self) -> Factor:
        for key in ("low", "high", "mean", "sd", "mode"):
            _finite(key, getattr(self, key))
        if not self.low < self.high:
            raise ValueError(f"low ({self.low:g}) must be below high ({self.high:g})")
        for name in self.settings:
            for bound in (self.low, self.high):
                try:
                    settings.validated(name, int(bound) if settings.setting(name).kind is int else bound)
                except ConfigurationError as error:
                    raise ValueError(str(error)) from None
        given = {key for key in ("mean", "sd", "mode") if getattr(self, key) is not None}
        needs = {"uniform": set(), "normal": {"mean", "sd"}, "triangular": {"mode"}}[self.distribution]
        if given != needs:
            extra, missing = sorted(given - needs), sorted(needs - given)
            words = ([f"needs {', '.join(missing)}"] if missing else []) + ([f"takes no {', '.join(extra)}"] if extra else [])
            raise ValueError(f"a {self.distribution} factor {' and '.join(words)}")
        if self.distribution == "normal":
            assert self.mean is not None and self.sd is not None
            if not self.sd > 0:
                raise ValueError(f"sd must be positive, got {self.sd:g}")
            if not self.low <= self.mean <= self.high:
                raise ValueError(f"mean {self.mean:g} lies outside [low, high] = [{self.low:g}, {self.high:g}]")
        if self.distribution == "triangular":
            assert self.mode is not None
            if not self.low <= self.mode < self.high:
                raise ValueError(f"mode {self.mode:g} must lie in [low, high) = [{self.low:g}, {self.high:g})")
            if self.high < 0:
                raise ValueError("SALib's triangular distribution needs high >= 0")
        return self

    @property
    def label(self) -> str:
        """The factor's name in tables: ``name``, else its settings joined by " + "."""
        return self.name or " + ".join(self.settings)

    def salib_bounds(self) -> tuple[list[float], str]:
        """The factor as SALib's problem wants it: its bounds and distribution name."""
        if self.distribution == "normal":
            assert self.mean is not None and self.sd is not None
            return [self.low, self.high, self.mean, self.sd], "truncnorm"
        if self.distribution == "triangular":
            assert self.mode is not None
            # SALib's triang: [lower, upper, peak as a fraction of the width]
            return [self.low, self.high, (self.mode - self.low) / (self.high - self.low)], "triang"
        return [self.low, self.high], "unif"


class Sensitivity(_Strict):
    """A study's sensitivity analysis (see the module docstring)."""

    method: Literal["oat", "sobol", "morris"]
    samples: int | None = None
    levels: int = Field(4, ge=2, le=100)
    seed: int = Field(0, ge=0, le=2**32 - 1)
    confidence: float = Field(0.95, gt=0.0, lt=1.0)
    resamples: int = Field(100, ge=10, le=10_000)
    factor: list[Factor] = Field(min_length=1, max_length=MAX_FACTORS)

    @model_validator(mode="after")
    def _check(self) -> Sensitivity:
        if self.method == "oat" and self.samples is not None:
            raise ValueError("one-at-a-time takes no samples (it runs each factor at low and high)")
        if self.samples is not None:
            if self.samples < 2:
                raise ValueError(f"samples must be at least 2, got {self.samples}")
            if self.method == "sobol" and self.samples & (self.samples - 1):
                raise ValueError(f"Saltelli's design needs samples = a power of 2 (e.g. 32, 64, 128), got {self.samples}")
        names = [f.label for f in self.factor]
        doubled = sorted({n for n in names if names.count(n) > 1})
        if doubled:
            raise ValueError(f"factor {', '.join(map(repr, doubled))} is named more than once")
        seen: dict[str, str] = {}
        for f in self.factor:
            for name in f.settings:
                if name in seen:
                    raise ValueError(f"{name} is in factors {seen[name]!r} and {f.label!r}; a setting belongs to one factor")
                seen[name] = f.label
        return self

    @property
    def n_samples(self) -> int:
        """Saltelli's N or Morris's trajectories (the default where not given); 0 for one-at-a-time."""
        if self.method == "oat":
            return 0
        return self.samples if self.samples is not None else DEFAULT_SAMPLES[self.method]

    def n_points(self) -> int:
        """Points of the design per base configuration (before equal configurations are merged)."""
        k = len(self.factor)
        if self.method == "oat":
            return 2 * k
        return self.n_samples * (k + 2 if self.method == "sobol" else k + 1)

    def problem(self) -> dict[str, Any]:
        """SALib's problem definition of the factors."""
        bounds, dists = zip(*(f.salib_bounds() for f in self.factor))
        return {"num_vars": len(self.factor), "names": [f.label for f in self.factor],
                "bounds": [list(b) for b in bounds], "dists": list(dists)}

    def settings_of(self) -> set[str]:
        return {name for f in self.factor for name in f.settings}
