"""The typed components a braking system is made of (MODEL.md sections 2 to 6).

Each component is a frozen pydantic model; each field has its unit (in its name and in
``unit``), its range (``ge``/``le``) and its documentation. Validation happens here and only
here: a component built with a bad value raises :class:`~precrash.errors.ConfigurationError`
naming the setting by its flat name (``aeb.max_decel_mps2``).

Components: :class:`BrakeStage` (the AEB) and :class:`PartialBrake` (the V2X partial brake,
a brake stage that also says which sensors detect for it), :class:`OnboardSensor`,
:class:`V2XLink`, :class:`Prediction`, :class:`Evasion`, :class:`Plant` and
:class:`CauseThresholds`. A configuration (:class:`precrash.systems.brakes.Configuration`)
holds one of each under the group names of :data:`GROUPS`.

Adding a prediction model: add its name to :data:`PREDICTION_MODELS` and its motions to
``engine/prediction.py``; the choice is then valid everywhere (``--set prediction.model=NAME``,
``--prediction``, study files).
"""

from __future__ import annotations

import math
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, StrictBool, field_validator

#: The prediction models the engines implement (``engine/prediction.py``): "cv" constant velocity
#: along the heading (the paper's), "ca" constant acceleration, "ctrv" constant turn rate and
#: speed, "route" the ego along its own recorded path, "intent" as route and the opponent along
#: its recorded path while V2X delivers (an idealised upper bound).
PREDICTION_MODELS: tuple[str, ...] = ("cv", "ca", "ctrv", "route", "intent")
#: Which sensors make the opponent known to the partial brake.
PB_DETECTION: tuple[str, ...] = ("v2x", "v2x+onboard")


def setting(default: Any, unit: str, doc: str, *, ge: float | None = None, le: float | None = None,
            legacy: str | None = None, choices: tuple[str, ...] | None = None):
    """A component field: default, unit ('-' for ratios, '' for choices and flags), doc, range.

    ``legacy`` is the field's Python keyword spelling (:func:`~precrash.systems.brakes.configure`)
    when it is not ``<group keyword prefix><field>``.
    """
    extra: dict[str, Any] = {"unit": unit}
    if legacy is not None:
        extra["legacy"] = legacy
    if choices is not None:
        extra["choices"] = list(choices)
    return Field(default, description=doc, ge=ge, le=le, json_schema_extra=extra)


class Component(BaseModel):
    """Base of the components: frozen, no unknown keys, finite numbers."""

    model_config = ConfigDict(frozen=True, extra="forbid", validate_default=True)

    @field_validator("*", mode="before")
    @classmethod
    def _finite(cls, value: Any) -> Any:
        if isinstance(value, float) and not math.isfinite(value):
            raise ValueError(f"must be a finite number, got {value!r}")
        return value


class BrakeStage(Component):
    """One brake stage (MODEL.md section 5): when it fires and how hard it brakes. The AEB."""

    max_decel_mps2: float = setting(9.0, "m/s^2", "maximum deceleration", ge=0.1, le=20.0)
    jerk_mps3: float = setting(45.0, "m/s^3", "jerk of the deceleration ramp", ge=0.1)
    delay_s: float = setting(0.12, "s", "brake application delay", ge=0.0)
    ttc_threshold_s: float = setting(1.25, "s", "TTC threshold: fires only if the predicted TTC is at most this", ge=0.0)
    ego_accel_threshold_mps2: float = setting(1.0, "m/s^2", "fires only if the ego acceleration is at most this")
    safety_distance_m: float = setting(0.5, "m", "safety distance d_s around the opponent's tube", ge=0.0)
    use_tte: StrictBool = setting(True, "", "'no time to evade' is a trigger condition")


class PartialBrake(BrakeStage):
    """The V2X partial brake: a brake stage with its own defaults and its detecting sensors."""

    max_decel_mps2: float = setting(4.0, "m/s^2", "maximum deceleration", ge=0.1, le=20.0)
    ttc_threshold_s: float = setting(2.0, "s", "TTC threshold, the V2X TTC: fires only if the predicted TTC is at most this", ge=0.0)
    use_tte: StrictBool = setting(False, "", "'no time to evade' is a trigger condition")
    detect: Literal["v2x", "v2x+onboard"] = setting(
        "v2x", "", "sensors that make the opponent known: 'v2x', or 'v2x+onboard' (either)"
    )


