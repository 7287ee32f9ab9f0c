"""Runs out (issue 15): simulated runs as trajectory tables and OpenSCENARIO, read back by precrash.

Round trip: the recorded cases (system ``none``: the case as the source gave it) exported as
tables and as OpenSCENARIO and read back simulate to the same outcomes as the originals with
every system. The fast test takes 40 default cases; the slow one all 1000.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

import precrash
from precrash.cases.openscenario import read_openscenario
from precrash.cases.sources import load_cases
from precrash.cli import app
from precrash.export import export_runs, simulated_trajectories
from precrash.simulation import simulate_configurations
from precrash.systems.brakes import configure

#: How far a centre read back from OpenSCENARIO may be from the exported one [m]: one unit in the
#: last place of the rear axle written (xosc_writer.reference_points; 1.4e-14 m at 100 m).
CENTRE_ULP_M = 1e-13
CONFIGS = [configure("none", "1R1V"), configure("aeb", "1R1V"), configure("v2x", "1R1V"), configure("two-stage", "1R1V"),
           configure("two-stage", "5R1V"), configure("aeb", "1V", friction_known=True)]


def _outcomes(cases):
    frame = simulate_configurations(cases, CONFIGS, progress=False, causes=False)
    return frame.sort_values(["config", "case_id"], kind="stable").reset_index(drop=True)


def _assert_same_outcomes(original, again, dt=0.01):
    assert len(original) == len(again)
    assert (original.case_id.values == again.case_id.values).all()
    np.testing.assert_array_equal(original.avoided.values, again.avoided.values)
    for column in ("t_pb_s", "t_aeb_s"):
        a, b = original[column].to_numpy(float), again[column].to_numpy(float)
        np.testing.assert_array_equal(np.isnan(a), np.isnan(b))
        assert np.nanmax(np.abs(a - b), initial=0.0) <= dt + 1e-9  # activation within one step


def _round_trip(tmp_path, n):
    everything = load_cases("default")
    original = everything.subset(range(n)) if n < len(everything) else everything
    ids = list(original.case_ids)
    export_runs(original, ids, [configure("none", "1R1V")], tmp_path)
    tables = {fmt: load_cases(str(tmp_path / "tables" / fmt)) for fmt in ("parquet", "csv")}
    xosc = load_cases(str(tmp_path / "xosc" / "none"))
    reference = _outcomes(original)
    for read_back in (*tables.values(), xosc):
        assert not read_back.rejected and sorted(read_back.case_ids) == sorted(ids)
        _assert_same_outcomes(reference, _outcomes(read_back))
    # the trajectories themselves come back exactly (the centres to a unit in the last place of
    # the rear axle that the file holds)
    for case in original.cases[:5]:
        [back], _ = read_openscenario(tmp_path / "xosc" / "none" / f"{case.case_id}.xosc")
        for role in ("ego", "opponent"):
            for name in ("t", "x", "y", "psi", "v", "a"):
                got, want = getattr(getattr(back, role).trajectory, name), getattr(getattr(case, role).trajectory, name)
                if name in ("x", "y"):
                    np.testing.assert_allclose(got, want, rtol=0.0, atol=CENTRE_ULP_M)
                else:
                    np.testing.assert_array_equal(got, want)
        assert back.mu == case.mu and [p.tolist() for p in back.obstructions] == [p.tolist() for p in case.obstructions]


def test_round_trip_of_40_default_cases_through_tables_and_openscenario(tmp_path):
    _round_trip(tmp_path, 40)


@pytest.mark.slow
def test_round_trip_of_every_default_case(tmp_path):
    _round_trip(tmp_path, 1000)


def test_a_simulated_run_reads_back_to_its_trajectories(tmp_path):
    cases = load_cases("default").subset(range(6))
    config = configure("two-stage", "1R1V")
    runs = simulated_trajectories(cases, None, config)
    outcomes = simulate_configurations(cases, [config], engine="reference", progress=False, causes=False)
    for run, avoided in zip(runs, outcomes.sort_values("case_id").avoided):
        assert run.attributes["system"] == "two-stage" and run.attributes["avoided"] == bool(avoided)
        assert np.all(np.diff(run.ego.trajectory.t) > 0) and run.ego.trajectory.t[0] == run.opponent.trajectory.t[0]
    files = export_runs(cases, None, [config], tmp_path)
    back = load_cases(str(tmp_path / "tables" / "parquet"))
    xosc = load_cases(str(tmp_path / "xosc" / "two-stage_1R1V"))
    for run in runs:
        for other, off in ((back.cases[back.index_of(run.case_id)], 0.0), (xosc.cases[xosc.index_of(run.case_id)], CENTRE_ULP_M)):
            np.testing.assert_allclose(other.ego.trajectory.x, run.ego.trajectory.x, rtol=0.0, atol=off)
            np.testing.assert_array_equal(other.ego.trajectory.v, run.ego.trajectory.v)
            np.testing.assert_allclose(other.opponent.trajectory.y, run.opponent.trajectory.y, rtol=0.0, atol=off)
    assert len(files["xosc"]) == 6


def test_a_braking_run_follows_its_recording_until_the_system_acts():
    cases = load_cases("default").subset(range(12))
    runs = simulated_trajectories(cases, None, configure("two-stage", "1R1V"))
    braked = [r for r in runs if np.isfinite(r.attributes["t_pb_s"]) or np.isfinite(r.attributes["t_aeb_s"])]
    assert braked
    for run in braked:
        i = cases.index_of(run.case_id)
        first = np.nanmin([run.attributes["t_pb_s"], run.attributes["t_aeb_s"]])
        k = int(round((first - cases.t0[i]) / cases.dt))
        ego = run.ego.trajectory
        np.testing.assert_array_equal(ego.x[: k + 1], cases.ego_x[i, : k + 1])  # the recording, replayed
        assert ego.v[-1] < ego.v[k] or len(ego) == k + 1  # then the brake slows the ego down
        np.testing.assert_array_equal(run.opponent.trajectory.x[: cases.n_samples[i]], cases.opp_x[i, : len(ego)][: cases.n_samples[i]])


def test_an_unknown_case_id_shows_how_ids_look():
    cases = load_cases("default").subset(range(3))
    with pytest.raises(precrash.InputError, match="its ids look like SYN0001, SYN0002, SYN0003"):
        simulated_trajectories(cases, ["nope"], configure("aeb", "1R1V"))


def _qc_issues(path) -> int:
    from qc_baselib import Configuration, Result, StatusType
    from qc_openscenario import constants
    from qc_openscenario import main as qc

    config = Configuration()
    config.set_config_param("InputFile", str(path))
    config.register_checker_bundle(constants.BUNDLE_NAME)
    result = Result()
    result.register_checker_bundle(name=constants.BUNDLE_NAME, description="precrash test", version=constants.BUNDLE_VERSION, summary="")
    result.set_result_version(version=constants.BUNDLE_VERSION)
    qc.run_checks(config, result)
    statuses = {c.checker_id: c.status for c in result.get_checker_results(constants.BUNDLE_NAME)}
    assert statuses["check_asam_xosc_xml_valid_schema"] == StatusType.COMPLETED
    return result.get_issue_count()


def test_exported_openscenario_passes_the_asam_quality_checker(tmp_path):
    cases = load_cases("default")
    chosen = [i for i in range(60) if cases.cases[i].obstructions][:1] + [0, 1]
    subset = cases.subset(chosen)
    files = export_runs(subset, None, [configure("none", "1R1V"), configure("two-stage", "1R1V")], tmp_path, formats=("xosc",))
    for file in files["xosc"]:
        assert _qc_issues(file) == 0, file
    # the checker does find what is wrong: an element the schema does not know
    broken = tmp_path / "broken.xosc"
    broken.write_text(files["xosc"][0].read_text().replace("<RoadNetwork/>", "<RoadNetwork/><Bogus/>"))
    assert _qc_issues(broken) > 0


def test_the_export_command_writes_tables_and_openscenario(tmp_path):
    out = tmp_path / "runs"
    result = CliRunner().invoke(app, ["export", "default", "--case", "SYN0001", "--case", "SYN0002", "--system", "none", "--system", "aeb", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "exported 2 cases x 2 systems: 4 .xosc files" in result.output
    assert sorted(p.name for p in (out / "xosc" / "aeb_1R1V").iterdir()) == ["SYN0001.xosc", "SYN0002.xosc"]
    samples = pd.read_parquet(out / "tables" / "parquet" / "samples.parquet")
    assert set(samples.case_id) == {"SYN0001@none", "SYN0002@none", "SYN0001@aeb_1R1V", "SYN0002@aeb_1R1V"}
    assert list(load_cases(str(out / "tables" / "csv")).case_ids) == list(load_cases(str(out / "tables" / "parquet")).case_ids)
    bad = CliRunner().invoke(app, ["export", "default", "--case", "NOPE", "--out", str(out)])
    assert bad.exit_code != 0
