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

from collections.abc import Sequence

import numba as nb
import numpy as np

from ..errors import InputError
from ..geometry import _first_overlap, turned_rectangle_corners
from .caseset import Resampled, resample_case
from .model import Case, Rejection, ShapeChecks, obstruction_shapes

OPPONENT_KINDS = ("car", "bicycle")


#: Bisection steps that locate the first touch between two samples (2^-40 of a step).
_TOUCH_ITERATIONS = 40
#: How far the footprints are moved into each other past the first touch [m] (relative motion).
_PROBE_DEPTH_M = 0.02
#: Distance within which a point counts as lying on a face [m].
_ON_FACE_M = 1e-6


def contact_zones(case: Case, sample: Resampled | None = None) -> tuple[str, str] | None:
    """Which face of each footprint is hit first: ('front'|'rear'|'left'|'right', ...) or None.

    The first touch is located between the last sample without overlap and the first with it
    (poses interpolated linearly, bisection); the footprints are then moved on by
    :data:`_PROBE_DEPTH_M` of relative motion. The overlap there is a small polygon whose
    boundary lies on faces of the two footprints: each footprint's hit face is the one that
    carries the longest part of it. (A front corner that strikes a side at a right angle
    gives the front; one that meets the other's front at a shallow angle to its own side
    gives that side; parallel faces that meet give themselves.)

    ``sample``: the case's :func:`resample_case` on the 10 ms grid, where the caller has it.
    """
    sample = resample_case(case) if sample is None else sample
    if sample.contact is None:
        return None
    sizes = _sizes(case)
    return _faces_of([_probe_poses(sample.ego, sample.opp, sample.contact, sizes)], [sizes])[0]


def _sizes(case: Case) -> tuple[tuple[float, float], tuple[float, float]]:
    """((ego length, width), (opponent length, width)) [m]."""
    return (case.ego.length_m, case.ego.width_m), (case.opponent.length_m, case.opponent.width_m)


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
    (el, ew), (ol, ow) = sizes
    probe = _probe_after(ego_track["x"], ego_track["y"], ego_track["psi"], opp_track["x"], opp_track["y"], opp_track["psi"],
                         k, float(el), float(ew), float(ol), float(ow), _TOUCH_ITERATIONS, _PROBE_DEPTH_M)
    return probe[0], probe[1]


@nb.njit(cache=True)
def _probe_after(ego_x, ego_y, ego_psi, opp_x, opp_y, opp_psi, k, el, ew, ol, ow, iterations, depth):
    """:func:`_probe_poses` for ``k >= 1`` in compiled code, [ego, opponent][x, y, psi]: the
    first touch bracketed (:func:`_touch_bracket`) between the poses at samples ``k - 1`` and
    ``k``, then ``depth`` [m] of relative motion on. Each pose is :func:`_pose`'s arithmetic."""
    before = np.empty((2, 3))
    change = np.empty((2, 3))
    for body, (x, y, psi) in enumerate(((ego_x, ego_y, ego_psi), (opp_x, opp_y, opp_psi))):
        before[body, 0], before[body, 1], before[body, 2] = x[k - 1], y[k - 1], psi[k - 1]
        change[body, 0], change[body, 1], change[body, 2] = x[k] - x[k - 1], y[k] - y[k - 1], psi[k] - psi[k - 1]
    start, end = before + 0.0 * change, before + 1.0 * change  # fractions 0 and 1
    _, high = _touch_bracket(start[0], end[0], start[1], end[1], el, ew, ol, ow, iterations)
    step_x = (end[0, 0] - start[0, 0]) - (end[1, 0] - start[1, 0])
    step_y = (end[0, 1] - start[0, 1]) - (end[1, 1] - start[1, 1])
    fraction = min(1.0, high + depth / max(np.hypot(step_x, step_y), 1e-12))
    return before + fraction * change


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


#: A footprint's faces; of faces that carry equal parts of the boundary, the first one wins.
FACES = ("front", "rear", "left", "right")


def _faces_of(poses, sizes) -> list[tuple[str, str]]:
    """(ego face, opponent face) of each pair of footprints: the faces carrying the longest part
    of the boundary of their overlap (:func:`contact_zones`), for many pairs at once.

    ``poses``: per pair (ego pose, opponent pose), each (x [m], y [m], psi [rad]); ``sizes``:
    per pair ((ego length, width), (opponent length, width)) [m].
    """
    if not poses:
        return []
    pose = np.array(poses, dtype=np.float64).reshape(-1, 2, 3)
    size = np.array(sizes, dtype=np.float64).reshape(-1, 2, 2)
    # one angle at a time, as one case at a time did: a loop over many angles may round otherwise
    cos = np.array([np.cos(angle) for angle in pose[:, :, 2].ravel().tolist()]).reshape(-1, 2)
    sin = np.array([np.sin(angle) for angle in pose[:, :, 2].ravel().tolist()]).reshape(-1, 2)
    corners = turned_rectangle_corners(pose[..., 0], pose[..., 1], cos, sin, size[..., 0], size[..., 1])
    points, owner = _overlap_boundaries(corners)
    same = owner[:-1] == owner[1:]  # consecutive points of one boundary: a segment of it
    start, end, pair = points[:-1][same], points[1:][same], owner[:-1][same]
    middle = (start + end) / 2.0
    # one segment at a time, as before (np.hypot of two scalars)
    length = np.array([np.hypot(dx, dy) for dx, dy in (end - start).tolist()], dtype=np.float64)
    share = np.zeros((pose.shape[0], 2, len(FACES)))
    for body in (0, 1):
        gaps = _gaps(middle, pose[pair, body], cos[pair, body], sin[pair, body], size[pair, body])
        face = np.argmin(np.abs(gaps), axis=1)  # the nearest face (the first of equally near ones)
        on = np.abs(gaps[np.arange(face.shape[0]), face]) <= _ON_FACE_M
        np.add.at(share, (pair[on], body, face[on]), length[on])  # in segment order, as a running sum
    best = np.argmax(share, axis=2)  # the first of equal shares
    return [(FACES[ego], FACES[opp]) for ego, opp in best.tolist()]