class OnboardSensor(Component):
    """The onboard sensor cone of a sensor set (MODEL.md section 3)."""

    fov_deg: float = setting(120.0, "deg", "total opening angle", ge=0.0, le=360.0)
    range_m: float = setting(120.0, "m", "range", ge=0.0)
    mount_m: float = setting(0.25, "m", "mount point behind the ego's front, on its centre line", ge=0.0)
    recognition_frac: float = setting(0.5, "-", "point of recognition, fraction of the opponent's length from its front", ge=0.0, le=1.0)
    delay_s: float = setting(0.2, "s", "detection delay", ge=0.0)


class V2XLink(Component):
    """The V2X "sensor": range, antennas, delay and channel (MODEL.md section 3)."""

    range_m: float = setting(56.0, "m", "communication range, antenna to antenna", ge=0.0)
    ego_antenna_frac: float = setting(0.75, "-", "ego antenna, fraction of the ego's length from its front", ge=0.0, le=1.0)
    opp_antenna_frac: float = setting(0.75, "-", "opponent antenna (cars), fraction of its length from its front", ge=0.0, le=1.0)
    two_wheeler_antenna_frac: float = setting(0.5, "-", "antenna of bicycles and motorcycles, fraction of length", ge=0.0, le=1.0)
    delay_s: float = setting(0.3, "s", "detection delay (message generation, latency, processing)", ge=0.0)
    penetration_rate: float = setting(1.0, "-", "probability that the opponent is equipped (drawn per case)", ge=0.0, le=1.0)
    message_interval_s: float = setting(0.0, "s", "message (CAM) interval; 0 = the state arrives every step", ge=0.0, le=10.0)
    pdr_at_range: float = setting(1.0, "-", "packet delivery ratio at the range's edge; falls as (d/range)^2 from 1 at 0 m", ge=0.0, le=1.0)
    track_timeout_s: float = setting(0.0, "s", "how long a track survives without a delivered message, beyond one interval", ge=0.0, le=10.0)
    seed: int = setting(0, "", "seed of the message losses and the equipment draw", ge=0, le=2**53)

    @field_validator("seed", mode="before")
    @classmethod
    def _integer(cls, value: Any) -> Any:
        if isinstance(value, bool) or (isinstance(value, float) and not value.is_integer()):
            raise ValueError(f"must be an integer, got {value!r}")
        return int(value) if isinstance(value, float) else value


class Prediction(Component):
    """How the systems predict the opponent and the conflict (MODEL.md section 4)."""

    horizon_s: float = setting(6.0, "s", "prediction horizon", ge=0.1, le=30.0, legacy="horizon_s")
    model: Literal["cv", "ca", "ctrv", "route", "intent"] = setting(
        "cv", "", "prediction model: " + ", ".join(PREDICTION_MODELS), legacy="prediction_model", choices=PREDICTION_MODELS)


class Evasion(Component):
    """The evasive manoeuvre of the 'no time to evade' condition (MODEL.md section 4)."""

    lat_accel_mps2: float = setting(3.0, "m/s^2", "lateral acceleration of the evasive manoeuvre (TTE)", ge=0.1, le=20.0)


class Plant(Component):
    """The simulation and the brake plant (MODEL.md section 2 and 5)."""

    dt_s: float = setting(0.01, "s", "simulation step", ge=1e-4, le=0.1)
    post_crash_s: float = setting(3.0, "s", "simulated time after the recorded crash time t_c", ge=0.0)
    g_mps2: float = setting(9.81, "m/s^2", "gravitational acceleration", ge=1.0, le=20.0)
    friction_known: StrictBool = setting(False, "", "stopping-distance plans use min(maximum, mu g) instead of the maximum")
    friction_circle: StrictBool = setting(False, "", "achieved deceleration limited by the friction circle with a_lat = v^2 kappa")


class CauseThresholds(Component):
    """Thresholds of the crash-cause analysis (MODEL.md section 6)."""

    steering_threshold_deg: float = setting(10.0, "deg", "cause Steering: heading change within the TTC window", ge=0.0, le=180.0)
    opp_accel_threshold_mps2: float = setting(1.0, "m/s^2", "cause Opponent acceleration: |a| above this while known", ge=0.0)


#: Group name (the prefix of the flat names) -> (component class, prefix of its Python keywords).
GROUPS: dict[str, tuple[type[Component], str]] = {
    "pb": (PartialBrake, "pb_"),
    "aeb": (BrakeStage, "aeb_"),
    "onboard": (OnboardSensor, "onboard_"),
    "v2x": (V2XLink, "v2x_"),
    "prediction": (Prediction, ""),
    "evasion": (Evasion, "evade_"),
    "plant": (Plant, ""),
    "causes": (CauseThresholds, ""),
}
