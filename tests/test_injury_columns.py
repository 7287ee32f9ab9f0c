"""The injury columns of the outcome table: masses, delta-v, impact type and the risk of each severity per run."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

import precrash
from precrash import schema
from precrash.injury import default_registry
from precrash.injury.columns import case_masses_of, injury_columns, run_casualties
from precrash.injury.masses import DEFAULT_MASS_KG


@pytest.fixture(scope="module")
def outcomes(default_cases):
    subset = default_cases.subset(np.arange(120))
    none = precrash.simulate(subset, system="none")
    aeb = precrash.simulate(subset, system="aeb")
    return subset, none, aeb


def test_simulate_returns_the_injury_columns_with_their_dtypes(outcomes):
    _, none, aeb = outcomes
    for frame in (none, aeb):
        for column in schema.INJURY_COLUMNS:
            assert column.name in frame.columns, column.name
            assert str(frame[column.name].dtype) == str(column.dtype), column.name
            assert column.doc
    assert {c.unit for c in schema.INJURY_COLUMNS if c.name.startswith("delta_v")} == {"m/s"}


def test_delta_v_columns_conserve_momentum_and_are_zero_when_avoided(outcomes):
    _, none, aeb = outcomes
    for frame in (none, aeb):
        crash = frame[~frame["avoided"]]
        assert len(crash) > 50
        # equal and opposite impulses: m1 |dv1| = m2 |dv2|
        np.testing.assert_allclose(crash["ego_mass_kg"] * crash["delta_v_ego_mps"],
                                   crash["opp_mass_kg"] * crash["delta_v_opp_mps"], rtol=1e-12)
        # plastic impact: the delta-vs add up to the closing speed
        a = np.radians(crash["impact_angle_deg"])
        closing = np.hypot(crash["ego_impact_speed_mps"] - crash["opp_impact_speed_mps"] * np.cos(a),
                           crash["opp_impact_speed_mps"] * np.sin(a))
        np.testing.assert_allclose(crash["delta_v_ego_mps"] + crash["delta_v_opp_mps"], closing, rtol=1e-12)
        avoided = frame[frame["avoided"]]
        assert (avoided[["delta_v_ego_mps", "delta_v_opp_mps", "risk_killed_ego"]] == 0).all().all()
        assert avoided["pdof_ego_deg"].isna().all() and avoided["impact_ego"].isna().all()
    assert aeb["avoided"].any()


def test_risk_columns_come_from_the_registry_and_are_nan_where_the_slot_is_empty(outcomes, default_cases):
    subset, none, _ = outcomes
    registry = default_registry()
    car_car = none["population_opp"].astype(str) == "car_occupant"
    crashed = ~none["avoided"]
    assert car_car.any() and (~car_car).any()
    for who in ("ego", "opp"):
        rows = none[car_car & crashed]
        impacts = rows[f"impact_{who}"].astype(str)
        assert set(impacts) <= {"frontal", "near_side", "far_side", "rear"}
        for severity, name in (("MAIS2+", "mais2"), ("MAIS3+", "mais3"), ("fatal", "killed")):
            for impact in set(impacts):
                at = rows[impacts == impact]
                function = registry.function(f"car_occupant/{impact}/{severity}")
                np.testing.assert_allclose(at[f"risk_{name}_{who}"], function(3.6 * at[f"delta_v_{who}_mps"]), rtol=1e-12)
    bike = none[~car_car & crashed]
    assert (bike["population_ego"].astype(str) == "car_occupant_vs_cyclist").all()
    assert (bike["population_opp"].astype(str) == "cyclist").all()
    # no function for the driver hitting a bicycle, nor for the cyclist's MAIS2+ and MAIS3+
    assert bike[["risk_mais2_ego", "risk_mais3_ego", "risk_killed_ego", "risk_mais2_opp", "risk_mais3_opp"]].isna().all().all()
    rosen = registry.function("cyclist/any/fatal")  # by the car's (the ego's) impact speed
    np.testing.assert_allclose(bike["risk_killed_opp"], rosen(3.6 * bike["ego_impact_speed_mps"]), rtol=1e-12)
    kinds = case_masses_of(subset).set_index("case_id")["opp_kind"]
    assert (kinds.loc[none.loc[car_car, "case_id"]] == "car").all()
    assert (kinds.loc[none.loc[~car_car, "case_id"]] == "bicycle").all()
    # the default set carries its drawn masses: none is defaulted, each is the case's own
    assert not none["mass_defaulted"].any()
    given = {c.case_id: (c.attributes["ego_mass_kg"], c.attributes["opponent_mass_kg"]) for c in subset.cases}
    np.testing.assert_array_equal(none["ego_mass_kg"], [given[i][0] for i in none["case_id"]])
    np.testing.assert_array_equal(none["opp_mass_kg"], [given[i][1] for i in none["case_id"]])
    assert none["ego_mass_kg"].nunique() > 100 and not set(none["ego_mass_kg"]) & set(DEFAULT_MASS_KG.values())
    # impact types: a car's are the driver's
    assert set(none.loc[crashed, "impact_ego"].astype(str)) <= {"frontal", "near_side", "far_side", "rear"}


def _case(kind: str, **attributes):
    return SimpleNamespace(ego=SimpleNamespace(kind="car"), opponent=SimpleNamespace(kind=kind), attributes=attributes)


def test_masses_come_from_the_case_else_the_default_and_unknown_kinds_give_nan_not_errors():
    from precrash.cases.model import KIND_CODE

    cases = [_case("car", ego_mass_kg=1200.0, opponent_mass_kg=2000.0), _case("bicycle"), _case("truck"),
             _case("car", ego_mass_kg="heavy")]
    fake = SimpleNamespace(cases=cases, case_ids=np.array(["a", "b", "c", "d"], dtype=object),
                           opp_kind=np.array([KIND_CODE[c.opponent.kind] for c in cases]))
    masses = case_masses_of(_Sized(fake))
    assert masses["ego_mass_kg"].tolist()[:2] == [1200.0, DEFAULT_MASS_KG["car"]]
    assert masses["opp_mass_kg"].iloc[0] == 2000.0 and masses["opp_mass_kg"].iloc[1] == DEFAULT_MASS_KG["bicycle"]
    assert np.isnan(masses["opp_mass_kg"].iloc[2])  # a truck: no default
    assert masses["mass_defaulted"].tolist() == [False, True, True, True]  # "heavy" is no mass: the default
    runs = pd.DataFrame({"case_id": ["a", "b", "c", "c"], "avoided": [False, False, False, True],
                         "ego_impact_speed_mps": [10.0, 10.0, 10.0, 0.0], "opp_impact_speed_mps": [5.0, 5.0, 5.0, 0.0],
                         "impact_angle_deg": [90.0, 90.0, 90.0, np.nan]})
    columns = injury_columns(runs, masses)
    assert np.isfinite(columns.loc[0, "delta_v_ego_mps"]) and np.isnan(columns.loc[2, "delta_v_ego_mps"])
    assert np.isnan(columns.loc[2, "risk_killed_ego"])  # unknown mass: unknown harm
    assert columns.loc[3, "delta_v_ego_mps"] == 0 and columns.loc[3, "risk_killed_ego"] == 0  # avoided: none
    # 1200 kg against 2000 kg: the lighter car takes 2000 / 3200 of the closing speed
    assert columns.loc[0, "delta_v_ego_mps"] == pytest.approx(2000 / 3200 * np.hypot(10.0, 5.0))


class _Sized:
    """A case-set stand-in with a length (the masses need only ids, kinds and attributes)."""

    def __init__(self, inner):
        self._inner = inner

    def __len__(self) -> int:
        return len(self._inner.case_ids)

    def __getattr__(self, name):
        return getattr(self._inner, name)


def test_run_casualties_count_each_population_and_keep_unknowns_unknown(outcomes):
    _, none, _ = outcomes
    table = run_casualties(none)
    car_car = (none["population_opp"].astype(str) == "car_occupant").to_numpy()
    crashed_bike = ~car_car & ~none["avoided"].to_numpy()
    for name in ("mais2", "mais3", "killed"):
        expected = (none[f"risk_{name}_ego"] + none[f"risk_{name}_opp"]).to_numpy()
        np.testing.assert_allclose(table.loc[car_car, f"{name}_car_occupant"], expected[car_car])
        assert (table.loc[~car_car, f"{name}_car_occupant"] == 0).all()
        assert (table.loc[car_car, f"{name}_cyclist"] == 0).all()
    np.testing.assert_allclose(table.loc[crashed_bike, "killed_cyclist"], none.loc[crashed_bike, "risk_killed_opp"])
    assert table.loc[crashed_bike, ["mais2_cyclist", "mais3_cyclist", "killed_car_occupant_vs_cyclist"]].isna().all().all()


def test_the_cli_writes_the_injury_columns(capsys, tmp_path):
    from cli_support import run_cli

    out = tmp_path / "none.parquet"
    code, _, stderr = run_cli(capsys, "simulate", "default", "--system", "none", "--out", str(out))
    assert code == 0, stderr
    frame = pd.read_parquet(out)
    api = precrash.simulate("default", system="none")
    for name in ("delta_v_ego_mps", "delta_v_opp_mps", "risk_killed_ego", "mass_defaulted"):
        np.testing.assert_array_equal(frame[name].to_numpy(), api[name].to_numpy())
    assert frame["impact_opp"].astype(str).tolist() == api["impact_opp"].astype(str).tolist()


def test_the_columns_do_not_depend_on_the_order_of_the_runs(outcomes):
    """A run's columns are its own: the one-run-per-case fast path and the general lookup agree."""
    subset, none, aeb = outcomes
    masses = case_masses_of(subset)
    both = pd.concat([none, aeb], ignore_index=True)
    in_order = injury_columns(none, masses)
    shuffled = both.sample(frac=1.0, random_state=4)
    general = injury_columns(shuffled, masses)
    pd.testing.assert_frame_equal(general.loc[none.index], in_order)
    pd.testing.assert_frame_equal(general.sort_index(), injury_columns(both, masses))
    with pytest.raises(KeyError, match="NOPE"):
        injury_columns(none.assign(case_id=["NOPE"] + list(none["case_id"].iloc[1:])), masses)
