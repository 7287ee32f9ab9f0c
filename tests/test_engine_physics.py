"""Closed-loop physics against closed forms: stopping, friction, trigger times, replay."""

import math

import numpy as np
import pytest

import precrash
from precrash.cases.builders import crossing_case
from precrash.cases.caseset import CaseSet
from precrash.engine.reference import simulate_case
from precrash.engine.stopping import stopping_distance, stopping_time
from precrash.simulation import simulate_configurations
from precrash.systems.brakes import configure

KMH = 1 / 3.6


def braking_run(ego_kmh, mu, system="aeb", **options):
    case = crossing_case("stop", ego_kmh, 20.0, mu=mu, duration_s=8.0)
    cases = CaseSet.from_cases([case], strict=True)
    config = configure(system, "5R1V", tte=False, **options)
    return cases, config, simulate_case(cases, 0, config, record=True)


def stop_of(run, stage):
    """(speed at activation, distance and time from activation to standstill) from the signals."""
    sig = run.signals
    t_fire = run.outcome[f"t_{stage}_s"]
    k_fire = int(np.flatnonzero(np.isclose(sig["t"], t_fire))[0])
    k_stop = int(np.flatnonzero(sig["ego_v"] <= 0.0)[0])
    # standstill falls inside the step before k_stop: interpolate the time of v = 0 linearly
    v_prev = sig["ego_v"][k_stop - 1]
    t_stop = sig["t"][k_stop - 1] + v_prev / (v_prev - sig["ego_v"][k_stop]) * (sig["t"][k_stop] - sig["t"][k_stop - 1])
    return sig["ego_v"][k_fire], sig["ego_s"][k_stop] - sig["ego_s"][k_fire], t_stop - t_fire


@pytest.mark.parametrize("ego_kmh", [20, 40, 60])
@pytest.mark.parametrize("system,stage,decel", [("aeb", "aeb", 9.0), ("v2x", "pb", 4.0)])
def test_closed_loop_stop_matches_closed_form(ego_kmh, system, stage, decel):
    _, _, run = braking_run(ego_kmh, 1.0, system)
    assert run.outcome["avoided"]
    v, distance, time = stop_of(run, stage)
    assert v == pytest.approx(ego_kmh * KMH, rel=1e-9)  # constant speed until the activation
    assert distance == pytest.approx(stopping_distance(v, 0.12, 0.0, decel, 45.0), abs=2e-3)
    assert time == pytest.approx(stopping_time(v, 0.12, 0.0, decel, 45.0), abs=0.011)


@pytest.mark.parametrize("mu", [0.3, 0.6])
def test_friction_caps_the_achieved_deceleration(mu):
    # plans with mu g and may brake early enough, so it stops in time
    _, _, run = braking_run(40, mu, "aeb", friction_known=True, aeb_ttc_threshold_s=4.0)
    sig = run.signals
    g_mu = mu * 9.81
    assert np.nanmax(sig["decel"]) == pytest.approx(g_mu, rel=1e-12)
    assert np.nanmax(sig["command"]) == pytest.approx(9.0)
    v, distance, _ = stop_of(run, "aeb")
    # the achieved deceleration ramps with the jerk to mu g and stays there
    assert distance == pytest.approx(stopping_distance(v, 0.12, 0.0, g_mu, 45.0), abs=3e-3)
    assert distance > stopping_distance(v, 0.12, 0.0, 9.0, 45.0) + 1.0


def test_replay_reproduces_every_recorded_crash(default_cases, varied):
    for cases in (default_cases, varied):
        for engine in ("kernel", "reference"):
            subset = cases if engine == "kernel" else cases.subset(range(0, len(cases), 5))
            outcomes = precrash.simulate(subset, system="none", engine=engine)
            assert not outcomes["avoided"].any()
            np.testing.assert_allclose(outcomes["t_impact_s"], subset.t_contact, atol=1e-9)


def test_replay_follows_the_recording_exactly(default_cases):
    run = simulate_case(default_cases, 3, configure("none"), record=True)
    n = len(run.signals["t"])
    np.testing.assert_array_equal(run.signals["ego_x"], default_cases.ego_x[3, :n])
    np.testing.assert_array_equal(run.signals["ego_v"], default_cases.ego_v[3, :n])


def crossing_state(cases):
    """Initial geometry of a 90 degree crossing from the right: ego along +x, opponent along +y."""
    e = dict(x=cases.ego_x[0, 0], y=cases.ego_y[0, 0], v=cases.ego_v[0, 0], L=cases.ego_length[0], W=cases.ego_width[0])
    o = dict(x=cases.opp_x[0, 0], y=cases.opp_y[0, 0], v=cases.opp_v[0, 0], L=cases.opp_length[0], W=cases.opp_width[0])
    return e, o