def _overlap_boundaries(corners: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points (P, 2) [m] along the boundary of the overlap of each pair of rectangles, and the
    pair (P,) each belongs to. ``corners``: (m, 2, 4, 2), the two rectangles of each pair.

    The overlap is shapely's intersection; where it is no polygon (the rectangles touch only,
    in a segment or a point) or empty, the boundary is that of its convex hull.
    """
    import shapely

    overlap = shapely.intersection(shapely.polygons(corners[:, 0]), shapely.polygons(corners[:, 1]))
    polygon = (shapely.get_type_id(overlap) == shapely.GeometryType.POLYGON) & ~shapely.is_empty(overlap)
    points, owner = shapely.get_coordinates(shapely.get_exterior_ring(overlap[polygon]), return_index=True)
    parts, owners = [points], [np.flatnonzero(polygon)[owner]]
    for i in np.flatnonzero(~polygon).tolist():  # rare: touching only
        hull = overlap[i].convex_hull
        touch = np.asarray(hull.exterior.coords if hull.geom_type == "Polygon" else hull.coords, dtype=np.float64)
        parts.append(touch.reshape(-1, 2))
        owners.append(np.full(parts[-1].shape[0], i))
    return np.concatenate(parts), np.concatenate(owners).astype(np.int64)


def _gaps(points: np.ndarray, pose: np.ndarray, cos: np.ndarray, sin: np.ndarray, size: np.ndarray) -> np.ndarray:
    """Signed distance [m] of points (S, 2) inside each face (:data:`FACES`) of the footprints
    at ``pose`` (S, 3) of ``size`` (S, 2): (S, 4); ``cos`` and ``sin`` (S,) of their headings."""
    dx, dy = points[:, 0] - pose[:, 0], points[:, 1] - pose[:, 1]
    forward, left = cos * dx + sin * dy, -sin * dx + cos * dy  # world_to_body
    half_l, half_w = size[:, 0] / 2.0, size[:, 1] / 2.0
    return np.stack([half_l - forward, half_l + forward, half_w - left, half_w + left], axis=1)


def paper_filter(cases: list[Case]) -> tuple[list[Case], list[Rejection]]:
    """Split cases into those in the paper's field of effect, each validated, and the rejected ones."""
    kept, rejected, _ = screen(cases)
    return kept, rejected


def screen(cases: list[Case]) -> tuple[list[Case], list[Rejection], list[Resampled]]:
    """:func:`paper_filter`, and the kept cases' :func:`resample_case` on the 10 ms grid (which
    the filter needs for the first contact; :func:`~precrash.cases.sources.load_cases` packs
    them when its grid is that one).

    Each case is checked in turn; the faces of the cases that touch are found at the end, all
    at once (:func:`_faces_of`).
    """
    reasons: list[str | None] = []
    samples: list[Resampled | None] = []
    touching: list[int] = []
    poses, sizes = [], []
    shapes = obstruction_shapes(cases)
    try:
        for i, case in enumerate(cases):
            reason, sample = _reason_before_contact(case, shapes[i]), None
            if reason is None:
                sample = resample_case(case)
                if sample.contact is None:
                    reason = "paper filter: the recorded footprints never touch, so the first contact is unknown"
                else:
                    touching.append(i)
                    sizes.append(_sizes(case))
                    poses.append(_probe_poses(sample.ego, sample.opp, sample.contact, sizes[-1]))
            reasons.append(reason)
            samples.append(sample)
    except Exception:
        _faces_of(poses, sizes)  # case by case, the faces of the earlier cases came first: an error there wins
        raise
    for i, zones in zip(touching, _faces_of(poses, sizes)):
        reasons[i] = _zones_reason(zones)
    kept, rejected, kept_samples = [], [], []
    for case, reason, sample in zip(cases, reasons, samples):
        if reason is None and sample is not None:
            kept.append(case)
            kept_samples.append(sample)
        else:
            rejected.append(Rejection(case.case_id, case.source, str(reason)))
    return kept, rejected, kept_samples


def _reason_before_contact(case: Case, shapes: Sequence[ShapeChecks | None] | None = None) -> str | None:
    """Why a case is rejected before its first contact is looked at (kinds, validation), or None.
    ``shapes``: as for :meth:`Case.validate`."""
    if case.ego.kind != "car":
        return f"paper filter: ego is a {case.ego.kind}, not a passenger car"
    if case.opponent.kind not in OPPONENT_KINDS:
        return f"paper filter: opponent is a {case.opponent.kind}, not a car or bicycle"
    try:
        case.validate(shapes)  # the contact geometry needs a consistent case
    except InputError as error:
        return str(error)
    return None


def _zones_reason(zones: tuple[str, str]) -> str | None:
    """Why a case whose first contact hits ``zones`` (ego face, opponent face) is rejected, or None."""
    sides = ("left", "right")
    if not ((zones[0] == "front" and zones[1] in sides) or (zones[0] in sides and zones[1] == "front")):
        return f"paper filter: first contact is ego {zones[0]} to opponent {zones[1]}, not front to side"
    return None
