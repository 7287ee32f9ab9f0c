"""The prediction models beyond constant velocity (``ca``, ``ctrv``, ``route``, ``intent``).

Closed forms: a circular-arc opponent crossing a straight ego (TTC against a brute-force
search, x_crash against the tube's analytic outer edge), a braking opponent predicted to stop
short of the conflict; the tube pieces' separating axes against the exact convex hull; and
both engines equal, run by run, for every model.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from precrash.cases.caseset import CaseSet
from precrash.cases.ncap import ncap_cases
from precrash.engine import curved, kernel, reference
from precrash.engine import plain_geometry as geo
from precrash.engine import plain_prediction as plain
from precrash.engine import prediction as pm
from precrash.engine.layout import SIGNAL_INDEX
from precrash.systems.brakes import configure
from test_equivalence import compare_engines

MODELS = ("ca", "ctrv", "route", "intent")
SAMPLED_SYSTEMS = {
    "aeb": dict(system="aeb", sensor_set="1R1V"),
    "v2x": dict(system="v2x", v2x_ttc_s=2.0),
    "two-stage": dict(system="two-stage", sensor_set="1R1V", v2x_ttc_s=2.0),
}
NO_PATH = plain.NO_PATH
EGO_SIZE = (4.6, 1.8)
OPP_SIZE = (4.4, 1.8)


def _kernel_args(motion: plain.Motion) -> tuple:
    """A reference Motion as the kernel's argument run (kind, kappa, psi, v, a, path, segment, start)."""
    xs, ys, psis, ss, n, s0, x0, y0 = motion.path
    return (motion.kind, motion.kappa, motion.psi, motion.v, motion.a, xs, ys, psis, ss, n, 0, s0, x0, y0)


def kernel_ttc(ego: plain.Motion, opp: plain.Motion, offset, horizon=6.0) -> float:
    return curved.sampled_ttc(*_kernel_args(ego), *_kernel_args(opp), offset[0], offset[1],
                              EGO_SIZE[0] / 2, EGO_SIZE[1] / 2, OPP_SIZE[0] / 2, OPP_SIZE[1] / 2, horizon)


def kernel_x_crash(ego: plain.Motion, opp: plain.Motion, offset, safety=0.5, horizon=6.0) -> float:
    return curved.sampled_x_crash(*_kernel_args(ego), *_kernel_args(opp), offset[0], offset[1],
                                  EGO_SIZE[0] / 2, EGO_SIZE[1] / 2, OPP_SIZE[0] / 2, OPP_SIZE[1] / 2, safety, horizon)


SIZES = EGO_SIZE + OPP_SIZE


def brute_force_ttc(ego: plain.Motion, opp: plain.Motion, offset, horizon=6.0, step=1e-4) -> float:
    """The first overlap on a 0.1 ms grid, with the exact polygon test of plain_geometry."""
    times = np.arange(0.0, horizon + step / 2, step)
    edx, edy, epsi = ego.poses_at(times)
    odx, ody, opsi = opp.poses_at(times)
    for j in range(len(times)):
        a = geo.rectangle(edx[j], edy[j], epsi[j], *EGO_SIZE)
        b = geo.rectangle(offset[0] + odx[j], offset[1] + ody[j], opsi[j], *OPP_SIZE)
        if geo.overlap(a, b):
            return float(times[j])
    return math.inf


def test_every_model_is_a_choice_of_the_component_and_a_code_of_the_engines():
    import typing

    from precrash.systems.components import PREDICTION_MODELS, Prediction

    assert typing.get_args(Prediction.model_fields["model"].annotation) == PREDICTION_MODELS == tuple(pm.MODEL_CODES)


# -- a circular-arc opponent (ctrv) crossing a straight ego --------------------------------------
def test_ctrv_arc_crossing_ttc_within_one_step_of_brute_force():
    ego = plain.Motion(pm.LINE, 0.0, 0.0, 10.0, 0.0, NO_PATH)
    for radius, speed in ((12.0, 6.0), (25.0, 8.0), (8.0, 4.0)):
        # the opponent heads north, turning left on a circle, and crosses the ego's path after a
        # sixth of a half turn, where the ego arrives at the same time
        crossing_time = radius * math.pi / 6 / speed
        start = (10.0 * crossing_time + radius * (1 - math.cos(math.pi / 6)), -radius / 2)
        opp = plain.Motion(pm.ARC, 1.0 / radius, math.pi / 2, speed, 0.0, NO_PATH)
        truth = brute_force_ttc(ego, opp, start, horizon=3.0)
        assert 0.3 < truth < crossing_time
        for sampled in (kernel_ttc(ego, opp, start), plain.first_overlap(ego, opp, start, SIZES, 6.0)):
            assert truth <= sampled < truth + 0.01 + 1e-4, (radius, truth, sampled)


