"""The [sensitivity] table of study files: parsing, errors, the sample plan, and the CLI end to end."""

from __future__ import annotations

import numpy as np
import pytest
import tomli_w

from cli_support import run_cli
from precrash import load_sensitivity, run_sensitivity, run_study
from precrash.errors import InputError, PrecrashError
from precrash.study.model import preset, study_from_dict
from precrash.study.plan import plan_samples
from precrash.study.sweep import plan_configurations

CASE_IDS = [f"SYN{i:04d}" for i in range(1, 9)]


def study(sensitivity: dict, **changes) -> dict:
    data = {
        "name": "sens",
        "cases": {"source": "default", "case_ids": CASE_IDS},
        "sweep": [{"label": "base", "systems": ["aeb", "v2x"], "sensor_sets": ["1R1V"]}],
        "sensitivity": sensitivity,
    }
    return data | changes


OAT = {"method": "oat", "factor": [
    {"settings": "aeb.ttc_threshold_s", "low": 0.8, "high": 2.0},
    {"settings": "v2x.range_m", "low": 30, "high": 100},
    {"settings": ["aeb.delay_s", "pb.delay_s"], "name": "brake delay", "low": 0.08, "high": 0.3},
]}


@pytest.mark.parametrize(("sensitivity", "message"), [
    ({"method": "fast", "factor": OAT["factor"]}, "sensitivity.method: Input should be 'oat', 'sobol' or 'morris'"),
    ({"method": "oat", "factor": []}, "sensitivity.factor: List should have at least 1 item"),
    ({"method": "oat", "factor": [{"settings": "aeb.ttc_treshold_s", "low": 1, "high": 2}]}, "unknown setting 'aeb.ttc_treshold_s'; did you mean aeb.ttc_threshold_s"),
    ({"method": "oat", "factor": [{"settings": "aeb.use_tte", "low": 0, "high": 1}]}, "aeb.use_tte is true or false; a factor ranges a number"),
    ({"method": "oat", "factor": [{"settings": "aeb.ttc_threshold_s", "low": 2, "high": 1}]}, "low (2) must be below high (1)"),
    ({"method": "oat", "factor": [{"settings": "aeb.ttc_threshold_s", "low": -1, "high": 1}]}, "aeb.ttc_threshold_s"),
    ({"method": "sobol", "samples": 48, "factor": OAT["factor"]}, "needs samples = a power of 2"),
    ({"method": "oat", "samples": 8, "factor": OAT["factor"]}, "one-at-a-time takes no samples"),
    ({"method": "oat", "factor": [{"settings": "aeb.ttc_threshold_s", "low": 1, "high": 2, "distribution": "normal", "mean": 1.5}]},
     "a normal factor needs sd"),
    ({"method": "oat", "factor": [{"settings": "aeb.ttc_threshold_s", "low": 1, "high": 2, "mode": 1.5}]}, "a uniform factor takes no mode"),
    ({"method": "oat", "factor": [{"settings": "aeb.ttc_threshold_s", "low": 1, "high": 2, "lo": 1}]},
     "unknown key 'lo' in sensitivity.factor[1]; allowed keys: settings, name, low, high"),
    ({"method": "oat", "factor": [{"settings": "aeb.delay_s", "low": 0, "high": 1}, {"settings": "aeb.delay_s", "name": "x", "low": 0, "high": 1}]},
     "aeb.delay_s is in factors 'aeb.delay_s' and 'x'"),
])
def test_a_bad_sensitivity_table_is_one_line_naming_the_key(sensitivity, message):
    with pytest.raises(InputError) as error:
        study_from_dict(study(sensitivity), file="bad.toml")
    text = str(error.value)
    assert message in text and "bad.toml" in text and "\n" not in text


def test_a_factor_may_not_range_a_swept_setting():
    data = study(OAT, sweep=[{"label": "grid", "systems": ["aeb"], "parameters": {"aeb.ttc_threshold_s": [1.0, 1.5]}}])
    with pytest.raises(InputError, match="aeb.ttc_threshold_s is swept by sweep 'grid'"):
        study_from_dict(data)


