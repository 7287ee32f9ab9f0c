"""The batched closed-loop kernel: numba, float64, one thread per (case, configuration) pair.

Same model and same decisions as ``reference.py`` (read its docstring), made of one jitted
function per concept, each a step of :func:`_run_pair`:

- sense: the onboard sensor's visibility (:func:`_onboard_visible`), the V2X channel
  (:func:`_v2x_delivered`) and how long each has known the opponent (:func:`_run_start`);
- predict, TTC and tube (:func:`_evaluate_stage`), stopping distance (``stopping.py``), time to
  evade (:func:`_no_time_to_evade`), on the geometry of ``sat.py`` (separating-axis intervals);
  the prediction models other than ``cv`` on the continuous geometry of ``curved.py``, compiled
  only into the batches that use them (:func:`_run_batch_sampled`);
- plant command and friction cap (``plant.py``), the ego's path (``path.py``);
- the cause summary (``summary.py``: the same fold as the reference's).

The leaf physics (stopping distance, plant, friction cap, channel draws, path) are written once
and called by both engines; the geometry is the kernel's own, so that the reference stays an
oracle. The output row is :data:`~.layout.OUTPUT_FIELDS`. A recording mode
(:func:`record_pair`) also keeps every per-step signal of :data:`~.layout.SIGNALS`, for the few
cases a report shows.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..cases.caseset import CaseSet
from ..cases.model import KIND_CODE, TWO_WHEELERS
from ..errors import ConfigurationError
from ..systems.brakes import Configuration
from ..systems.components import MAX_DELAY_S, MAX_POST_CRASH_S
from ..systems.parameters import SETTINGS
from . import channel
from .curved import N_MOTION, motion_no_evade, motion_ttc, motion_x_crash, step_motions, straight_tube_distance
from .layout import N_OUT, N_SIGNALS, OUTPUT_INDEX, SIGNAL_INDEX, STAGE_NAMES, STAGE_SIGNALS, summary_slot
from .path import path_at
from .plant import (
    N_PLANT,
    P_ACTIVE,
    P_RAMP_START,
    ego_acceleration,
    friction_cap,
    plant_command,
    plant_fire,
    plant_remaining_delay,
)
from .prediction import CTRV, CV, INTENT, MODEL_CODES, path_rate_bounds
from .sat import QUADRATIC_SCRATCH, _linear_entry, _overlap, _quadratic_hits, _sight_blocked, quadratic_hits_into  # noqa: F401  (tests use them here)
from .stopping import stopping_distance
from .summary import (
    C_T_KNOWN,
    C_T_STAR,
    N_SUMMARY,
    fold_steering,
    fold_step,
    needs_tte,
    waits_for_detection,
    write_summary,
)

INF = math.inf
__all__ = ["N_OUT", "STAGE_NAMES", "pack_configuration", "record_pair", "run_kernel"]

# -- the per-configuration global parameter vector (filled by pack_configuration) --------------
GLOBAL_FIELDS: tuple[str, ...] = (
    "dt", "post_crash", "g", "friction_known", "friction_circle", "cos_half_fov", "onboard_range", "mount",
    "recognition", "onboard_steps", "v2x_range", "v2x_ego_antenna", "v2x_opp_antenna", "v2x_two_wheeler_antenna",
    "v2x_steps", "horizon", "evade", "steering_rad", "opp_accel", "pb_detect_onboard", "penetration",
    "message_steps", "track_steps", "pdr_at_range", "seed", "model",
)
(G_DT, G_POST, G_G, G_FRICTION_KNOWN, G_FRICTION_CIRCLE, G_COS_HALF_FOV, G_RANGE, G_MOUNT, G_RECOG, G_ONB_STEPS,
 G_V2X_RANGE, G_V2X_EGO, G_V2X_OPP, G_V2X_TW, G_V2X_STEPS, G_HORIZON, G_EVADE, G_STEER_RAD, G_OPP_ACC, G_PB_ONBOARD,
 G_PENETRATION, G_MSG_STEPS, G_TRACK_STEPS, G_PDR_AT_RANGE, G_SEED, G_MODEL) = range(len(GLOBAL_FIELDS))
N_GLOBAL = len(GLOBAL_FIELDS)

# -- the per-stage parameter table (rows in the order of STAGE_NAMES) ---------------------------
STAGE_FIELDS: tuple[str, ...] = ("fitted", "max_decel", "jerk", "delay", "ttc_threshold", "accel_threshold",
                                 "safety_distance", "use_tte", "use_ttc", "use_ego_accel", "ideal_detection")
S_FITTED, S_MAX, S_JERK, S_DELAY, S_TTC, S_ACC, S_DS, S_TTE, S_USE_TTC, S_USE_ACC, S_IDEAL = range(len(STAGE_FIELDS))
N_STAGE_FIELDS = len(STAGE_FIELDS)

# -- output and signal slots, by name ------------------------------------------------------------
O_AVOIDED, O_T_IMPACT = OUTPUT_INDEX["avoided"], OUTPUT_INDEX["t_impact_s"]
O_EGO_V, O_OPP_V = OUTPUT_INDEX["ego_impact_speed_mps"], OUTPUT_INDEX["opp_impact_speed_mps"]
O_REL_V, O_ANGLE = OUTPUT_INDEX["rel_impact_speed_mps"], OUTPUT_INDEX["impact_angle_deg"]
O_T_FIRE = tuple(OUTPUT_INDEX[f"t_{stage}_s"] for stage in STAGE_NAMES)
O_SUMMARY = tuple(summary_slot(stage, "t_star_s") for stage in STAGE_NAMES)
_SIG = SIGNAL_INDEX
R_T, R_EX, R_EY, R_EPSI, R_EV, R_EA, R_ES = (_SIG[n] for n in ("t", "ego_x", "ego_y", "ego_psi", "ego_v", "ego_a", "ego_s"))
R_CMD, R_DECEL = _SIG["command"], _SIG["decel"]
R_OX, R_OY, R_OPSI, R_OV, R_OA = (_SIG[n] for n in ("opp_x", "opp_y", "opp_psi", "opp_v", "opp_a"))
R_VIS_ONB, R_KNOWN_ONB, R_VIS_V2X, R_KNOWN_V2X = (_SIG[n] for n in ("visible_onboard", "known_onboard", "visible_v2x", "known_v2x"))
R_STAGE = tuple(_SIG[f"{stage}_known"] for stage in STAGE_NAMES)  # first signal of each stage's block
(R_KNOWN, R_PREDICTED, R_TTC, R_TTC_OK, R_X_CRASH, R_X_STOP, R_TTB, R_TTB_OK, R_ACCEL_OK, R_NO_EVADE, R_READY,
 R_ACTIVE) = (i for i, _ in enumerate(STAGE_SIGNALS))

PB = STAGE_NAMES.index("pb")
AEB = STAGE_NAMES.index("aeb")

#: Clearance [m] beyond which an obstruction's bounding box cannot touch a sight line (the
#: rounding of coordinates up to 1e6 m is below 1e-9 m).
BOX_MARGIN = 1e-6

#: Pairs a thread takes at a time from the shared queue of a batch.
SCHEDULE_CHUNK = 4

_TWO_WHEELER_CODES = np.array(sorted(KIND_CODE[k] for k in TWO_WHEELERS), dtype=np.int64)
_EQUIPMENT_SLOT = np.uint64(channel.EQUIPMENT_SLOT)
_uniform = channel.uniform_u64  # the channel draw (tests compare it here)
_stopping_distance = stopping_distance


def _delay_steps(delay_s: float, dt: float) -> int:
    return int(math.ceil(delay_s / dt - 1e-9))


# The kernel's integer limits follow from the settings' bounds: the packed step counts are
# float64 in the global vector and int64 in the loops; both hold them exactly far below 2**53.
_MIN_DT_S = float(SETTINGS["plant.dt_s"].minimum or 0.0)
#: Most steps of a delay (the longest delay at the shortest step).
MAX_DELAY_STEPS = _delay_steps(MAX_DELAY_S, _MIN_DT_S)
#: Most steps after the recorded crash (the longest post-crash time at the shortest step).
MAX_POST_CRASH_STEPS = int(round(MAX_POST_CRASH_S / _MIN_DT_S))


def _checked_steps(name: str, steps: int, most: int) -> int:
    """A step count the kernel packs, refused beyond what the settings' bounds allow (a
    configuration built around the validation, e.g. with ``model_construct``)."""
    if not 0 <= steps <= most:
        raise ConfigurationError(f"{name} gives {steps} steps; the engines take at most {most} (its bounds: `precrash settings`)")
    return steps


def pack_configuration(config: Configuration) -> tuple[np.ndarray, np.ndarray]:
    """The configuration's components as the kernel's (global vector, stage table): every read
    of a configuration by the kernel is here."""
    plant, onboard, v2x, causes = config.plant, config.onboard, config.v2x, config.causes
    dt = plant.dt_s
    g = np.zeros(N_GLOBAL)
    g[G_DT], g[G_POST], g[G_G] = dt, plant.post_crash_s, plant.g_mps2
    _checked_steps("plant.post_crash_s", int(round(plant.post_crash_s / dt)), MAX_POST_CRASH_STEPS)
    g[G_FRICTION_KNOWN], g[G_FRICTION_CIRCLE] = float(plant.friction_known), float(plant.friction_circle)
    g[G_COS_HALF_FOV] = math.cos(math.radians(onboard.fov_deg) / 2.0)
    g[G_RANGE], g[G_MOUNT], g[G_RECOG] = onboard.range_m, onboard.mount_m, onboard.recognition_frac
    g[G_ONB_STEPS] = _checked_steps("onboard.delay_s", _delay_steps(onboard.delay_s, dt), MAX_DELAY_STEPS)
    g[G_V2X_RANGE], g[G_V2X_EGO] = v2x.range_m, v2x.ego_antenna_frac
    g[G_V2X_OPP], g[G_V2X_TW] = v2x.opp_antenna_frac, v2x.two_wheeler_antenna_frac
    g[G_V2X_STEPS] = _checked_steps("v2x.delay_s", _delay_steps(v2x.delay_s, dt), MAX_DELAY_STEPS)
    g[G_HORIZON], g[G_EVADE] = config.prediction.horizon_s, config.evasion.lat_accel_mps2
    g[G_STEER_RAD], g[G_OPP_ACC] = math.radians(causes.steering_threshold_deg), causes.opp_accel_threshold_mps2
    g[G_PB_ONBOARD] = float(config.pb.detect == "v2x+onboard")
    g[G_PENETRATION], g[G_PDR_AT_RANGE], g[G_SEED] = v2x.penetration_rate, v2x.pdr_at_range, float(v2x.seed)
    g[G_MSG_STEPS] = max(1, int(round(v2x.message_interval_s / dt)))
    g[G_TRACK_STEPS] = g[G_MSG_STEPS] + int(round(v2x.track_timeout_s / dt))
    g[G_MODEL] = MODEL_CODES[config.prediction.model]
    stages = np.zeros((len(STAGE_NAMES), N_STAGE_FIELDS))
    for row, name in enumerate(STAGE_NAMES):  # each stage's component and whether it is fitted
        stage, fitted = getattr(config, name), getattr(config, f"has_{name}")
        stages[row] = (float(fitted), stage.max_decel_mps2, stage.jerk_mps3, stage.delay_s, stage.ttc_threshold_s,
                       stage.ego_accel_threshold_mps2, stage.safety_distance_m, float(stage.use_tte),
                       float(stage.use_ttc), float(stage.use_ego_accel), float(stage.ideal_detection))
    return g, stages


# ---------------------------------------------------------------------------------------------
# sense
# ---------------------------------------------------------------------------------------------
@nb.njit(cache=True, inline="always", error_model="numpy")
def _onboard_visible(g, dx, dy, ce, se, co, so, ehl, ohl, ol, ex, ey, verts, boxes, vertex_offsets, p_first, p_last):
    """Whether the opponent's point of recognition is visible to the onboard set: in range,
    in the cone, no obstruction on the sight line. Ego-centred: (dx, dy) is the opponent's
    centre minus the ego's, (ex, ey) the ego's centre (to move the obstructions)."""
    mx = (ehl - g[G_MOUNT]) * ce
    my = (ehl - g[G_MOUNT]) * se
    rx = dx + (ohl - g[G_RECOG] * ol) * co
    ry = dy + (ohl - g[G_RECOG] * ol) * so
    vx, vy = rx - mx, ry - my
    dist = math.hypot(vx, vy)
    if not (dist <= g[G_RANGE] and (dist == 0.0 or (ce * vx + se * vy) / dist >= g[G_COS_HALF_FOV])):
        return False
    lo_x, hi_x, lo_y, hi_y = min(mx, rx) + ex, max(mx, rx) + ex, min(my, ry) + ey, max(my, ry) + ey
    for poly in range(p_first, p_last):
        # an obstruction whose bounding box is clear of the sight line's by far more than the
        # rounding of either cannot block it: the exact test is skipped, its answer unchanged
        if (hi_x + BOX_MARGIN < boxes[poly, 0] or lo_x - BOX_MARGIN > boxes[poly, 1]
                or hi_y + BOX_MARGIN < boxes[poly, 2] or lo_y - BOX_MARGIN > boxes[poly, 3]):
            continue
        if _sight_blocked(mx, my, rx, ry, verts, vertex_offsets[poly], vertex_offsets[poly + 1], ex, ey):
            return False
    return True


@nb.njit(cache=True, inline="always", error_model="numpy")
def _v2x_delivered(g, k, dx, dy, ce, se, co, so, ehl, el, ohl, ol, opp_antenna, equipped, seed, key):
    """Whether the opponent's message of step k arrives (only at message slots)."""
    msg_steps = int(g[G_MSG_STEPS])
    if k % msg_steps != 0 or not equipped:
        return False
    aex = (ehl - g[G_V2X_EGO] * el) * ce
    aey = (ehl - g[G_V2X_EGO] * el) * se
    aox = dx + (ohl - opp_antenna * ol) * co
    aoy = dy + (ohl - opp_antenna * ol) * so
    ratio = channel.delivery_ratio(math.hypot(aox - aex, aoy - aey), g[G_V2X_RANGE], g[G_PDR_AT_RANGE])
    return _uniform(seed, key, np.uint64(k // msg_steps)) < ratio


@nb.njit(cache=True, inline="always", error_model="numpy")
def _run_start(run, k, visible):
    """The step at which the present unbroken run of visibility began (-1: not visible)."""
    if not visible:
        return -1
    return k if run < 0 else run


# ---------------------------------------------------------------------------------------------
# predict, TTC, tube, stopping distance, time to evade
# ---------------------------------------------------------------------------------------------
@nb.njit(cache=True, inline="always", error_model="numpy")
def _no_time_to_evade(g, dx, dy, wx, wy, ce, se, co, so, ehl, ehw, ohl, ohw, scratch):
    """Neither an evasive offset of 1/2 a_evade tau^2 to the left nor to the right avoids the
    predicted overlap within the horizon (``scratch``: a buffer of QUADRATIC_SCRATCH floats)."""
    half = 0.5 * g[G_EVADE]
    horizon = g[G_HORIZON]
    return quadratic_hits_into(dx, dy, wx, wy, half * se, -half * ce, ce, se, ehl, ehw, co, so, ohl, ohw, horizon, scratch) \
        and quadratic_hits_into(dx, dy, wx, wy, -half * se, half * ce, ce, se, ehl, ehw, co, so, ohl, ohw, horizon, scratch)


@nb.njit(cache=True, inline="always", error_model="numpy")
def _time_to_collision(g, dx, dy, ce, se, co, so, ehl, ehw, ohl, ohw, v, ov):
    """The predicted TTC [s] with the opponent's true state (inf: no crash within the horizon).
    The same for every stage: computed once per step."""
    wx, wy = ov * co - v * ce, ov * so - v * se
    return _linear_entry(dx, dy, wx, wy, ce, se, ehl, ehw, co, so, ohl, ohw, g[G_HORIZON])


@nb.njit(cache=True, inline="always", error_model="numpy")
def _accel_ok(st, stage, a_now):
    """The ego-acceleration condition of stage ``stage`` (always true where it is switched off)."""
    return st[stage, S_USE_ACC] < 0.5 or a_now <= st[stage, S_ACC]


@nb.njit(cache=True, inline="always", error_model="numpy")
def _x_stop(g, st, stage, v, plant, t, command, g_mu):
    """x_stop [m] of stage ``stage`` from the present speed and brake level (as :func:`_evaluate_stage`)."""
    plan = st[stage, S_MAX]
    level = command
    if g[G_FRICTION_KNOWN] > 0.5:
        plan = min(plan, g_mu)
        level = min(level, g_mu)
    return stopping_distance(v, plant_remaining_delay(plant, t, st[stage, S_DELAY]), level, plan, st[stage, S_JERK])


@nb.njit(cache=True, inline="always", error_model="numpy")
def _evaluate_stage(g, st, stage, ttc, x_crash, v, plant, t, command, a_now, g_mu):
    """Stage ``stage``'s trigger conditions but Detection and TTE, from the step's TTC [s] and
    x_crash [m] (with the stage's safety distance): (predicted, TTC ok, x_stop, TTB ok,
    acceleration ok). ``command``: the plant's commanded deceleration at t [m/s^2]."""
    predicted = ttc < INF
    ttc_ok = predicted and (st[stage, S_USE_TTC] < 0.5 or ttc <= st[stage, S_TTC])
    x_stop = _x_stop(g, st, stage, v, plant, t, command, g_mu)
    ttb_ok = v > 0.0 and x_crash - x_stop <= 0.0
    accel_ok = _accel_ok(st, stage, a_now)
    return predicted, ttc_ok, x_stop, ttb_ok, accel_ok


# ---------------------------------------------------------------------------------------------
# one (case, configuration) pair
# ---------------------------------------------------------------------------------------------
@nb.njit(cache=True, inline="always", error_model="numpy")
def _record_states(rec, k, t, ex, ey, epsi, v, s, ox, oy, opsi, ov, oa):
    rec[k, R_T], rec[k, R_EX], rec[k, R_EY], rec[k, R_EPSI], rec[k, R_EV], rec[k, R_ES] = t, ex, ey, epsi, v, s
    rec[k, R_OX], rec[k, R_OY], rec[k, R_OPSI], rec[k, R_OV], rec[k, R_OA] = ox, oy, opsi, ov, oa


@nb.njit(cache=True, error_model="numpy")
def _run_pair(g, st, key, t0, n, k_contact, ex_r, ey_r, epsi_r, ev_r, ea_r, es_r, ox_r, oy_r, opsi_r, ov_r, oa_r, os_r,
              el, ew, ol, ow, two_wheeler, mu, p_first, p_last, vertex_offsets, verts, boxes, out, psi_hist, record, sampled,
              rec):
    """Simulate one pair into ``out`` (an output row); with ``record``, every signal into ``rec``
    (steps x signals, rows up to the last step). Returns the number of steps run.

    ``record`` is compiled as a constant (one specialisation each way): the batch version carries
    none of the recording code. ``sampled`` is ``None`` where every configuration predicts with
    ``cv``, else ``True``: numba drops the branches of a test ``sampled is None`` by the argument's
    type before it types their calls, so the ``cv`` specialisations neither carry nor compile the
    sampled predictions (a constant ``False`` would only be folded after every call was compiled:
    the sampled geometry took 10 of the 23 s of compiling the ``cv`` batch kernel)."""
    nb.literally(record)
    dt = g[G_DT]
    circle = g[G_FRICTION_CIRCLE] > 0.5
    gravity = g[G_G]
    g_mu = mu * gravity
    k_last = k_contact + int(round(g[G_POST] / dt))
    opp_antenna = g[G_V2X_TW] if two_wheeler else g[G_V2X_OPP]
    steps_onb = int(g[G_ONB_STEPS])
    steps_v2x = int(g[G_V2X_STEPS])
    track_steps = int(g[G_TRACK_STEPS])
    ehl, ehw, ohl, ohw = el / 2.0, ew / 2.0, ol / 2.0, ow / 2.0
    n_stages = st.shape[0]

    plant = np.zeros(N_PLANT)
    plant[P_RAMP_START] = INF
    fired = np.full(n_stages, INF)
    summary = np.empty((n_stages, N_SUMMARY))
    summary[:, :] = INF
    summary[:, N_SUMMARY - 2:] = 0.0  # the two flags
    run_onb = -1
    run_v2x = -1
    seed = np.uint64(int(g[G_SEED]))
    equipped = _uniform(seed, key, _EQUIPMENT_SLOT) < g[G_PENETRATION]
    last_delivered = -1
    following = True  # the ego replays its recording until a stage is active or it ends
    stopped = False
    s = es_r[0]
    v = ev_r[0]
    idx = 0  # path segment
    k_impact = -1
    for i in range(N_OUT):
        out[i] = np.nan
    out[O_AVOIDED] = 1.0
    out[O_EGO_V] = 0.0
    out[O_OPP_V] = 0.0
    out[O_REL_V] = 0.0
    ready = np.zeros(n_stages, dtype=np.bool_)
    scratch = np.empty(QUADRATIC_SCRATCH)
    k_end = k_last
    aeb_fitted = st[AEB, S_FITTED] > 0.5
    pb_fitted = st[PB, S_FITTED] > 0.5
    uses_onboard = record or aeb_fitted or (pb_fitted and g[G_PB_ONBOARD] > 0.5)
    model = CV if sampled is None else int(g[G_MODEL])
    uses_v2x = record or pb_fitted or model == INTENT  # intent: the opponent's path arrives over V2X
    motion = np.zeros(N_MOTION)  # the predicted motions of a model other than cv (set per step, see the stage loop)
    ego_bounds = np.ones(2)  # the bounds of the recorded paths' rates (curved.step_motions)
    opp_bounds = np.ones(2)
    if sampled is not None:  # (pruned from the cv specialisations by the argument's type)
        if model != CV:
            ego_bounds[0], ego_bounds[1] = path_rate_bounds(ex_r, ey_r, epsi_r, es_r, n)
            opp_bounds[0], opp_bounds[1] = path_rate_bounds(ox_r, oy_r, opsi_r, os_r, n)

    for k in range(k_last + 1):
        t = k * dt  # the run's own clock; reported times are t0 + t
        # -- ego state (recording, or re-timed along the path) ------------------------------------
        if following:
            s = es_r[k]
            v = ev_r[k]
        path_x, path_y, path_psi, kappa, idx = path_at(ex_r, ey_r, epsi_r, es_r, n, s, idx)
        if following:
            ex, ey, epsi = ex_r[k], ey_r[k], epsi_r[k]
        else:
            ex, ey, epsi = path_x, path_y, path_psi
        psi_hist[k] = epsi
        # -- opponent: recording, then straight on ----------------------------------------------
        if k < n:
            ox, oy, opsi, ov, oa = ox_r[k], oy_r[k], opsi_r[k], ov_r[k], oa_r[k]
        else:
            past = (k - (n - 1)) * dt
            opsi, ov, oa = opsi_r[n - 1], ov_r[n - 1], 0.0
            ox = ox_r[n - 1] + ov * past * math.cos(opsi)
            oy = oy_r[n - 1] + ov * past * math.sin(opsi)
        ce, se = math.cos(epsi), math.sin(epsi)
        co, so = math.cos(opsi), math.sin(opsi)
        dx, dy = ox - ex, oy - ey  # ego-centred from here on

        # -- collision ----------------------------------------------------------------------------
        if _overlap(dx, dy, ce, se, ehl, ehw, co, so, ohl, ohw):
            k_impact = k
            k_end = k
            out[O_AVOIDED] = 0.0
            out[O_T_IMPACT] = t0 + t
            out[O_EGO_V] = v
            out[O_OPP_V] = ov
            out[O_REL_V] = math.hypot(v * ce - ov * co, v * se - ov * so)
            out[O_ANGLE] = math.degrees(math.atan2(math.sin(opsi - epsi), math.cos(opsi - epsi)))
            if record:  # the impact step: states only, nothing is evaluated
                rec[k, :] = 0.0
                _record_states(rec, k, t0 + t, ex, ey, epsi, v, s, ox, oy, opsi, ov, oa)
                rec[k, R_EA], rec[k, R_CMD], rec[k, R_DECEL] = np.nan, np.nan, np.nan
                for stage in range(n_stages):
                    rec[k, R_STAGE[stage] + R_TTC] = INF
                    rec[k, R_STAGE[stage] + R_X_CRASH] = INF
                    rec[k, R_STAGE[stage] + R_X_STOP] = np.nan
                    rec[k, R_STAGE[stage] + R_TTB] = np.nan
            break

        # -- sense (only with the sensors a fitted stage uses) ----------------------------------
        visible_onb = uses_onboard and _onboard_visible(g, dx, dy, ce, se, co, so, ehl, ohl, ol, ex, ey, verts, boxes,
                                                        vertex_offsets, p_first, p_last)
        run_onb = _run_start(run_onb, k, visible_onb)
        if uses_v2x and _v2x_delivered(g, k, dx, dy, ce, se, co, so, ehl, el, ohl, ol, opp_antenna, equipped, seed, key):
            last_delivered = k
        visible_v2x = last_delivered >= 0 and k - last_delivered < track_steps
        run_v2x = _run_start(run_v2x, k, visible_v2x)
        known_onb = run_onb >= 0 and k - run_onb >= steps_onb
        known_v2x = run_v2x >= 0 and k - run_v2x >= steps_v2x

        # -- the ego's acceleration now -----------------------------------------------------------
        a_drv = ea_r[k] if k < n else 0.0
        active = plant[P_ACTIVE] > 0.5
        command_now = plant_command(plant, t)
        if stopped:
            a_now = 0.0
        else:
            a_now = ego_acceleration(a_drv, friction_cap(command_now, mu, gravity, circle, v, kappa), active)

        # -- stages, each on the state before this step's activations -------------------------------
        ttc = -1.0  # not computed yet this step
        tube_safety = -1.0  # the safety distance x_crash was computed with (-1: none yet)
        tube_limit = INF  # and how far along the ego's path it was searched
        x_crash = INF
        motion_key = 0  # which stage's motions ttc and x_crash are of (0: none yet; sampled models)
        for stage in range(n_stages):
            ready[stage] = False
            if st[stage, S_FITTED] < 0.5:
                continue
            if st[stage, S_IDEAL] > 0.5:  # seen from the first step: known once the sensor's delay has passed
                if stage == PB:
                    known = k >= steps_v2x or (g[G_PB_ONBOARD] > 0.5 and k >= steps_onb)
                else:
                    known = k >= steps_onb
            elif stage == PB:
                known = known_v2x or (g[G_PB_ONBOARD] > 0.5 and known_onb)
            else:
                known = known_onb
            done = fired[stage] < INF
            # fired: the summary is complete; stopped for good without t*: t* needs TTB <= 0, which
            # needs speed, so no first time can follow. Either way only the Opponent-acceleration flag moves
            if (done or (stopped and summary[stage, C_T_STAR] == INF)) and not record:
                if known and abs(oa) > g[G_OPP_ACC]:
                    summary[stage, N_SUMMARY - 1] = 1.0
                if known and summary[stage, C_T_KNOWN] == INF:
                    summary[stage, C_T_KNOWN] = t
                continue
            if not known and not record and waits_for_detection(summary, stage, st[stage, S_TTE] > 0.5):
                continue
            if sampled is None or model == CV:
                if ttc < 0.0:
                    ttc = _time_to_collision(g, dx, dy, ce, se, co, so, ehl, ehw, ohl, ohw, v, ov)
                if ttc < INF or record:  # without a predicted crash, x_crash and the TTB decide nothing
                    if st[stage, S_DS] != tube_safety:
                        tube_safety = st[stage, S_DS]
                        x_crash = straight_tube_distance(dx, dy, ce, se, co, so, ov * g[G_HORIZON], tube_safety, ehl, ehw, ohl, ohw)
            else:
                # the motions of this step; with ctrv the opponent's turn rate is as the stage's own
                # sensor has seen it, so stages with different delays predict differently
                window = (steps_v2x if stage == PB else steps_onb) if model == CTRV else 0
                if window + 1 != motion_key:
                    motion_key = window + 1
                    step_motions(motion, model, window, k, n, dt, s, idx, a_now, kappa, ex_r, ey_r, es_r,
                                 ox_r, oy_r, opsi_r, os_r, ov, oa, visible_v2x, ego_bounds, opp_bounds)
                    ttc = motion_ttc(motion, n, s, epsi, v, ex_r, ey_r, epsi_r, es_r, opsi, ov, ox_r, oy_r, opsi_r, os_r,
                                     dx, dy, ehl, ehw, ohl, ohw, g[G_HORIZON])
                    tube_safety = -1.0
                    x_crash = INF
                # only whether x_crash <= x_stop decides (TTB): the tube is searched up to x_stop (all of it
                # when recording); a search that found it, or found nothing up to a longer limit, holds
                limit = INF if record else _x_stop(g, st, stage, v, plant, t, command_now, g_mu)
                if ttc < INF and (st[stage, S_DS] != tube_safety or (x_crash == INF and limit > tube_limit)):
                    tube_safety, tube_limit = st[stage, S_DS], limit
                    x_crash = motion_x_crash(motion, n, s, epsi, v, ex_r, ey_r, epsi_r, es_r, opsi, ov, ox_r, oy_r, opsi_r,
                                             os_r, dx, dy, ce, se, co, so, ehl, ehw, ohl, ohw, tube_safety, g[G_HORIZON], limit)
            if ttc < INF or record:
                predicted, ttc_ok, x_stop, ttb_ok, accel_ok = _evaluate_stage(
                    g, st, stage, ttc, x_crash, v, plant, t, command_now, a_now, g_mu)
            else:
                predicted, ttc_ok, x_stop, ttb_ok, accel_ok = False, False, INF, False, _accel_ok(st, stage, a_now)
            use_tte = st[stage, S_TTE] > 0.5
            others_ok = predicted and ttc_ok and ttb_ok and accel_ok
            no_evade = False
            if (record and use_tte) or needs_tte(summary, stage, use_tte, known, others_ok, predicted and ttb_ok):
                if sampled is None or model == CV:
                    wx, wy = ov * co - v * ce, ov * so - v * se
                    no_evade = _no_time_to_evade(g, dx, dy, wx, wy, ce, se, co, so, ehl, ehw, ohl, ohw, scratch)
                else:
                    no_evade = motion_no_evade(motion, 0.5 * g[G_EVADE], n, s, epsi, v, ex_r, ey_r, epsi_r, es_r, opsi, ov,
                                               ox_r, oy_r, opsi_r, os_r, dx, dy, ehl, ehw, ohl, ohw, g[G_HORIZON])
            fold_step(summary, stage, t, done, known, abs(oa) > g[G_OPP_ACC], predicted, ttb_ok, ttc_ok, accel_ok,
                      use_tte, no_evade)
            ready[stage] = known and others_ok and (no_evade or not use_tte) and not done
            if record:
                r = R_STAGE[stage]
                rec[k, r + R_KNOWN], rec[k, r + R_PREDICTED], rec[k, r + R_TTC] = known, predicted, ttc
                rec[k, r + R_TTC_OK], rec[k, r + R_X_CRASH], rec[k, r + R_X_STOP] = ttc_ok, x_crash, x_stop
                rec[k, r + R_TTB] = (x_crash - x_stop) / v if v > 0.0 else INF
                rec[k, r + R_TTB_OK], rec[k, r + R_ACCEL_OK], rec[k, r + R_NO_EVADE] = ttb_ok, accel_ok, no_evade and use_tte
                rec[k, r + R_READY] = others_ok and (no_evade or not use_tte)
                rec[k, r + R_ACTIVE] = done or ready[stage]
        for stage in range(n_stages):
            if ready[stage]:
                fired[stage] = t
                plant_fire(plant, t, st[stage, S_MAX], st[stage, S_JERK], st[stage, S_DELAY])
        if record:
            _record_states(rec, k, t0 + t, ex, ey, epsi, v, s, ox, oy, opsi, ov, oa)
            command = plant_command(plant, t)
            rec[k, R_EA], rec[k, R_CMD] = a_now, command
            rec[k, R_DECEL] = friction_cap(command, mu, gravity, circle, v, kappa)
            rec[k, R_VIS_ONB], rec[k, R_KNOWN_ONB] = visible_onb, known_onb
            rec[k, R_VIS_V2X], rec[k, R_KNOWN_V2X] = visible_v2x, known_v2x

        # -- plant and ego motion over [t_k, t_k+1] ---------------------------------------------------
        active = plant[P_ACTIVE] > 0.5
        if following and (active or k >= n - 1):
            following = False
        if following or stopped:
            continue
        decel = friction_cap(plant_command(plant, t + dt / 2.0), mu, gravity, circle, v, kappa)
        a = ego_acceleration(a_drv, decel, active)
        v_next = v + a * dt
        if v_next <= 0.0 and a < 0.0:
            s += v * v / (-2.0 * a)
            v = 0.0
            stopped = active
        else:
            s += v * dt + 0.5 * a * dt * dt
            v = v_next if v_next > 0.0 else 0.0

    for stage in range(n_stages):
        out[O_T_FIRE[stage]] = t0 + fired[stage] if fired[stage] < INF else np.nan
        fitted = st[stage, S_FITTED] > 0.5
        if k_impact >= 0 and fitted:
            if k_impact < n:
                fold_steering(summary, stage, psi_hist, opsi_r, k_impact, st[stage, S_TTC], dt, g[G_STEER_RAD])
            else:  # past the recording the opponent keeps its last heading
                opp_psi = np.empty(k_impact + 1)
                for k in range(k_impact + 1):
                    opp_psi[k] = opsi_r[k] if k < n else opsi_r[n - 1]
                fold_steering(summary, stage, psi_hist, opp_psi, k_impact, st[stage, S_TTC], dt, g[G_STEER_RAD])
        write_summary(out, O_SUMMARY[stage], summary, stage, t0, fitted)
    return k_end + 1


@nb.njit(cache=True, error_model="numpy")
def _record_one(g, st, key, t0, n, k_contact, ex_r, ey_r, epsi_r, ev_r, ea_r, es_r, ox_r, oy_r, opsi_r, ov_r, oa_r, os_r,
                el, ew, ol, ow, two_wheeler, mu, p_first, p_last, vertex_offsets, verts, boxes, out, psi_hist, rec):
    """:func:`_run_pair` in recording mode (``cv``), called from compiled code: the constants are
    then resolved once, when this is compiled (and cached), not at every call from Python."""
    return _run_pair(g, st, key, t0, n, k_contact, ex_r, ey_r, epsi_r, ev_r, ea_r, es_r, ox_r, oy_r, opsi_r, ov_r, oa_r, os_r,
                     el, ew, ol, ow, two_wheeler, mu, p_first, p_last, vertex_offsets, verts, boxes, out, psi_hist, True, None, rec)


@nb.njit(cache=True, error_model="numpy")
def _record_one_sampled(g, st, key, t0, n, k_contact, ex_r, ey_r, epsi_r, ev_r, ea_r, es_r, ox_r, oy_r, opsi_r, ov_r, oa_r,
                        os_r, el, ew, ol, ow, two_wheeler, mu, p_first, p_last, vertex_offsets, verts, boxes, out, psi_hist, rec):
    """:func:`_record_one` for any prediction model."""
    return _run_pair(g, st, key, t0, n, k_contact, ex_r, ey_r, epsi_r, ev_r, ea_r, es_r, ox_r, oy_r, opsi_r, ov_r, oa_r, os_r,
                     el, ew, ol, ow, two_wheeler, mu, p_first, p_last, vertex_offsets, verts, boxes, out, psi_hist, True, True, rec)


@nb.njit(cache=True, inline="always", error_model="numpy")
def _batch_width(globals_, ex):
    """Steps a run of the batch can take at most (the longest recording plus the post-crash time)."""
    post_steps_max = 0
    for c in range(globals_.shape[0]):
        steps = int(round(globals_[c, G_POST] / globals_[c, G_DT]))
        if steps > post_steps_max:
            post_steps_max = steps
    return ex.shape[1] + post_steps_max + 2


@nb.njit(cache=True, parallel=True, error_model="numpy")
def _run_batch(globals_, stages, pair_case, pair_config, keys, t0, n_samples, k_contact,
               ex, ey, epsi, ev, ea, es, ox, oy, opsi, ov, oa, opp_s,
               el, ew, ol, ow, two_wheeler, mu, poly_offsets, vertex_offsets, verts, boxes, out):
    """Every pair of a batch whose configurations all predict with ``cv``."""
    width = _batch_width(globals_, ex)
    no_record = np.empty((1, N_SIGNALS))
    for p in nb.prange(pair_case.shape[0]):
        i = pair_case[p]
        c = pair_config[p]
        psi_hist = np.empty(width)
        _run_pair(globals_[c], stages[c], keys[i], t0[i], n_samples[i], k_contact[i],
                  ex[i], ey[i], epsi[i], ev[i], ea[i], es[i], ox[i], oy[i], opsi[i], ov[i], oa[i], opp_s[i],
                  el[i], ew[i], ol[i], ow[i], two_wheeler[i], mu[i],
                  poly_offsets[i], poly_offsets[i + 1], vertex_offsets, verts, boxes, out[p], psi_hist, False, None, no_record)


@nb.njit(cache=True, parallel=True, error_model="numpy")
def _run_batch_sampled(globals_, stages, pair_case, pair_config, keys, t0, n_samples, k_contact,
                       ex, ey, epsi, ev, ea, es, ox, oy, opsi, ov, oa, opp_s,
                       el, ew, ol, ow, two_wheeler, mu, poly_offsets, vertex_offsets, verts, boxes, out):
    """:func:`_run_batch` for batches with other prediction models (compiled only when used)."""
    width = _batch_width(globals_, ex)
    no_record = np.empty((1, N_SIGNALS))
    for p in nb.prange(pair_case.shape[0]):
        i = pair_case[p]
        c = pair_config[p]
        psi_hist = np.empty(width)
        _run_pair(globals_[c], stages[c], keys[i], t0[i], n_samples[i], k_contact[i],
                  ex[i], ey[i], epsi[i], ev[i], ea[i], es[i], ox[i], oy[i], opsi[i], ov[i], oa[i], opp_s[i],
                  el[i], ew[i], ol[i], ow[i], two_wheeler[i], mu[i],
                  poly_offsets[i], poly_offsets[i + 1], vertex_offsets, verts, boxes, out[p], psi_hist, False, True, no_record)


def _case_arrays(cases: CaseSet) -> dict:
    """The case set's arrays in one layout and dtype each, whatever the caller built: one
    compiled specialisation of the kernel."""
    floats = ("t0", "ego_x", "ego_y", "ego_psi", "ego_v", "ego_a", "ego_s", "opp_x", "opp_y", "opp_psi", "opp_v",
              "opp_a", "opp_s", "ego_length", "ego_width", "opp_length", "opp_width", "mu")
    arrays = {name: np.ascontiguousarray(getattr(cases, name), dtype=np.float64) for name in floats}
    for name in ("n_samples", "k_contact", "poly_offsets", "vertex_offsets"):
        arrays[name] = np.ascontiguousarray(getattr(cases, name), dtype=np.int64)
    arrays["keys"] = np.ascontiguousarray(cases.case_keys, dtype=np.uint64)
    arrays["two_wheeler"] = np.ascontiguousarray(np.isin(cases.opp_kind, _TWO_WHEELER_CODES))
    arrays["verts"] = np.ascontiguousarray(cases.vertices, dtype=np.float64).reshape(-1, 2)
    arrays["boxes"] = _bounding_boxes(arrays["verts"], arrays["vertex_offsets"])
    return arrays


def _bounding_boxes(verts: np.ndarray, vertex_offsets: np.ndarray) -> np.ndarray:
    """(n_polygons, 4): x_min, x_max, y_min, y_max [m] of each obstruction polygon; a polygon
    without vertices gets an empty box (it blocks nothing)."""
    n_polys = len(vertex_offsets) - 1
    boxes = np.empty((max(n_polys, 0), 4))
    boxes[:, 0::2] = INF
    boxes[:, 1::2] = -INF
    filled = np.flatnonzero(np.diff(vertex_offsets) > 0)
    if len(filled):
        starts = vertex_offsets[filled]
        for column, (axis, reduce) in enumerate(((0, np.minimum), (0, np.maximum), (1, np.minimum), (1, np.maximum))):
            # reduceat over the filled polygons' starts: each segment runs to the next start, so
            # the empty polygons between them (no vertices) add nothing
            boxes[filled, column] = reduce.reduceat(verts[:, axis], starts)[: len(filled)]
    return boxes


def _check_grid(cases: CaseSet, configs: list[Configuration]) -> None:
    for config in configs:
        if abs(config.plant.dt_s - cases.dt) > 1e-12:
            raise ValueError(f"case set grid {cases.dt} s differs from plant.dt_s {config.plant.dt_s} s")


def run_kernel(cases: CaseSet, configs: list[Configuration], pair_case: np.ndarray, pair_config: np.ndarray) -> np.ndarray:
    """Simulate the given (case index, configuration index) pairs; returns (n_pairs, N_OUT)."""
    _check_grid(cases, configs)
    packed = [pack_configuration(c) for c in configs]
    globals_ = np.ascontiguousarray(np.stack([p[0] for p in packed]))
    stages = np.ascontiguousarray(np.stack([p[1] for p in packed]))
    out = np.empty((pair_case.shape[0], N_OUT))
    a = _case_arrays(cases)
    # dynamic scheduling in small chunks: runs end at very different steps (an avoided run
    # goes on to t_c + 3 s, a crash stops at the impact), so equal static shares are unequal work
    batch = _run_batch if (globals_[:, G_MODEL] == CV).all() else _run_batch_sampled
    with nb.parallel_chunksize(SCHEDULE_CHUNK):
        batch(globals_, stages, np.ascontiguousarray(pair_case, dtype=np.int64),
                   np.ascontiguousarray(pair_config, dtype=np.int64), a["keys"], a["t0"], a["n_samples"], a["k_contact"],
                   a["ego_x"], a["ego_y"], a["ego_psi"], a["ego_v"], a["ego_a"], a["ego_s"],
                   a["opp_x"], a["opp_y"], a["opp_psi"], a["opp_v"], a["opp_a"], a["opp_s"],
                   a["ego_length"], a["ego_width"], a["opp_length"], a["opp_width"], a["two_wheeler"], a["mu"],
                   a["poly_offsets"], a["vertex_offsets"], a["verts"], a["boxes"], out)
    return out


def record_pair(cases: CaseSet, i: int, config: Configuration) -> tuple[np.ndarray, np.ndarray]:
    """Run case ``i`` with ``config`` in recording mode: (output row, signals).

    The signals are (steps run, N_SIGNALS), columns :data:`~.layout.SIGNALS`; the output row
    is the one :func:`run_kernel` gives for the same pair (the same code path).
    """
    _check_grid(cases, [config])
    g, st = pack_configuration(config)
    a = _case_arrays(cases.subset([i]))
    width = a["ego_x"].shape[1] + int(round(g[G_POST] / g[G_DT])) + 2
    out = np.empty(N_OUT)
    rec = np.zeros((width, N_SIGNALS))
    record = _record_one if g[G_MODEL] == CV else _record_one_sampled
    steps = record(g, st, a["keys"][0], a["t0"][0], a["n_samples"][0], a["k_contact"][0],
                      a["ego_x"][0], a["ego_y"][0], a["ego_psi"][0], a["ego_v"][0], a["ego_a"][0], a["ego_s"][0],
                      a["opp_x"][0], a["opp_y"][0], a["opp_psi"][0], a["opp_v"][0], a["opp_a"][0], a["opp_s"][0],
                      a["ego_length"][0], a["ego_width"][0], a["opp_length"][0], a["opp_width"][0],
                      a["two_wheeler"][0], a["mu"][0], a["poly_offsets"][0], a["poly_offsets"][1],
                      a["vertex_offsets"], a["verts"], a["boxes"], out, np.empty(width), rec)
    return out, rec[:steps]
