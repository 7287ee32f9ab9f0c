"""The prediction models beyond constant velocity (``ca``, ``ctrv``, ``route``, ``intent``).

The continuous geometry of both engines (the kernel's ``curved.py``, the reference's
``plain_prediction.py``) against closed forms and against a brute force of its own
(``prediction_brute_force.py``: 1 ms scans refined by bisection) on the scenarios of issue 27:
TTC within 1e-6 s, x_crash within 1 mm, the same time-to-evade; a seeded property test over
random motion pairs; and both engines equal, run by run, for every model.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import prediction_brute_force as bf
from precrash.cases.caseset import CaseSet
from precrash.cases.ncap import ncap_cases
from precrash.engine import curved, kernel, reference
from precrash.engine import plain_prediction as plain
from precrash.engine import prediction as pm
from precrash.engine.layout import SIGNAL_INDEX
from precrash.systems.brakes import configure
from prediction_brute_force import ARC, LINE, PATH, Spec
from test_equivalence import behaviour_sample, compare_engines

MODELS = ("ca", "ctrv", "route", "intent")
SAMPLED_SYSTEMS = {
    "aeb": dict(system="aeb", sensor_set="1R1V"),
    "v2x": dict(system="v2x", v2x_ttc_s=2.0),
    "two-stage": dict(system="two-stage", sensor_set="1R1V", v2x_ttc_s=2.0),
}
CAR = (4.6, 1.8, 4.4, 1.8)  # ego length, width, opponent length, width [m]
BICYCLE = (4.6, 1.8, 1.8, 0.6)
SAFETY = 0.5
HORIZON = 6.0


def _path(spec: Spec) -> tuple:
    if spec.kind != PATH:
        return plain.NO_PATH
    xs, ys, psis, ss = (np.ascontiguousarray(a, dtype=float) for a in spec.path)
    return plain.recorded_path(xs, ys, psis, ss, spec.s0)


def motion(spec: Spec) -> plain.Motion:
    """The reference's motion of a spec."""
    path = _path(spec)
    return plain.Motion(spec.kind, spec.kappa, spec.psi, spec.v, spec.a, path, plain.path_bounds(path))


def _kernel_args(spec: Spec) -> tuple:
    """A spec as the kernel's argument run (kind, kappa, psi, v, a, path, segment, start, rate bounds)."""
    m = motion(spec)
    xs, ys, psis, ss, n, s0, x0, y0 = m.path
    tp, kb = m.rate_bounds()
    return (m.kind, m.kappa, m.psi, m.v, m.a, xs, ys, psis, ss, n, 0, s0, x0, y0, tp, kb)


def kernel_ttc(ego: Spec, opp: Spec, offset, sizes=CAR, side=0.0, half_lat=0.0) -> float:
    el, ew, ol, ow = sizes
    return curved.first_contact(*_kernel_args(ego), *_kernel_args(opp), offset[0], offset[1], el / 2, ew / 2, ol / 2, ow / 2,
                                HORIZON, side, half_lat)


def kernel_no_evade(ego: Spec, opp: Spec, offset, sizes, lat_accel) -> bool:
    return all(kernel_ttc(ego, opp, offset, sizes, side, 0.5 * lat_accel) < math.inf for side in (1.0, -1.0))


def kernel_x_crash(ego: Spec, opp: Spec, offset, sizes=CAR, safety=SAFETY) -> float:
    el, ew, ol, ow = sizes
    return curved.tube_x_crash(*_kernel_args(ego), *_kernel_args(opp), offset[0], offset[1], el / 2, ew / 2, ol / 2, ow / 2,
                               safety, HORIZON, math.inf)


def engines_ttc(ego: Spec, opp: Spec, offset, sizes=CAR) -> tuple[float, float]:
    return kernel_ttc(ego, opp, offset, sizes), plain.first_overlap(motion(ego), motion(opp), offset, sizes, HORIZON)


def engines_x_crash(ego: Spec, opp: Spec, offset, sizes=CAR, safety=SAFETY) -> tuple[float, float]:
    return kernel_x_crash(ego, opp, offset, sizes, safety), plain.x_crash(motion(ego), motion(opp), offset, sizes, safety, HORIZON)