def test_the_resolved_study_keeps_the_table_and_a_study_without_one_hashes_as_before():
    with_table = study_from_dict(study(OAT))
    assert study_from_dict(with_table.resolved()) == with_table
    plain = {k: v for k, v in study(OAT).items() if k != "sensitivity"}
    assert "sensitivity" not in study_from_dict(plain).resolved()
    assert preset("paper").sensitivity is None


def test_one_at_a_time_plan_merges_equal_configurations():
    """Each factor at low and high on every base; a factor that does not apply to a system (the
    V2X range for the AEB) gives the base configuration itself, which is simulated once."""
    parsed = study_from_dict(study(OAT))
    plan = plan_samples(parsed)
    bases = plan_configurations(parsed)
    assert [b.base for b in plan.bases] == bases
    aeb, v2x = plan.bases
    assert aeb.names == ("aeb.ttc_threshold_s low", "aeb.ttc_threshold_s high", "v2x.range_m low", "v2x.range_m high",
                         "brake delay low", "brake delay high")
    assert list(aeb.configs[2:4]) == [aeb.base.index] * 2  # V2X range: the AEB does not use it
    assert list(v2x.configs[0:2]) == [v2x.base.index] * 2  # the AEB's TTC threshold: V2X does not use it
    assert len(plan.planned) == 2 + 4 + 4
    by_index = {p.index: p.configuration for p in plan.planned}
    assert by_index[aeb.configs[0]].aeb.ttc_threshold_s == 0.8
    assert by_index[aeb.configs[5]].aeb.delay_s == 0.3 and by_index[v2x.configs[5]].pb.delay_s == 0.3
    assert np.isnan(aeb.values[0, 1]) and aeb.values[0, 0] == 0.8


def test_run_study_says_to_use_sensitivity():
    with pytest.raises(PrecrashError, match="has a \\[sensitivity\\] table: run it with `precrash sensitivity`"):
        run_study(study_from_dict(study(OAT)))


def test_one_at_a_time_in_memory_reads_the_shares_of_low_and_high():
    results = run_sensitivity(study_from_dict(study(OAT)), workers=1, progress=False)
    runs = results.run.runs
    indices = results.indices
    for points in results.plan.bases:
        rows = indices[(indices["config"] == points.base.index) & (indices["output"] == "avoided") & ~indices["weighted"]]
        for i, factor in enumerate(results.run.study.sensitivity.factor):
            row = rows[rows["factor"] == factor.label].iloc[0]
            low = 100 * runs.loc[runs["config"] == points.configs[2 * i], "avoided"].mean()
            high = 100 * runs.loc[runs["config"] == points.configs[2 * i + 1], "avoided"].mean()
            base = 100 * runs.loc[runs["config"] == points.base.index, "avoided"].mean()
            assert (row.value_low, row.value_high, row.value) == pytest.approx((low, high, base))
            assert row.swing == pytest.approx(max(low, high, base) - min(low, high, base))
            assert row.applies == any(points.base.configuration.applies(n) for n in factor.settings)
        not_used = rows[~rows["applies"]]
        assert (not_used["swing"] == 0).all() and len(not_used) == 1


def test_the_cli_runs_a_study_file_end_to_end(tmp_path, capsys):
    path = tmp_path / "sens.toml"
    path.write_text(tomli_w.dumps(study(OAT)))
    out = tmp_path / "out"
    code, stdout, stderr = run_cli(capsys, "sensitivity", str(path), "--out", str(out), "--workers", "1")
    assert code == 0, stderr
    assert "sens: oat, 3 factors, 2 base configurations, 10 configurations" in stdout
    for name in ("tables/sensitivity.md", "tables/sensitivity.csv", "tables/sensitivity_points.csv", "report.html",
                 "figures/sensitivity-aeb-1r-1v.png", "figures/sensitivity-aeb-1r-1v.svg"):
        assert (out / name).is_file(), name
    report = (out / "report.html").read_text()
    assert "What this result depends on" in report and "synthetic" in report
    markdown = (out / "tables/sensitivity.md").read_text()
    assert "## AEB 1R/1V" in markdown and "Not used by this system (every index 0): v2x.range_m." in markdown
    code, again, _ = run_cli(capsys, "sensitivity", str(path), "--out", str(out), "--workers", "1")
    assert code == 0 and "already simulated" in again
    loaded = load_sensitivity(out)
    assert loaded.indices.to_csv(index=False) == (out / "tables/sensitivity.csv").read_text()


