"""The calibration of the synthetic default set: decision tables, importance weights, the
command, the shipped record, the paper's published numbers and the comparison table."""

from __future__ import annotations

import json
import math
import tomllib
from collections import Counter
from importlib import resources

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from precrash.analysis.paper_results import calibration_targets, paper_results, quantity_masks
from precrash.cases.synthetic import calibration as cal
from precrash.cases.synthetic import free
from precrash.cases.synthetic.calibrate import HUBER_PTS, Objective, Pool, _Slots, huber, target_vector
from precrash.cases.synthetic.population import Decisions
from precrash.cases.synthetic.scenario import decide_stratum, draw_scenario, draw_stratum
from precrash.cli import app, main
from precrash.report.paper_comparison import paper_comparison


# -- decision tables and their replay -------------------------------------------------------------
def test_replaying_a_stratum_gives_its_probability_and_the_same_stratum():
    rng = np.random.default_rng(3)
    for _ in range(50):
        stratum = draw_stratum(rng)
        replay = Decisions.replay(cal.POPULATION, stratum.decisions)
        again = decide_stratum(replay)
        assert again == stratum
        expected = math.prod(cal.POPULATION.probability(d) for d in stratum.decisions)
        assert math.isclose(math.exp(cal.POPULATION.log_probability(stratum.decisions)), expected, rel_tol=1e-12)


def test_the_banded_decisions_bound_their_continuous_values():
    """Impact third, swerve size and rural speed regime are decisions of the stratum; the value
    drawn for the case lies in the band the decision chose (each band's values only)."""
    rng = np.random.default_rng(8)
    seen = Counter()
    for _ in range(600):
        stratum = draw_stratum(rng)
        scenario = draw_scenario(rng, stratum)
        low, high = cal.IMPACT_FRACTION_BANDS[stratum.opp_kind][stratum.impact_band]
        assert low <= scenario.impact_fraction <= high
        seen[("impact", stratum.impact_band)] += 1
        for who, conduct, plan in (("ego", stratum.ego, scenario.ego), ("opponent", stratum.opp, scenario.opp)):
            assert (plan.steer is not None) == conduct.steers == bool(conduct.steer_band)
            if plan.steer is not None:
                low, high = cal.STEER_HEADING_BANDS_DEG[who][conduct.steer_band]
                assert low - 1e-9 <= math.degrees(abs(plan.steer.heading_change_rad)) <= high + 1e-9
                seen[("steer", conduct.steer_band)] += 1
            if plan.kind == "car" and plan.motion.behaviour in ("constant_speed", "decelerating", "turning", "pull_out"):
                dist = cal.CAR_SPEED_KMH[stratum.area][conduct.speed_band]
                assert dist.low - 1e-6 <= plan.motion.travel_mps * 3.6 <= dist.high + 1e-6
                seen[("speed", conduct.speed_band)] += 1
    assert {k for k in seen} >= {("impact", b) for b in ("front", "middle", "rear")} | {("steer", "gentle"), ("steer", "strong")} \
        | {("speed", b) for b in ("limit_30", "limit_50", "limit_70", "limit_100")}


def test_a_population_without_a_key_gives_it_probability_zero():
    rng = np.random.default_rng(4)
    strata = [draw_stratum(rng) for _ in range(200)]
    without = cal.POPULATION.with_values(chances={"ego_yields": 0.0})
    yielding = [s for s in strata if ("ego_yields", True) in s.decisions]
    assert yielding and all(without.log_probability(s.decisions) == -math.inf for s in yielding)


def test_importance_weights_reproduce_the_shares_of_another_population():
    """Strata drawn under one population, reweighted to another, give that one's shares."""
    slots = _Slots()
    proposal = slots.normalised(np.array([(f.low + f.high) / 2 for f in free.FREE]))
    q = cal.population(free.free_values(proposal))
    rng = np.random.default_rng(5)
    strata = [draw_stratum(rng, q) for _ in range(4000)]
    target = free.vector_of(cal.POPULATION)
    pool = Pool(slots)
    empty = np.zeros((len(free.EVADE_LAT_ACCEL_GRID), len(strata), 9), dtype=bool)
    pool.add([list(s.decisions) for s in strata], empty, np.zeros((len(strata), 9), dtype=bool), proposal)
    w = pool.weights(target)
    direct_rng = np.random.default_rng(6)
    direct = [draw_stratum(direct_rng) for _ in range(20_000)]
    for name, of in (("ego priority", lambda s: s.ego.role == "priority"), ("bicycle", lambda s: s.opp_kind == "bicycle"),
                     ("ego accelerates", lambda s: s.ego.behaviour in ("pull_out", "rolling_start", "accelerating"))):
        weighted = float(np.sum(w * np.array([of(s) for s in strata])))
        expected = float(np.mean([of(s) for s in direct]))
        ess = 1.0 / float(np.sum(w * w))
        sd = math.sqrt(expected * (1 - expected) / ess) + math.sqrt(expected * (1 - expected) / len(direct))
        assert abs(weighted - expected) <= 4 * sd, name