def assert_close(values, truth, tolerance, label=""):
    for value in values:
        if math.isinf(truth):
            assert value == math.inf, (label, values, truth)
        else:
            assert abs(value - truth) <= tolerance, (label, values, truth)


def straight_arc_straight(first=15.0, radius=10.0, last=25.0, spacing=0.1):
    """A recorded path: east for ``first`` m, a left quarter circle, north for ``last`` m."""
    s = np.arange(0.0, first + 0.5 * math.pi * radius + last + spacing / 2, spacing)
    on_arc = np.clip(s - first, 0.0, 0.5 * math.pi * radius)
    psi = on_arc / radius
    x = np.minimum(s, first) + radius * np.sin(psi)
    y = radius * (1.0 - np.cos(psi)) + np.maximum(s - first - 0.5 * math.pi * radius, 0.0)
    return x, y, psi, s


def crossing_arc(radius: float, speed: float, ego_speed: float = 10.0):
    """A straight ego and an opponent on a circle of ``radius`` turning left, away from it,
    that crosses the ego's path after a sixth of a half turn when the ego arrives there."""
    crossing_time = radius * math.pi / 6 / speed
    start = (ego_speed * crossing_time + radius * (1 - math.cos(math.pi / 6)), -radius / 2)
    return Spec(LINE, 0.0, 0.0, ego_speed), Spec(ARC, 1.0 / radius, math.pi / 2, speed), start


#: The scenarios of issue 27: (ego, opponent, offset, sizes).
SCENARIOS = {
    **{f"circle {radius:g} m": (*crossing_arc(radius, speed), CAR)
       for radius, speed in ((6.0, 4.0), (8.0, 4.0), (12.0, 6.0), (25.0, 8.0), (40.0, 8.0))},
    "bicycle on a circle": (*crossing_arc(10.0, 5.0, ego_speed=8.0), BICYCLE),
    "braking, stops short": (Spec(LINE, 0.0, 0.0, 8.0), Spec(LINE, 0.0, math.pi / 2, 8.0, -4.0), (30.0, -30.0), CAR),
    "braking, stops in the lane": (Spec(LINE, 0.0, 0.0, 8.0), Spec(LINE, 0.0, math.pi / 2, 8.0, -4.0), (30.0, -9.0), CAR),
    "accelerating both": (Spec(LINE, 0.0, 0.0, 6.0, 2.0), Spec(LINE, 0.0, math.pi / 2, 4.0, 3.0), (20.0, -15.0), CAR),
    "turning ego, oncoming car": (Spec(ARC, 1.0 / 12.0, 0.0, 8.0), Spec(LINE, 0.0, math.pi, 10.0), (19.7, 3.5), CAR),
    "both turning": (Spec(ARC, 1.0 / 12.0, 0.0, 8.0), Spec(ARC, -1.0 / 15.0, math.pi, 9.0), (18.5, -0.08), CAR),
    "recorded route": (Spec(PATH, 0.0, 0.0, 8.0, 0.0, straight_arc_straight(), 2.0), Spec(LINE, 0.0, math.pi, 7.0),
                       (55.2, 18.09), CAR),
}


def test_every_model_is_a_choice_of_the_component_and_a_code_of_the_engines():
    import typing

    from precrash.systems.components import PREDICTION_MODELS, Prediction

    assert typing.get_args(Prediction.model_fields["model"].annotation) == PREDICTION_MODELS == tuple(pm.MODEL_CODES)



# -- the scenarios of issue 27 against the brute force ---------------------------------------------
@pytest.mark.parametrize("name", list(SCENARIOS))
def test_ttc_and_time_to_evade_against_the_brute_force(name):
    ego, opp, offset, sizes = SCENARIOS[name]
    truth = bf.ttc(ego, opp, offset, sizes)
    if name != "braking, stops short":
        assert truth < math.inf, name  # every scenario but that one crashes
    assert_close(engines_ttc(ego, opp, offset, sizes), truth, 1e-6, name)
    for lat_accel in (3.0, 6.0):
        expected = bf.no_evade(ego, opp, offset, sizes, lat_accel)
        assert kernel_no_evade(ego, opp, offset, sizes, lat_accel) == expected, (name, lat_accel)
        assert plain.no_time_to_evade(motion(ego), motion(opp), offset, sizes, HORIZON, lat_accel) == expected, (name, lat_accel)


