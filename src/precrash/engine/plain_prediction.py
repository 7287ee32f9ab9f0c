"""The reference engine's continuous geometry on predictions other than ``cv``: plain Python.

The same questions as the kernel's ``curved.py`` (the first overlap, whether an evasive
offset avoids it, the first touch of the tube along the ego's path), answered in the
reference's own terms: the footprints are the polygons of ``plain_geometry``, and their
separation is their Euclidean distance, the distance from the origin to their Minkowski
difference, along the line between their closest points.

The search is conservative advancement. From a time at which the footprints are a distance
``d`` apart, no contact can come before either

- ``d / V``: ``V`` bounds the speed of every corner of both footprints until the horizon, so
  the distance shrinks at most that fast; or
- the first time at which, along the line between the closest points (held fixed), some pair
  of corners could have closed their gap: each corner's projection is bounded by its present
  velocity and a bound on its acceleration (valid while the recorded paths' rates hold, up
  to their next samples).

It steps to the later of the two, at least :data:`TOLERANCE_S`. The tube's first touch nests
the same search: the ego, held at a length ``x`` along its path, and the opponent's grown
footprint driving along its own path; each step of that search keeps a share of the distance
as clearance, and the ego may then drive as far as no clearance is used up.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from . import plain_geometry as geo
from . import prediction as pm

#: Shortest step [s] of the time searches (the precision of the TTC).
TOLERANCE_S = 1e-9
#: Shortest step [m] along the paths (the precision of x_crash).
TOLERANCE_M = 1e-9
#: Share of the distance a step along the tube keeps as clearance for the ego's step.
CLEARANCE_SHARE = 0.85


#: A recorded path from a point on it: (xs, ys, psis, ss [m], samples, s0 [m], x0 [m], y0 [m]).
RecordedPath = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int, float, float, float]
NO_PATH: RecordedPath = (np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1), 1, 0.0, 0.0, 0.0)


class BodyState(NamedTuple):
    """A footprint's centre [m] and heading [rad], their rates [m/s, rad/s], and what bounds
    its corners' acceleration: the path's heading rate ``k`` [rad/m], position rate ``t_norm``,
    the turn of that rate ``curve`` [1/m]; ``knot_dt`` [s] until the path's rates change."""

    x: float
    y: float
    psi: float
    vx: float
    vy: float
    omega: float
    k: float
    t_norm: float
    curve: float
    knot_dt: float


@dataclass(frozen=True)
class Motion:
    """One vehicle's predicted motion: path (kind, curvature [1/m], heading [rad]; for a
    recorded path its arrays and where on it the vehicle is, and the bounds (position rate,
    heading rate [rad/m]) of its rates) and speed profile (v [m/s], a [m/s^2], clamped at
    standstill)."""

    kind: int
    kappa: float
    psi: float
    v: float
    a: float
    path: RecordedPath  #: NO_PATH unless kind is PATH
    path_bounds: tuple[float, float] = (1.0, 0.0)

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

    def rate_bounds(self) -> tuple[float, float]:
        """Bounds of the path's position rate [m/m] and heading rate [rad/m] everywhere."""
        if self.kind == pm.LINE:
            return 1.0, 0.0
        if self.kind == pm.ARC:
            return 1.0, abs(self.kappa)
        return self.path_bounds

    def along(self, length: float) -> BodyState:
        """The pose ``length`` [m] along the path and its rates per metre (a unit speed)."""
        xs, ys, psis, ss, n, s0, x0, y0 = self.path
        x, y, psi, segment = pm.pose_along(self.kind, self.kappa, self.psi, xs, ys, psis, ss, n, s0, x0, y0, length, 0)
        tx, ty, k, knot, _ = pm.path_rates(self.kind, self.kappa, self.psi, xs, ys, psis, ss, n, s0, length, segment)
        return BodyState(x, y, psi, tx, ty, k, k, math.hypot(tx, ty), abs(self.kappa) if self.kind == pm.ARC else 0.0,
                         knot - length)

    def at(self, tau: float, side: float = 0.0, half_lat: float = 0.0) -> BodyState:
        """The state at predicted time ``tau`` [s]; ``side`` (+1 left, -1 right) offsets the body
        by ``half_lat`` tau^2 [m] across its path, its heading unchanged (the evasive manoeuvre)."""
        length = float(pm.travel(self.v, self.a, tau))
        here = self.along(length)
        u = float(pm.speed_at(self.v, self.a, tau))
        x, y, vx, vy, omega = here.x, here.y, u * here.vx, u * here.vy, u * here.k
        if side:
            across = (-math.sin(here.psi), math.cos(here.psi))
            offset, rate = side * half_lat * tau * tau, 2.0 * side * half_lat * tau
            # d/dt (offset * across) = rate * across + offset * d(across)/dt, d(across)/dt = -omega * heading
            x, y = x + offset * across[0], y + offset * across[1]
            vx += rate * across[0] - offset * omega * math.cos(here.psi)
            vy += rate * across[1] - offset * omega * math.sin(here.psi)
        knot_dt = math.inf if here.knot_dt == math.inf else float(pm.time_to_travel(self.v, self.a, tau, here.knot_dt))
        return here._replace(x=x, y=y, vx=vx, vy=vy, omega=omega, knot_dt=knot_dt)