def test_the_huber_loss_is_squared_within_the_tolerance_and_linear_beyond():
    err = np.array([0.0, 1.0, -2.0, 3.0, -12.0])
    assert huber(err).tolist() == [0.0, 1.0, 4.0, 2 * HUBER_PTS * 3.0 - HUBER_PTS**2, 2 * HUBER_PTS * 12.0 - HUBER_PTS**2]
    # the slope beyond the bend is that at the bend: one more point of a large miss costs as much as of a 2-point one
    assert math.isclose(huber(np.array([13.0]))[0] - huber(np.array([12.0]))[0], 2 * HUBER_PTS)


def test_a_generation_evaluated_at_once_gives_each_candidate_its_own_loss():
    """The vectorised objective (all of a generation in one matrix product) equals the loss of
    each candidate alone, TTE grid index included."""
    slots = _Slots()
    proposal = slots.normalised(np.array([(f.low + f.high) / 2 for f in free.FREE]))
    rng = np.random.default_rng(9)
    strata = [draw_stratum(rng, cal.population(free.free_values(proposal))) for _ in range(300)]
    n_grid = len(free.EVADE_LAT_ACCEL_GRID)
    pool = Pool(slots)
    pool.add([list(s.decisions) for s in strata], rng.random((n_grid, len(strata), 9)) < 0.3,
             rng.random((len(strata), 9)) < 0.3, proposal)
    objective = Objective(pool, target_vector()[1])
    low, high = np.array(free.bounds()).T
    x = np.vstack([rng.uniform(low, high, size=(7, len(low))).T, rng.integers(0, n_grid, 7)[None, :].astype(float)])
    batch = objective(x)
    single = [objective(x[:, i]) for i in range(x.shape[1])]
    assert np.allclose(batch, single, rtol=1e-12, atol=1e-9)
    assert len(set(np.round(batch, 6))) > 1  # the candidates differ
    est, _ = pool.estimate(x[:, 0], int(x[-1, 0]))
    w = pool.weights(x[:, 0])
    assert np.allclose(est[:9], 100 * w @ pool.aeb[int(x[-1, 0])])


# -- the shipped calibration ----------------------------------------------------------------------------
def test_every_free_quantity_is_inside_its_range_and_the_friction_mean_stays():
    x = free.vector_of(cal.POPULATION)
    for f, value in zip(free.FREE, x):
        assert f.low - 1e-9 <= value <= f.high + 1e-9, (f.table, f.key, value)
        assert f.reason
    mu = free.expected_mu(cal.POPULATION, cal.FRICTION_BANDS, cal.FRICTION_CLASS_SHARES)
    assert abs(mu - free.MU_MEAN) <= free.MU_MEAN_TOLERANCE + 1e-9
    low, high = free.EVADE_LAT_ACCEL_RANGE
    assert low <= cal.EVADE_LAT_ACCEL_MPS2 <= high


def test_the_shipped_record_holds_the_search():
    record = cal.load_calibration()
    search = record["search"]
    names, targets = target_vector()
    assert search["targets"] == dict(zip(names, map(float, targets)))
    assert set(search["final_error_pts"]) == set(names)
    assert search["regenerated"] == {"n": 1000, "seed": 2025}
    assert isinstance(search["seed"], int) and search["rounds"]


