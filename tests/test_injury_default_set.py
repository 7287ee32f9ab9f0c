"""delta-v on every run of the default set: momentum, the baseline counts, and the runs a system made harder."""

from __future__ import annotations

import numpy as np
import pytest

from precrash.cases.model import PARTICIPANT_KINDS
from precrash.injury import (
    case_casualties,
    case_masses,
    default_registry,
    delta_v,
    expected_casualties,
    participant_table,
    raised_harm_runs,
    yearly_benefit,
)
from precrash.injury.columns import case_masses_of, run_casualties
from precrash.simulation import simulate_configurations


@pytest.fixture(scope="module")
def runs(default_cases, paper_configs):
    out = simulate_configurations(default_cases, list(paper_configs.values()), progress=False, causes=False)
    out["config"] = out["system"].astype(str)
    # the default set carries its drawn masses: case_masses takes them as given, no default fills in
    drawn = case_masses_of(default_cases)
    kinds = [PARTICIPANT_KINDS[k] for k in default_cases.opp_kind]
    masses = case_masses(default_cases.case_ids.astype(str), ["car"] * len(default_cases), kinds,
                         ego_mass_kg=drawn["ego_mass_kg"], opp_mass_kg=drawn["opp_mass_kg"])
    assert not masses["mass_defaulted"].any()
    return out, masses


def test_momentum_is_conserved_on_every_crash_run_of_the_default_set(runs):
    out, masses = runs
    crash = out[~out["avoided"]].merge(masses, on="case_id", suffixes=("", "_given"))
    assert len(crash) > 1000
    m1, m2 = crash["ego_mass_kg"].to_numpy(), crash["opp_mass_kg"].to_numpy()
    np.testing.assert_array_equal(m1, crash["ego_mass_kg_given"].to_numpy())  # the outcome columns' masses
    dv = delta_v(crash["ego_impact_speed_mps"], crash["opp_impact_speed_mps"], crash["impact_angle_deg"], m1, m2)
    momentum = m1[:, None] * dv.ego + m2[:, None] * dv.opp
    assert np.max(np.abs(momentum)) < 1e-9 * np.max(m1 * 30.0)
    assert np.all(np.isfinite(dv.ego_mps)) and np.all(dv.ego_mps > 0)
    # the outcome table's own delta-v columns are these, on every crash run
    np.testing.assert_allclose(crash["delta_v_ego_mps"], dv.ego_mps, rtol=1e-12)
    np.testing.assert_allclose(crash["delta_v_opp_mps"], dv.opp_mps, rtol=1e-12)


def test_a_run_with_none_gives_the_baseline_injury_counts(runs):
    out, _ = runs
    measures = [f"{n}_{p}" for n in ("mais2", "mais3", "killed") for p in ("car_occupant", "cyclist")]
    yearly = yearly_benefit(run_casualties(out), "none", n_boot=300, seed=3, measures=measures).set_index("config")
    none = out[out["config"] == "none"]
    car_car = none["population_opp"].astype(str) == "car_occupant"
    for name in ("mais2", "mais3", "killed"):
        m = f"{name}_car_occupant"
        baseline = float((none.loc[car_car, "weight"] * (none.loc[car_car, f"risk_{name}_ego"]
                                                        + none.loc[car_car, f"risk_{name}_opp"])).sum())
        assert baseline > 0
        row = yearly.loc["none"]
        assert row[f"{m}_without"] == pytest.approx(baseline) and row[f"{m}_with"] == pytest.approx(baseline)
        assert row[f"{m}_spared"] == 0 and row["avoided_share"] == 0
        # every system spares some, less than all, with intervals around it
        for system in ("aeb", "v2x", "two-stage"):
            r = yearly.loc[system]
            assert 0 < r[f"{m}_spared"] < baseline
            assert 0 < r[f"{m}_spared_lo"] <= r[f"{m}_spared"] <= r[f"{m}_spared_hi"] <= baseline
            assert r[f"{m}_spared_avoided"] + r[f"{m}_spared_mitigated"] == pytest.approx(r[f"{m}_spared"])
            assert r[f"{m}_spared_avoided_lo"] <= r[f"{m}_spared_avoided"] <= r[f"{m}_spared_avoided_hi"]
    for system in ("aeb", "v2x", "two-stage"):
        r = yearly.loc[system]
        assert 0 < r["killed_cyclist_spared"] <= r["killed_cyclist_without"]
        assert np.isnan(r["mais3_cyclist_spared"])  # no function: not a number


def test_few_runs_got_harder_and_each_is_explained(runs):
    out, masses = runs
    parts = expected_casualties(participant_table(out, masses), default_registry())
    listed = raised_harm_runs(parts, "none")
    crash_runs = int((~out.loc[out["config"] != "none", "avoided"]).sum())
    n_runs = listed[["case_id", "config"]].drop_duplicates().shape[0]
    assert n_runs <= 0.02 * crash_runs, (n_runs, crash_runs)
    assert not listed["explanation"].str.startswith("changed impact configuration (no single").any()
    # a raised risk without a raised delta-v comes with another impact type (another slot's function:
    # e.g. far side -> frontal, the frontal MAIS2+ curve lies above the all-modes one), and says so
    risk_only = listed[listed["raised"] == "risk"]
    assert (risk_only["impact_base"] != risk_only["impact_system"]).all()
    assert risk_only["explanation"].str.contains("impact type").all()
    # the long table's delta-v is the outcome table's
    wide = out.set_index(["config", "case_id"])
    ego = parts[parts["participant"] == "ego"].set_index(["config", "case_id"])
    np.testing.assert_allclose(ego["delta_v_mps"], wide.loc[ego.index, "delta_v_ego_mps"], rtol=1e-12)
    assert case_casualties(parts)["killed_car_occupant"].notna().all()