def recorded_path(xs: np.ndarray, ys: np.ndarray, psis: np.ndarray, ss: np.ndarray, s0: float) -> RecordedPath:
    """A recorded path (arrays over arc length ``ss``) from arc length ``s0`` [m]."""
    n = len(ss)
    x0, y0, _ = pm.path_start(xs, ys, ss, n, s0, 0)
    return (xs, ys, psis, ss, n, s0, x0, y0)


def path_bounds(path: RecordedPath) -> tuple[float, float]:
    """The bounds of a recorded path's position and heading rates (for :class:`Motion`)."""
    xs, ys, psis, ss, n = path[:5]
    tp, k = pm.path_rate_bounds(xs, ys, psis, ss, n)
    return float(tp), float(k)


# -- the separation of two footprints ------------------------------------------------------------
def separation(a: list[geo.Point], b: list[geo.Point]) -> tuple[float, float, float]:
    """(distance [m], nx, ny): how far apart two convex polygons are, 0 when they overlap or
    touch, and the unit direction from ``a``'s closest point to ``b``'s."""
    difference = geo.minkowski_difference(a, b)  # points p_a - p_b
    if geo.contains(difference, (0.0, 0.0)):
        return 0.0, 0.0, 0.0
    best, zx, zy = math.inf, 0.0, 0.0
    for i, (x0, y0) in enumerate(difference):
        x1, y1 = difference[(i + 1) % len(difference)]
        ex, ey = x1 - x0, y1 - y0
        f = min(1.0, max(0.0, -(x0 * ex + y0 * ey) / (ex * ex + ey * ey)))
        px, py = x0 + f * ex, y0 + f * ey
        if math.hypot(px, py) < best:
            best, zx, zy = math.hypot(px, py), px, py
    if best == 0.0:  # the origin on the boundary, which rounding put outside: touching
        return 0.0, 0.0, 0.0
    return best, -zx / best, -zy / best  # the closest p_a - p_b is z: b lies along -z from a


def _corner_motion(state: BodyState, corners: list[geo.Point]) -> list[tuple[float, float, float, float]]:
    """(x, y, vx, vy) of each corner of a footprint moving with ``state`` (its centre the
    corners' mean, wherever it was placed)."""
    cx, cy = sum(p[0] for p in corners) / 4, sum(p[1] for p in corners) / 4
    return [(px, py, state.vx - state.omega * (py - cy), state.vy + state.omega * (px - cx)) for px, py in corners]


def _first_root(gap: float, rate: float, accel: float) -> float:
    """The first h > 0 at which gap + rate h - accel h^2 / 2 is 0 (gap > 0, accel >= 0)."""
    if gap <= 0.0:
        return 0.0
    if accel == 0.0:
        return gap / -rate if rate < 0.0 else math.inf
    # h = (rate + sqrt(rate^2 + 2 accel gap)) / accel, written without cancellation for rate < 0
    root = math.sqrt(rate * rate + 2.0 * accel * gap)
    return (rate + root) / accel if rate > 0.0 else 2.0 * gap / (root - rate)


