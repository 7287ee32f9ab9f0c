"""The crash-cause analysis: one constructed case per cause, invariants, tie-breaking."""

import math

import pytest

import precrash
from precrash.analysis.causes import FLAGS, stage_cause
from precrash.cases.builders import arc_motion, crossing_case, lay_on_grid
from precrash.cases.caseset import CaseSet
from precrash.systems.brakes import configure
from precrash.vocabulary import cause_label


def turning_opponent(mu=1.0):
    """The opponent bends into the ego's path over its last 12 m (heading change ~70 deg)."""
    ego = arc_motion(-2.25, 0.0, 0.0, speed_kmh=30)
    opp = arc_motion(0.9, -1.0, math.radians(90), speed_kmh=30, curvature=0.1, turn_length_m=12)
    return lay_on_grid("turning-opponent", ego, opp, duration_s=5.0, mu=mu)


def drifting_ego():
    """The ego drifts left on a gentle curve (< 10 deg in the last 1.25 s) into an oncoming car."""
    psi0, curvature = 0.12, 0.006
    ego = arc_motion(-2.25 * math.cos(psi0), -2.25 * math.sin(psi0), psi0, speed_kmh=40, curvature=curvature, turn_length_m=psi0 / curvature)
    opp = arc_motion(2.3, 1.6, math.pi, speed_kmh=40)
    return lay_on_grid("drifting-ego", ego, opp, duration_s=5.0, mu=1.0)


# name: (case, simulate options, expected label, flags that must be set)
CONSTRUCTED = {
    "Detection": (lambda: crossing_case("hidden", 40, 30, obstruction="building", obstruction_gap_m=2.5), dict(system="aeb"), "Det", {"flag_aeb_det"}),
    "TTE": (lambda: crossing_case("fast", 60, 30), dict(system="aeb", evade_lat_accel_mps2=6.0), "TTE", {"flag_aeb_tte"}),
    "TTC": (lambda: crossing_case("fast", 60, 30), dict(system="v2x", v2x_ttc_s=1.25), "TTC", {"flag_pb_ttc"}),
    "Ego acceleration": (lambda: crossing_case("pulling-out", 40, 30, ego_accel_mps2=2.0, ego_accel_duration_s=3.0), dict(system="two-stage"), "Ego a x2", {"flag_aeb_ego_a", "flag_pb_ego_a"}),
    "Friction": (lambda: crossing_case("icy", 40, 30, mu=0.3), dict(system="aeb", tte=False), "Fri", {"flag_aeb_fri"}),
    "Friction & TTC": (lambda: crossing_case("icy-fast", 50, 30, mu=0.3), dict(system="two-stage", tte=False, v2x_ttc_s=1.25), "Fri & TTC", {"flag_aeb_fri", "flag_pb_ttc"}),
    "Steering": (turning_opponent, dict(system="v2x"), "Ste", {"flag_pb_ste"}),
    "Friction with Steering": (lambda: turning_opponent(mu=0.3), dict(system="aeb", tte=False), "Fri", {"flag_aeb_fri", "flag_aeb_ste"}),
    "Opponent acceleration": (lambda: crossing_case("braking-opponent", 40, 10, opp_accel_mps2=-4, opp_accel_duration_s=1.5, impact_fraction=0.25), dict(system="v2x"), "Opp a", {"flag_pb_opp_a"}),
    "Not classified": (drifting_ego, dict(system="aeb", tte=False), "N. c.", set()),
    # flag combinations and 2-stage pairs of the paper's figures
    "Friction with Opponent acceleration": (lambda: crossing_case("braking-opponent-icy", 40, 10, opp_accel_mps2=-4, opp_accel_duration_s=1.5, impact_fraction=0.25, mu=0.6), dict(system="aeb", tte=False), "Fri", {"flag_aeb_fri", "flag_aeb_opp_a"}),
    "2-stage Det & TTC": (lambda: crossing_case("hidden-fast", 60, 30, obstruction="building", obstruction_gap_m=2.5), dict(system="two-stage", v2x_ttc_s=1.25), "Det & TTC", {"flag_aeb_det", "flag_pb_ttc"}),
    "2-stage Fri & Ste": (lambda: turning_opponent(mu=0.6), dict(system="two-stage", tte=False), "Fri & Ste", {"flag_aeb_fri", "flag_aeb_ste", "flag_pb_ste"}),
    "2-stage Fri & N. c.": (lambda: drifting_ego().replace(mu=0.6), dict(system="two-stage", tte=False), "Fri & N. c.", {"flag_aeb_fri"}),
}


