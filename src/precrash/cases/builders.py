"""Constructed crashes from a few numbers: the straight crossing.

:func:`crossing_case` builds a front-to-side crash of two participants on straight paths
(ego along +x), backwards from the impact: the ego's front centre meets the opponent's near
side at a chosen fraction of its length at the nominal impact time, the first contact of the
two footprints is found numerically, and the recording is laid on the 10 ms grid so that its
last sample is the first one with overlapping footprints (first touch half a step before it).

:func:`example_crossings` is the small built-in set used until a richer default exists.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from .caseset import DEFAULT_DT_S
from .model import Case, Participant, Trajectory
from .trajectory_kit import Motion, SpeedProfile, arc_path, first_touch_time, footprints_overlap

KMH = 1.0 / 3.6

#: Footprint (length, width) [m] by kind when none is given: a mid-size passenger car and a
#: bicycle with its rider (Euro NCAP bicycle target EBT: 1.80 x 0.60 m, rounded up).
DEFAULT_SIZE_M: dict[str, tuple[float, float]] = {
    "car": (4.5, 1.8),
    "bicycle": (1.8, 0.65),
    "motorcycle": (2.2, 0.8),
    "pedestrian": (0.5, 0.6),
    "truck": (9.0, 2.5),
}

#: How far past the nominal impact the first contact is searched [s].
NOMINAL_SEARCH_AFTER_S = 0.1
#: Longest recording an :func:`arc_motion` covers before its impact [s] (its path's length).
ARC_MOTION_HORIZON_S = 120.0


def arc_motion(x0: float, y0: float, psi0: float, *, speed_kmh: float, curvature: float = 0.0, turn_length_m: float = 0.0,
               accel_mps2: float = 0.0, accel_duration_s: float = 0.0) -> Motion:
    """A motion that passes the pose (x0, y0, psi0) at the nominal impact time ``tau = 0``.

    The path is straight, except over the last ``turn_length_m`` metres before the pose (and
    on after it), where it bends with ``curvature`` [1/m] (positive: to the left). The
    participant moves at constant speed, except over the last ``accel_duration_s`` seconds
    before the nominal impact, where it accelerates at ``accel_mps2`` (negative: brakes) to
    reach ``speed_kmh`` at the impact; after the impact it holds that speed. A
    :class:`~.trajectory_kit.Motion`: called with ``tau`` [s] (array), it gives the states.
    """
    phases = [(accel_duration_s, accel_mps2)] if accel_mps2 else []
    try:
        profile = SpeedProfile.backwards(speed_kmh * KMH, phases, hold_after_impact=True)
    except ValueError:
        raise ValueError("the speed before the acceleration phase would be negative") from None
    back = profile.v_initial * ARC_MOTION_HORIZON_S + profile.phases_distance_m + 1.0
    ahead = profile.v_impact * (NOMINAL_SEARCH_AFTER_S + 1.0) + 1.0
    path = arc_path(x0, y0, psi0, curvature=curvature, turn_length_m=turn_length_m, back_m=back, ahead_m=ahead)
    return path.motion(0.0, profile)


def lay_on_grid(case_id: str, ego_motion, opp_motion, *, ego_size_m=DEFAULT_SIZE_M["car"], opp_size_m=DEFAULT_SIZE_M["car"],
                opp_kind: str = "car", duration_s: float = 6.0, dt: float = DEFAULT_DT_S, ego_wheelbase_m: float = 2.7,
                **case_fields) -> Case:
    """A Case from two motions (functions of tau giving :class:`~.trajectory_kit.States`, such as
    :func:`arc_motion`) that meet near tau = 0.

    The first contact of the footprints is searched backwards from ``tau = 0`` (to within
    :data:`~.trajectory_kit.CONTACT_SEARCH_STEP_S`), and the recording is laid on the grid so that its last
    sample lies half a step after the first touch: the first sample with overlap.
    """
    ego_len, ego_wid = ego_size_m
    opp_len, opp_wid = opp_size_m
    overlapping = footprints_overlap(ego_motion, opp_motion, ego_size_m, opp_size_m)

    if overlapping(np.array([-duration_s]))[0]:
        raise ValueError("the constructed motions already overlap at the start of the recording")
    # search a little past the nominal impact: there the footprints may only just touch
    tau_touch = first_touch_time(overlapping, -duration_s, NOMINAL_SEARCH_AFTER_S)
    n = int(round(duration_s / dt)) + 1
    t = dt * np.arange(n)
    tau = tau_touch + dt / 2.0 - (t[-1] - t)
    ego, opp = ego_motion(tau), opp_motion(tau)
    return Case(
        case_id=case_id,
        ego=Participant("car", ego_len, ego_wid, Trajectory(t, *ego), wheelbase_m=ego_wheelbase_m),
        opponent=Participant(opp_kind, opp_len, opp_wid, Trajectory(t, *opp)),
        **case_fields,
    )


def crossing_case(
    case_id: str,
    ego_speed_kmh: float,
    opp_speed_kmh: float,
    *,
    angle_deg: float = 90.0,
    opp_from: str = "right",
    opp_kind: str = "car",
    impact_fraction: float = 0.5,
    obstruction: str | None = None,
    obstruction_gap_m: float = 4.0,
    mu: float = 1.0,
    duration_s: float = 6.0,
    ego_size_m: tuple[float, float] = DEFAULT_SIZE_M["car"],
    opp_size_m: tuple[float, float] | None = None,
    ego_accel_mps2: float = 0.0,
    ego_accel_duration_s: float = 0.0,
    opp_accel_mps2: float = 0.0,
    opp_accel_duration_s: float = 0.0,
    dt: float = DEFAULT_DT_S,
    weight: float = 1.0,
) -> Case:
    """A straight crossing crash (Euro NCAP CCCscp style when the angle is 90 degrees).

    Args:
        ego_speed_kmh, opp_speed_kmh: speeds at the impact [km/h].
        angle_deg: angle between the two headings [deg] (90: perpendicular paths).
        opp_from: "right" or "left" of the ego.
        impact_fraction: where the ego's front centre meets the opponent's side, as a fraction
            of the opponent's length from its front [-].
        obstruction: None or "building": a block at the corner between the ego's approach and
            the opponent's, ``obstruction_gap_m`` from both paths.
        duration_s: length of the recording [s].
        ego_accel_mps2, ego_accel_duration_s: the ego accelerates (or brakes) at this rate over
            the last seconds before the impact (and the opponent likewise).
    """
    if opp_from not in ("right", "left"):
        raise ValueError("opp_from must be 'right' or 'left'")
    ego_len, ego_wid = ego_size_m
    opp_len, opp_wid = opp_size_m or DEFAULT_SIZE_M[opp_kind]
    side = 1.0 if opp_from == "right" else -1.0  # from the right, the opponent drives towards +y
    psi_o = side * math.radians(angle_deg)
    u_o = np.array([math.cos(psi_o), math.sin(psi_o)])
    n_o = np.array([-u_o[1], u_o[0]])
    facing = n_o if n_o @ np.array([-1.0, 0.0]) > 0.0 else -n_o  # outward normal of the side facing the ego
    opp_centre = -(opp_len / 2.0 - impact_fraction * opp_len) * u_o - (opp_wid / 2.0) * facing
    ego = arc_motion(-ego_len / 2.0, 0.0, 0.0, speed_kmh=ego_speed_kmh, accel_mps2=ego_accel_mps2, accel_duration_s=ego_accel_duration_s)
    opp = arc_motion(opp_centre[0], opp_centre[1], psi_o, speed_kmh=opp_speed_kmh, accel_mps2=opp_accel_mps2, accel_duration_s=opp_accel_duration_s)
    obstructions: tuple[np.ndarray, ...] = ()
    if obstruction == "building":
        obstructions = (_corner_block(opp_centre, u_o, side, obstruction_gap_m, ego_wid),)
    elif obstruction is not None:
        raise ValueError(f"unknown obstruction {obstruction!r}")
    return lay_on_grid(
        case_id,
        ego,
        opp,
        ego_size_m=(ego_len, ego_wid),
        opp_size_m=(opp_len, opp_wid),
        opp_kind=opp_kind,
        duration_s=duration_s,
        dt=dt,
        mu=mu,
        obstructions=obstructions,
        weight=weight,
        source="builder:crossing",
        attributes={
            "crash_type": "straight_crossing",
            "ego_speed_kmh": ego_speed_kmh,
            "opp_speed_kmh": opp_speed_kmh,
            "angle_deg": angle_deg,
            "opp_from": opp_from,
            "obstruction": obstruction or "none",
        },
    )


def _corner_block(opp_centre: np.ndarray, u_o: np.ndarray, side: float, gap: float, ego_width: float) -> np.ndarray:
    """A 30 m block in the quadrant between the ego's approach (-x) and the opponent's.

    Its corner is ``gap`` metres from the ego's path (y = 0) and from the opponent's path on
    the ego's side of the crossing.
    """
    # x where the opponent's path crosses y = 0
    x_cross = opp_centre[0] - opp_centre[1] * u_o[0] / u_o[1]
    slope = u_o[0] / u_o[1]  # dx/dy along the opponent's path
    y_near = -side * (gap + ego_width / 2.0)  # the opponent approaches from -side*y
    x_near = x_cross + slope * y_near - gap / abs(u_o[1])
    far = 30.0
    return np.array(
        [
            (x_near, y_near),
            (x_near - far, y_near),
            (x_near - far, y_near - side * far),
            (x_near + slope * (-side * far), y_near - side * far),
        ]
    )


def example_crossings() -> list[Case]:
    """Sixty constructed crossings: the embedded default until the synthetic set exists.

    Ego 20 to 60 km/h; opponent cars at 30 and 50 km/h and bicycles at 15 and 22 km/h, from
    the left and the right, at 75 to 105 degrees; each unobstructed on a dry road, hidden by a
    corner building, and unobstructed on a low-friction road.
    """
    cases = []
    angles = itertools.cycle([90.0, 75.0, 105.0, 85.0])
    frictions = itertools.cycle([0.5, 0.3, 0.7])
    opponents = [("car", 30.0), ("car", 50.0), ("bicycle", 15.0), ("bicycle", 22.0)]
    for number, (ego_speed, (kind, opp_speed), variant) in enumerate(
        itertools.product([20.0, 30.0, 40.0, 50.0, 60.0], opponents, ["open", "obstructed", "slippery"])
    ):
        cases.append(
            crossing_case(
                f"X{number + 1:03d}",
                ego_speed,
                opp_speed,
                angle_deg=next(angles),
                opp_from="right" if number % 2 else "left",
                opp_kind=kind,
                impact_fraction=0.25 if kind == "car" else 0.5,
                obstruction="building" if variant == "obstructed" else None,
                mu=next(frictions) if variant == "slippery" else 1.0,
            )
        )
    return cases
