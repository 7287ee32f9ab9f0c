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

Every setting names where its default comes from (``source``, listed by ``precrash settings``
and docs/model.md section 7): one of :data:`SOURCES`. A default the calibration of the synthetic
default set chose is read from the calibration record (:func:`calibrated`), so that the record
``precrash cases calibrate`` writes is the one place the value lives.

Adding a prediction model: add its name to :data:`PREDICTION_MODELS` and its motions to
``engine/prediction.py``; the choice is then valid everywhere (``--set prediction.model=NAME``,
``--prediction``, study files).
"""

from __future__ import annotations

import json
import math
from functools import cache
from importlib import resources
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, StrictBool, field_validator

#: The prediction models the engines implement (``engine/prediction.py``): "cv" constant velocity
#: along the heading (the paper's), "ca" constant acceleration, "ctrv" constant turn rate and
#: speed, "route" the ego along its own recorded path, "intent" as route and the opponent along
#: its recorded path while V2X delivers (an idealised upper bound).
PREDICTION_MODELS: tuple[str, ...] = ("cv", "ca", "ctrv", "route", "intent")
#: Which sensors make the opponent known to the partial brake.
PB_DETECTION: tuple[str, ...] = ("v2x", "v2x+onboard")

# Physical bounds shared by several settings. Every setting has both ends; the engines' step
# counts follow from them (``engine/kernel.py``: MAX_DELAY_STEPS, MAX_POST_CRASH_STEPS).
#: Longest delay of a sensor, a link or a brake [s] (the paper's are 0.12 to 0.3 s).
MAX_DELAY_S = 10.0
#: Longest simulated time after the recorded crash [s] (a stop from 6 m/s at the smallest
#: deceleration, 0.1 m/s^2).
MAX_POST_CRASH_S = 60.0
#: Longest TTC threshold [s]: the longest prediction horizon (no TTC beyond it is predicted).
MAX_TTC_S = 30.0
#: Largest acceleration, jerk and range a setting may take.
MAX_ACCEL_MPS2 = 20.0
MAX_JERK_MPS3 = 1000.0
MAX_SENSOR_RANGE_M = 1000.0
MAX_V2X_RANGE_M = 5000.0


#: Where a default comes from: key -> what ``precrash settings`` prints after "default from:".
SOURCES: dict[str, str] = {
    "paper": "paper",  # the paper states the value (its tables of brake and sensor parameters, its text)
    "MODEL.md": "MODEL.md decision",  # the paper leaves it open; the model specification fixes it
    "precrash": "precrash decision",  # an option beyond the paper and MODEL.md, off (or neutral) by default
    "calibration": "calibration (synthetic default set, synthetic_calibration.json)",  # precrash cases calibrate chose it
}
#: The calibration record of the synthetic default set (package data, written by ``precrash cases calibrate``).
CALIBRATION_FILE = "data/synthetic_calibration.json"


@cache
def _calibration_record() -> dict[str, Any]:
    return json.loads(resources.files("precrash").joinpath(CALIBRATION_FILE).read_text(encoding="utf-8"))


def calibrated(key: str) -> float:
    """A model default that the calibration of the synthetic default set chose: entry ``key`` of
    :data:`CALIBRATION_FILE` (e.g. ``evade_lat_accel_mps2``)."""
    return float(_calibration_record()[key])


def setting(default: Any, unit: str, doc: str, *, source: str, ge: float | None = None, le: float | None = None,
            legacy: str | None = None, choices: tuple[str, ...] | None = None):
    """A component field: default, unit ('-' for ratios, '' for choices and flags), doc, where
    the default comes from (a key of :data:`SOURCES`), range.

    ``legacy`` is the field's Python keyword spelling (:func:`~precrash.systems.brakes.configure`)
    when it is not ``<group keyword prefix><field>``.
    """
    if source not in SOURCES:
        raise ValueError(f"unknown source {source!r} of a default; known: {', '.join(SOURCES)}")
    extra: dict[str, Any] = {"unit": unit, "source": source}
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

    max_decel_mps2: float = setting(9.0, "m/s^2", "maximum deceleration", source="paper", ge=0.1, le=20.0)
    jerk_mps3: float = setting(45.0, "m/s^3", "jerk of the deceleration ramp", source="paper", ge=0.1, le=MAX_JERK_MPS3)
    delay_s: float = setting(0.12, "s", "brake application delay", source="paper", ge=0.0, le=MAX_DELAY_S)
    ttc_threshold_s: float = setting(1.25, "s", "TTC threshold: fires only if the predicted TTC is at most this", source="paper", ge=0.0, le=MAX_TTC_S)
    ego_accel_threshold_mps2: float = setting(1.0, "m/s^2", "fires only if the ego acceleration is at most this", source="paper",
                                              ge=-MAX_ACCEL_MPS2, le=MAX_ACCEL_MPS2)
    safety_distance_m: float = setting(0.5, "m", "safety distance d_s around the opponent's tube", source="paper", ge=0.0, le=10.0)
    use_tte: StrictBool = setting(True, "", "'no time to evade' is a trigger condition", source="paper")
    use_ttc: StrictBool = setting(True, "", "'TTC <= threshold' is a trigger condition (off: any predicted crash will do)",
                                   source="precrash")
    use_ego_accel: StrictBool = setting(True, "", "'ego acceleration <= threshold' is a trigger condition", source="precrash")
    ideal_detection: StrictBool = setting(
        False, "", "the stage's sensors see the opponent from the first step (no occlusion, range, field of view or "
        "V2X loss): known once the sensor's delay has passed", source="precrash")


class PartialBrake(BrakeStage):
    """The V2X partial brake: a brake stage with its own defaults and its detecting sensors."""

    max_decel_mps2: float = setting(4.0, "m/s^2", "maximum deceleration", source="paper", ge=0.1, le=20.0)
    # the paper varies it over 2, 1.5 and 1.25 s; the default is the first of its values
    ttc_threshold_s: float = setting(2.0, "s", "TTC threshold, the V2X TTC: fires only if the predicted TTC is at most this",
                                     source="paper", ge=0.0, le=MAX_TTC_S)
    use_tte: StrictBool = setting(False, "", "'no time to evade' is a trigger condition", source="paper")
    detect: Literal["v2x", "v2x+onboard"] = setting(
        "v2x", "", "sensors that make the opponent known: 'v2x', or 'v2x+onboard' (either)", source="MODEL.md"
    )


class OnboardSensor(Component):
    """The onboard sensor cone of a sensor set (MODEL.md section 3); the defaults are the 1R/1V set."""

    fov_deg: float = setting(120.0, "deg", "total opening angle", source="paper", ge=0.0, le=360.0)
    range_m: float = setting(120.0, "m", "range", source="paper", ge=0.0, le=MAX_SENSOR_RANGE_M)
    mount_m: float = setting(0.25, "m", "mount point behind the ego's front, on its centre line", source="paper", ge=0.0, le=100.0)
    recognition_frac: float = setting(0.5, "-", "point of recognition, fraction of the opponent's length from its front",
                                      source="paper", ge=0.0, le=1.0)
    delay_s: float = setting(0.2, "s", "detection delay", source="paper", ge=0.0, le=MAX_DELAY_S)


class V2XLink(Component):
    """The V2X "sensor": range, antennas, delay and channel (MODEL.md section 3). The channel's
    defaults are the paper's perfect channel with every opponent equipped."""

    range_m: float = setting(56.0, "m", "communication range, antenna to antenna", source="paper", ge=0.0, le=MAX_V2X_RANGE_M)
    ego_antenna_frac: float = setting(0.75, "-", "ego antenna, fraction of the ego's length from its front", source="paper", ge=0.0, le=1.0)
    opp_antenna_frac: float = setting(0.75, "-", "opponent antenna (cars), fraction of its length from its front",
                                      source="paper", ge=0.0, le=1.0)
    two_wheeler_antenna_frac: float = setting(0.5, "-", "antenna of bicycles and motorcycles, fraction of length",
                                              source="paper", ge=0.0, le=1.0)
    delay_s: float = setting(0.3, "s", "detection delay (message generation, latency, processing)", source="paper", ge=0.0, le=MAX_DELAY_S)
    penetration_rate: float = setting(1.0, "-", "probability that the opponent is equipped (drawn per case)", source="paper", ge=0.0, le=1.0)
    message_interval_s: float = setting(0.0, "s", "message (CAM) interval; 0 = the state arrives every step",
                                        source="paper", ge=0.0, le=10.0)
    pdr_at_range: float = setting(1.0, "-", "packet delivery ratio at the range's edge; falls as (d/range)^2 from 1 at 0 m",
                                  source="paper", ge=0.0, le=1.0)
    track_timeout_s: float = setting(0.0, "s", "how long a track survives without a delivered message, beyond one interval",
                                     source="precrash", ge=0.0, le=10.0)
    seed: int = setting(0, "", "seed of the message losses and the equipment draw", source="precrash", ge=0, le=2**53)

    @field_validator("seed", mode="before")
    @classmethod
    def _integer(cls, value: Any) -> Any:
        if isinstance(value, bool) or (isinstance(value, float) and not value.is_integer()):
            raise ValueError(f"must be an integer, got {value!r}")
        return int(value) if isinstance(value, float) else value


