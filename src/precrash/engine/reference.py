"""The reference implementation of the closed-loop model: plain, step by step, the oracle.

It follows MODEL.md sections 2 to 5 in its own words, one case at a time, and records every
per-step signal (``record=True``) that the crash-cause analysis and the plots need. It is
slow on purpose: the batched kernel (``kernel.py``) must agree with it, and tests hold them
equal.

Decisions where MODEL.md leaves a detail open (the kernel makes the same ones):

- At step k the footprints are tested first; an overlap is the crash at t_k and nothing else
  happens in that step. Otherwise both stages are evaluated on the state at t_k and the plant
  before this step's activations; a stage whose conditions all hold fires at t_k.
- The plant has one application delay, started by the first activation: the ramp may begin
  at ``min(t_fire + delay)`` over the fired stages. A later stage with a higher maximum ramps
  from the command it finds, with its own jerk, no second delay.
- Once a stage is active the ego's acceleration is ``min(a_drv, -achieved deceleration)``
  (0 achieved during the delay: the system also takes the throttle). The plant's deceleration
  over a step is its value at the middle of the step, which integrates the jerk ramp exactly.
- The ego acceleration condition reads the ego's acceleration at t_k as defined above.
- TTB needs a moving ego: at standstill TTB is +inf and no stage fires.
- The driver's acceleration at step k is the recorded one at sample k, 0 past the recording.
- Prediction models other than ``cv`` (``prediction.py``): one set of motions per step (per
  stage with ``ctrv``, whose opponent turn rate is seen over the stage's sensor delay), the
  continuous geometry of ``plain_prediction.py``; x_crash only with a predicted crash.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..cases.caseset import CaseSet
from ..cases.model import KIND_CODE, TWO_WHEELERS
from ..systems.brakes import Configuration
from . import channel
from . import plain_geometry as geo
from . import plain_prediction as sampled
from . import prediction as pm
from .layout import N_OUT, OUTPUT_INDEX, summary_slot
from .path import path_at
from .plant import P_ACTIVE, friction_cap, new_plant, plant_command, plant_fire, plant_remaining_delay
from .stopping import stopping_distance
from .summary import fold_steering, fold_step, new_summary, write_summary

STAGES = ("pb", "aeb")

#: Values recorded at the impact step for signals that are not evaluated there.
_BLANK = {"ego_a": math.nan, "command": math.nan, "decel": math.nan, "ttc": math.inf, "x_crash": math.inf,
          "x_stop": math.nan, "ttb": math.nan}


def _blank_value(name: str):
    key = name if name in _BLANK else name.split("_", 1)[-1]  # "aeb_ttc" -> "ttc"
    return _BLANK.get(key, False)
_TWO_WHEELER_CODES = {KIND_CODE[kind] for kind in TWO_WHEELERS}


@dataclass(frozen=True)
class Stage:
    """The parameters of one brake stage (see :func:`stage_views`)."""

    name: str
    max_decel: float
    jerk: float
    delay: float
    ttc_threshold: float
    accel_threshold: float
    safety_distance: float
    use_tte: bool
    use_ttc: bool = True
    use_ego_accel: bool = True
    ideal_detection: bool = False

    def ttc_holds(self, ttc: float | None) -> bool:
        """The TTC condition for a predicted TTC [s] (None: no crash predicted)."""
        return ttc is not None and (not self.use_ttc or ttc <= self.ttc_threshold)

    def accel_holds(self, a_now: float) -> bool:
        """The ego-acceleration condition for the ego's acceleration now [m/s^2]."""
        return not self.use_ego_accel or a_now <= self.accel_threshold



def stage_views(config: Configuration) -> tuple[Stage, ...]:
    """The fitted stages of a configuration, partial brake first (the one place that reads them)."""
    stages = []
    for name in ("pb", "aeb"):
        if getattr(config, f"has_{name}"):
            c = getattr(config, name)
            stages.append(Stage(name, c.max_decel_mps2, c.jerk_mps3, c.delay_s, c.ttc_threshold_s,
                                c.ego_accel_threshold_mps2, c.safety_distance_m, c.use_tte, c.use_ttc, c.use_ego_accel,
                                c.ideal_detection))
    return tuple(stages)