def test_the_calibrated_tte_lateral_acceleration_is_the_model_default():
    """The value the calibration chose is the component's default (read from the shipped record),
    named as coming from the calibration; no preset restates it."""
    from precrash.systems.components import Evasion
    from precrash.systems.parameters import SETTINGS

    shipped = json.loads(resources.files("precrash").joinpath("data/synthetic_calibration.json").read_text(encoding="utf-8"))
    assert Evasion().lat_accel_mps2 == float(shipped["evade_lat_accel_mps2"]) == cal.EVADE_LAT_ACCEL_MPS2
    assert SETTINGS["evasion.lat_accel_mps2"].default == cal.EVADE_LAT_ACCEL_MPS2
    assert SETTINGS["evasion.lat_accel_mps2"].source == "calibration"
    for name in ("paper", "prediction", "counterfactual"):
        text = resources.files("precrash").joinpath(f"study/presets/{name}.toml").read_text(encoding="utf-8")
        assert "lat_accel_mps2" not in json.dumps(tomllib.loads(text)), name


# -- the command -----------------------------------------------------------------------------------
def test_a_tiny_calibration_runs_and_writes_a_record(tmp_path):
    out, store = tmp_path / "calibration.json", tmp_path / "cases.npz"
    result = CliRunner().invoke(app, [
        "cases", "calibrate", "--pool", "12", "--rounds", "2", "--maxiter", "1", "--popsize", "1", "--seed", "3",
        "--n", "6", "--set-seed", "9", "--out", str(out), "--store", str(store),
    ])  # fmt: skip
    assert result.exit_code == 0, result.output
    record = json.loads(out.read_text(encoding="utf-8"))
    assert len(record["search"]["rounds"]) == 2 and record["search"]["rounds"][0]["evaluations"] > 0
    assert len(record["search"]["final_error_pts"]) == 18
    assert record["evade_lat_accel_mps2"] in free.EVADE_LAT_ACCEL_GRID
    # a record written elsewhere does not move the model's default, and the command says where it lives
    assert f"this record chose {record['evade_lat_accel_mps2']:g} m/s^2" in result.output
    assert "synthetic_calibration.json" in result.output
    for table, values in record["population"]["shares"].items():
        assert math.isclose(sum(values.values()), 1.0, abs_tol=1e-9), table
    assert store.is_file()


def test_calibrate_refuses_a_bad_output_name(tmp_path, capsys):
    with pytest.raises(SystemExit) as exited:
        main(["cases", "calibrate", "--out", str(tmp_path / "x.txt")])
    assert exited.value.code == 2
    assert "must end in .json" in capsys.readouterr().err


# -- the paper's published numbers ------------------------------------------------------------------
def test_the_paper_results_hold_every_published_number():
    results = paper_results()
    where = Counter(r.where.split(" (")[0] for r in results)
    assert where == {"Table 3": 21, "Figure 4": 8, "Figure 5": 8, "Table 4": 16, "Table 5": 12, "Figure 6": 4,
                     "Table 6": 9, "text, section 'Comparison to other studies'": 1}
    targets = calibration_targets()
    assert len(targets) == 18 and {(r.system, r.sensor_set) for r in targets} == {("aeb", "1R1V"), ("v2x", "1R1V")}
    by = {(r.system, r.sensor_set, r.v2x_ttc_s if not math.isnan(r.v2x_ttc_s) else None, r.variant, r.quantity): r.value_pct
          for r in results}
    assert by[("aeb", "1R1V", None, "", "Avoided")] == 36.4
    assert by[("aeb", "1R1V", None, "", "Fri")] == 27.7
    assert by[("aeb", "1R1V", None, "known friction, no TTE", "Avoided")] == 62.3
    assert by[("aeb", "1R1V", None, "aeb.ttc_threshold_s=1, onboard.delay_s=0.25", "Avoided")] == 34.3
    assert by[("two-stage", "1R1V", 1.25, "", "Fri & TTC")] == 16.4
    assert by[("v2x", "1R1V", 1.5, "", "TTC")] == 30.8


def test_ste_counts_friction_crashes_flagged_steering_like_the_paper():
    rows = pd.DataFrame({"avoided": [False, False, False, True], "cause": ["fri", "ste", "fri", None],
                         "flag_aeb_ste": [True, True, False, False], "flag_aeb_opp_a": [False, False, True, False]})
    masks = quantity_masks(rows, "aeb", ["Fri", "Ste", "Opp a", "Avoided"])
    assert masks["Fri"].tolist() == [True, False, True, False]
    assert masks["Ste"].tolist() == [True, True, False, False]
    assert masks["Opp a"].tolist() == [False, False, True, False]
    assert masks["Avoided"].tolist() == [False, False, False, True]