@pytest.mark.parametrize("name", ["circle 8 m", "bicycle on a circle", "turning ego, oncoming car", "recorded route"])
def test_x_crash_against_the_brute_force(name):
    ego, opp, offset, sizes = SCENARIOS[name]
    truth = bf.x_crash(ego, opp, offset, sizes, SAFETY)
    assert truth < math.inf
    assert_close(engines_x_crash(ego, opp, offset, sizes), truth, 1e-3, name)


@pytest.mark.slow
@pytest.mark.parametrize("name", [name for name in SCENARIOS if name not in
                                  ("circle 8 m", "bicycle on a circle", "turning ego, oncoming car", "recorded route")])
def test_x_crash_against_the_brute_force_every_scenario(name):
    ego, opp, offset, sizes = SCENARIOS[name]
    assert_close(engines_x_crash(ego, opp, offset, sizes), bf.x_crash(ego, opp, offset, sizes, SAFETY), 1e-3, name)


def test_a_corner_clip_shorter_than_one_sample_is_found():
    """A fast crossing car clips the rear of the ego for 5 ms: the 10 ms samples of the earlier
    models stepped over it. Relative to the ego the opponent moves by (-10, 20) m/s: its width
    leaves the ego's length at 1.205 s, 5 ms after its length has reached the ego's width."""
    ego, opp = Spec(LINE, 0.0, 0.0, 10.0), Spec(LINE, 0.0, math.pi / 2, 20.0)
    offset = (12.05 - 3.2, -24.0 - 3.1)
    truth = bf.ttc(ego, opp, offset, CAR)
    assert truth == pytest.approx(1.2, abs=1e-9)
    later = [bf.poses(spec, np.array([1.21])) for spec in (ego, opp)]  # one 10 ms sample later: apart
    assert not bf.overlap((*later[0], 2.3, 0.9), (offset[0] + later[1][0], offset[1] + later[1][1], later[1][2], 2.2, 0.9))[0]
    assert_close(engines_ttc(ego, opp, offset), truth, 1e-6)


# -- closed forms of the tube on both sides of a curve ---------------------------------------------
@pytest.mark.parametrize("radius", [6.0, 8.0, 12.0, 25.0, 40.0])
def test_x_crash_outside_a_curve_is_the_corner_circle(radius):
    """The tube of a footprint driving round a circle of radius R is bounded outside by the
    circle its outer corners trace, radius hypot(R + w/2 + d_s, l/2 + d_s): an ego driving
    straight at the circle's centre touches it first with the middle of its front."""
    centre = radius + 25.0
    # clockwise from the bottom, half the circle within the horizon
    ego, opp = Spec(LINE, 0.0, 0.0, 10.0), Spec(ARC, -1.0 / radius, math.pi, math.pi * radius / HORIZON)
    outer = math.hypot(radius + CAR[3] / 2 + SAFETY, CAR[2] / 2 + SAFETY)
    assert_close(engines_x_crash(ego, opp, (centre, -radius)), centre - outer - CAR[0] / 2, 1e-6, radius)


@pytest.mark.parametrize("radius", [6.0, 8.0, 12.0, 25.0, 40.0])
def test_x_crash_inside_a_curve_is_the_inner_edge_circle(radius):
    """Inside, the tube is bounded by the circle the middle of its inner edge traces, radius
    R - w/2 - d_s: an ego driving out from the circle's centre touches it first with the
    corners of its front, at hypot(x + l/2, w/2) = R - w/2 - d_s (the hull of consecutive
    footprints bridged this circle's chords, and put x_crash 1 to 6 cm short)."""
    inner = radius - CAR[3] / 2 - SAFETY
    if inner < math.hypot(CAR[0], CAR[1]) / 2:
        pytest.skip("the ego at the centre already touches the tube")
    # the opponent drives round the whole circle within the horizon, anticlockwise from the bottom
    ego, opp = Spec(LINE, 0.0, 0.0, 10.0), Spec(ARC, 1.0 / radius, 0.0, 2.0 * math.pi * radius / HORIZON)
    analytic = math.sqrt(inner * inner - (CAR[1] / 2) ** 2) - CAR[0] / 2
    assert_close(engines_x_crash(ego, opp, (0.0, -radius)), analytic, 1e-6, radius)