class Plant:
    """The brake actuator: delayed, jerk-limited command shared by the stages (``plant.py``)."""

    def __init__(self) -> None:
        self.state = new_plant()

    @property
    def active(self) -> bool:
        return bool(self.state[P_ACTIVE] > 0.5)

    def command(self, t: float) -> float:
        """Commanded deceleration [m/s^2] at time t."""
        return plant_command(self.state, t)

    def remaining_delay(self, t: float, stage: Stage) -> float:
        return plant_remaining_delay(self.state, t, stage.delay)

    def fire(self, t: float, stage: Stage) -> None:
        plant_fire(self.state, t, stage.max_decel, stage.jerk, stage.delay)


class EgoPath:
    """The ego's recorded path as a function of arc length, extended straight past its end."""

    arrays: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]  #: x, y, psi, arc length

    def __init__(self, xs, ys, psis, ss):
        x, y, psi, arc = (np.ascontiguousarray(a, dtype=np.float64) for a in (xs, ys, psis, ss))
        self.arrays = (x, y, psi, arc)
        self.segment = 0

    def at(self, s: float) -> tuple[float, float, float, float]:
        """(x, y, psi, curvature) at arc length s (never behind an earlier call's s)."""
        x, y, psi, kappa, self.segment = path_at(*self.arrays, len(self.arrays[3]), s, self.segment)
        return x, y, psi, kappa


@dataclass
class CaseRun:
    """What one (case, configuration) run produced."""

    case_id: str
    outcome: dict
    row: np.ndarray  # the output row, fields layout.OUTPUT_FIELDS (the kernel's layout)
    signals: dict[str, np.ndarray] | None = None
    stages: tuple[str, ...] = ()
    extra: dict = field(default_factory=dict)


def _known_after(run_start: int | None, k: int, steps_needed: int) -> bool:
    return run_start is not None and k - run_start >= steps_needed


def _delay_steps(delay_s: float, dt: float) -> int:
    return int(math.ceil(delay_s / dt - 1e-9))


