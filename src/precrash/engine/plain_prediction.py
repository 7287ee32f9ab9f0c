"""The reference engine's geometry on sampled predictions: brute force over every sample, NumPy.

The same questions as the kernel's ``curved.py`` (read its docstring), answered without its
shortcuts: every sample time is tested for the TTC and the evasion, every pair of an ego pose
and a tube sample for x_crash (a pair is tested exactly when the two footprints' bounding
circles meet), and the footprints' overlap is its own: the corners of both rectangles projected
on the four edge normals (the kernel compares projection radii).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import prediction as pm

#: Corner signs (length, width) of a footprint, counter-clockwise.
_CORNERS = ((1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0))
#: The same as two arrays: (length signs, width signs).
_CORNER_SIGNS = np.array(_CORNERS).T
#: The hull's candidate bridging edges: from corner i of the first footprint (points 4..7 of
#: :func:`hull_overlap`) to corners i - 1, i, i + 1 of the second (points 8..11).
_BRIDGE_FROM = np.array([4 + i for i in range(4) for _ in (-1, 0, 1)])
_BRIDGE_TO = np.array([8 + (i + shift) % 4 for i in range(4) for shift in (-1, 0, 1)])
#: Slack [m] of the bounding-circle test that selects the pairs tested exactly.
_CIRCLE_SLACK_M = 1e-6
#: Ego poses tested together for x_crash (the first touching one ends the search).
_CHUNK = 32


#: A recorded path from a point on it: (xs, ys, psis, ss [m], samples, s0 [m], x0 [m], y0 [m]).
RecordedPath = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int, float, float, float]


@dataclass(frozen=True)
class Motion:
    """One vehicle's predicted motion: path (kind, curvature [1/m], heading [rad]; for a
    recorded path its arrays and where on it the vehicle is) and speed profile (v [m/s],
    a [m/s^2], clamped at standstill)."""

    kind: int
    kappa: float
    psi: float
    v: float
    a: float
    path: RecordedPath  #: zeros unless kind is PATH

    def poses_at(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(dx, dy, psi) arrays at the predicted ``times`` [s]."""
        xs, ys, psis, ss, n, s0, x0, y0 = self.path
        return pm.poses_at(self.kind, self.kappa, self.psi, self.v, self.a, xs, ys, psis, ss, n, s0, x0, y0, times)

    def poses_along(self, lengths: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(dx, dy, psi) arrays ``lengths`` [m] along the path."""
        xs, ys, psis, ss, n, s0, x0, y0 = self.path
        return pm.poses_along(self.kind, self.kappa, self.psi, xs, ys, psis, ss, n, s0, x0, y0, lengths)

    def distance(self, horizon_s: float) -> float:
        """Distance [m] covered over the horizon."""
        return float(pm.travel(self.v, self.a, horizon_s))


NO_PATH: RecordedPath = (np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1), 1, 0.0, 0.0, 0.0)


def recorded_path(xs: np.ndarray, ys: np.ndarray, psis: np.ndarray, ss: np.ndarray, s0: float) -> RecordedPath:
    """A recorded path (arrays over arc length ``ss``) from arc length ``s0`` [m]."""
    n = len(ss)
    x0, y0, _ = pm.path_start(xs, ys, ss, n, s0, 0)
    return (xs, ys, psis, ss, n, s0, x0, y0)


def _corners(cx, cy, psi, half_length, half_width) -> list[tuple[np.ndarray, np.ndarray]]:
    """The four corners (x, y) of footprints, counter-clockwise (arrays that broadcast)."""
    c, s = np.cos(psi), np.sin(psi)
    return [(cx + c * (sl * half_length) - s * (sw * half_width), cy + s * (sl * half_length) + c * (sw * half_width))
            for sl, sw in _CORNERS]


def footprints_overlap(a: tuple, b: tuple) -> np.ndarray:
    """Whether rectangles ``a`` and ``b`` (each (cx, cy, psi, half length, half width), arrays
    that broadcast) overlap, touching included: no edge normal of either separates their
    corners' projections."""
    corners_a, corners_b = _corners(*a), _corners(*b)
    separated = np.zeros(np.broadcast(a[0], a[2], b[0], b[2]).shape, dtype=bool)
    for psi in (a[2], b[2]):
        for ux, uy in ((np.cos(psi), np.sin(psi)), (-np.sin(psi), np.cos(psi))):
            pa = [x * ux + y * uy for x, y in corners_a]
            pb = [x * ux + y * uy for x, y in corners_b]
            lo_a, hi_a = np.minimum(np.minimum(pa[0], pa[1]), np.minimum(pa[2], pa[3])), np.maximum(np.maximum(pa[0], pa[1]), np.maximum(pa[2], pa[3]))
            lo_b, hi_b = np.minimum(np.minimum(pb[0], pb[1]), np.minimum(pb[2], pb[3])), np.maximum(np.maximum(pb[0], pb[1]), np.maximum(pb[2], pb[3]))
            separated |= (hi_a < lo_b) | (hi_b < lo_a)
    return ~separated


def _relative(ego: Motion, opp: Motion, offset: tuple[float, float], times: np.ndarray):
    edx, edy, epsi = ego.poses_at(times)
    odx, ody, opsi = opp.poses_at(times)
    return offset[0] + odx - edx, offset[1] + ody - edy, epsi, opsi


def first_overlap(ego: Motion, opp: Motion, offset: tuple[float, float], sizes: tuple, horizon_s: float) -> float:
    """TTC [s]: the first sample time with overlapping footprints (inf: none). ``offset``:
    opponent centre minus ego centre now; ``sizes``: (ego length, width, opponent length, width)."""
    el, ew, ol, ow = sizes
    times = pm.sample_times(horizon_s)
    cx, cy, epsi, opsi = _relative(ego, opp, offset, times)
    hits = footprints_overlap((0.0, 0.0, epsi, el / 2, ew / 2), (cx, cy, opsi, ol / 2, ow / 2))
    return float(times[np.argmax(hits)]) if hits.any() else math.inf


def no_time_to_evade(ego: Motion, opp: Motion, offset: tuple[float, float], sizes: tuple, horizon_s: float,
                     lat_accel: float) -> bool:
    """Neither evasive offset of 1/2 a tau^2 (left or right of the ego's predicted path, its
    heading unchanged) avoids an overlap at the sample times."""
    el, ew, ol, ow = sizes
    times = pm.sample_times(horizon_s)
    cx, cy, epsi, opsi = _relative(ego, opp, offset, times)
    lateral = 0.5 * lat_accel * times * times
    for side in (1.0, -1.0):
        ex, ey = -np.sin(epsi) * side * lateral, np.cos(epsi) * side * lateral
        if not footprints_overlap((ex, ey, epsi, el / 2, ew / 2), (cx, cy, opsi, ol / 2, ow / 2)).any():
            return False
    return True


def hull_overlap(ego: tuple, first: tuple, second: tuple) -> np.ndarray:
    """Whether the footprint ``ego`` overlaps the convex hull of footprints ``first`` and
    ``second`` (each (cx, cy, psi, half length, half width), arrays that broadcast).

    Separating axes: the edge normals of all three, and the normals of the segments from each
    corner of ``first`` to the same and the neighbouring corners of ``second`` (the hull's
    bridging edges are among these while the two differ by less than a quarter turn; a test
    holds this against the exact hull of ``plain_geometry``). Each corner and axis is the
    arithmetic of :func:`_corners` and ``cos``/``sin`` of the given headings, computed for all
    corners of a footprint in one array operation."""
    shape = np.broadcast(ego[0], ego[2], first[0], first[2], second[0], second[2]).shape
    # points and axes on the first axis: the minima and maxima over them are element-wise
    # operations on whole arrays (a reduction over a short last axis is many times slower)
    x, y = np.empty((12,) + shape), np.empty((12,) + shape)  # the ego's corners, then the tube's
    axes_x, axes_y = np.empty((18,) + shape), np.empty((18,) + shape)
    signs = _CORNER_SIGNS.reshape((2, 4) + (1,) * len(shape))
    for part, (cx, cy, psi, half_length, half_width) in enumerate((ego, first, second)):
        c, s = np.cos(psi), np.sin(psi)
        along, across = signs[0] * np.asarray(half_length), signs[1] * np.asarray(half_width)
        x[4 * part:4 * part + 4] = cx + c * along - s * across
        y[4 * part:4 * part + 4] = cy + s * along + c * across
        axes_x[2 * part], axes_x[2 * part + 1] = c, -s
        axes_y[2 * part], axes_y[2 * part + 1] = s, c
    axes_x[6:] = -(y[_BRIDGE_TO] - y[_BRIDGE_FROM])
    axes_y[6:] = x[_BRIDGE_TO] - x[_BRIDGE_FROM]
    projection = x[:, None] * axes_x[None] + y[:, None] * axes_y[None]  # (12 points, 18 axes, ...)
    ego_p, tube_p = projection[:4], projection[4:]
    separated = (ego_p.max(axis=0) < tube_p.min(axis=0)) | (tube_p.max(axis=0) < ego_p.min(axis=0))
    return ~separated.any(axis=0)


def x_crash(ego: Motion, opp: Motion, offset: tuple[float, float], sizes: tuple, safety_m: float, horizon_s: float) -> float:
    """x_crash [m]: distance along the ego's predicted path (over what it covers in the horizon)
    until its footprint touches the tube, inf if it does not there. The tube is the opponent's
    footprint grown by ``safety_m``, along the opponent's predicted path: the convex hulls of
    its footprints at consecutive sample lengths."""
    el, ew, ol, ow = sizes
    ghl, ghw = ol / 2 + safety_m, ow / 2 + safety_m
    tx, ty, tpsi = opp.poses_along(pm.sample_lengths(opp.distance(horizon_s)))
    tx, ty = tx + offset[0], ty + offset[1]
    # pieces: (pose j, pose j + 1); one pose is a piece of itself
    j0, j1 = (np.arange(len(tx) - 1), np.arange(1, len(tx))) if len(tx) > 1 else (np.zeros(1, int), np.zeros(1, int))
    mx, my = 0.5 * (tx[j0] + tx[j1]), 0.5 * (ty[j0] + ty[j1])
    half = 0.5 * np.hypot(tx[j1] - tx[j0], ty[j1] - ty[j0])
    lengths = pm.sample_lengths(ego.distance(horizon_s))
    ex, ey, epsi = ego.poses_along(lengths)
    reach = math.hypot(el / 2, ew / 2) + math.hypot(ghl, ghw) + _CIRCLE_SLACK_M

    def touching(x, y, psi) -> np.ndarray:
        """Which of the ego poses (arrays) touch a piece of the tube."""
        pose, piece = np.nonzero(np.hypot(x[:, None] - mx[None, :], y[:, None] - my[None, :]) <= reach + half[None, :])
        a, b = j0[piece], j1[piece]
        hits = hull_overlap((x[pose], y[pose], psi[pose], el / 2, ew / 2), (tx[a], ty[a], tpsi[a], ghl, ghw),
                            (tx[b], ty[b], tpsi[b], ghl, ghw))
        out = np.zeros(len(x), dtype=bool)
        out[pose[hits]] = True
        return out

    first = -1
    for start in range(0, len(lengths), _CHUNK):  # in order, a chunk of poses at a time
        touched = touching(ex[start:start + _CHUNK], ey[start:start + _CHUNK], epsi[start:start + _CHUNK])
        if touched.any():
            first = start + int(np.argmax(touched))
            break
    if first < 0:
        return math.inf
    if first == 0:
        return 0.0
    lo, hi = float(lengths[first - 1]), float(lengths[first])
    for _ in range(pm.BISECTIONS):
        mid = 0.5 * (lo + hi)
        if touching(*ego.poses_along(np.array([mid])))[0]:
            hi = mid
        else:
            lo = mid
    return hi
