"""The kernel's continuous geometry on predictions other than ``cv`` (``ca``, ``ctrv``, ``route``,
``intent``): numba.

A motion is the tuple of :mod:`.prediction`: path kind, curvature, heading, speed,
acceleration, and for recorded paths the arrays, the start arc length and its point. On these:

- :func:`first_contact`: the first predicted time at which the footprints overlap (the TTC),
  or, with an evasive offset, whether they overlap at all (time-to-evade);
- :func:`tube_x_crash`: how far the ego drives along its predicted path until its footprint
  touches the tube, the union of the opponent's grown footprints at every point of the
  opponent's predicted path.

Both are *conservative advancement*: from a time at which the footprints are apart, the next
time tested is one before which they cannot have met. The separation is measured on the edge
normal of either footprint that separates them most (a lower bound on their distance), and
two bounds say how fast it can shrink:

- first order: no corner of a footprint moves faster than its speed times its path's rate
  plus its turn rate times its half-diagonal (:func:`_speed_bound`); the distance cannot
  shrink faster than the two together;
- second order: along the separating normal, held fixed, every corner's projection moves
  with its present velocity plus at most half a bound on its acceleration times the time
  squared (:func:`_accel_bound`). This bound holds while a recorded path's rates hold (up to
  its next sample), so a step ends there at the latest.

The step taken is the longer of the two. Near a contact the second-order step closes most of
the remaining time at once, and a close pass is crossed in steps of the order of the square
root of the gap. A step is never shorter than :data:`TOLERANCE_S` (:data:`TOLERANCE_M` along a
path): a contact is found to that precision, and only one shallower than the distance the
footprints cover in it could be stepped over.

The reference engine answers the same questions in its own way (``plain_prediction.py``).
"""

from __future__ import annotations

import math

import numba as nb

from .prediction import (
    ARC,
    LINE,
    PATH,
    ego_motion,
    observed_yaw_rate,
    opp_motion,
    path_rates,
    path_start,
    pose_along,
    speed_at,
    time_to_travel,
    top_speed,
    travel,
)
from .sat import _linear_entry

INF = math.inf
#: The shortest step [s] of the time search: TTC is found to it.
TOLERANCE_S = 1e-9
#: The shortest step [m] along the paths (x_crash and the tube): x_crash is found to it.
TOLERANCE_M = 1e-9
#: Share of the present gap that a step of the tube search leaves as its clearance (the rest
#: is what the opponent's footprint may close within the step); the ego's step is made from it.
KEEP = 0.85
#: How far [m] the ego's points may move in one step of the tube search (a bound on its
#: turning faces holds up to it).
EGO_REACH_M = 10.0
#: Steps after which a search stops (never reached on the default set; a guard).
MAX_STEPS = 100000


@nb.njit(cache=True, inline="always", error_model="numpy")
def straight_tube_distance(dx, dy, ce, se, co, so, length, safety, ehl, ehw, ohl, ohw):
    """x_crash [m] of a straight ego and a straight tube: how far the ego drives along its
    heading until its footprint touches the opponent's footprint grown by the safety distance
    and stretched over the ``length`` [m] it drives within the horizon (exact)."""
    reach = length / 2.0
    tdx = -(dx + reach * co)
    tdy = -(dy + reach * so)
    return _linear_entry(tdx, tdy, ce, se, co, so, ohl + safety + reach, ohw + safety, ce, se, ehl, ehw, INF)