def test_ctrv_arc_x_crash_within_1_cm_of_the_tube_edge():
    """The tube of a footprint driving round a circle of radius R is bounded outside by the
    circle its outer corners trace, radius hypot(R + w/2 + d_s, l/2 + d_s): an ego driving
    straight at the circle's centre touches it first with the middle of its front."""
    safety = 0.5
    ego = plain.Motion(pm.LINE, 0.0, 0.0, 10.0, 0.0, NO_PATH)
    for radius, centre in ((10.0, 40.0), (20.0, 50.0), (6.0, 30.0)):
        # from the bottom of the circle heading west, clockwise (turning right) through its left end
        opp = plain.Motion(pm.ARC, -1.0 / radius, math.pi, 6.0, 0.0, NO_PATH)
        start = (centre, -radius)
        outer = math.hypot(radius + OPP_SIZE[1] / 2 + safety, OPP_SIZE[0] / 2 + safety)
        analytic = centre - outer - EGO_SIZE[0] / 2
        for value in (kernel_x_crash(ego, opp, start, safety), plain.x_crash(ego, opp, start, SIZES, safety, 6.0)):
            assert abs(value - analytic) < 0.01, (radius, value, analytic)


def test_x_crash_along_a_curved_ego_path_matches_a_straight_one_rotated():
    """A ctrv ego with zero curvature and a straight one give the same x_crash (the sampled
    search against the exact linear entry) to 1 mm."""
    opp = plain.Motion(pm.LINE, 0.0, math.pi / 2, 7.0, 0.0, NO_PATH)
    start = (30.0, -20.0)
    straight = plain.Motion(pm.LINE, 0.0, 0.0, 12.0, 0.0, NO_PATH)
    arc = plain.Motion(pm.ARC, 0.0, 0.0, 12.0, 0.0, NO_PATH)
    ego_fp = geo.rectangle(0.0, 0.0, 0.0, *EGO_SIZE)
    grown = geo.rectangle(start[0], start[1], math.pi / 2, OPP_SIZE[0] + 1.0, OPP_SIZE[1] + 1.0)
    exact = geo.first_entry(geo.minkowski_difference(geo.swept(grown, 0.0, 42.0), ego_fp), (1.0, 0.0))
    for value in (kernel_x_crash(arc, opp, start), plain.x_crash(arc, opp, start, SIZES, 0.5, 6.0),
                  kernel_x_crash(straight, opp, start)):
        assert abs(value - exact) < 1e-3


# -- a braking opponent (ca) ------------------------------------------------------------------------
def test_ca_braking_opponent_that_stops_short_predicts_no_crash():
    # the opponent comes from the south at 8 m/s, 30 m away from the ego's path, braking at 4 m/s^2:
    # it stops after 8 m. With constant velocity it would reach the ego's path.
    start = (30.0, -30.0)
    braking = plain.Motion(pm.LINE, 0.0, math.pi / 2, 8.0, -4.0, NO_PATH)
    constant = plain.Motion(pm.LINE, 0.0, math.pi / 2, 8.0, 0.0, NO_PATH)
    ego_motion = plain.Motion(pm.LINE, 0.0, 0.0, 8.0, 0.0, NO_PATH)
    assert math.isfinite(kernel_ttc(ego_motion, constant, start))
    assert math.isfinite(plain.first_overlap(ego_motion, constant, start, SIZES, 6.0))
    assert kernel_ttc(ego_motion, braking, start) == math.inf
    assert plain.first_overlap(ego_motion, braking, start, SIZES, 6.0) == math.inf
    assert pm.travel(8.0, -4.0, 6.0) == pytest.approx(8.0)


def test_travel_clamps_the_speed_at_zero():
    assert pm.travel(10.0, -2.0, 3.0) == pytest.approx(10.0 * 3 - 9.0)
    assert pm.travel(10.0, -2.0, 20.0) == pytest.approx(25.0)  # stopped after 5 s, 25 m
    assert pm.travel(0.0, -2.0, 1.0) == 0.0
    assert pm.travel(5.0, 1.0, 2.0) == pytest.approx(12.0)


def test_observed_yaw_rate_is_the_heading_change_over_the_sensor_delay():
    psi = np.linspace(0.0, 1.0, 101)  # 0.01 rad per step
    assert pm.observed_yaw_rate(psi, 101, 50, 20, 0.01) == pytest.approx(1.0)
    assert pm.observed_yaw_rate(psi, 101, 5, 20, 0.01) == pytest.approx(1.0)  # the start of the run: a shorter window
    assert pm.observed_yaw_rate(psi, 101, 0, 20, 0.01) == 0.0
    assert pm.observed_yaw_rate(psi, 101, 150, 20, 0.01) == 0.0  # past the recording it drives straight on