def test_x_crash_of_a_straight_tube_equals_the_closed_form():
    """A ctrv ego with zero curvature crossing a straight tube: the continuous search against
    the exact linear entry the straight models use."""
    opp = Spec(LINE, 0.0, math.pi / 2, 7.0)
    offset = (30.0, -20.0)
    exact = curved.straight_tube_distance(offset[0], offset[1], 1.0, 0.0, 0.0, 1.0, 42.0, SAFETY, 2.3, 0.9, 2.2, 0.9)
    assert exact == pytest.approx(30.0 - 2.3 - 0.9 - SAFETY)
    assert_close(engines_x_crash(Spec(ARC, 0.0, 0.0, 12.0), opp, offset), exact, 1e-6)


def test_ca_braking_opponent_that_stops_short_predicts_no_crash_and_cv_does():
    ego, braking, offset, sizes = SCENARIOS["braking, stops short"]
    constant = Spec(LINE, 0.0, math.pi / 2, 8.0)
    assert all(value < math.inf for value in engines_ttc(ego, constant, offset))
    assert engines_ttc(ego, braking, offset) == (math.inf, math.inf)
    assert pm.travel(8.0, -4.0, 6.0) == pytest.approx(8.0)


# -- random motion pairs -----------------------------------------------------------------------------
def random_pair(rng: np.random.Generator) -> tuple[Spec, Spec, tuple[float, float]]:
    """Two motions of any kind, curvature and acceleration that meet near a common point."""
    def spec(v):
        kind = int(rng.choice([LINE, ARC, PATH]))
        a = float(rng.uniform(-3.0, 2.0)) if rng.random() < 0.5 else 0.0
        kappa = float(rng.uniform(0.03, 0.15) * rng.choice([-1.0, 1.0]))
        if kind == PATH:
            x, y, psi, s = straight_arc_straight(float(rng.uniform(2.0, 15.0)), 1.0 / abs(kappa), 40.0)
            return Spec(PATH, 0.0, 0.0, v, a, (x, math.copysign(1.0, kappa) * y, math.copysign(1.0, kappa) * psi, s), 0.0)
        return Spec(kind, kappa if kind == ARC else 0.0, 0.0, v, a)

    ego, opp = spec(float(rng.uniform(4.0, 15.0))), spec(float(rng.uniform(2.0, 12.0)))
    heading = float(rng.uniform(-math.pi, math.pi))
    opp = Spec(opp.kind, opp.kappa, heading, opp.v, opp.a,
               None if opp.path is None else _rotated(opp.path, heading), opp.s0)
    # place the opponent so that its position after a random time is near the ego's then
    meet = float(rng.uniform(0.5, 4.0))
    ex, ey, _ = bf.poses(ego, np.array([meet]))
    ox, oy, _ = bf.poses(opp, np.array([meet]))
    return ego, opp, (float(ex[0] - ox[0] + rng.uniform(-3.0, 3.0)), float(ey[0] - oy[0] + rng.uniform(-3.0, 3.0)))


def _rotated(path, angle):
    x, y, psi, s = path
    c, s_ = math.cos(angle), math.sin(angle)
    return c * x - s_ * y, s_ * x + c * y, psi + angle, s


@pytest.mark.parametrize("seed", range(4))
def test_ttc_and_time_to_evade_on_random_motion_pairs(seed):
    rng = np.random.default_rng(seed)
    for _ in range(6):
        ego, opp, offset = random_pair(rng)
        truth = bf.ttc(ego, opp, offset, CAR)
        assert_close(engines_ttc(ego, opp, offset), truth, 1e-6, (ego, opp, offset))
        expected = bf.no_evade(ego, opp, offset, CAR, 3.0)
        assert kernel_no_evade(ego, opp, offset, CAR, 3.0) == expected
        assert plain.no_time_to_evade(motion(ego), motion(opp), offset, CAR, HORIZON, 3.0) == expected


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(4))
def test_x_crash_on_random_motion_pairs(seed):
    rng = np.random.default_rng(100 + seed)
    for _ in range(4):
        ego, opp, offset = random_pair(rng)
        assert_close(engines_x_crash(ego, opp, offset), bf.x_crash(ego, opp, offset, CAR, SAFETY), 1e-3, (ego, opp, offset))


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