# -- one body's predicted state ------------------------------------------------------------------
@nb.njit(cache=True, inline="always", error_model="numpy")
def _state(kind, kappa, psi0, v, a, xs, ys, psis, ss, n, s0, x0, y0, segment, tau, side, half_lat):
    """(x, y, psi, vx, vy, omega, k, t_norm, t_curve, knot_dt, segment) of a body at predicted
    time ``tau`` [s]: its centre's displacement [m] and velocity [m/s], heading [rad] and turn
    rate [rad/s], its path's heading rate k [rad/m], position rate |t| and the turn of t [1/m],
    and the time [s] until its path's rates change. ``side`` (+1 left, -1 right, 0 none) offsets
    it by ``half_lat`` tau^2 [m] across its path, heading unchanged (the evasive manoeuvre)."""
    length = travel(v, a, tau)
    px, py, psi, segment = pose_along(kind, kappa, psi0, xs, ys, psis, ss, n, s0, x0, y0, length, segment)
    tx, ty, k, knot, _ = path_rates(kind, kappa, psi0, xs, ys, psis, ss, n, s0, length, segment)
    u = speed_at(v, a, tau)
    vx, vy, omega = u * tx, u * ty, u * k
    if side != 0.0:
        c, s = math.cos(psi), math.sin(psi)
        off = side * half_lat * tau * tau
        rate = 2.0 * side * half_lat * tau
        px, py = px - s * off, py + c * off
        vx, vy = vx - s * rate - off * omega * c, vy + c * rate - off * omega * s
    knot_dt = time_to_travel(v, a, tau, knot - length) if knot < INF else INF
    curve = abs(kappa) if kind == ARC else 0.0
    return px, py, psi, vx, vy, omega, k, math.hypot(tx, ty), curve, knot_dt, segment


@nb.njit(cache=True, inline="always", error_model="numpy")
def _accel_bound(a, top, k, t_norm, curve, rho, half_lat, horizon):
    """Bound [m/s^2] on the acceleration of every point of a footprint (half-diagonal ``rho``)
    while its path's rates hold: speed change |a| along the path's rate, the path's own turn
    (``curve`` [1/m]) at the top speed, the footprint's turn about its centre, and with an
    evasive offset (``half_lat`` > 0) that offset's acceleration up to the horizon."""
    k = abs(k)
    bound = abs(a) * (t_norm + k * rho) + top * top * (curve + k * k * rho)
    if half_lat > 0.0:
        turn = top * k
        bound += half_lat * (2.0 + 4.0 * horizon * turn + horizon * horizon * (abs(a) * k + turn * turn))
    return bound


@nb.njit(cache=True, inline="always", error_model="numpy")
def _speed_bound(top, tp, kb, rho, half_lat, horizon):
    """Bound [m/s] on the speed of every point of a footprint up to the horizon: ``tp`` and
    ``kb`` bound its path's position rate and heading rate [rad/m] (:func:`path_rate_bounds`)."""
    bound = top * (tp + kb * rho)
    if half_lat > 0.0:
        bound += half_lat * (2.0 * horizon + horizon * horizon * top * kb)
    return bound


@nb.njit(cache=True, inline="always", error_model="numpy")
def _radius(c, s, hl, hw, ax, ay):
    return hl * abs(c * ax + s * ay) + hw * abs(-s * ax + c * ay)


@nb.njit(cache=True, inline="always", error_model="numpy")
def _separation(dx, dy, ce, se, ehl, ehw, co, so, ohl, ohw):
    """(gap, nx, ny, axis): the largest separating gap [m] over the four edge normals of two
    rectangles (centre offset (dx, dy) = second minus first), that normal, pointing from the
    first to the second, and which it is (0, 1: the first's length and width axes; 2, 3: the
    second's). gap <= 0: they overlap (touching included)."""
    best, bx, by, which = -INF, 0.0, 0.0, 0
    for axis in range(4):
        if axis == 0:
            ax, ay = ce, se
        elif axis == 1:
            ax, ay = -se, ce
        elif axis == 2:
            ax, ay = co, so
        else:
            ax, ay = -so, co
        proj = dx * ax + dy * ay
        gap = abs(proj) - _radius(ce, se, ehl, ehw, ax, ay) - _radius(co, so, ohl, ohw, ax, ay)
        if gap > best:
            sign = 1.0 if proj >= 0.0 else -1.0
            best, bx, by, which = gap, sign * ax, sign * ay, axis
    return best, bx, by, which


