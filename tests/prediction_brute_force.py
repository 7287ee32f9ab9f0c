"""A brute force of the predicted geometry, independent of both engines (tests/test_prediction.py).

Its own poses (closed forms of a line, a circle and a recorded path by ``np.interp``), its own
overlap test (the corners of both rectangles on the four edge normals), and plain scans: the
TTC is the first overlap on a 1 ms grid refined by bisection; x_crash the first touching ego
pose on a 1 cm grid along its path, refined by bisection, against the opponent's grown
footprints at every millimetre of its path (a KD-tree picks those within reach).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

LINE, ARC, PATH = 0, 1, 2
STEP_S = 1e-3
TUBE_STEP_M = 1e-3
SCAN_STEP_M = 1e-2
HALVINGS = 50


@dataclass(frozen=True)
class Spec:
    """A predicted motion: path kind, curvature [1/m] (ARC), heading [rad], speed [m/s],
    acceleration [m/s^2] (clamped at standstill), and for PATH the recorded arrays
    (x, y, psi, s) and the arc length s0 [m] at which the vehicle is."""

    kind: int
    kappa: float
    psi: float
    v: float
    a: float = 0.0
    path: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None
    s0: float = 0.0


def travel(spec: Spec, t: np.ndarray) -> np.ndarray:
    """Distance [m] along the path after times t [s]."""
    t = np.asarray(t, dtype=float)
    if spec.a < 0.0:
        stop = -spec.v / spec.a
        return np.where(t < stop, spec.v * t + 0.5 * spec.a * t * t, spec.v * spec.v / (-2.0 * spec.a))
    return spec.v * t + 0.5 * spec.a * t * t


def along(spec: Spec, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x, y, psi) displacement [m] and heading at lengths s [m] along the path."""
    s = np.asarray(s, dtype=float)
    if spec.kind == LINE:
        return s * math.cos(spec.psi), s * math.sin(spec.psi), np.full_like(s, spec.psi)
    if spec.kind == ARC:
        psi = spec.psi + spec.kappa * s
        return ((np.sin(psi) - math.sin(spec.psi)) / spec.kappa, (math.cos(spec.psi) - np.cos(psi)) / spec.kappa, psi)
    xs, ys, psis, ss = spec.path
    at = spec.s0 + s
    x, y, psi = np.interp(at, ss, xs), np.interp(at, ss, ys), np.interp(at, ss, psis)
    past = np.maximum(at - ss[-1], 0.0)  # straight on past the end
    x, y = x + past * math.cos(psis[-1]), y + past * math.sin(psis[-1])
    return x - np.interp(spec.s0, ss, xs), y - np.interp(spec.s0, ss, ys), psi


def poses(spec: Spec, t: np.ndarray, side: float = 0.0, half_lat: float = 0.0):
    x, y, psi = along(spec, travel(spec, t))
    offset = side * half_lat * np.asarray(t, dtype=float) ** 2
    return x - np.sin(psi) * offset, y + np.cos(psi) * offset, psi


def overlap(a: tuple, b: tuple) -> np.ndarray:
    """Whether rectangles a and b, each (x, y, psi, half length, half width) of arrays, overlap
    (touching included)."""
    def corners(x, y, psi, hl, hw):
        c, s = np.cos(psi), np.sin(psi)
        return [(x + c * i * hl - s * j * hw, y + s * i * hl + c * j * hw) for i, j in ((1, 1), (-1, 1), (-1, -1), (1, -1))]

    ca, cb = corners(*a), corners(*b)
    apart = np.zeros(np.broadcast(a[0], a[2], b[0], b[2]).shape, dtype=bool)
    for psi in (a[2], b[2]):
        for ux, uy in ((np.cos(psi), np.sin(psi)), (-np.sin(psi), np.cos(psi))):
            pa = np.array([x * ux + y * uy for x, y in ca])
            pb = np.array([x * ux + y * uy for x, y in cb])
            apart |= (pa.max(axis=0) < pb.min(axis=0)) | (pb.max(axis=0) < pa.min(axis=0))
    return ~apart


def ttc(ego: Spec, opp: Spec, offset, sizes, horizon: float = 6.0, side: float = 0.0, half_lat: float = 0.0) -> float:
    """The first overlap [s]: on a 1 ms grid, then bisection (inf: none on the grid)."""
    el, ew, ol, ow = sizes

    def hits(t):
        ex, ey, epsi = poses(ego, t, side, half_lat)
        ox, oy, opsi = poses(opp, t)
        return overlap((ex, ey, epsi, el / 2, ew / 2), (offset[0] + ox, offset[1] + oy, opsi, ol / 2, ow / 2))

    times = np.arange(0.0, horizon + STEP_S / 2, STEP_S)
    found = hits(times)
    if not found.any():
        return math.inf
    j = int(np.argmax(found))
    if j == 0:
        return 0.0
    lo, hi = times[j - 1], times[j]
    for _ in range(HALVINGS):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if hits(np.array([mid]))[0] else (mid, hi)
    return float(hi)


def no_evade(ego: Spec, opp: Spec, offset, sizes, lat_accel: float, horizon: float = 6.0) -> bool:
    return all(ttc(ego, opp, offset, sizes, horizon, side, 0.5 * lat_accel) < math.inf for side in (1.0, -1.0))


def x_crash(ego: Spec, opp: Spec, offset, sizes, safety: float, horizon: float = 6.0) -> float:
    """The first length [m] along the ego's path at which its footprint touches the tube
    (1 cm scan, then bisection; inf: none)."""
    el, ew, ol, ow = sizes
    ghl, ghw = ol / 2 + safety, ow / 2 + safety
    reach_o = float(travel(opp, np.array([horizon]))[0])
    tx, ty, tpsi = along(opp, np.arange(0.0, reach_o + TUBE_STEP_M / 2, TUBE_STEP_M))
    tx, ty = tx + offset[0], ty + offset[1]
    tree = cKDTree(np.column_stack([tx, ty]))
    reach = math.hypot(el / 2, ew / 2) + math.hypot(ghl, ghw) + 1e-6

    def touches(x):
        ex, ey, epsi = along(ego, np.array([x]))
        near = tree.query_ball_point([ex[0], ey[0]], reach)
        if not near:
            return False
        near = np.asarray(near)
        return bool(overlap((ex[0], ey[0], epsi[0], el / 2, ew / 2), (tx[near], ty[near], tpsi[near], ghl, ghw)).any())

    reach_e = float(travel(ego, np.array([horizon]))[0])
    lengths = np.append(np.arange(0.0, reach_e, SCAN_STEP_M), reach_e)
    for j, x in enumerate(lengths):
        if touches(x):
            if j == 0:
                return 0.0
            lo, hi = lengths[j - 1], x
            for _ in range(HALVINGS):
                mid = 0.5 * (lo + hi)
                lo, hi = (lo, mid) if touches(mid) else (mid, hi)
            return float(hi)
    return math.inf
