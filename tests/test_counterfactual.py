"""Counterfactual crash causes (docs/causes.md): constructed crashes whose answer is known, the
case transforms, the bound on runs, and both engines equal on the re-simulations."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from factories import varied_cases
from precrash import schema
from precrash.analysis import counterfactual as cf
from precrash.cases.builders import arc_motion, crossing_case, lay_on_grid
from precrash.cases.caseset import CaseSet
from precrash.simulation import simulate_configurations
from precrash.systems.brakes import configure

#: The paper preset's evasion (it sets 3.0 m/s^2) and the option.
PAPER = {"evasion.lat_accel_mps2": 3.0, "causes.counterfactual": True}
CF_COLUMNS = [c.name for c in schema.COUNTERFACTUAL_COLUMNS]


def late_swerve(case_id: str) -> object:
    """The opponent drives on a line that misses the ego, then bends into its path over the last 6 m."""
    ego = arc_motion(-2.25, 0.0, 0.0, speed_kmh=40)
    opp = arc_motion(1.0, -1.8, math.pi / 2, speed_kmh=25, curvature=0.12, turn_length_m=6.0)
    return lay_on_grid(case_id, ego, opp, duration_s=6.0, mu=1.0)


#: Constructed crashes of the AEB 1R/1V and the one removal that saves each (all others fail).
KNOWN = {
    "occluded": (crossing_case("occluded", 40, 30, obstruction="building", obstruction_gap_m=2.0), {"det"}),
    "slippery": (crossing_case("slippery", 30, 30, mu=0.3), {"fri_known", "fri_1"}),
    "tte-delayed": (crossing_case("tte-delayed", 60, 10, impact_fraction=0.1), {"tte"}),
    "accelerating": (crossing_case("accelerating", 30, 30, ego_accel_mps2=2.0, ego_accel_duration_s=3.0), {"ego_a"}),
    "late-swerve": (late_swerve("late-swerve"), {"ste"}),
}


def _true(value) -> bool:
    return not pd.isna(value) and bool(value)


@pytest.fixture(scope="module")
def known_outcomes():
    cases = CaseSet.from_cases([case for case, _ in KNOWN.values()], strict=True)
    config = configure("aeb", "1R1V", settings=PAPER)
    return cases, config, simulate_configurations(cases, [config]).set_index("case_id")


@pytest.mark.parametrize("name", list(KNOWN))
def test_only_the_known_removal_saves_a_constructed_crash(known_outcomes, name):
    _, _, outcomes = known_outcomes
    row = outcomes.loc[name]
    assert not row["avoided"]
    saved = {r for r in cf.REMOVALS if _true(row[f"cf_saved_{r}"])}
    assert saved == KNOWN[name][1]
    assert row["cf_order"] == 1 and set(row["cf_sets"].split("|")) == KNOWN[name][1]
    # every removal that applies was run once, no more (a single removal saves it: no pairs)
    applied = [r for r in cf.REMOVALS if not pd.isna(row[f"cf_saved_{r}"])]
    replayed = [r for r in cf.REPLAYED if r in applied]
    assert [r for r in cf.REPLAYED if not pd.isna(row[f"cf_replay_crash_{r}"])] == replayed
    assert row["cf_runs"] == len(applied) + len(replayed)


def test_the_straightened_swerve_still_crashes_without_a_system(known_outcomes):
    """The straight paths keep the conflict: the AEB avoids that crash, it does not vanish by itself."""
    row = known_outcomes[2].loc["late-swerve"]
    assert _true(row["cf_saved_ste"]) and _true(row["cf_replay_crash_ste"])


def test_rule_based_cause_of_the_constructed_crashes(known_outcomes):
    """The rules name the same causes as the re-simulations on these clear cases."""
    _, _, outcomes = known_outcomes
    assert outcomes.loc[list(KNOWN), "cause"].tolist() == ["det", "fri", "tte", "ego_a", "ste"]


def test_engines_equal_on_the_counterfactual_runs(known_outcomes):
    cases, config, kernel = known_outcomes
    reference = simulate_configurations(cases, [config], engine="reference").set_index("case_id")
    pd.testing.assert_frame_equal(kernel[CF_COLUMNS], reference[CF_COLUMNS])


def _engines_equal_on_varied(n: int, seed: int, system: str) -> pd.DataFrame:
    cases = CaseSet.from_cases(varied_cases(n, seed=seed), strict=True)
    config = configure(system, "1V", v2x_ttc_s=1.25, settings=PAPER)
    kernel = simulate_configurations(cases, [config])
    reference = simulate_configurations(cases, [config], engine="reference")
    pd.testing.assert_frame_equal(kernel[CF_COLUMNS], reference[CF_COLUMNS])
    return kernel


@pytest.mark.slow  # the reference engine over some 30 runs (20 s on the shared machine); the constructed crashes' test is fast
def test_engines_equal_on_a_varied_sample():
    """Random crashes (turning, accelerating, occluded, slippery) with the 2-stage brake: the same answers."""
    kernel = _engines_equal_on_varied(5, 8, "two-stage")
    assert (~kernel["avoided"]).sum() == 3


@pytest.mark.slow
@pytest.mark.parametrize("system", ["aeb", "v2x", "two-stage"])
def test_engines_equal_on_many_varied_crashes(system):
    kernel = _engines_equal_on_varied(60, 11, system)
    assert (kernel["cf_order"] >= 2).any()  # pairs (or triples) compared too


def test_pairs_when_no_single_removal_saves_it():
    """A fast crossing where the TTC threshold and TTE both hold the AEB back: neither alone saves it,
    the pair does; the bound on runs holds."""
    case = crossing_case("fast", 80, 10, impact_fraction=0.1)
    outcomes = simulate_configurations(CaseSet.from_cases([case], strict=True), [configure("aeb", "1R1V", settings=PAPER)])
    row = outcomes.iloc[0]
    assert not any(_true(row[f"cf_saved_{r}"]) for r in cf.REMOVALS)
    assert row["cf_order"] == 2 and "tte+ttc" in row["cf_sets"].split("|")
    assert row["cf_runs"] <= cf.MAX_RUNS_PER_CRASH


def test_no_columns_without_the_option_and_none_for_avoided_runs(known_outcomes):
    cases, _, outcomes = known_outcomes
    plain = simulate_configurations(cases, [configure("aeb", "1R1V", settings={"evasion.lat_accel_mps2": 3.0})])
    assert plain[CF_COLUMNS].isna().all().all()
    avoided = simulate_configurations(cases, [configure("aeb", "1R1V", settings={**PAPER, "aeb.use_tte": False,
                                                                                  "plant.friction_known": True})])
    assert avoided.loc[avoided["avoided"], CF_COLUMNS].isna().all().all()
    assert list(outcomes.columns[-len(CF_COLUMNS):]) == CF_COLUMNS


def test_removals_are_the_schema_columns():
    assert cf.REMOVALS == schema.COUNTERFACTUAL_REMOVALS
    assert cf.MAX_RUNS_PER_CRASH == 8 + 2 + 21 + 35


# -- the case transforms -----------------------------------------------------------------------------
def _one(case) -> CaseSet:
    return CaseSet.from_cases([case], strict=True)


def test_straightening_holds_heading_and_speed_profile():
    cases = _one(late_swerve("s"))
    config = configure("aeb", "1R1V")
    n = int(cases.n_samples[0])
    crash = cf.Crash(0, 0, k_impact=n - 1, k_known=-1)
    copy = cases.subset([0])
    cf.transform_case(copy, 0, ("ste",), config, crash)
    k0 = cf.steering_window_start(config, int(cases.k_contact[0]), n - 1, cases.dt)
    assert k0 == n - 1 - 125  # the AEB's 1.25 s window
    np.testing.assert_array_equal(copy.opp_psi[0, k0:n], cases.opp_psi[0, k0])
    np.testing.assert_array_equal(copy.opp_v[0], cases.opp_v[0])
    np.testing.assert_array_equal(copy.opp_x[0, :k0 + 1], cases.opp_x[0, :k0 + 1])
    # the same arc lengths along the straight line
    steps = np.hypot(np.diff(copy.opp_x[0, :n]), np.diff(copy.opp_y[0, :n]))
    np.testing.assert_allclose(steps, np.diff(cases.opp_s[0, :n]), atol=1e-9)
    assert np.ptp(cases.opp_psi[0, k0:n]) > math.radians(10)


def test_held_opponent_speed_from_the_known_step():
    case = crossing_case("a", 40, 20, opp_accel_mps2=2.0, opp_accel_duration_s=2.0)
    cases = _one(case)
    n = int(cases.n_samples[0])
    k_known = 100
    copy = cases.subset([0])
    cf.transform_case(copy, 0, ("opp_a",), configure("aeb"), cf.Crash(0, 0, n - 1, k_known))
    held = cases.opp_v[0, k_known]
    np.testing.assert_array_equal(copy.opp_v[0, k_known:], held)
    np.testing.assert_array_equal(copy.opp_a[0, k_known:], 0.0)
    travelled = np.hypot(copy.opp_x[0, n - 1] - copy.opp_x[0, k_known], copy.opp_y[0, n - 1] - copy.opp_y[0, k_known])
    assert travelled == pytest.approx(held * cases.dt * (n - 1 - k_known), abs=1e-6)  # a straight path
    np.testing.assert_array_equal(copy.opp_x[0, :k_known + 1], cases.opp_x[0, :k_known + 1])


def test_why_shows_the_rules_and_the_counterfactual(known_outcomes):
    from precrash.analysis.timeline import explain

    cases, config, _ = known_outcomes
    text = explain(cases, "occluded", config)
    assert "crash cause: Det" in text
    lines = {line.split(":")[0].strip(): line for line in text.splitlines() if ": " in line}
    assert lines["det"].rstrip().endswith("avoided") and lines["ttc"].rstrip().endswith("crash")
    assert lines["fri_1"].rstrip().endswith("cannot change the run")
    assert "smallest saving set (1): det" in text


def test_tables_and_figure_of_the_constructed_crashes(known_outcomes):
    from precrash.report.counterfactual import counterfactual_tables, saved_chart_data
    from precrash.report.figures import saved_chart

    _, config, outcomes = known_outcomes
    frame = outcomes.reset_index()
    frame["label"], frame["variant"] = config.label(), ""
    tables = {t.name: t for t in counterfactual_tables(frame)}
    saved = tables["counterfactual_saved"].cells()
    row = f"{config.label()} (5 crashes)"
    assert saved.loc[row, "Det"].startswith("20.0 ") and saved.loc[row, "Fri (μ = 1)"].startswith("20.0 ")
    assert saved.loc[row, "needs a pair"].startswith("0.0 ")
    agreement = tables[next(n for n in tables if n.startswith("counterfactual_agreement_"))].cells()
    assert agreement.loc["Det (1)", "Det"].startswith("100.0 ") and agreement.loc["Det (1)", "TTE"].startswith("0.0 ")
    assert agreement.loc["Ste (1)", "Ste"].startswith("100.0 ")
    assert agreement.loc["Ste (1)", "Ste: no crash without a system"].startswith("0.0 ")
    assert "counterfactual_not_classified" not in tables  # the rules classify every one of them
    figure = saved_chart(saved_chart_data(frame))
    assert len(figure.axes) == 1