@nb.njit(cache=True, inline="always", error_model="numpy")
def _positive_root(g, w, acc):
    """The first h > 0 at which g + w h - acc/2 h^2 reaches 0 (g > 0, acc >= 0; inf: never)."""
    if g <= 0.0:
        return 0.0
    if acc <= 0.0:
        return g / -w if w < 0.0 else INF
    root = math.sqrt(w * w + 2.0 * acc * g)
    return 2.0 * g / (root - w) if w <= 0.0 else (w + root) / acc


@nb.njit(cache=True, inline="always", error_model="numpy")
def _face_step(nx, ny, ax, ay, avx, avy, aw, aturn, ra, bx, by, bc, bs, bhl, bhw, bvx, bvy, bw, margin, acc, speed):
    """The longest step [s] over which no corner of footprint B can come within ``margin`` of
    the face of footprint A whose outward normal (nx, ny) (towards B) separates them.

    The normal turns with A, so A's own extent along it stays ``ra``; each corner of B has the
    gap n . (q - c_A) - ra, which changes at w = turn(n) . (q - c_A) + n . (v_q - v_A) now, and
    whose second derivative is bounded by (aw^2 + aturn) (|q - c_A| + 1) + 2 |aw| speed + acc
    (``aw`` A's turn rate, ``aturn`` a bound on its turn acceleration, ``acc`` on both bodies'
    corner accelerations, ``speed`` on their speeds: over at most 1 / speed the corner gets at
    most 1 m further from A's centre). A: centre, velocity; B: centre, heading (cos, sin), half
    sizes, velocity, turn rate."""
    step = 1.0 / speed if speed > 0.0 else INF
    turn2 = aw * aw + aturn
    for i in range(4):
        lx = bhl if i == 0 or i == 3 else -bhl
        ly = bhw if i < 2 else -bhw
        rx, ry = bc * lx - bs * ly, bs * lx + bc * ly
        qx, qy = bx + rx - ax, by + ry - ay  # the corner from A's centre
        gap = nx * qx + ny * qy - ra - margin
        rate = aw * (nx * qy - ny * qx) + nx * (bvx - bw * ry - avx) + ny * (bvy + bw * rx - avy)
        step = min(step, _positive_root(gap, rate, turn2 * (math.hypot(qx, qy) + 1.0) + 2.0 * abs(aw) * speed + acc))
    return step


@nb.njit(cache=True, error_model="numpy")
def first_contact(ek, ekap, epsi, ev, ea, exs, eys, epsis, ess, en, eseg, es0, ex0, ey0, etp, ekb,
                  ok, okap, opsi, ov, oa, oxs, oys, opsis, oss, on, oseg, os0, ox0, oy0, otp, okb,
                  dx, dy, ehl, ehw, ohl, ohw, horizon, side, half_lat):
    """The first predicted time [s] in [0, horizon] at which the footprints overlap, touching
    included (inf: none), to :data:`TOLERANCE_S`. (dx, dy): opponent centre minus ego centre
    now; e*/o*: the two motions (``eseg``/``oseg`` a segment of their recorded paths at or before
    the present one; ``etp, ekb`` / ``otp, okb`` the bounds of their paths' rates). ``side``
    and ``half_lat``: the ego's evasive offset (0: none)."""
    rho_e, rho_o = math.hypot(ehl, ehw), math.hypot(ohl, ohw)
    top_e, top_o = top_speed(ev, ea, horizon), top_speed(ov, oa, horizon)
    lat = half_lat if side != 0.0 else 0.0
    speed = _speed_bound(top_e, etp, ekb, rho_e, lat, horizon) + _speed_bound(top_o, otp, okb, rho_o, 0.0, horizon)
    seg_e, seg_o = eseg, oseg
    tau = 0.0
    for _ in range(MAX_STEPS):
        pex, pey, pe, vex, vey, we, ke, tne, cue, knot_e, seg_e = _state(
            ek, ekap, epsi, ev, ea, exs, eys, epsis, ess, en, es0, ex0, ey0, seg_e, tau, side, half_lat)
        pox, poy, po, vox, voy, wo, ko, tno, cuo, knot_o, seg_o = _state(
            ok, okap, opsi, ov, oa, oxs, oys, opsis, oss, on, os0, ox0, oy0, seg_o, tau, 0.0, 0.0)
        ce, se, co, so = math.cos(pe), math.sin(pe), math.cos(po), math.sin(po)
        cx, cy = dx + pox - pex, dy + poy - pey
        gap, nx, ny, axis = _separation(cx, cy, ce, se, ehl, ehw, co, so, ohl, ohw)
        if gap <= 0.0:
            return tau
        step = gap / speed if speed > 0.0 else INF
        acc = (_accel_bound(ea, top_e, ke, tne, cue, rho_e, lat, horizon)
               + _accel_bound(oa, top_o, ko, tno, cuo, rho_o, 0.0, horizon))
        if axis < 2:  # a face of the ego separates: the opponent's corners against it
            face = _face_step(nx, ny, 0.0, 0.0, vex, vey, we, abs(ea * ke), ehl if axis == 0 else ehw,
                              cx, cy, co, so, ohl, ohw, vox, voy, wo, 0.0, acc, speed)
        else:
            face = _face_step(-nx, -ny, cx, cy, vox, voy, wo, abs(oa * ko), ohl if axis == 2 else ohw,
                              0.0, 0.0, ce, se, ehl, ehw, vex, vey, we, 0.0, acc, speed)
        step = max(step, min(face, knot_e, knot_o))
        tau += max(step, TOLERANCE_S)
        if tau > horizon:
            return INF
    return tau


