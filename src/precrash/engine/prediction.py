"""The prediction models' motions (MODEL.md section 4; issue "prediction beyond constant
heading"), written once in numba for both engines.

A prediction model says where each vehicle will be: a *path* (a straight line along the present
heading, a circular arc, or a recorded path) and a *speed profile* along it (constant speed,
or constant acceleration with the speed clamped at 0). :func:`pose_at` gives the predicted
pose after a time, :func:`pose_along` after a distance along the path; both as a displacement
from the present position, so the engines' ego-centred geometry stays ego-centred.

Models (:data:`MODEL_CODES`):

- ``cv``: both vehicles at constant speed along their present heading (the paper's);
- ``ca``: both at constant acceleration along their heading, speed clamped at 0;
- ``ctrv``: both at constant speed on a circle: the ego's turn rate is v times its path's
  curvature (its own yaw rate), the opponent's the heading change its detecting sensor has seen
  over the sensor's delay (:func:`observed_yaw_rate`);
- ``route``: the ego at constant speed along its own recorded path (navigation and indicator:
  the recorded path, not the recorded timing); the opponent as ``cv``;
- ``intent``: as ``route``, and the opponent at constant speed along its recorded path while
  the V2X link delivers its messages (an idealised upper bound: the opponent's intention is
  known exactly), else as ``cv``.

The geometry on these motions (first overlap, tube, evasion) is each engine's own; only the
motions and their rates (:func:`path_rates`, :func:`speed_at`, which bound how fast a footprint
can move) are shared, like the path and the stopping distance.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

#: Prediction model name -> code in the engines.
MODEL_CODES: dict[str, int] = {"cv": 0, "ca": 1, "ctrv": 2, "route": 3, "intent": 4}
CV, CA, CTRV, ROUTE, INTENT = (MODEL_CODES[m] for m in ("cv", "ca", "ctrv", "route", "intent"))

#: Path kinds of a predicted motion.
LINE, ARC, PATH = 0, 1, 2

@nb.njit(cache=True, inline="always", error_model="numpy")
def travel(v, a, tau):
    """Distance [m] covered in ``tau`` [s] from speed ``v`` [m/s] at constant acceleration ``a``
    [m/s^2], the speed clamped at 0 (a braking vehicle stops; it does not reverse)."""
    if a < 0.0 and v + a * tau <= 0.0:
        return v * v / (-2.0 * a)
    return v * tau + 0.5 * a * tau * tau


@nb.njit(cache=True, inline="always", error_model="numpy")
def pose_along(kind, kappa, psi0, xs, ys, psis, ss, n, s0, x0, y0, length, segment):
    """(dx, dy, psi, segment): the pose ``length`` [m] along a predicted path, as a displacement
    [m] from its start, and the heading [rad] there.

    ``kind`` LINE: along ``psi0``; ARC: a circle of curvature ``kappa`` [1/m] tangent to ``psi0``
    (the chord form, exact and without cancellation for small curvatures); PATH: the recorded
    path ``xs, ys, psis`` over arc length ``ss`` (first ``n`` samples, straight past the end)
    from arc length ``s0``, whose point is (x0, y0). ``segment``: a path segment at or before
    the answer's (a previous call's, for increasing lengths; 0 when unknown).
    """
    if kind == LINE:
        return length * math.cos(psi0), length * math.sin(psi0), psi0, segment
    if kind == ARC:
        half = 0.5 * kappa * length
        chord = length * (math.sin(half) / half if half != 0.0 else 1.0)
        return chord * math.cos(psi0 + half), chord * math.sin(psi0 + half), psi0 + kappa * length, segment
    idx = segment
    s = s0 + length
    while idx < n - 1 and ss[idx + 1] <= s:
        idx += 1
    if idx >= n - 1:
        psi = psis[n - 1]
        extra = s - ss[n - 1]
        return xs[n - 1] + extra * math.cos(psi) - x0, ys[n - 1] + extra * math.sin(psi) - y0, psi, idx
    span = ss[idx + 1] - ss[idx]
    f = (s - ss[idx]) / span if span > 0.0 else 0.0
    x = xs[idx] + f * (xs[idx + 1] - xs[idx])
    y = ys[idx] + f * (ys[idx + 1] - ys[idx])
    return x - x0, y - y0, psis[idx] + f * (psis[idx + 1] - psis[idx]), idx


@nb.njit(cache=True, inline="always", error_model="numpy")
def path_start(xs, ys, ss, n, s0, segment):
    """(x, y, segment): the point of a recorded path at arc length ``s0`` [m] (see
    :func:`pose_along`; ``segment`` at or before its segment), the origin of its displacements."""
    dx, dy, _, idx = pose_along(PATH, 0.0, 0.0, xs, ys, xs, ss, n, s0, 0.0, 0.0, 0.0, segment)
    return dx, dy, idx


@nb.njit(cache=True, error_model="numpy")
def poses_at(kind, kappa, psi0, v, a, xs, ys, psis, ss, n, s0, x0, y0, times):
    """The predicted poses at ``times`` [s] (increasing): arrays (dx, dy, psi) of
    :func:`pose_along` at the distances :func:`travel` gives."""
    m = times.shape[0]
    dx, dy, psi = np.empty(m), np.empty(m), np.empty(m)
    segment = 0
    for j in range(m):
        dx[j], dy[j], psi[j], segment = pose_along(kind, kappa, psi0, xs, ys, psis, ss, n, s0, x0, y0,
                                                   travel(v, a, times[j]), segment)
    return dx, dy, psi


@nb.njit(cache=True, error_model="numpy")
def poses_along(kind, kappa, psi0, xs, ys, psis, ss, n, s0, x0, y0, lengths):
    """The poses at ``lengths`` [m] (increasing) along a predicted path: arrays (dx, dy, psi)."""
    m = lengths.shape[0]
    dx, dy, psi = np.empty(m), np.empty(m), np.empty(m)
    segment = 0
    for j in range(m):
        dx[j], dy[j], psi[j], segment = pose_along(kind, kappa, psi0, xs, ys, psis, ss, n, s0, x0, y0, lengths[j], segment)
    return dx, dy, psi


@nb.njit(cache=True, inline="always", error_model="numpy")
def heading_at(psis, n, k):
    """The opponent's heading [rad] at step ``k``: recorded, then its last (straight on)."""
    return psis[k] if k < n else psis[n - 1]