def separating_face(a: list[geo.Point], b: list[geo.Point]) -> tuple[float, int, int]:
    """(gap [m], owner, edge): the edge of either convex polygon (counter-clockwise) whose
    line has the other polygon furthest beyond it: the polygon it belongs to (0: ``a``, 1: ``b``)
    and its index (from corner ``edge`` to the next). gap <= 0: no edge separates them."""
    best, owner, edge = -math.inf, 0, 0
    for which, (p, q) in enumerate(((a, b), (b, a))):
        for i, (x0, y0) in enumerate(p):
            x1, y1 = p[(i + 1) % len(p)]
            length = math.hypot(x1 - x0, y1 - y0)
            nx, ny = (y1 - y0) / length, (x0 - x1) / length  # outward for a counter-clockwise polygon
            gap = min(nx * (x - x0) + ny * (y - y0) for x, y in q)
            if gap > best:
                best, owner, edge = gap, which, i
    return best, owner, edge


def _face_time(face: list[geo.Point], face_state: BodyState, face_turn: float, edge: int,
               other: list[tuple[float, float, float, float]], clearance: float, accel: float, speed: float) -> float:
    """Time until some corner of ``other`` (as :func:`_corner_motion`) could come within
    ``clearance`` of the line of edge ``edge`` of the polygon ``face``, which moves and turns
    with ``face_state`` (``face_turn`` bounds its turn acceleration): the edge's normal turns
    with it, so its own distance from its centre along the normal stays fixed; each corner's
    distance beyond the line changes at its present rate, with a second derivative of at most
    (w^2 + w') (|q - c| + 1) + 2 |w| V + accel, over at most 1 / V (``speed``: V, a bound on
    every corner's speed) in which |q - c| grows by at most 1 m."""
    (x0, y0), (x1, y1) = face[edge], face[(edge + 1) % len(face)]
    length = math.hypot(x1 - x0, y1 - y0)
    nx, ny = (y1 - y0) / length, (x0 - x1) / length
    cx, cy = sum(p[0] for p in face) / len(face), sum(p[1] for p in face) / len(face)
    own = nx * (x0 - cx) + ny * (y0 - cy)
    w = face_state.omega
    time = 1.0 / speed if speed > 0.0 else math.inf
    for qx, qy, qvx, qvy in other:
        rx, ry = qx - cx, qy - cy
        gap = nx * rx + ny * ry - own - clearance
        # d/dt of n . (q - c): the normal turns at w (n -> (-ny, nx)), the corner moves relative to the centre
        rate = w * (-ny * rx + nx * ry) + nx * (qvx - face_state.vx) + ny * (qvy - face_state.vy)
        bound = (w * w + face_turn) * (math.hypot(rx, ry) + 1.0) + 2.0 * abs(w) * speed + accel
        time = min(time, _first_root(gap, rate, bound))
    return time


def _accel(state: BodyState, a: float, top: float, rho: float, half_lat: float = 0.0, horizon: float = 0.0) -> float:
    """Bound [m/s^2] on the acceleration of any corner (half-diagonal ``rho``) while the path's
    rates hold: along the path a t + v^2 dt/ds, about the centre k a r and (k v)^2 r; with an
    evasive offset c tau^2 across the path, its second derivative up to the horizon."""
    k = abs(state.k)
    bound = abs(a) * state.t_norm + top * top * state.curve + abs(a) * k * rho + (top * k) ** 2 * rho
    if half_lat:
        turn = top * k
        bound += half_lat * (2.0 + 4.0 * horizon * turn + horizon * horizon * (abs(a) * k + turn * turn))
    return bound


def _speed(motion: Motion, rho: float, horizon: float, half_lat: float = 0.0) -> float:
    """Bound [m/s] on the speed of any corner until the horizon."""
    tp, kb = motion.rate_bounds()
    top = float(pm.top_speed(motion.v, motion.a, horizon))
    bound = top * (tp + kb * rho)
    if half_lat:
        bound += half_lat * (2.0 * horizon + horizon * horizon * top * kb)
    return bound