# -- the tube ----------------------------------------------------------------------------------
@nb.njit(cache=True, inline="always", error_model="numpy")
def _ego_approach(owner_ego, nx, ny, cx, cy, ce, se, ehl, ehw, co, so, ghl, ghw, tx, ty, ke, curve_e, lx, ko, speed, span):
    """(rate, curvature): how fast per metre the ego, driving along its path, can close a gap
    on the separating face (nx, ny) (from the ego to the opponent) found at one step of the
    tube's walk that covers ``span`` [m] of the opponent's path, and a bound on that rate's
    change per metre. ``owner_ego``: the face is the ego's (it turns with the ego), else the
    opponent's (turning by at most ``ko`` [rad/m] along the span)."""
    rate, reach = -INF, 0.0
    for i in range(4):
        lxc = ehl if i == 0 or i == 3 else -ehl
        lyc = ehw if i < 2 else -ehw
        if owner_ego:  # the opponent's corners against the ego's turning face
            qx = cx + co * (ghl if i == 0 or i == 3 else -ghl) - so * (ghw if i < 2 else -ghw)
            qy = cy + so * (ghl if i == 0 or i == 3 else -ghl) + co * (ghw if i < 2 else -ghw)
            rate = max(rate, nx * tx + ny * ty - ke * (nx * qy - ny * qx))
            reach = max(reach, math.hypot(qx, qy))
        else:  # the ego's corners against the opponent's face
            rx, ry = ce * lxc - se * lyc, se * lxc + ce * lyc
            rate = max(rate, nx * (tx - ke * ry) + ny * (ty + ke * rx))
    if owner_ego:
        return rate + abs(ke) * span * speed, ke * ke * (reach + EGO_REACH_M) + 2.0 * abs(ke) * math.hypot(tx, ty) + curve_e
    return rate + abs(ko) * span * lx, curve_e + ke * ke * math.hypot(ehl, ehw)