@nb.njit(cache=True, inline="always", error_model="numpy")
def observed_yaw_rate(psis, n, k, window_steps, dt):
    """The opponent's yaw rate [rad/s] as its sensor has seen it at step ``k``: its heading
    change over the sensor's delay (``window_steps`` steps, at least 1, the window over which
    a known opponent has been seen), shorter at the start of the run (0 at step 0)."""
    back = max(1, window_steps)
    first = k - back if k >= back else 0
    if k == first:
        return 0.0
    return (heading_at(psis, n, k) - heading_at(psis, n, first)) / ((k - first) * dt)


@nb.njit(cache=True, inline="always", error_model="numpy")
def arc_curvature(v, yaw_rate):
    """Curvature [1/m] of a constant-turn-rate path: yaw rate over speed (0 at standstill)."""
    return yaw_rate / v if v > 0.0 else 0.0


@nb.njit(cache=True, inline="always", error_model="numpy")
def ego_motion(model, a_now, kappa_path):
    """(path kind, curvature [1/m], acceleration [m/s^2]) of the ego's prediction under
    ``model``: ``a_now`` its acceleration now, ``kappa_path`` its path's curvature here."""
    if model == CA:
        return LINE, 0.0, a_now
    if model == CTRV:
        return ARC, kappa_path, 0.0
    if model == ROUTE or model == INTENT:
        return PATH, 0.0, 0.0
    return LINE, 0.0, 0.0