def first_overlap(ego: Motion, opp: Motion, offset: tuple[float, float], sizes: tuple, horizon_s: float,
                  side: float = 0.0, half_lat: float = 0.0) -> float:
    """TTC [s]: the first predicted time in [0, horizon] with overlapping (or touching)
    footprints, to :data:`TOLERANCE_S` (inf: none). ``offset``: opponent centre minus ego
    centre now; ``sizes``: (ego length, width, opponent length, width); ``side`` and
    ``half_lat``: the ego's evasive offset."""
    el, ew, ol, ow = sizes
    rho_e, rho_o = math.hypot(el, ew) / 2, math.hypot(ol, ow) / 2
    lat = half_lat if side else 0.0
    speed = _speed(ego, rho_e, horizon_s, lat) + _speed(opp, rho_o, horizon_s)
    top_e, top_o = float(pm.top_speed(ego.v, ego.a, horizon_s)), float(pm.top_speed(opp.v, opp.a, horizon_s))
    tau = 0.0
    while tau <= horizon_s:
        e, o = ego.at(tau, side, lat), opp.at(tau)
        ego_fp = geo.rectangle(e.x, e.y, e.psi, el, ew)
        opp_fp = geo.rectangle(offset[0] + o.x, offset[1] + o.y, o.psi, ol, ow)
        distance, _, _ = separation(ego_fp, opp_fp)
        if distance == 0.0:
            return tau
        accel = _accel(e, ego.a, top_e, rho_e, lat, horizon_s) + _accel(o, opp.a, top_o, rho_o)
        _, owner, edge = separating_face(ego_fp, opp_fp)
        if owner == 0:
            face = _face_time(ego_fp, e, abs(ego.a * e.k), edge, _corner_motion(o, opp_fp), 0.0, accel, speed)
        else:
            face = _face_time(opp_fp, o, abs(opp.a * o.k), edge, _corner_motion(e, ego_fp), 0.0, accel, speed)
        tau += max(distance / speed, min(face, e.knot_dt, o.knot_dt), TOLERANCE_S)
    return math.inf


def no_time_to_evade(ego: Motion, opp: Motion, offset: tuple[float, float], sizes: tuple, horizon_s: float,
                     lat_accel: float) -> bool:
    """Neither evasive offset of 1/2 a tau^2 (left or right of the ego's predicted path, its
    heading unchanged) avoids an overlap within the horizon."""
    return all(first_overlap(ego, opp, offset, sizes, horizon_s, side, 0.5 * lat_accel) < math.inf for side in (1.0, -1.0))


#: How far [m] the ego's corners may move in one step of the tube search (the bound on the
#: ego's own turning edges assumes no more).
EGO_REACH_M = 10.0


def _ego_closing(here: BodyState, ego_fp: list[geo.Point], opp_fp: list[geo.Point], owner: int, edge: int,
                 span: float, walk_speed: float, ego_rate: float, opp_turn: float) -> tuple[float, float]:
    """(rate, bound): how fast per metre the ego, driving on along its path, closes the gap
    beyond the separating edge found at one step of the tube's walk covering ``span`` [m] of
    the opponent's path, and a bound on the change of that rate per metre. The edge is the
    ego's (``owner`` 0: it turns with the ego, the opponent's corners moving by up to
    ``walk_speed`` per metre of the span) or the opponent's (turning by ``opp_turn`` [rad/m])."""
    face = ego_fp if owner == 0 else opp_fp
    (x0, y0), (x1, y1) = face[edge], face[(edge + 1) % 4]
    length = math.hypot(x1 - x0, y1 - y0)
    nx, ny = (y1 - y0) / length, (x0 - x1) / length
    k, rho_e = here.k, math.hypot(ego_fp[0][0] - ego_fp[2][0], ego_fp[0][1] - ego_fp[2][1]) / 2
    if owner == 0:
        reach = max(math.hypot(qx - here.x, qy - here.y) for qx, qy in opp_fp)
        rate = max(nx * here.vx + ny * here.vy - k * (-ny * (qx - here.x) + nx * (qy - here.y)) for qx, qy in opp_fp)
        return (rate + abs(k) * span * walk_speed,
                k * k * (reach + EGO_REACH_M) + 2.0 * abs(k) * math.hypot(here.vx, here.vy) + here.curve)
    rate = max(-(nx * vx + ny * vy) for _, _, vx, vy in _corner_motion(here, ego_fp))
    return rate + opp_turn * span * ego_rate, here.curve + k * k * rho_e