@nb.njit(cache=True, error_model="numpy")
def _tube_clear(px, py, pe, ehl, ehw, tx, ty, ke, curve_e, lx, knot_e,
                ok, okap, opsi, oxs, oys, opsis, oss, on, oseg, os0, ox0, oy0, otp, okb,
                dx, dy, ghl, ghw, length, floor):
    """(touches, step, closest): whether the ego footprint at (px, py) with heading ``pe``
    touches the tube (the grown footprint, half sizes ``ghl, ghw``, at every length in
    [0, ``length``] of the opponent's path from (dx, dy)), and if not, how far [m] the ego may
    drive along its path before it can: its path's position rate is (tx, ty), heading rate
    ``ke``, turn of the rate ``curve_e``, and ``lx`` bounds how fast any of its points moves per
    metre, those rates hold for ``knot_e`` [m]. ``closest``: the smallest gap [m] seen.

    The opponent's footprint walks its path as in :func:`first_contact` (1 m per unit of
    'time', the ego held still), each step keeping :data:`KEEP` of the present gap as
    clearance, but no more than ``floor`` [m] (where the tube is far, a clearance that would
    not limit the ego's step); the ego's step is the shortest over all the steps that uses up
    no clearance (:func:`_ego_approach`)."""
    rho_g = math.hypot(ghl, ghw)
    ce, se = math.cos(pe), math.sin(pe)
    speed = otp + okb * rho_g
    ego_step = EGO_REACH_M / lx  # (the bound on the ego's turning faces holds while its points move that far)
    closest = INF
    seg = oseg
    sigma = 0.0
    for _ in range(MAX_STEPS):
        pox, poy, po, vox, voy, wo, ko, tno, cuo, knot, seg = _state(
            ok, okap, opsi, 1.0, 0.0, oxs, oys, opsis, oss, on, os0, ox0, oy0, seg, sigma, 0.0, 0.0)
        co, so = math.cos(po), math.sin(po)
        cx, cy = dx + pox - px, dy + poy - py
        gap, nx, ny, axis = _separation(cx, cy, ce, se, ehl, ehw, co, so, ghl, ghw)
        if gap <= 0.0:
            return True, 0.0, 0.0
        closest = min(closest, gap)
        keep = min(KEEP * gap, floor)
        first = (gap - keep) / speed
        acc = _accel_bound(0.0, 1.0, ko, tno, cuo, rho_g, 0.0, 0.0)
        if axis < 2:
            face = _face_step(nx, ny, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, ehl if axis == 0 else ehw,
                              cx, cy, co, so, ghl, ghw, vox, voy, wo, keep, acc, speed)
        else:
            face = _face_step(-nx, -ny, cx, cy, vox, voy, wo, 0.0, ghl if axis == 2 else ghw,
                              0.0, 0.0, ce, se, ehl, ehw, 0.0, 0.0, 0.0, keep, acc, speed)
        face = min(face, knot)
        if face > first:
            rate, curvature = _ego_approach(axis < 2, nx, ny, cx, cy, ce, se, ehl, ehw, co, so, ghl, ghw, tx, ty, ke, curve_e,
                                            lx, ko, speed, face)
            # the second-order bound holds while the ego's rates do; the first-order one anywhere
            ego_step = min(ego_step, max(keep / lx, min(_positive_root(keep, -rate, curvature), knot_e)))
            step = face
        else:
            ego_step = min(ego_step, keep / lx)
            step = first
        if step < TOLERANCE_M:
            step, ego_step = TOLERANCE_M, 0.0
        sigma += step
        if sigma > length:
            return False, ego_step, closest
    return False, 0.0, closest


@nb.njit(cache=True, error_model="numpy")
def tube_x_crash(ek, ekap, epsi, ev, ea, exs, eys, epsis, ess, en, eseg, es0, ex0, ey0, etp, ekb,
                 ok, okap, opsi, ov, oa, oxs, oys, opsis, oss, on, oseg, os0, ox0, oy0, otp, okb,
                 dx, dy, ehl, ehw, ohl, ohw, safety, horizon, limit):
    """x_crash [m] along the ego's predicted path: the first length, up to the distance it
    covers in the horizon and up to ``limit`` [m], at which its footprint touches the tube
    (inf: none there), to :data:`TOLERANCE_M`. The tube is the opponent's footprint grown by ``safety`` [m] on every
    side at every point of its predicted path over the horizon."""
    ghl, ghw = ohl + safety, ohw + safety
    length_o = travel(ov, oa, horizon)
    length_e = travel(ev, ea, horizon)
    lx = etp + ekb * math.hypot(ehl, ehw)
    seg = eseg
    x = 0.0
    floor = INF
    for _ in range(MAX_STEPS):
        px, py, pe, seg = pose_along(ek, ekap, epsi, exs, eys, epsis, ess, en, es0, ex0, ey0, x, seg)
        tx, ty, ke, knot, _ = path_rates(ek, ekap, epsi, exs, eys, epsis, ess, en, es0, x, seg)
        curve = abs(ekap) if ek == ARC else 0.0
        touches, step, closest = _tube_clear(px, py, pe, ehl, ehw, tx, ty, ke, curve, lx, knot - x,
                                             ok, okap, opsi, oxs, oys, opsis, oss, on, oseg, os0, ox0, oy0, otp, okb,
                                             dx, dy, ghl, ghw, length_o, floor)
        if touches:
            return x
        # the clearance the next search needs at most: a share of the smallest gap it can expect
        floor = KEEP * max(closest - lx * step, (1.0 - KEEP) * closest)
        x += max(step, TOLERANCE_M)
        if x > length_e or x > limit:
            return INF
    return x