def test_the_comparison_marks_targets_only_on_the_default_set():
    n = 40
    rows = []
    for config, (system, ttc, label) in enumerate((("aeb", np.nan, "AEB 1R/1V"), ("v2x", 2.0, "V2X"))):
        rows.append(pd.DataFrame({
            "config": config, "sweep": "overall", "label": label, "variant": "", "system": system, "sensor_set": "1R1V",
            "pb.ttc_threshold_s": ttc, "plant.friction_known": False, "aeb.use_tte": True, "avoided": np.arange(n) < 10,
            "cause": np.where(np.arange(n) < 10, None, "fri"), "weight": 1.0,
            "flag_aeb_ste": False, "flag_aeb_opp_a": False, "flag_pb_ste": False, "flag_pb_opp_a": False,
        }))
    outcomes = pd.concat(rows, ignore_index=True)
    comparison = paper_comparison(outcomes, calibrated=True)
    frame = comparison.frame
    assert len(frame) == 18 and set(frame["role"]) == {"target"}
    aeb = frame[(frame["configuration"] == "AEB 1R/1V") & (frame["quantity"] == "Avoided")].iloc[0]
    assert aeb["run_pct"] == 25.0 and math.isclose(aeb["diff_pts"], 25.0 - 36.4)
    assert aeb["run_lo_pct"] < 25.0 < aeb["run_hi_pct"]
    assert "calibration target" in comparison.to_markdown()
    assert "calibration target" not in paper_comparison(outcomes, calibrated=False).to_markdown()
    assert comparison.checks()["targets_n"] == 18


# -- the study's own parameters (one value for every configuration of a study) ------------------------
def test_study_parameters_apply_to_every_configuration_without_changing_labels():
    from precrash.errors import InputError
    from precrash.study.model import study_from_dict
    from precrash.study.sweep import plan_configurations

    base = {"name": "x", "sweep": [{"label": "a", "systems": ["aeb", "v2x"]},
                                   {"label": "b", "systems": ["aeb"], "parameters": {"evasion.lat_accel_mps2": 8.0}}]}
    plain = plan_configurations(study_from_dict(base))
    with_parameters = plan_configurations(study_from_dict({**base, "parameters": {"evasion.lat_accel_mps2": 4.5}}))
    assert [p.label for p in plain] == [p.label for p in with_parameters]
    values = [p.configuration.evasion.lat_accel_mps2 for p in with_parameters]
    assert values == [4.5, 4.5, 8.0]  # a sweep's own value wins
    assert "parameters" not in study_from_dict(base).resolved()
    with pytest.raises(InputError, match="single values"):
        study_from_dict({**base, "parameters": {"evasion.lat_accel_mps2": [4.0, 5.0]}})
    with pytest.raises(InputError, match="unknown setting .evade_accel.; did you mean evasion.lat_accel_mps2"):
        study_from_dict({**base, "parameters": {"evade_accel": 4.0}})


# -- the report: the synthetic notice only on the default set ---------------------------------------
@pytest.mark.parametrize("on_default", [True, False])
def test_the_report_says_synthetic_only_on_the_default_set(tmp_path, on_default):
    import precrash
    from precrash.cases.sources import default_cases
    from precrash.cases.store import save_cases

    ids = [f"SYN{i:04d}" for i in range(1, 21)]
    source = "default"
    if not on_default:
        source = str(save_cases([c for c in default_cases() if c.case_id in ids], tmp_path / "gidas-like.npz"))
    study = {"name": "t", "cases": {"source": source, "case_ids": ids},
             "sweep": [{"label": "overall", "systems": ["aeb", "v2x"], "v2x_ttc_s": [2.0]}]}
    from precrash.study.model import study_from_dict

    results = precrash.run_study(study_from_dict(study), workers=1, progress=False, report=False)
    page = results.write_report(tmp_path / "report.html").read_text(encoding="utf-8")
    overview = page[page.index("id='overview'"):page.index("</section>", page.index("id='overview'"))]
    assert ("synthetic, not GIDAS" in overview) is on_default
    assert "Paper vs this run" in page and "36.4" in page  # the AEB 1R/1V row, on any case set
    assert ("calibration target" in page) is on_default