def evaluate_stage(stage: Stage, config: Configuration, mu: float, ego: tuple, opp: tuple, sizes: tuple, plant: Plant, t: float,
                   a_now: float, motions: tuple[sampled.Motion, sampled.Motion] | None = None, memo: dict | None = None) -> dict:
    """The trigger conditions of one stage (all but Detection) for a given opponent state.

    ``ego`` and ``opp`` are (x, y, psi, v); ``sizes`` (ego_len, ego_wid, opp_len, opp_wid);
    ``t`` [s] on the run's own clock (the plant's). The simulation passes ego-centred positions.
    ``motions``: the (ego, opponent) predicted motions of a prediction model other than ``cv``
    (continuous geometry, ``plain_prediction.py``); None: constant velocity, in closed form.
    ``memo``: answers already found in this step for the same states (and motions), which do
    not depend on the stage: the configuration space, TTC, time-to-evade and the tube per safety
    distance (filled in; the stages of a step share it).
    """
    memo = {} if memo is None else memo
    if motions is not None:
        return _evaluate_sampled(stage, config, mu, ego, opp, sizes, plant, t, a_now, motions, memo)
    ex, ey, epsi, ev = ego
    ox, oy, opsi, ov = opp
    el, ew, ol, ow = sizes
    ue = (math.cos(epsi), math.sin(epsi))
    uo = (math.cos(opsi), math.sin(opsi))
    rel_v = (ov * uo[0] - ev * ue[0], ov * uo[1] - ev * ue[1])
    ego_fp = geo.rectangle(ex, ey, epsi, el, ew)
    # the answers that do not depend on the stage (but for the tube's safety distance) are
    # shared by the stages of a step through ``memo``: the same states, the same arithmetic
    if "config_space" not in memo:
        memo["config_space"] = geo.minkowski_difference(ego_fp, geo.rectangle(ox, oy, opsi, ol, ow))
        # crash predicted, TTC: constant velocity and heading for both
        memo["ttc"] = geo.first_entry(memo["config_space"], rel_v, t_max=config.prediction.horizon_s)
    config_space, ttc = memo["config_space"], memo["ttc"]
    predicted = ttc is not None
    ttc_ok = stage.ttc_holds(ttc)

    # the tube: the opponent's footprint grown by d_s on every side, swept over the horizon
    ds = stage.safety_distance
    if ("x_crash", ds) not in memo:
        grown = geo.rectangle(ox, oy, opsi, ol + 2 * ds, ow + 2 * ds)
        tube = geo.swept(grown, ov * uo[0] * config.prediction.horizon_s, ov * uo[1] * config.prediction.horizon_s)
        entry = geo.first_entry(geo.minkowski_difference(tube, ego_fp), ue)
        memo["x_crash", ds] = math.inf if entry is None else entry
    x_crash = memo["x_crash", ds]

    # x_stop from the present speed and brake level under the stage's plan
    x_stop = _stopping(stage, config, mu, ev, plant, t)
    ttb = (x_crash - x_stop) / ev if ev > 0.0 else math.inf
    ttb_ok = ev > 0.0 and x_crash - x_stop <= 0.0
    accel_ok = stage.accel_holds(a_now)

    if stage.use_tte and "no_evade" not in memo:
        # evasive offset 1/2 a tau^2 to either side, heading unchanged: the opponent's
        # displacement relative to the ego gains -(+-) 1/2 a tau^2 along the ego's left normal
        half = 0.5 * config.evasion.lat_accel_mps2
        left = (-ue[1], ue[0])
        memo["no_evade"] = all(
            geo.first_entry(config_space, rel_v, (-side * half * left[0], -side * half * left[1]), config.prediction.horizon_s) is not None
            for side in (1.0, -1.0)
        )
    no_evade = stage.use_tte and memo["no_evade"]
    ready = predicted and ttc_ok and ttb_ok and accel_ok and (no_evade or not stage.use_tte)
    return {
        "predicted": predicted,
        "ttc": ttc if predicted else math.inf,
        "ttc_ok": ttc_ok,
        "x_crash": x_crash,
        "x_stop": x_stop,
        "ttb": ttb,
        "ttb_ok": ttb_ok,
        "accel_ok": accel_ok,
        "no_evade": no_evade,
        "ready": ready,
    }


def _stopping(stage: Stage, config: Configuration, mu: float, v: float, plant: Plant, t: float) -> float:
    """x_stop [m] from the present speed and brake level under the stage's plan."""
    g_mu = mu * config.plant.g_mps2
    plan = min(stage.max_decel, g_mu) if config.plant.friction_known else stage.max_decel
    level = plant.command(t)
    if config.plant.friction_known:
        level = min(level, g_mu)
    return stopping_distance(v, plant.remaining_delay(t, stage), level, plan, stage.jerk)