# -- the kernel's entry points: one step's motions, kept in a small buffer -----------------------
#: Slots of a motion buffer (:func:`step_motions`): the ego's path kind, curvature, acceleration,
#: path segment and path origin, then the opponent's, and its arc length on its path; then the
#: bounds of both paths' rates.
(M_EK, M_EKAP, M_EACC, M_ESEG, M_EX0, M_EY0, M_OK, M_OKAP, M_OACC, M_OSEG, M_OS0, M_OX0, M_OY0,
 M_ETP, M_EKB, M_OTP, M_OKB) = range(17)
N_MOTION = 17


@nb.njit(cache=True, inline="always", error_model="numpy")
def _rate_bounds(kind, kappa, path_tp, path_kb):
    """(tp, kb): bounds of a predicted path's position and heading rates (:func:`_speed_bound`)."""
    if kind == LINE:
        return 1.0, 0.0
    if kind == ARC:
        return 1.0, abs(kappa)
    return path_tp, path_kb


@nb.njit(cache=True, error_model="numpy")
def step_motions(motion, model, window, k, n, dt, s, segment, a_now, kappa, ex_r, ey_r, es_r,
                 ox_r, oy_r, opsi_r, os_r, ov, oa, intent_known, ego_bounds, opp_bounds):
    """Fill ``motion`` (:data:`N_MOTION` floats) with step ``k``'s predicted motions under
    ``model``: ``s``, ``segment`` the ego's arc length and path segment, ``window`` the
    detecting sensor's delay in steps (the opponent's observed turn rate); ``ego_bounds``,
    ``opp_bounds`` the (tp, kb) of the recorded paths (:func:`~.prediction.path_rate_bounds`)."""
    ek, ekap, eacc = ego_motion(model, a_now, kappa)
    okind, okap, oacc = opp_motion(model, ov, oa, observed_yaw_rate(opsi_r, n, k, window, dt), intent_known)
    e_first = segment if ek == PATH else 0
    ex0, ey0 = 0.0, 0.0
    if ek == PATH:
        ex0, ey0, _ = path_start(ex_r, ey_r, es_r, n, s, e_first)
    o_first = (k if k < n else n - 1) if okind == PATH else 0
    os0 = os_r[k] if k < n else os_r[n - 1] + ov * ((k - (n - 1)) * dt)
    ox0, oy0 = 0.0, 0.0
    if okind == PATH:
        ox0, oy0, _ = path_start(ox_r, oy_r, os_r, n, os0, o_first)
    motion[M_EK], motion[M_EKAP], motion[M_EACC], motion[M_ESEG], motion[M_EX0], motion[M_EY0] = ek, ekap, eacc, e_first, ex0, ey0
    motion[M_OK], motion[M_OKAP], motion[M_OACC], motion[M_OSEG] = okind, okap, oacc, o_first
    motion[M_OS0], motion[M_OX0], motion[M_OY0] = os0, ox0, oy0
    motion[M_ETP], motion[M_EKB] = _rate_bounds(ek, ekap, ego_bounds[0], ego_bounds[1])
    motion[M_OTP], motion[M_OKB] = _rate_bounds(okind, okap, opp_bounds[0], opp_bounds[1])