# -- the tube's pieces: the separating axes are those of the exact hull -----------------------------
def test_piece_overlap_equals_the_exact_convex_hull():
    rng = np.random.default_rng(13)
    points = np.empty((12, 2))
    disagreements = 0
    for _ in range(3000):
        hl, hw = rng.uniform(0.5, 3.0), rng.uniform(0.3, 1.2)
        x1, y1, psi1 = rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-math.pi, math.pi)
        step, turn = rng.uniform(0.0, 0.5), rng.uniform(-0.3, 0.3)
        x2, y2, psi2 = x1 + step * math.cos(psi1), y1 + step * math.sin(psi1), psi1 + turn
        ex, ey, epsi = rng.uniform(-6, 6), rng.uniform(-6, 6), rng.uniform(-math.pi, math.pi)
        hull = geo.convex_hull(geo.rectangle(x1, y1, psi1, 2 * hl, 2 * hw) + geo.rectangle(x2, y2, psi2, 2 * hl, 2 * hw))
        exact = geo.overlap(geo.rectangle(ex, ey, epsi, *EGO_SIZE), hull)
        poses = np.array([[x1, y1, math.cos(psi1), math.sin(psi1), hl], [x2, y2, math.cos(psi2), math.sin(psi2), hl]])
        fast = curved._piece_overlap(ex, ey, math.cos(epsi), math.sin(epsi), EGO_SIZE[0] / 2, EGO_SIZE[1] / 2, poses, 0, 1, hw, points)
        oracle = bool(plain.hull_overlap((ex, ey, epsi, EGO_SIZE[0] / 2, EGO_SIZE[1] / 2), (x1, y1, psi1, hl, hw),
                                         (x2, y2, psi2, hl, hw)))
        disagreements += (fast != exact) + (oracle != exact)
    assert disagreements == 0


# -- both engines, every model ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def short_default_cases(default_cases):
    """The twelve shortest default cases (the reference is slow on sampled predictions; the slow
    tests take a spread sample)."""
    shortest = np.argsort(default_cases.n_samples, kind="stable")[:12]
    return default_cases.subset(np.sort(shortest))


#: (system, model) pairs of the quick comparison: every model on the 2-stage brake (both stages),
#: and on each stage alone the models whose code differs by stage (ctrv: the stage's own sensor
#: delay; intent: the V2X link an AEB alone evaluates for it). The slow test below takes every pair.
QUICK_PAIRS = [("two-stage", model) for model in MODELS] + [(name, model) for name in ("aeb", "v2x") for model in ("ctrv", "intent")]


@pytest.mark.parametrize("name, model", QUICK_PAIRS)
def test_engines_equal_for_every_prediction_model(short_default_cases, model, name):
    which = (MODELS.index(model) * 3 + list(SAMPLED_SYSTEMS).index(name)) % len(short_default_cases)
    compare_engines(short_default_cases.subset([which]), configure(**SAMPLED_SYSTEMS[name], prediction_model=model))


@pytest.fixture(scope="module")
def turning_ncap_points():
    """A Euro NCAP CCFtap point: the ego turns across the opponent's path (the whole grids: slow)."""
    cases = ncap_cases("2026/CCFtap", dt=0.01)
    return CaseSet.from_cases([cases[len(cases) // 2]], dt=0.01, strict=True)


def test_engines_equal_on_a_turning_ncap_point(turning_ncap_points):
    compare_engines(turning_ncap_points, configure("two-stage", "1R1V", v2x_ttc_s=2.0, prediction_model="route"))


def test_kernel_recording_equals_reference_signals_with_a_route(short_default_cases):
    config = configure("two-stage", "1R1V", v2x_ttc_s=2.0, prediction_model="route")
    run = reference.simulate_case(short_default_cases, 1, config, record=True)
    row, signals = kernel.record_pair(short_default_cases, 1, config)
    np.testing.assert_array_equal(np.isnan(row), np.isnan(run.row))
    for name in ("pb_ttc", "aeb_ttc", "pb_ttb_ok", "aeb_ttb_ok", "aeb_no_evade", "pb_predicted"):
        np.testing.assert_array_equal(signals[:, SIGNAL_INDEX[name]], run.signals[name].astype(float), err_msg=name)
    for name in ("pb_x_crash", "aeb_x_crash"):  # bisected along the same sample lengths: equal, not close
        np.testing.assert_array_equal(signals[:, SIGNAL_INDEX[name]], run.signals[name], err_msg=name)


@pytest.mark.slow
@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("name", list(SAMPLED_SYSTEMS))
def test_engines_equal_for_every_prediction_model_on_a_default_sample(default_cases, model, name):
    sample = default_cases.subset(np.linspace(0, len(default_cases) - 1, 10).astype(int))
    compare_engines(sample, configure(**SAMPLED_SYSTEMS[name], prediction_model=model))


@pytest.mark.slow
@pytest.mark.parametrize("spec", ["2026/CCFtap", "2026/CMFtap"])
@pytest.mark.parametrize("model", ["route", "intent"])
def test_engines_equal_on_the_ncap_turning_grids(spec, model):
    cases = CaseSet.from_cases(ncap_cases(spec, dt=0.01), dt=0.01, strict=True)
    compare_engines(cases, configure("two-stage", "1R1V", v2x_ttc_s=2.0, prediction_model=model))