def closed_form_ttc(e, o, t):
    """TTC at time t of the axis-aligned 90 degree crossing (both at constant speed)."""
    x_front = e["x"] + e["v"] * t + e["L"] / 2
    x_rear = e["x"] + e["v"] * t - e["L"] / 2
    y_front = o["y"] + o["v"] * t + o["L"] / 2
    y_rear = o["y"] + o["v"] * t - o["L"] / 2
    enter = max((o["x"] - o["W"] / 2 - x_front) / e["v"], (-e["W"] / 2 - y_front) / o["v"])
    leave = min((o["x"] + o["W"] / 2 - x_rear) / e["v"], (e["W"] / 2 - y_rear) / o["v"])
    return enter if enter <= leave else math.inf


def closed_form_x_crash(e, o, t, d_s=0.5):
    """Distance the ego front has to the tube's near face at time t."""
    return (o["x"] - o["W"] / 2 - d_s) - (e["x"] + e["v"] * t + e["L"] / 2)


@pytest.mark.parametrize("ego_kmh,opp_kmh", [(30, 20), (50, 40), (60, 60)])
def test_ttc_and_ttb_signals_against_closed_form(ego_kmh, opp_kmh):
    case = crossing_case("x", ego_kmh, opp_kmh, duration_s=4.0)
    cases = CaseSet.from_cases([case], strict=True)
    config = configure("aeb", "5R1V", tte=False, onboard_fov_deg=360.0)
    run = simulate_case(cases, 0, config, record=True)
    e, o = crossing_state(cases)
    sig = run.signals
    t_rel = sig["t"] - cases.t0[0]
    k_fire = int(np.flatnonzero(sig["aeb_active"])[0])
    checked = 0
    for k in range(0, k_fire + 1, 7):
        ttc = closed_form_ttc(e, o, t_rel[k])
        if math.isfinite(ttc) and ttc <= config.prediction.horizon_s:
            assert sig["aeb_ttc"][k] == pytest.approx(ttc, abs=1e-9)
            x_crash = closed_form_x_crash(e, o, t_rel[k])
            x_stop = stopping_distance(e["v"], 0.12, 0.0, 9.0, 45.0)
            assert sig["aeb_x_crash"][k] == pytest.approx(x_crash, abs=1e-9)
            assert sig["aeb_ttb"][k] == pytest.approx((x_crash - x_stop) / e["v"], abs=1e-9)
            checked += 1
    assert checked > 3


@pytest.mark.parametrize("ego_kmh,opp_kmh", [(20, 20), (30, 50), (50, 30), (60, 60)])
@pytest.mark.parametrize("system", ["aeb", "v2x"])
def test_trigger_time_against_closed_form(ego_kmh, opp_kmh, system):
    """Activation = first step at which TTB <= 0 and TTC <= threshold (detected early, no TTE)."""
    case = crossing_case("x", ego_kmh, opp_kmh, duration_s=6.0)
    cases = CaseSet.from_cases([case], strict=True)
    config = configure(system, "5R1V", tte=False, onboard_fov_deg=360.0, v2x_range_m=500.0, v2x_ttc_s=2.0)
    stage = "aeb" if system == "aeb" else "pb"
    e, o = crossing_state(cases)
    decel = getattr(config, stage).max_decel_mps2
    threshold = getattr(config, stage).ttc_threshold_s
    x_stop = stopping_distance(e["v"], 0.12, 0.0, decel, 45.0)
    t_ttb = (closed_form_x_crash(e, o, 0.0) - x_stop) / e["v"]
    t_ttc = closed_form_ttc(e, o, 0.0) - threshold
    delay = config.onboard.delay_s if stage == "aeb" else config.v2x.delay_s
    expected = cases.t0[0] + math.ceil(max(t_ttb, t_ttc, delay) / config.plant.dt_s - 1e-9) * config.plant.dt_s
    outcomes = {engine: precrash.simulate(cases, system, "5R1V", engine=engine, tte=False, onboard_fov_deg=360.0,
                                          v2x_range_m=500.0, v2x_ttc_s=2.0) for engine in ("kernel", "reference")}
    for frame in outcomes.values():
        assert frame[f"t_{stage}_s"].iat[0] == pytest.approx(expected, abs=1e-9)


def test_case_overlapping_at_first_sample_is_rejected_with_reason():
    """Issue 18: footprints that overlap at the first sample used to pass validation and crash
    the reference engine; such a case is rejected, with the reason, and the others still run."""
    good = crossing_case("good", 50.0, 30.0)
    ego = good.ego.trajectory
    from precrash.cases.model import Participant, Trajectory

    # the opponent sits on the ego from the start: same centre, crossing heading
    on_top = Trajectory(ego.t, ego.x, ego.y, ego.psi + math.pi / 2, ego.v, ego.a)
    bad = good.replace(case_id="inside", opponent=Participant("car", 4.5, 1.8, on_top))
    cases = CaseSet.from_cases([good, bad])
    assert list(cases.case_ids) == ["good"]
    (rejection,) = cases.rejected
    assert rejection.case_id == "inside"
    assert "overlap at the first common sample" in rejection.reason
    with pytest.raises(precrash.errors.InputError, match="case inside.*overlap at the first common sample"):
        CaseSet.from_cases([bad], strict=True)
    outcomes = simulate_configurations(cases, [configure("two-stage")], engine="reference")
    assert outcomes.precrash.rejected["case_id"].tolist() == ["inside"]