def test_the_cli_gives_one_line_for_a_bad_table(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(tomli_w.dumps(study({"method": "sobol", "samples": 48, "factor": OAT["factor"]})))
    code, stdout, stderr = run_cli(capsys, "sensitivity", str(path), "--out", str(tmp_path / "out"))
    assert code == 2
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and "bad.toml" in lines[0] and "sensitivity: Saltelli's design needs samples = a power of 2" in lines[0]
    assert "Traceback" not in stderr and not (tmp_path / "out").exists()


def test_the_cli_refuses_a_study_without_a_table(capsys, tmp_path):
    code, _, stderr = run_cli(capsys, "sensitivity", "paper", "--out", str(tmp_path / "out"))
    assert code == 2 and "has no [sensitivity] table" in stderr and len(stderr.strip().splitlines()) == 1


def test_method_and_samples_can_be_replaced_and_are_checked_again(tmp_path, capsys):
    assumptions = preset("assumptions")
    assert assumptions.sensitivity.method == "sobol" and assumptions.sensitivity.samples == 32
    oat = assumptions.with_sensitivity(method="oat")
    assert oat.sensitivity.method == "oat" and oat.sensitivity.samples is None and oat.sensitivity.factor == assumptions.sensitivity.factor
    assert oat.study_hash() != assumptions.study_hash()
    code, _, stderr = run_cli(capsys, "sensitivity", "assumptions", "--samples", "48", "--out", str(tmp_path / "out"))
    assert code == 2 and "power of 2" in stderr and len(stderr.strip().splitlines()) == 1


def test_the_assumptions_preset_ranges_each_open_setting_within_its_own_range():
    """Every factor's base value (the model's default) lies inside its range, and each says why."""
    study = preset("assumptions")
    plan = plan_samples(study)
    assert [b.base.label for b in plan.bases] == ["AEB 1R/1V", "V2X partial brake 1R/1V, V2X TTC 2 s", "2-stage brake 1R/1V, V2X TTC 2 s"]
    assert [len(set(b.configs)) for b in plan.bases] == [352, 352, 448] and len(plan.planned) == 3 + 352 + 352 + 448
    base = plan.bases[2].base.configuration
    for factor in study.sensitivity.factor:
        assert factor.why
        for name in factor.settings:
            assert factor.low <= base.value(name) <= factor.high, name
    assert base.value("evasion.lat_accel_mps2") == 3.0


def test_the_designs_draw_each_distribution_within_its_bounds():
    """SALib's Saltelli design scales each factor by its distribution: a normal cut at low and
    high, a triangular with its mode, a uniform; Morris keeps to its grid of levels."""
    from precrash.study.design import design_points
    from precrash.study.sensitivity import Sensitivity

    factors = [
        {"settings": "aeb.ttc_threshold_s", "low": 0.5, "high": 2.5, "distribution": "normal", "mean": 1.25, "sd": 0.2},
        {"settings": "aeb.delay_s", "low": 0.0, "high": 0.4, "distribution": "triangular", "mode": 0.1},
        {"settings": "v2x.range_m", "low": 40.0, "high": 80.0},
    ]
    values, names = design_points(Sensitivity.model_validate({"method": "sobol", "samples": 256, "seed": 1, "factor": factors}))
    assert values.shape == (256 * 5, 3) and names[0] == "sobol 1"
    normal, triangular, uniform = values.T
    assert normal.min() >= 0.5 and normal.max() <= 2.5 and abs(np.median(normal) - 1.25) < 0.03 and 0.15 < normal.std() < 0.25
    assert triangular.min() >= 0.0 and triangular.max() <= 0.4 and abs(triangular.mean() - (0.0 + 0.4 + 0.1) / 3) < 0.01
    assert uniform.min() >= 40.0 and uniform.max() <= 80.0 and abs(uniform.mean() - 60.0) < 1.0
    morris, _ = design_points(Sensitivity.model_validate({"method": "morris", "samples": 6, "levels": 4, "factor": factors[2:]}))
    assert morris.shape == (6 * 2, 1) and set(np.round(morris[:, 0], 6)) <= {40.0, 53.333333, 66.666667, 80.0}