class Prediction(Component):
    """How the systems predict the opponent and the conflict (MODEL.md section 4)."""

    horizon_s: float = setting(6.0, "s", "prediction horizon", source="MODEL.md", ge=0.1, le=MAX_TTC_S, legacy="horizon_s")
    model: Literal["cv", "ca", "ctrv", "route", "intent"] = setting(
        "cv", "", "prediction model: " + ", ".join(PREDICTION_MODELS), source="MODEL.md", legacy="prediction_model",
        choices=PREDICTION_MODELS)


class Evasion(Component):
    """The evasive manoeuvre of the 'no time to evade' condition (MODEL.md section 4)."""

    # The paper says only "a predefined lateral acceleration": the calibration chose it (3 to 9 m/s^2).
    lat_accel_mps2: float = setting(calibrated("evade_lat_accel_mps2"), "m/s^2", "lateral acceleration of the evasive manoeuvre (TTE)",
                                    source="calibration", ge=0.1, le=20.0)


class Plant(Component):
    """The simulation and the brake plant (MODEL.md section 2 and 5)."""

    dt_s: float = setting(0.01, "s", "simulation step", source="paper", ge=1e-4, le=0.1)
    post_crash_s: float = setting(3.0, "s", "simulated time after the recorded crash time t_c", source="MODEL.md", ge=0.0, le=MAX_POST_CRASH_S)
    g_mps2: float = setting(9.81, "m/s^2", "gravitational acceleration", source="MODEL.md", ge=1.0, le=20.0)
    friction_known: StrictBool = setting(False, "", "stopping-distance plans use min(maximum, mu g) instead of the maximum", source="paper")
    friction_circle: StrictBool = setting(False, "", "achieved deceleration limited by the friction circle with a_lat = v^2 kappa",
                                          source="MODEL.md")


class CauseThresholds(Component):
    """Thresholds of the crash-cause analysis (MODEL.md section 6); the paper says "significantly"."""

    steering_threshold_deg: float = setting(10.0, "deg", "cause Steering: heading change within the TTC window", source="MODEL.md",
                                            ge=0.0, le=180.0)
    opp_accel_threshold_mps2: float = setting(1.0, "m/s^2", "cause Opponent acceleration: |a| above this while known",
                                              source="MODEL.md", ge=0.0, le=MAX_ACCEL_MPS2)
    counterfactual: StrictBool = setting(
        False, "", "re-simulate every crash once per cause with that cause removed, then pairs and triples (docs/causes.md)", source="precrash")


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