def _evaluate_sampled(stage: Stage, config: Configuration, mu: float, ego: tuple, opp: tuple, sizes: tuple, plant: Plant,
                      t: float, a_now: float, motions: tuple[sampled.Motion, sampled.Motion], memo: dict) -> dict:
    """:func:`evaluate_stage` on a prediction other than ``cv``: TTC and evasion over the
    continuous predicted times, x_crash along the predicted paths (in closed form for straight
    paths of both), only when a crash is predicted (inf otherwise: it decides nothing then)."""
    ego_motion, opp_motion = motions
    offset = (opp[0] - ego[0], opp[1] - ego[1])
    horizon = config.prediction.horizon_s
    # the answers are shared by the stages that predict the same motions in a step (``memo``):
    # they do not depend on the stage but for the safety distance
    if "ttc" not in memo:
        memo["ttc"] = sampled.first_overlap(ego_motion, opp_motion, offset, sizes, horizon)
    ttc = memo["ttc"]
    predicted = math.isfinite(ttc)
    x_crash = math.inf
    if predicted:
        if ego_motion.kind == pm.LINE and opp_motion.kind == pm.LINE:
            ds = stage.safety_distance
            reach = opp_motion.distance(horizon)
            grown = geo.rectangle(offset[0], offset[1], opp[2], sizes[2] + 2 * ds, sizes[3] + 2 * ds)
            tube = geo.swept(grown, reach * math.cos(opp[2]), reach * math.sin(opp[2]))
            ego_fp = geo.rectangle(0.0, 0.0, ego[2], sizes[0], sizes[1])
            entry = geo.first_entry(geo.minkowski_difference(tube, ego_fp), (math.cos(ego[2]), math.sin(ego[2])))
            x_crash = math.inf if entry is None else entry
        else:
            key = ("x_crash", stage.safety_distance)
            if key not in memo:
                memo[key] = sampled.x_crash(ego_motion, opp_motion, offset, sizes, stage.safety_distance, horizon)
            x_crash = memo[key]
    v = ego[3]
    x_stop = _stopping(stage, config, mu, v, plant, t)
    if stage.use_tte and "no_evade" not in memo:
        memo["no_evade"] = sampled.no_time_to_evade(ego_motion, opp_motion, offset, sizes, horizon, config.evasion.lat_accel_mps2)
    no_evade = stage.use_tte and memo["no_evade"]
    ttc_ok = stage.ttc_holds(ttc if predicted else None)
    ttb_ok = v > 0.0 and x_crash - x_stop <= 0.0
    accel_ok = stage.accel_holds(a_now)
    return {
        "predicted": predicted,
        "ttc": ttc,
        "ttc_ok": ttc_ok,
        "x_crash": x_crash,
        "x_stop": x_stop,
        "ttb": (x_crash - x_stop) / v if v > 0.0 else math.inf,
        "ttb_ok": ttb_ok,
        "accel_ok": accel_ok,
        "no_evade": no_evade,
        "ready": predicted and ttc_ok and ttb_ok and accel_ok and (no_evade or not stage.use_tte),
    }


def _motions(model: int, stage: Stage, config: Configuration, dt: float, k: int, n: int, s: float, epsi: float, v: float,
             a_now: float, kappa: float, ego_path: tuple, opsi: float, ov: float, oa: float, opp_path: tuple,
             intent_known: bool) -> tuple[sampled.Motion, sampled.Motion]:
    """The (ego, opponent) predicted motions of step ``k`` for ``stage`` (``prediction.py``)."""
    kind, curvature, accel = pm.ego_motion(model, a_now, kappa)
    path = sampled.recorded_path(ego_path[0], ego_path[1], ego_path[2], ego_path[3], s) if kind == pm.PATH else sampled.NO_PATH
    ego = sampled.Motion(kind, curvature, epsi, v, accel, path, sampled.path_bounds(path))
    # the opponent's turn rate as the stage's own sensor has seen it, over its delay
    delay = config.v2x.delay_s if stage.name == "pb" else config.onboard.delay_s
    yaw_rate = pm.observed_yaw_rate(opp_path[2], n, k, _delay_steps(delay, dt), dt)
    kind, curvature, accel = pm.opp_motion(model, ov, oa, yaw_rate, intent_known)
    xs, ys, psis, ss = opp_path
    s_opp = ss[k] if k < n else ss[n - 1] + ov * ((k - (n - 1)) * dt)
    path = sampled.recorded_path(xs, ys, psis, ss, s_opp) if kind == pm.PATH else sampled.NO_PATH
    opp = sampled.Motion(kind, curvature, opsi, ov, accel, path, sampled.path_bounds(path))
    return ego, opp


def _achieved(command: float, mu: float, config: Configuration, v: float, kappa: float) -> float:
    return friction_cap(command, mu, config.plant.g_mps2, config.plant.friction_circle, v, kappa)