# -- both engines, every model ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def short_default_cases(default_cases):
    """The twelve shortest default cases (the reference is slow on sampled predictions; the slow
    tests take a spread sample)."""
    shortest = np.argsort(default_cases.n_samples, kind="stable")[:12]
    return default_cases.subset(np.sort(shortest))


#: (system, model) pairs of the quick comparison: the two-stage brake (both stages) on a turning
#: opponent (ctrv) and on the ego's route, and the partial brake alone on ctrv (its own sensor
#: delay). The reference is slow on these models (tens of seconds a case): the slow test below
#: takes every pair, and a behaviour sample of the default set per model and system.
QUICK_PAIRS = [("two-stage", "ctrv"), ("two-stage", "route"), ("v2x", "ctrv")]
ALL_PAIRS = [(name, model) for name in SAMPLED_SYSTEMS for model in MODELS]


def _compare_one(short_default_cases, name, model):
    which = (MODELS.index(model) * 3 + list(SAMPLED_SYSTEMS).index(name)) % len(short_default_cases)
    compare_engines(short_default_cases.subset([which]), configure(**SAMPLED_SYSTEMS[name], prediction_model=model))


@pytest.mark.parametrize("name, model", QUICK_PAIRS)
def test_engines_equal_for_every_prediction_model(short_default_cases, model, name):
    _compare_one(short_default_cases, name, model)


@pytest.mark.slow
@pytest.mark.parametrize("name, model", [pair for pair in ALL_PAIRS if pair not in QUICK_PAIRS])
def test_engines_equal_for_every_prediction_model_and_system(short_default_cases, model, name):
    _compare_one(short_default_cases, name, model)


@pytest.fixture(scope="module")
def turning_ncap_points():
    """A Euro NCAP CCFtap point: the ego turns across the opponent's path (the whole grids: slow)."""
    cases = ncap_cases("2026/CCFtap", dt=0.01)
    return CaseSet.from_cases([cases[len(cases) // 2]], dt=0.01, strict=True)


@pytest.mark.slow
def test_engines_equal_on_a_turning_ncap_point(turning_ncap_points):
    compare_engines(turning_ncap_points, configure("two-stage", "1R1V", v2x_ttc_s=2.0, prediction_model="route"))


def test_kernel_recording_equals_reference_signals_with_a_route(short_default_cases):
    config = configure("two-stage", "1R1V", v2x_ttc_s=2.0, prediction_model="route")
    run = reference.simulate_case(short_default_cases, 1, config, record=True)
    row, signals = kernel.record_pair(short_default_cases, 1, config)
    np.testing.assert_array_equal(np.isnan(row), np.isnan(run.row))
    for name in ("pb_ttb_ok", "aeb_ttb_ok", "aeb_no_evade", "pb_predicted"):
        np.testing.assert_array_equal(signals[:, SIGNAL_INDEX[name]], run.signals[name].astype(float), err_msg=name)
    for name in ("pb_ttc", "aeb_ttc"):  # each engine's continuous search, 0 to 1e-9 s after the first contact
        np.testing.assert_allclose(signals[:, SIGNAL_INDEX[name]], run.signals[name], rtol=0.0, atol=2e-9, err_msg=name)
    for name in ("pb_x_crash", "aeb_x_crash"):  # each engine's continuous search, to 1e-9 m
        np.testing.assert_allclose(signals[:, SIGNAL_INDEX[name]], run.signals[name], rtol=0.0, atol=1e-7, err_msg=name)


@pytest.mark.slow
@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("name", list(SAMPLED_SYSTEMS))
def test_engines_equal_for_every_prediction_model_on_a_default_sample(default_cases, model, name):
    config = configure(**SAMPLED_SYSTEMS[name], prediction_model=model)
    compare_engines(behaviour_sample(default_cases, config, spread=2), config)


@pytest.mark.slow
@pytest.mark.parametrize("spec", ["2026/CCFtap", "2026/CMFtap"])
@pytest.mark.parametrize("model", ["route", "intent"])
def test_engines_equal_on_the_ncap_turning_grids(spec, model):
    cases = CaseSet.from_cases(ncap_cases(spec, dt=0.01), dt=0.01, strict=True)
    compare_engines(cases, configure("two-stage", "1R1V", v2x_ttc_s=2.0, prediction_model=model))