@pytest.mark.parametrize("name", list(CONSTRUCTED))
def test_constructed_case_is_classified_as_designed(name):
    build, options, label, flags = CONSTRUCTED[name]
    cases = CaseSet.from_cases([build()], strict=True)
    for engine in ("kernel", "reference"):
        row = precrash.simulate(cases, engine=engine, **options).iloc[0]
        assert not row["avoided"]
        assert cause_label(row["cause"]) == label, (engine, row["cause"])  # keys stored, labels shown
        set_flags = {c for c in row.index if c.startswith("flag_") and row[c]}
        assert set_flags == flags, (engine, set_flags)


def test_avoided_crash_has_no_cause():
    cases = CaseSet.from_cases([crossing_case("easy", 30, 30)], strict=True)
    row = precrash.simulate(cases, system="two-stage").iloc[0]
    assert row["avoided"] and row.isna()["cause"] and not any(row[c] for c in row.index if c.startswith("flag_"))


@pytest.mark.parametrize("system", ["aeb", "v2x", "two-stage"])
def test_every_crash_has_exactly_one_label(default_cases, varied, system):
    for cases in (default_cases, varied):
        outcomes = precrash.simulate(cases, system=system, sensor_set="1R1V", v2x_ttc_s=1.5)
        crashed = ~outcomes["avoided"]
        assert outcomes.loc[crashed, "cause"].notna().all()
        assert outcomes.loc[~crashed, "cause"].isna().all()
        shares = outcomes["cause"].astype(object).fillna("Avoided").value_counts(normalize=True)
        assert shares.sum() == pytest.approx(1.0)
        assert shares.get("Avoided", 0.0) == pytest.approx(outcomes["avoided"].mean())


def test_no_system_crashes_are_labelled(default_cases):
    outcomes = precrash.simulate(default_cases, system="none")
    assert (outcomes["cause"] == "no_system").all()


def summary(**fields):
    base = {"t_star_s": 1.0, "t_det_s": math.nan, "t_tte_s": math.nan, "t_ttc_s": math.nan, "t_ego_a_s": math.nan, "steering": 0.0, "opp_accel": 0.0}
    base.update(fields)
    return base


def test_trigger_cause_is_the_longest_delay_with_ties_in_order():
    p = configure("two-stage", "1R1V")
    s = summary(t_det_s=1.3, t_tte_s=1.5, t_ttc_s=1.5, t_ego_a_s=1.0)
    assert stage_cause(s, 1.5, 1.0, "aeb", p).primary == "tte"  # TTE and TTC tie: TTE comes first
    assert stage_cause(s, 1.5, 1.0, "pb", p).primary == "ttc"  # the partial brake has no TTE condition
    never = summary(t_det_s=1.1, t_tte_s=1.2, t_ttc_s=math.nan, t_ego_a_s=1.0)
    assert stage_cause(never, math.nan, 1.0, "aeb", p).primary == "ttc"  # never held: infinite delay


def test_on_time_activation_is_never_a_trigger_cause():
    p = configure("two-stage", "1R1V")
    on_time = summary(t_det_s=1.0, t_tte_s=1.01, t_ttc_s=1.0, t_ego_a_s=1.0)
    assert stage_cause(on_time, 1.01, 1.0, "aeb", p).primary == "nc"
    assert stage_cause(on_time, 1.01, 0.5, "aeb", p).primary == "fri"
    assert stage_cause(on_time, 1.01, 0.5, "aeb", configure("two-stage", "1R1V", friction_known=True)).primary == "nc"
    # partial brake plans 4 m/s^2: mu 0.45 (4.41 m/s^2) is enough, 0.4 is not
    assert stage_cause(on_time, 1.01, 0.45, "pb", p).primary == "nc"
    assert stage_cause(on_time, 1.01, 0.40, "pb", p).primary == "fri"


def test_without_t_star_only_steering_opponent_or_unclassified():
    p = configure("two-stage", "1R1V")
    assert stage_cause(summary(t_star_s=math.nan, steering=1.0, opp_accel=1.0), math.nan, 0.2, "aeb", p).primary == "ste"
    assert stage_cause(summary(t_star_s=math.nan, opp_accel=1.0), math.nan, 0.2, "aeb", p).primary == "opp_a"
    result = stage_cause(summary(t_star_s=math.nan), math.nan, 0.2, "aeb", p)
    assert result.primary == "nc" and not result.flags


def test_flag_columns_cover_every_flag():
    outcomes = precrash.simulate("default", system="two-stage")
    for stage in ("aeb", "pb"):
        for flag in FLAGS:
            assert outcomes[f"flag_{stage}_{flag}"].dtype == bool