def simulate_case(cases: CaseSet, i: int, config: Configuration, record: bool = True) -> CaseRun:
    """Run case ``i`` of ``cases`` in closed loop with ``config``; see the module docstring."""
    dt = cases.dt
    if abs(dt - config.plant.dt_s) > 1e-12:
        raise ValueError(f"case set grid {dt} s differs from parameter dt_s {config.plant.dt_s} s")
    n = int(cases.n_samples[i])
    t0 = float(cases.t0[i])
    rec = {name: getattr(cases, f"ego_{name}")[i, :n].tolist() for name in ("x", "y", "psi", "v", "a", "s")}
    opp_rec = {name: getattr(cases, f"opp_{name}")[i, :n].tolist() for name in ("x", "y", "psi", "v", "a")}
    path = EgoPath(rec["x"], rec["y"], rec["psi"], rec["s"])
    el, ew = float(cases.ego_length[i]), float(cases.ego_width[i])
    ol, ow = float(cases.opp_length[i]), float(cases.opp_width[i])
    sizes = (el, ew, ol, ow)
    mu = float(cases.mu[i])
    obstructions = [[(float(x), float(y)) for x, y in polygon] for polygon in cases.obstructions_of(i)]
    two_wheeler = int(cases.opp_kind[i]) in _TWO_WHEELER_CODES
    opp_antenna = config.v2x.two_wheeler_antenna_frac if two_wheeler else config.v2x.opp_antenna_frac
    k_last = int(cases.k_contact[i]) + int(round(config.plant.post_crash_s / dt))

    stages = stage_views(config)
    model = pm.MODEL_CODES[config.prediction.model]
    opp_path = tuple(np.ascontiguousarray(getattr(cases, f"opp_{name}")[i, :n]) for name in ("x", "y", "psi", "s"))
    ego_path = path.arrays
    fired_at: dict[str, float] = {}
    plant = Plant()
    steps_onboard = _delay_steps(config.onboard.delay_s, dt)
    steps_v2x = _delay_steps(config.v2x.delay_s, dt)
    run_onboard: int | None = None
    run_v2x: int | None = None
    case_key, seed = int(cases.case_keys[i]), int(config.v2x.seed)
    equipped = channel.uniform(seed, case_key, channel.EQUIPMENT_SLOT) < config.v2x.penetration_rate
    message_steps = max(1, int(round(config.v2x.message_interval_s / dt)))
    track_steps = message_steps + int(round(config.v2x.track_timeout_s / dt))
    last_delivered: int | None = None
    cos_half_fov = math.cos(math.radians(config.onboard.fov_deg) / 2.0)

    following = True  # the ego replays its recording until a stage is active or the recording ends
    stopped = False
    s, v = rec["s"][0], rec["v"][0]
    signals: dict[str, list] = {}

    def put(name: str, value) -> None:
        if record:
            signals.setdefault(name, []).append(value)

    summaries = new_summary(len(stages))  # one row per fitted stage, in the order of `stages`
    ego_psi_seen: list[float] = []  # headings of every step, for the Steering flag
    opp_psi_seen: list[float] = []
    k_impact = -1
    outcome = {"avoided": True, "t_impact_s": math.nan, "ego_impact_speed_mps": 0.0, "opp_impact_speed_mps": 0.0,
               "rel_impact_speed_mps": 0.0, "impact_angle_deg": math.nan}
    for k in range(k_last + 1):
        # the run's own clock (0 at the first sample): the plant's arithmetic does not depend on
        # where the recording sits in time; reported times are t0 + tau
        tau = k * dt
        t = t0 + tau
        # -- states at t_k ------------------------------------------------------------------
        if following:
            s, v = rec["s"][k], rec["v"][k]
            ex, ey, epsi = rec["x"][k], rec["y"][k], rec["psi"][k]
            kappa = path.at(s)[3]
        else:
            ex, ey, epsi, kappa = path.at(s)
        if k < n:
            ox, oy, opsi, ov, oa = (opp_rec[name][k] for name in ("x", "y", "psi", "v", "a"))
        else:
            past = (k - (n - 1)) * dt
            opsi, ov, oa = opp_rec["psi"][n - 1], opp_rec["v"][n - 1], 0.0
            ox = opp_rec["x"][n - 1] + ov * past * math.cos(opsi)
            oy = opp_rec["y"][n - 1] + ov * past * math.sin(opsi)
        # geometry in ego-centred coordinates: rounding does not grow with the distance from
        # the origin, and a rigid motion of the whole case changes nothing
        rx, ry = ox - ex, oy - ey
        ego_psi_seen.append(epsi)
        opp_psi_seen.append(opsi)
        ego_fp = geo.rectangle(0.0, 0.0, epsi, el, ew)
        opp_fp = geo.rectangle(rx, ry, opsi, ol, ow)

        # -- collision ----------------------------------------------------------------------
        if geo.overlap(ego_fp, opp_fp):
            if record:  # the impact step: states only, nothing is evaluated
                for name, value in (("t", t), ("ego_x", ex), ("ego_y", ey), ("ego_psi", epsi), ("ego_v", v),
                                    ("ego_s", s), ("opp_x", ox), ("opp_y", oy), ("opp_psi", opsi), ("opp_v", ov), ("opp_a", oa)):
                    put(name, value)
                for name in list(signals):
                    if len(signals[name]) == len(signals["t"]) - 1:
                        signals[name].append(_blank_value(name))
            ue, uo = (math.cos(epsi), math.sin(epsi)), (math.cos(opsi), math.sin(opsi))
            rel = math.hypot(v * ue[0] - ov * uo[0], v * ue[1] - ov * uo[1])
            angle = math.degrees(math.atan2(math.sin(opsi - epsi), math.cos(opsi - epsi)))
            outcome = {"avoided": False, "t_impact_s": t, "ego_impact_speed_mps": v, "opp_impact_speed_mps": ov,
                       "rel_impact_speed_mps": rel, "impact_angle_deg": angle}
            k_impact = k
            break

        # -- sensors ------------------------------------------------------------------------
        ue = (math.cos(epsi), math.sin(epsi))
        uo = (math.cos(opsi), math.sin(opsi))
        mount = ((el / 2 - config.onboard.mount_m) * ue[0], (el / 2 - config.onboard.mount_m) * ue[1])
        target = (rx + (ol / 2 - config.onboard.recognition_frac * ol) * uo[0], ry + (ol / 2 - config.onboard.recognition_frac * ol) * uo[1])
        dx, dy = target[0] - mount[0], target[1] - mount[1]
        dist = math.hypot(dx, dy)
        in_cone = dist <= config.onboard.range_m and (dist == 0.0 or (ue[0] * dx + ue[1] * dy) / dist >= cos_half_fov)
        visible_onboard = in_cone and not any(
            geo.sight_blocked(mount, target, [(x - ex, y - ey) for x, y in poly]) for poly in obstructions
        )
        ant_e = ((el / 2 - config.v2x.ego_antenna_frac * el) * ue[0], (el / 2 - config.v2x.ego_antenna_frac * el) * ue[1])
        ant_o = (rx + (ol / 2 - opp_antenna * ol) * uo[0], ry + (ol / 2 - opp_antenna * ol) * uo[1])
        if k % message_steps == 0:  # a message slot: is the opponent's message delivered?
            distance = math.hypot(ant_o[0] - ant_e[0], ant_o[1] - ant_e[1])
            ratio = channel.delivery_ratio(distance, config.v2x.range_m, config.v2x.pdr_at_range)
            if equipped and channel.uniform(seed, case_key, k // message_steps) < ratio:
                last_delivered = k
        visible_v2x = last_delivered is not None and k - last_delivered < track_steps
        run_onboard = (k if run_onboard is None else run_onboard) if visible_onboard else None
        run_v2x = (k if run_v2x is None else run_v2x) if visible_v2x else None
        known_onboard = _known_after(run_onboard, k, steps_onboard)
        known_v2x = _known_after(run_v2x, k, steps_v2x)

        # -- the ego's acceleration now ---------------------------------------------------
        a_drv = rec["a"][k] if k < n else 0.0
        decel_now = _achieved(plant.command(tau), mu, config, v, kappa)
        a_now = 0.0 if stopped else (min(a_drv, -decel_now) if plant.active else a_drv)

        # -- stages: each on its own, on the state before this step's activations ------------
        firing = []
        step_motions: dict[str, tuple] = {}
        step_memo: dict[str, dict] = {}
        for stage in stages:
            onboard_too = config.pb.detect == "v2x+onboard"
            if stage.ideal_detection:  # the sensors see the opponent from step 0: known once their delay has passed
                known = (k >= steps_v2x or (onboard_too and k >= steps_onboard)) if stage.name == "pb" else k >= steps_onboard
            else:
                known = known_v2x or (onboard_too and known_onboard) if stage.name == "pb" else known_onboard
            ego_state, opp_state = (0.0, 0.0, epsi, v), (rx, ry, opsi, ov)
            motions = None
            window = stage.name if model == pm.CTRV else ""  # one set of motions per step, per sensor delay with ctrv
            if model != pm.CV:
                if window not in step_motions:
                    step_motions[window] = _motions(model, stage, config, dt, k, n, s, epsi, v, a_now, kappa, ego_path,
                                                    opsi, ov, oa, opp_path, visible_v2x)
                motions = step_motions[window]
            memo = step_memo.setdefault(window, {})
            view = evaluate_stage(stage, config, mu, ego_state, opp_state, sizes, plant, tau, a_now, motions, memo) if known else None
            truth = view if view is not None else evaluate_stage(stage, config, mu, ego_state, opp_state, sizes, plant, tau,
                                                                 a_now, motions, memo)
            if stage.name not in fired_at and view is not None and view["ready"]:
                firing.append(stage)
            fold_step(summaries, stages.index(stage), tau, stage.name in fired_at, known, abs(oa) > config.causes.opp_accel_threshold_mps2,
                      truth["predicted"], truth["ttb_ok"], truth["ttc_ok"], truth["accel_ok"], stage.use_tte, truth["no_evade"])
            if record:
                put(f"{stage.name}_known", known)
                for key, value in truth.items():
                    put(f"{stage.name}_{key}", value)
                put(f"{stage.name}_active", stage.name in fired_at or stage in firing)
        for stage in firing:
            fired_at[stage.name] = t
            plant.fire(tau, stage)

        if record:
            for name, value in (("t", t), ("ego_x", ex), ("ego_y", ey), ("ego_psi", epsi), ("ego_v", v), ("ego_a", a_now),
                                ("ego_s", s), ("command", plant.command(tau)), ("decel", _achieved(plant.command(tau), mu, config, v, kappa)),
                                ("opp_x", ox), ("opp_y", oy), ("opp_psi", opsi), ("opp_v", ov), ("opp_a", oa),
                                ("visible_onboard", visible_onboard), ("known_onboard", known_onboard),
                                ("visible_v2x", visible_v2x), ("known_v2x", known_v2x)):
                put(name, value)

        # -- plant and ego motion over [t_k, t_k+1] -----------------------------------------
        if following and (plant.active or k >= n - 1):
            following = False
        if following or stopped:
            continue
        decel = _achieved(plant.command(tau + dt / 2.0), mu, config, v, kappa)
        a = min(a_drv, -decel) if plant.active else a_drv
        v_next = v + a * dt
        if v_next <= 0.0 and a < 0.0:
            s += v * v / (-2.0 * a)
            v = 0.0
            stopped = plant.active
        else:
            s += v * dt + 0.5 * a * dt * dt
            v = max(v_next, 0.0)

    outcome["t_pb_s"] = fired_at.get("pb", math.nan)
    outcome["t_aeb_s"] = fired_at.get("aeb", math.nan)
    row = np.full(N_OUT, math.nan)
    for name, value in outcome.items():
        row[OUTPUT_INDEX[name]] = float(value)
    for index, stage in enumerate(stages):
        if k_impact >= 0:
            fold_steering(summaries, index, np.array(ego_psi_seen), np.array(opp_psi_seen), k_impact, stage.ttc_threshold, dt,
                          math.radians(config.causes.steering_threshold_deg))
        write_summary(row, summary_slot(stage.name, "t_star_s"), summaries, index, t0, True)
    arrays = {name: np.asarray(values) for name, values in signals.items()} if record else None
    return CaseRun(case_id=str(cases.case_ids[i]), outcome=outcome, row=row, signals=arrays,
                   stages=tuple(st.name for st in stages))