@nb.njit(cache=True, inline="always", error_model="numpy")
def opp_motion(model, v, a, yaw_rate, intent_known):
    """(path kind, curvature [1/m], acceleration [m/s^2]) of the opponent's prediction under
    ``model``: ``v``, ``a`` its speed and acceleration, ``yaw_rate`` [rad/s] as its sensor has
    seen it, ``intent_known`` whether its intended path arrives over V2X now."""
    if model == CA:
        return LINE, 0.0, a
    if model == CTRV:
        return ARC, arc_curvature(v, yaw_rate), 0.0
    if model == INTENT and intent_known:
        return PATH, 0.0, 0.0
    return LINE, 0.0, 0.0



# -- the rates of a predicted motion (the continuous geometry of both engines bounds them) ---------
@nb.njit(cache=True, inline="always", error_model="numpy")
def speed_at(v, a, tau):
    """Speed [m/s] after ``tau`` [s] from ``v`` at constant acceleration ``a``, clamped at 0."""
    u = v + a * tau
    return u if u > 0.0 else 0.0


@nb.njit(cache=True, inline="always", error_model="numpy")
def top_speed(v, a, tau_end):
    """The highest speed [m/s] of the profile from now until ``tau_end`` [s]."""
    return speed_at(v, a, tau_end) if a > 0.0 else v


@nb.njit(cache=True, inline="always", error_model="numpy")
def path_rates(kind, kappa, psi0, xs, ys, psis, ss, n, s0, length, segment):
    """(tx, ty, k, knot, segment): the derivatives of the pose of :func:`pose_along` with respect
    to the length [m] along the path just past ``length``: the position's (tx, ty) [m/m] and the
    heading's k [rad/m]; ``knot`` [m] the length at which these rates next change (inf for a
    line or an arc; the next recorded sample of a path). A recorded path is linear between its
    samples in position and heading, so these rates hold from ``length`` up to ``knot``. A
    length within 1 nm of a sample counts as past it (a step that ends on a sample goes on
    with the next segment)."""
    if kind == LINE:
        return math.cos(psi0), math.sin(psi0), 0.0, math.inf, segment
    if kind == ARC:
        psi = psi0 + kappa * length
        return math.cos(psi), math.sin(psi), kappa, math.inf, segment
    idx = segment
    s = s0 + length + 1e-9
    while idx < n - 1 and ss[idx + 1] <= s:
        idx += 1
    if idx >= n - 1:
        psi = psis[n - 1]
        return math.cos(psi), math.sin(psi), 0.0, math.inf, idx
    span = ss[idx + 1] - ss[idx]
    return ((xs[idx + 1] - xs[idx]) / span, (ys[idx + 1] - ys[idx]) / span, (psis[idx + 1] - psis[idx]) / span,
            ss[idx + 1] - s0, idx)


@nb.njit(cache=True, error_model="numpy")
def path_rate_bounds(xs, ys, psis, ss, n):
    """(tp, k): bounds over a whole recorded path (and its straight extension) of the position's
    rate [m/m] and the heading's rate [rad/m] along its length (samples at the same length,
    where the path does not move, are skipped)."""
    tp, k = 1.0, 0.0
    for i in range(n - 1):
        span = ss[i + 1] - ss[i]
        if span > 0.0:
            tp = max(tp, math.hypot(xs[i + 1] - xs[i], ys[i + 1] - ys[i]) / span)
            k = max(k, abs(psis[i + 1] - psis[i]) / span)
    return tp, k


@nb.njit(cache=True, inline="always", error_model="numpy")
def time_to_travel(v, a, tau, distance):
    """Time [s] after ``tau`` until the profile (v, a) has driven ``distance`` [m] further
    (inf: it stops before)."""
    if distance <= 0.0:
        return 0.0
    u = speed_at(v, a, tau)
    if a == 0.0:
        return distance / u if u > 0.0 else math.inf
    disc = u * u + 2.0 * a * distance
    if disc < 0.0:
        return math.inf
    root = u + math.sqrt(disc)
    return 2.0 * distance / root if root > 0.0 else math.inf
