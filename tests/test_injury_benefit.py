"""From runs to people: participant table, expected casualties, per-case and yearly benefit."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from precrash.errors import InputError
from precrash.injury import (
    case_benefit,
    case_casualties,
    case_masses,
    default_registry,
    delta_v,
    expected_casualties,
    participant_table,
    raised_harm_runs,
    yearly_benefit,
)
from test_injury_risk import synthetic_risk


def outcomes() -> pd.DataFrame:
    rows = [
        # case, config, avoided, v_ego, v_opp, angle, weight
        ("c1", "none", False, 12.0, 8.0, 90.0, 10.0),
        ("c2", "none", False, 10.0, 5.0, -90.0, 20.0),
        ("c3", "none", False, 9.0, 9.0, 100.0, 30.0),
        ("c1", "aeb", False, 6.0, 8.0, 90.0, 10.0),
        ("c2", "aeb", True, 0.0, 0.0, np.nan, 20.0),
        ("c3", "aeb", False, 6.0, 9.0, 175.0, 30.0),
    ]
    return pd.DataFrame(rows, columns=["case_id", "config", "avoided", "ego_impact_speed_mps",
                                       "opp_impact_speed_mps", "impact_angle_deg", "weight"])


def masses() -> pd.DataFrame:
    return case_masses(["c1", "c2", "c3"], ["car"] * 3, ["car", "bicycle", "car"])


def test_participant_table_has_the_delta_v_of_both_and_zero_when_avoided():
    table = participant_table(outcomes(), masses())
    assert len(table) == 12
    m = masses().set_index("case_id")
    row = table[(table.case_id == "c2") & (table.config == "none")].set_index("participant")
    dv = delta_v(10.0, 5.0, -90.0, m.loc["c2", "ego_mass_kg"], m.loc["c2", "opp_mass_kg"])
    assert row.loc["ego", "delta_v_mps"] == pytest.approx(float(dv.ego_mps))
    assert row.loc["opponent", "delta_v_mps"] == pytest.approx(float(dv.opp_mps))
    assert row.loc["opponent", "population"] == "cyclist"
    assert row.loc["ego", "population"] == "car_occupant_vs_cyclist"
    assert row.loc["opponent", "car_impact_speed_kmh"] == pytest.approx(36.0)
    assert row.loc["ego", "delta_v_kmh"] == pytest.approx(3.6 * row.loc["ego", "delta_v_mps"])
    avoided = table[(table.case_id == "c2") & (table.config == "aeb")]
    assert (avoided["delta_v_mps"] == 0).all() and avoided["avoided"].all()
    car = table[(table.case_id == "c1") & (table.config == "none")].set_index("participant")
    assert car.loc["opponent", "population"] == "car_occupant"
    assert car.loc["opponent", "impact"] in ("near_side", "far_side", "frontal", "rear")
    assert table["mass_defaulted"].all()


def test_bad_input_names_table_case_and_column():
    bad = outcomes()
    bad.loc[0, "opp_impact_speed_mps"] = np.nan
    with pytest.raises(InputError) as error:
        participant_table(bad, masses())
    assert "case c1" in str(error.value) and "column opp_impact_speed_mps" in str(error.value)
    with pytest.raises(InputError, match="column missing"):
        participant_table(outcomes().drop(columns="weight"), masses())
    with pytest.raises(InputError, match="no masses"):
        participant_table(outcomes(), masses().iloc[:2])


def test_empty_slots_give_nan_not_numbers_and_avoided_gives_zero():
    registry = default_registry()
    expected = expected_casualties(participant_table(outcomes(), masses()), registry)
    crashed = ~expected["avoided"]
    assert (expected.loc[~crashed, ["risk_mais2", "risk_mais3", "risk_killed"]] == 0).all().all()
    occupant = crashed & (expected["population"] == "car_occupant")
    cyclist = crashed & (expected["population"] == "cyclist")
    driver_vs_bike = crashed & (expected["population"] == "car_occupant_vs_cyclist")
    assert occupant.any() and cyclist.any() and driver_vs_bike.any()
    # car occupants: every severity from the function of their impact type's slot
    for severity, name in (("MAIS2+", "mais2"), ("MAIS3+", "mais3"), ("fatal", "killed")):
        for row in expected[occupant].itertuples():
            function = registry.function(f"car_occupant/{row.impact}/{severity}")
            assert getattr(row, f"risk_{name}") == pytest.approx(float(function(row.delta_v_kmh)), rel=1e-12)
    # cyclists: fatal by the car's impact speed (Rosén and Sander), MAIS2+ and MAIS3+ empty
    rosen = registry.function("cyclist/any/fatal")
    assert np.allclose(expected.loc[cyclist, "risk_killed"], rosen(expected.loc[cyclist, "car_impact_speed_kmh"]))
    assert expected.loc[cyclist, ["risk_mais2", "risk_mais3"]].isna().all().all()
    assert expected.loc[driver_vs_bike, ["risk_mais2", "risk_mais3", "risk_killed"]].isna().all().all()
    cases = case_casualties(expected)
    assert cases.loc[cases.avoided, "mais3"].eq(0).all()
    # a car-bicycle crash has participants without a function: its total is unknown
    by_run = cases.set_index(["config", "case_id"])
    assert np.isnan(by_run.loc[("none", "c2"), "mais3"]) and np.isnan(by_run.loc[("none", "c2"), "killed"])
    # per population: each is counted where its own slots are filled
    assert by_run.loc[("none", "c2"), "killed_car_occupant"] == 0  # a car-bicycle crash has no car_occupant
    assert by_run.loc[("none", "c2"), "killed_cyclist"] > 0 and np.isnan(by_run.loc[("none", "c2"), "mais3_cyclist"])
    assert by_run.loc[("none", "c1"), "killed_car_occupant"] == pytest.approx(
        expected[(expected.config == "none") & (expected.case_id == "c1")]["risk_killed"].sum())
    assert by_run.loc[("none", "c1"), "killed_cyclist"] == 0
    yearly = yearly_benefit(cases, "none", n_boot=200, seed=2,
                            measures=["killed_car_occupant", "killed_cyclist", "mais3_cyclist"])
    row = yearly.set_index("config").loc["aeb"]
    assert np.isfinite(row["killed_car_occupant_spared"]) and np.isnan(row["mais3_cyclist_spared"])
    # the aeb avoids c2 (car-bicycle): the cyclist's whole baseline risk is spared, by avoiding it
    assert row["killed_cyclist_spared"] == pytest.approx(row["killed_cyclist_without"])
    assert row["killed_cyclist_spared_avoided"] == pytest.approx(row["killed_cyclist_without"])
    assert row["killed_cyclist_spared_mitigated"] == 0
    assert row["avoided_per_year"] == 20.0 and row["avoided_per_year_lo"] <= 20.0 <= row["avoided_per_year_hi"]


def registry_with_test_functions():
    """Every slot filled with a test-only function (steeper for higher severities)."""
    registry = default_registry()
    for slot in registry.slots():
        shift = {"MAIS2+": 0.0, "MAIS3+": 1.5, "fatal": 3.0}[slot.severity]
        registry = registry.register(slot, synthetic_risk(-4.0 - shift, 0.08, id="test-only"), choose=True)
    return registry


def test_expected_casualties_per_case_and_the_yearly_benefit():
    expected = expected_casualties(participant_table(outcomes(), masses()), registry_with_test_functions())
    cases = case_casualties(expected)
    # Per run: the sum over both participants of each one's risk.
    one = expected[(expected.case_id == "c1") & (expected.config == "none")]
    assert cases.set_index(["config", "case_id"]).loc[("none", "c1"), "mais3"] == pytest.approx(one["risk_mais3"].sum())
    assert (cases["mais2"] >= cases["mais3"]).all() and (cases["mais3"] >= cases["killed"]).all()
    per_case = case_benefit(cases, "none")
    assert np.allclose(per_case["mais3_spared"], per_case["mais3_without"] - per_case["mais3_with"])
    yearly = yearly_benefit(cases, "none", n_boot=500, seed=1).set_index("config")
    w = cases[cases.config == "none"].set_index("case_id")["weight"]
    base = cases[cases.config == "none"].set_index("case_id")["mais3"]
    aeb = cases[cases.config == "aeb"].set_index("case_id")["mais3"]
    assert yearly.loc["aeb", "mais3_spared"] == pytest.approx(float((w * (base - aeb)).sum()))
    assert yearly.loc["aeb", "mais3_spared_lo"] <= yearly.loc["aeb", "mais3_spared"] <= yearly.loc["aeb", "mais3_spared_hi"]
    # The baseline against itself: the baseline counts, nothing spared, a zero-width interval.
    assert yearly.loc["none", "mais3_with"] == pytest.approx(yearly.loc["none", "mais3_without"])
    assert yearly.loc["none", "mais3_spared"] == 0 and yearly.loc["none", "mais3_spared_hi"] == 0
    assert yearly.loc["aeb", "avoided_share"] == pytest.approx(20.0 / 60.0)
    assert yearly.loc["none", "avoided_share"] == 0
    assert yearly.loc["aeb", "avoided_share_lo"] <= 20 / 60 <= yearly.loc["aeb", "avoided_share_hi"]


def test_yearly_benefit_needs_the_same_cases_in_every_configuration():
    cases = case_casualties(expected_casualties(participant_table(outcomes(), masses()), registry_with_test_functions()))
    with pytest.raises(InputError, match="baseline's 3 cases"):
        yearly_benefit(cases[~((cases.config == "aeb") & (cases.case_id == "c3"))], "none", n_boot=50)
    with pytest.raises(InputError, match="baseline"):
        yearly_benefit(cases, "v2x", n_boot=50)


def test_yearly_benefit_does_not_depend_on_the_order_of_the_rows():
    cases = case_casualties(expected_casualties(participant_table(outcomes(), masses()), registry_with_test_functions()))
    in_order = yearly_benefit(cases, "none", n_boot=100, seed=3)
    # the other configurations' rows in reverse case order (the baseline's order is the bootstrap's)
    aeb_reversed = pd.concat([cases[cases.config == c].iloc[:: 1 if c == "none" else -1] for c in cases.config.unique()])
    pd.testing.assert_frame_equal(yearly_benefit(aeb_reversed, "none", n_boot=100, seed=3), in_order)


def test_runs_with_a_slower_ego_but_a_harder_hit_are_listed_and_explained():
    expected = expected_casualties(participant_table(outcomes(), masses()), registry_with_test_functions())
    listed = raised_harm_runs(expected, "none")
    # c3: the ego is slower (9 -> 6 m/s) but the impact turns almost head-on (100 -> 175 deg).
    assert set(listed["case_id"]) == {"c3"}
    assert (listed["config"] == "aeb").all()
    assert listed["explanation"].str.contains("impact angle 100.0 -> 175.0").all()
    # c1: slower ego, same geometry: both delta-vs fall, so it is not listed; c2 is avoided.
    c1 = expected[expected.case_id == "c1"].pivot(index="participant", columns="config", values="delta_v_mps")
    assert (c1["aeb"] < c1["none"]).all()


def test_a_harder_hit_from_a_small_turn_of_the_impact_angle_alone_is_explained_by_it():
    # SYN0933-like: the ego slows from 1.2930 to 1.2928 m/s and the angle turns by 0.04 deg, the
    # opponent's speed along the ego heading (6.389 cos 81.7 deg = 0.92 m/s) stays below the ego's
    frame = pd.DataFrame([("k", "none", False, 1.2930, 6.389, -81.74, 1.0), ("k", "aeb", False, 1.2928, 6.389, -81.78, 1.0)],
                         columns=["case_id", "config", "avoided", "ego_impact_speed_mps", "opp_impact_speed_mps",
                                  "impact_angle_deg", "weight"])
    parts = participant_table(frame, case_masses(["k"], ["car"], ["bicycle"]))
    rel = [np.hypot(v1 - 6.389 * np.cos(np.radians(a)), 6.389 * np.sin(np.radians(a))) for v1, a in ((1.2930, -81.74), (1.2928, -81.78))]
    assert rel[1] > rel[0]  # the angle's turn outweighs the slower ego
    listed = raised_harm_runs(parts, "none")
    assert len(listed) == 2 and set(listed["participant"]) == {"ego", "opponent"}
    text = listed["explanation"].iloc[0]
    assert "impact angle -81.7400 -> -81.7800 deg" in text and f"{rel[0]:.6f} -> {rel[1]:.6f} m/s" in text
    assert not listed["explanation"].str.startswith("changed impact configuration").any()


def test_avoided_crashes_spare_their_whole_risk_and_slower_ones_the_difference():
    """Random runs with the project's registry: per case, an avoided crash spares its baseline
    risk (all of it, in the avoided part), a crash that remains spares the difference of the risks
    (in the mitigated part); per year, the parts add up, the spared never exceed the baseline,
    and the intervals cover the estimates."""
    rng = np.random.default_rng(29)
    n = 300
    ids = [f"r{i}" for i in range(n)]
    speed = rng.uniform(3.0, 18.0, n)
    opp = rng.uniform(0.0, 12.0, n)
    angle = rng.uniform(-180.0, 180.0, n)
    avoided = rng.random(n) < 0.4
    slower = speed * rng.uniform(0.2, 1.0, n)
    frame = pd.DataFrame({
        "case_id": ids * 2, "config": ["none"] * n + ["sys"] * n, "avoided": np.r_[np.zeros(n, bool), avoided],
        "ego_impact_speed_mps": np.r_[speed, np.where(avoided, 0.0, slower)],
        "opp_impact_speed_mps": np.r_[opp, np.where(avoided, 0.0, opp)],
        "impact_angle_deg": np.r_[angle, np.where(avoided, np.nan, angle)], "weight": np.tile(rng.uniform(1, 20, n), 2)})
    kinds = np.where(rng.random(n) < 0.6, "car", "bicycle")
    cases = case_casualties(expected_casualties(participant_table(frame, case_masses(ids, ["car"] * n, kinds)),
                                                default_registry()))
    measures = ["mais2_car_occupant", "mais3_car_occupant", "killed_car_occupant", "killed_cyclist"]
    per_case = case_benefit(cases, "none", measures).set_index(["config", "case_id"]).loc["sys"].loc[ids]
    for m in measures:
        without, with_ = per_case[f"{m}_without"].to_numpy(), per_case[f"{m}_with"].to_numpy()
        assert np.all(with_[avoided] == 0)
        np.testing.assert_allclose(per_case[f"{m}_spared_avoided"].to_numpy()[avoided], without[avoided])
        assert np.all(per_case[f"{m}_spared_mitigated"].to_numpy()[avoided] == 0)
        np.testing.assert_allclose(per_case[f"{m}_spared"].to_numpy()[~avoided], (without - with_)[~avoided])
        assert np.all(per_case[f"{m}_spared_avoided"].to_numpy()[~avoided] == 0)
        assert np.all(per_case[f"{m}_spared"].to_numpy() <= without)
    yearly = yearly_benefit(cases, "none", n_boot=400, seed=4, measures=measures).set_index("config").loc["sys"]
    for m in measures:
        assert yearly[f"{m}_spared"] == pytest.approx(yearly[f"{m}_spared_avoided"] + yearly[f"{m}_spared_mitigated"])
        assert 0 < yearly[f"{m}_spared"] <= yearly[f"{m}_without"]
        for part in ("with", "spared", "spared_avoided", "spared_mitigated"):
            assert yearly[f"{m}_{part}_lo"] <= yearly[f"{m}_{part}"] <= yearly[f"{m}_{part}_hi"], (m, part)
    # a slower ego in these random geometries mostly, not always, lowers the risk
    assert yearly["killed_car_occupant_spared_mitigated"] > 0
