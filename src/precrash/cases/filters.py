"""The paper's case filter: the field of effect of an intersection braking system.

Ego a passenger car; opponent a passenger car or a bicycle; first contact front to side
(Zimmermann et al., section "GIDAS and PCM test data set": front-to-side crashes). As in
GIDAS' collision type, front to side holds in either direction: the ego's front into the
opponent's side, or the opponent's front into the ego's side (a car turning across the path
of an oncoming one, as openPASS case 1000232, is struck on its side, and the ego's braking
can still keep it out of the opponent's path). The faces are found from the
recorded footprints at the first touch (:func:`contact_zones`). Every case that does not pass
is returned as a :class:`Rejection` with the reason; a case that fails validation is rejected
with its validation error.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..errors import InputError
from ..geometry import _first_overlap, first_overlap_index, rectangle_corners, world_to_body
from .caseset import resample_case
from .model import Case, Rejection

OPPONENT_KINDS = ("car", "bicycle")


#: Bisection steps that locate the first touch between two samples (2^-40 of a step).
_TOUCH_ITERATIONS = 40
#: How far the footprints are moved into each other past the first touch [m] (relative motion).
_PROBE_DEPTH_M = 0.02
#: Distance within which a point counts as lying on a face [m].
_ON_FACE_M = 1e-6


def contact_zones(case: Case) -> tuple[str, str] | None:
    """Which face of each footprint is hit first: ('front'|'rear'|'left'|'right', ...) or None.

    The first touch is located between the last sample without overlap and the first with it
    (poses interpolated linearly, bisection); the footprints are then moved on by
    :data:`_PROBE_DEPTH_M` of relative motion. The overlap there is a small polygon whose
    boundary lies on faces of the two footprints: each footprint's hit face is the one that
    carries the longest part of it. (A front corner that strikes a side at a right angle
    gives the front; one that meets the other's front at a shallow angle to its own side
    gives that side; parallel faces that meet give themselves.)
    """
    sizes = ((case.ego.length_m, case.ego.width_m), (case.opponent.length_m, case.opponent.width_m))
    sample = resample_case(case)
    k = first_overlap_index(sample.ego, sample.opp, *sizes)
    if k is None:
        return None
    ego, opp = _probe_poses(sample.ego, sample.opp, k, sizes)
    return _faces((ego, opp), sizes)


def _pose(track: dict[str, np.ndarray], k: int, fraction: float = 1.0) -> np.ndarray:
    """(x, y, psi) at sample ``k - 1 + fraction`` (psi is unwrapped on the grid)."""
    now = np.array([track["x"][k], track["y"][k], track["psi"][k]])
    if k == 0:
        return now
    before = np.array([track["x"][k - 1], track["y"][k - 1], track["psi"][k - 1]])
    return before + fraction * (now - before)


def _probe_poses(ego_track, opp_track, k: int, sizes) -> tuple[np.ndarray, np.ndarray]:
    """Poses just past the first touch (the sample itself when the recording starts overlapped)."""
    if k == 0:
        return _pose(ego_track, 0), _pose(opp_track, 0)
    ego_before, ego_now = _pose(ego_track, k, 0.0), _pose(ego_track, k)
    opp_before, opp_now = _pose(opp_track, k, 0.0), _pose(opp_track, k)
    (el, ew), (ol, ow) = sizes
    _, high = _touch_bracket(ego_before, ego_now, opp_before, opp_now, float(el), float(ew), float(ol), float(ow), _TOUCH_ITERATIONS)
    step = (ego_now - ego_before)[:2] - (opp_now - opp_before)[:2]
    fraction = min(1.0, high + _PROBE_DEPTH_M / max(float(np.hypot(*step)), 1e-12))
    return _pose(ego_track, k, fraction), _pose(opp_track, k, fraction)


@nb.njit(cache=True)
def _touch_bracket(ego_before, ego_now, opp_before, opp_now, el, ew, ol, ow, iterations):
    """``trajectory_kit.bisect_first`` of "the footprints overlap at ``fraction``" between the
    poses (x, y, psi) ``*_before`` (fraction 0, apart) and ``*_now`` (1, overlapping), in
    compiled code: (low, high) after ``iterations`` halvings. Each pose is :func:`_pose`'s
    ``before + fraction * (now - before)``, element by element, the same arithmetic."""
    ego = np.empty((3, 1))
    opp = np.empty((3, 1))
    low, high = 0.0, 1.0
    for _ in range(iterations):
        middle = 0.5 * (low + high)
        for i in range(3):
            ego[i, 0] = ego_before[i] + middle * (ego_now[i] - ego_before[i])
            opp[i, 0] = opp_before[i] + middle * (opp_now[i] - opp_before[i])
        if _first_overlap(ego[0], ego[1], ego[2], el, ew, opp[0], opp[1], opp[2], ol, ow) >= 0:
            high = middle
        else:
            low = middle
    return low, high


def _gaps(local: np.ndarray, size) -> dict[str, float]:
    """Signed distance of a point (in the body frame) inside each face of a footprint [m]."""
    half_l, half_w = size[0] / 2.0, size[1] / 2.0
    return {"front": half_l - local[0], "rear": half_l + local[0], "left": half_w - local[1], "right": half_w + local[1]}


def _faces(poses, sizes) -> tuple[str, str]:
    """(ego face, opponent face): the faces carrying the longest part of the overlap's boundary."""
    from shapely.geometry import Polygon

    rectangles = [Polygon(rectangle_corners(*pose, *size)) for pose, size in zip(poses, sizes)]
    overlap = rectangles[0].intersection(rectangles[1])
    if overlap.geom_type != "Polygon" or overlap.is_empty:
        overlap = overlap.convex_hull  # touching only: a segment or a point
    coords = np.asarray(overlap.exterior.coords if overlap.geom_type == "Polygon" else overlap.coords)
    share = [dict.fromkeys(("front", "rear", "left", "right"), 0.0) for _ in poses]
    for start, end in zip(coords[:-1], coords[1:]):
        middle, length = (start + end) / 2.0, float(np.hypot(*(end - start)))
        for body, (pose, size) in enumerate(zip(poses, sizes)):
            gaps = _gaps(world_to_body(middle, pose), size)
            face = min(gaps, key=lambda name: abs(gaps[name]))
            if abs(gaps[face]) <= _ON_FACE_M:
                share[body][face] += length
    ego_face, opp_face = (max(faces, key=lambda face: faces[face]) for faces in share)
    return ego_face, opp_face


def paper_filter(cases: list[Case]) -> tuple[list[Case], list[Rejection]]:
    """Split cases into those in the paper's field of effect, each validated, and the rejected ones."""
    kept, rejected = [], []
    for case in cases:
        reason = _rejection_reason(case)
        if reason is None:
            kept.append(case)
        else:
            rejected.append(Rejection(case.case_id, case.source, reason))
    return kept, rejected


def _rejection_reason(case: Case) -> str | None:
    if case.ego.kind != "car":
        return f"paper filter: ego is a {case.ego.kind}, not a passenger car"
    if case.opponent.kind not in OPPONENT_KINDS:
        return f"paper filter: opponent is a {case.opponent.kind}, not a car or bicycle"
    try:
        case.validate()  # the contact geometry needs a consistent case
    except InputError as error:
        return str(error)
    zones = contact_zones(case)
    if zones is None:
        return "paper filter: the recorded footprints never touch, so the first contact is unknown"
    sides = ("left", "right")
    if not ((zones[0] == "front" and zones[1] in sides) or (zones[0] in sides and zones[1] == "front")):
        return f"paper filter: first contact is ego {zones[0]} to opponent {zones[1]}, not front to side"
    return None