@nb.njit(cache=True, error_model="numpy")
def motion_contact(motion, n, s, epsi, v, ex_r, ey_r, epsi_r, es_r, opsi, ov, ox_r, oy_r, opsi_r, os_r,
                   dx, dy, ehl, ehw, ohl, ohw, horizon, side, half_lat):
    """:func:`first_contact` on the motions of a buffer."""
    m = motion
    return first_contact(int(m[M_EK]), m[M_EKAP], epsi, v, m[M_EACC], ex_r, ey_r, epsi_r, es_r, n, int(m[M_ESEG]), s,
                         m[M_EX0], m[M_EY0], m[M_ETP], m[M_EKB],
                         int(m[M_OK]), m[M_OKAP], opsi, ov, m[M_OACC], ox_r, oy_r, opsi_r, os_r, n, int(m[M_OSEG]), m[M_OS0],
                         m[M_OX0], m[M_OY0], m[M_OTP], m[M_OKB], dx, dy, ehl, ehw, ohl, ohw, horizon, side, half_lat)


@nb.njit(cache=True, error_model="numpy")
def motion_ttc(motion, n, s, epsi, v, ex_r, ey_r, epsi_r, es_r, opsi, ov, ox_r, oy_r, opsi_r, os_r,
               dx, dy, ehl, ehw, ohl, ohw, horizon):
    """The TTC [s] on the motions of a buffer (inf: no overlap within the horizon)."""
    return motion_contact(motion, n, s, epsi, v, ex_r, ey_r, epsi_r, es_r, opsi, ov, ox_r, oy_r, opsi_r, os_r,
                          dx, dy, ehl, ehw, ohl, ohw, horizon, 0.0, 0.0)


@nb.njit(cache=True, error_model="numpy")
def motion_x_crash(motion, n, s, epsi, v, ex_r, ey_r, epsi_r, es_r, opsi, ov, ox_r, oy_r, opsi_r, os_r,
                   dx, dy, ce, se, co, so, ehl, ehw, ohl, ohw, safety, horizon, limit):
    """x_crash [m] on the motions of a buffer: the exact linear entry when both paths are
    straight, else :func:`tube_x_crash` up to ``limit`` [m] (inf: not touched there)."""
    m = motion
    if int(m[M_EK]) == LINE and int(m[M_OK]) == LINE:
        return straight_tube_distance(dx, dy, ce, se, co, so, travel(ov, m[M_OACC], horizon), safety, ehl, ehw, ohl, ohw)
    return tube_x_crash(int(m[M_EK]), m[M_EKAP], epsi, v, m[M_EACC], ex_r, ey_r, epsi_r, es_r, n, int(m[M_ESEG]), s, m[M_EX0],
                        m[M_EY0], m[M_ETP], m[M_EKB], int(m[M_OK]), m[M_OKAP], opsi, ov, m[M_OACC], ox_r, oy_r, opsi_r, os_r,
                        n, int(m[M_OSEG]), m[M_OS0], m[M_OX0], m[M_OY0], m[M_OTP], m[M_OKB],
                        dx, dy, ehl, ehw, ohl, ohw, safety, horizon, limit)


@nb.njit(cache=True, error_model="numpy")
def motion_no_evade(motion, half_accel, n, s, epsi, v, ex_r, ey_r, epsi_r, es_r, opsi, ov, ox_r, oy_r, opsi_r, os_r,
                    dx, dy, ehl, ehw, ohl, ohw, horizon):
    """No time to evade: with either evasive offset (left, right) of 1/2 a_evade tau^2 across
    the ego's predicted path the footprints still overlap within the horizon."""
    for side in (1.0, -1.0):
        if motion_contact(motion, n, s, epsi, v, ex_r, ey_r, epsi_r, es_r, opsi, ov, ox_r, oy_r, opsi_r, os_r,
                          dx, dy, ehl, ehw, ohl, ohw, horizon, side, half_accel) == INF:
            return False
    return True