def _tube_clearance(here: BodyState, ego_size: tuple[float, float], opp: Motion, offset: tuple[float, float],
                    grown: tuple[float, float], length: float, ego_rate: float, cap: float) -> tuple[bool, float, float]:
    """(touches, step [m], closest [m]): whether the ego footprint at ``here`` (a pose on its
    path, with its rates per metre, which hold for ``here.knot_dt`` [m]) touches the tube, the
    opponent's ``grown`` footprint at every length in [0, ``length``] along its path; if not,
    how far the ego may drive before it can (``ego_rate`` bounds how fast any of its points
    moves per metre), and the smallest distance met. Each step along the tube keeps
    :data:`CLEARANCE_SHARE` of the distance as clearance, no more than ``cap``."""
    el, ew = ego_size
    gl, gw = grown
    rho_g = math.hypot(gl, gw) / 2
    ego_fp = geo.rectangle(here.x, here.y, here.psi, el, ew)
    still = here._replace(vx=0.0, vy=0.0, omega=0.0)
    tp, kb = opp.rate_bounds()
    walk_speed = tp + kb * rho_g
    sigma, step_x, closest = 0.0, EGO_REACH_M / ego_rate, math.inf
    while sigma <= length:
        o = opp.along(sigma)
        opp_fp = geo.rectangle(offset[0] + o.x, offset[1] + o.y, o.psi, gl, gw)
        distance, _, _ = separation(ego_fp, opp_fp)
        if distance == 0.0:
            return True, 0.0, 0.0
        closest = min(closest, distance)
        keep = min(CLEARANCE_SHARE * distance, cap)
        plain = (distance - keep) / walk_speed
        accel = _accel(o, 0.0, 1.0, rho_g)
        _, owner, edge = separating_face(ego_fp, opp_fp)
        if owner == 0:
            face = _face_time(ego_fp, still, 0.0, edge, _corner_motion(o, opp_fp), keep, accel, walk_speed)
        else:
            face = _face_time(opp_fp, o, 0.0, edge, _corner_motion(still, ego_fp), keep, accel, walk_speed)
        face = min(face, o.knot_dt)
        if face > plain:
            rate, bound = _ego_closing(here, ego_fp, opp_fp, owner, edge, face, walk_speed, ego_rate, abs(o.k))
            # the second-order bound holds while the ego's rates do (to its path's next sample)
            step_x = min(step_x, max(keep / ego_rate, min(_first_root(keep, -rate, bound), here.knot_dt)))
        else:
            step_x = min(step_x, keep / ego_rate)
        step = max(plain, face)
        if step < TOLERANCE_M:
            step, step_x = TOLERANCE_M, 0.0
        sigma += step
    return False, step_x, closest


def x_crash(ego: Motion, opp: Motion, offset: tuple[float, float], sizes: tuple, safety_m: float, horizon_s: float,
            limit_m: float = math.inf) -> float:
    """x_crash [m]: distance along the ego's predicted path (over what it covers in the horizon,
    and no further than ``limit_m``) until its footprint touches the tube, to
    :data:`TOLERANCE_M`, inf if it does not there. The tube is the opponent's footprint grown
    by ``safety_m`` on every side, at every point of its predicted path over the horizon."""
    el, ew, ol, ow = sizes
    grown = (ol + 2 * safety_m, ow + 2 * safety_m)
    tp, kb = ego.rate_bounds()
    ego_rate = tp + kb * math.hypot(el, ew) / 2
    reach_o, reach_e = opp.distance(horizon_s), min(ego.distance(horizon_s), limit_m)
    x, cap = 0.0, math.inf
    while x <= reach_e:
        here = ego.along(x)
        touches, step, closest = _tube_clearance(here, (el, ew), opp, offset, grown, reach_o, ego_rate, cap)
        if touches:
            return x
        # the next search needs no more clearance than a share of the distance it can expect
        cap = CLEARANCE_SHARE * max(closest - ego_rate * step, (1.0 - CLEARANCE_SHARE) * closest)
        x += max(step, TOLERANCE_M)
    return math.inf
