"""Any OpenSCENARIO through esmini (issue 28): the ``--csv_logger`` reader and ``--via esmini``.

The scenarios are precrash's own exports (whose trajectories are known) and small edits of them;
the tests that run esmini skip, saying why, where it does not run.
"""

from __future__ import annotations

import numpy as np
import pytest
from typer.testing import CliRunner

import precrash
from cli_support import run_cli
from precrash.cases.esmini import ESMINI_ENV, esmini_binary, esmini_cases, read_esmini_log, run_esmini
from precrash.cases.sources import load_cases
from precrash.cases.store import load_store
from precrash.cli import app
from precrash.export import export_runs
from precrash.simulation import simulate_configurations
from precrash.study.casespec import CaseSpec
from precrash.study.model import Study
from precrash.systems.brakes import configure
from test_export_esmini import ESMINI, _esmini_runs

needs_esmini = pytest.mark.skipif(_esmini_runs() is not None, reason=str(_esmini_runs()))
CASES = ["SYN0001", "SYN0003"]  # a car and a bicycle opponent


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    folder = tmp_path_factory.mktemp("exported")
    cases = load_cases("default", case_ids=CASES)
    export_runs(cases, None, [configure("none", "1R1V")], folder, formats=("xosc",))
    return cases, folder / "xosc" / "none"


@needs_esmini
def test_a_scenario_played_in_esmini_reads_back_to_its_case(exported):
    cases, folder = exported
    played = load_cases(str(folder), via="esmini", esmini=str(ESMINI))
    assert sorted(played.case_ids) == CASES and not played.rejected
    for original in cases.cases:
        back = played.cases[played.index_of(original.case_id)]
        assert back.attributes["source_format"] == "esmini" and back.mu == original.mu
        for role in ("ego", "opponent"):
            ours, theirs = getattr(original, role), getattr(back, role)
            assert (theirs.kind, theirs.length_m, theirs.width_m, theirs.wheelbase_m) == (ours.kind, ours.length_m, ours.width_m, ours.wheelbase_m)
            k = np.round((ours.trajectory.t - theirs.trajectory.t[0]) / 0.01).astype(int)  # esmini's steps at the samples
            assert np.allclose(theirs.trajectory.t[k], ours.trajectory.t, atol=1e-9)
            assert np.hypot(theirs.trajectory.x[k] - ours.trajectory.x, theirs.trajectory.y[k] - ours.trajectory.y).max() <= 0.01
            assert np.abs(theirs.trajectory.v[k] - ours.trajectory.v).max() < 0.5  # estimated from the positions
    # simulated again: the same crashes at the same times (esmini saw them there too)
    config = configure("none", "1R1V")
    first = simulate_configurations(cases, [config], progress=False, causes=False).set_index("case_id")
    again = simulate_configurations(played, [config], progress=False, causes=False).set_index("case_id")
    for case_id in CASES:
        assert not again.loc[case_id, "avoided"]
        assert abs(again.loc[case_id, "t_impact_s"] - first.loc[case_id, "t_impact_s"]) <= 0.01 + 1e-9
        assert abs(played.cases[played.index_of(case_id)].attributes["esmini_contact_s"] - first.loc[case_id, "t_impact_s"]) <= 0.01 + 1e-9


@needs_esmini
def test_an_esmini_log_is_a_source(exported, tmp_path):
    _, folder = exported
    log = run_esmini(folder / "SYN0003.xosc", tmp_path / "run.csv", esmini=ESMINI)
    cases = load_cases(str(log))
    assert list(cases.case_ids) == ["SYN0003"] and cases.cases[0].opponent.kind == "bicycle"
    logged = read_esmini_log(log)
    assert set(logged.entities) == {"Ego", "Opponent"} and logged.t[1] - logged.t[0] == pytest.approx(0.01)
    # without its scenario the kinds are unknown: the ego is taken as a car, the opponent as other
    alone = tmp_path / "alone" / "run.csv"
    alone.parent.mkdir()
    alone.write_text(log.read_text().replace("Scenario File Name: ", "Scenario File Name: gone/"))
    case = load_cases(str(alone)).cases[0]
    assert (case.ego.kind, case.opponent.kind, case.attributes["mu_source"]) == ("car", "other", "assumed dry road")


@needs_esmini
def test_a_scenario_with_one_moving_vehicle_is_a_one_line_error(exported, tmp_path):
    _, folder = exported
    text = (folder / "SYN0001.xosc").read_text()
    # the opponent's trajectory made a standstill: every vertex at its first position
    head, rest = text.split('<Trajectory name="Opponent_trajectory"', 1)
    body, tail = rest.split("</Trajectory>", 1)
    first = body.split("<WorldPosition ", 1)[1].split("/>", 1)[0]
    parts = body.split("<WorldPosition ")
    body = parts[0] + "".join("<WorldPosition " + first + "/>" + p.split("/>", 1)[1] for p in parts[1:])
    still = tmp_path / "still.xosc"
    still.write_text(head + '<Trajectory name="Opponent_trajectory"' + body + "</Trajectory>" + tail)
    with pytest.raises(precrash.InputError, match=r"moves 1 road user \(Ego\) of 2 entities; a crash needs two"):
        load_cases(str(still), via="esmini", esmini=str(ESMINI))


@needs_esmini
def test_esmini_failing_is_a_one_line_error(tmp_path):
    bad = tmp_path / "bad.xosc"
    bad.write_text("<OpenSCENARIO><Bogus/></OpenSCENARIO>")
    with pytest.raises(precrash.InputError, match="esmini failed on the scenario: OpenSCENARIO v0.0 not supported") as caught:
        load_cases(str(bad), via="esmini", esmini=str(ESMINI))
    assert "\n" not in str(caught.value)
    # in a folder, a file esmini cannot play is a rejection with that reason
    (tmp_path / "folder").mkdir()
    bad.rename(tmp_path / "folder" / "bad.xosc")
    cases = load_cases(str(tmp_path / "folder"), via="esmini", esmini=str(ESMINI))
    assert len(cases) == 0 and [r.case_id for r in cases.rejected] == ["bad"] and "v0.0 not supported" in cases.rejected[0].reason


def test_a_missing_esmini_is_a_one_line_error(monkeypatch, tmp_path):
    monkeypatch.delenv(ESMINI_ENV, raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(precrash.InputError, match="no esmini to run: name its binary with --esmini PATH or the environment variable PRECRASH_ESMINI"):
        esmini_binary()
    with pytest.raises(precrash.InputError, match="esmini not found or not executable .--esmini names it."):
        esmini_binary(tmp_path / "nope")
    monkeypatch.setenv(ESMINI_ENV, str(tmp_path / "nope"))
    with pytest.raises(precrash.InputError, match="PRECRASH_ESMINI names it"):
        load_cases(str(tmp_path), via="esmini")
    with pytest.raises(precrash.InputError, match="unknown way to read a source: via 'carla'"):
        load_cases(str(tmp_path), via="carla")


def test_a_csv_file_that_is_no_esmini_log_says_what_is_read(tmp_path):
    other = tmp_path / "samples.csv"
    other.write_text("case_id,t,x\n")
    with pytest.raises(precrash.InputError, match="not an esmini --csv_logger log: trajectory tables are read as their folder"):
        load_cases(str(other))


@needs_esmini
def test_the_cli_converts_and_simulates_via_esmini(exported, tmp_path, monkeypatch, capsys):
    _, folder = exported
    out = tmp_path / "played.npz"
    done = CliRunner().invoke(app, ["cases", "convert", str(folder / "SYN0001.xosc"), str(out), "--via", "esmini", "--esmini", str(ESMINI)])
    assert done.exit_code == 0, done.output
    assert "wrote 1 cases" in done.output and load_store(out)[0].attributes["source_format"] == "esmini"
    monkeypatch.setenv(ESMINI_ENV, str(ESMINI))
    done = CliRunner().invoke(app, ["simulate", str(folder), "--via", "esmini", "--system", "none"])
    assert done.exit_code == 0, done.output
    assert "avoided 0 of 2" in done.output, done.output
    monkeypatch.setenv(ESMINI_ENV, str(tmp_path / "nope"))
    code, _, err = run_cli(capsys, "cases", "convert", str(folder), str(out), "--via", "esmini")
    assert code == 2 and err.count("\n") == 1 and "esmini not found or not executable (PRECRASH_ESMINI names it)" in err, err


def test_a_study_names_the_esmini_route():
    study = Study.model_validate({"name": "s", "cases": {"source": "x.xosc", "via": "esmini", "esmini": "/opt/esmini"},
                                  "sweep": [{"label": "a", "systems": ["none"]}]})
    assert study.resolved()["cases"]["via"] == "esmini" and study.resolved()["cases"]["esmini"] == "/opt/esmini"
    plain = Study.model_validate({"name": "s", "sweep": [{"label": "a", "systems": ["none"]}]})
    assert "via" not in plain.resolved()["cases"]  # a study without it hashes as before
    with pytest.raises(Exception, match="esmini"):
        Study.model_validate({"name": "s", "cases": {"via": "carla"}, "sweep": [{"label": "a", "systems": ["none"]}]})


@needs_esmini
def test_a_study_loads_its_cases_through_esmini(exported):
    _, folder = exported
    cases = CaseSpec(str(folder), False, None, 0.01, "esmini", str(ESMINI)).load()
    assert sorted(cases.case_ids) == CASES and all(c.attributes["source_format"] == "esmini" for c in cases.cases)


def _log(rows: list[str]) -> str:
    """A minimal esmini 3.x csv log of two entities (the columns precrash reads, in esmini's form)."""
    per = ["Entity_Name [-]", "Entity_ID [-]", "bb_x [m]", "bb_y [m]", "bb_length [m]", "bb_width [m]", "World_Position_X [m]",
           "World_Position_Y [m]", "World_Heading_Angle [rad]", "collision_ids"]
    header = ", ".join(["Index [-]", "TimeStamp [s]", *(f"#{k} {name}" for k in (1, 2) for name in per)])
    return "esmini GIT REV: N/A\nScenario File Name: gone.xosc\nNumber of Vehicles: 2\n" + header + "\n" + "\n".join(rows) + "\n"


def _row(k: int, ego_x: str = "", collision: str = "") -> str:
    t = 0.01 * k
    ego = f"Ego, 0, 1.3, 0, 4.5, 1.8, {ego_x or repr(-20.0 + 10.0 * t)}, 0, 0, {collision}"
    opp = f"Opponent, 1, 1.3, 0, 4.5, 1.8, 0, {-20.0 + 10.0 * t!r}, 1.5707963, "
    return f"{k}, {t:.6f}, {ego}, {opp}"


def test_a_hand_written_log_reads_without_esmini(tmp_path):
    log = tmp_path / "run.csv"
    log.write_text(_log([_row(k, collision="1" if k >= 150 else "") for k in range(300)]))
    [case], _ = esmini_cases(log)
    assert case.case_id == "gone" and case.attributes["esmini_contact_s"] == pytest.approx(1.5)
    assert case.ego.trajectory.x[0] == pytest.approx(-20.0 + 1.3) and case.opponent.trajectory.y[0] == pytest.approx(-20.0 + 1.3)
    assert np.allclose(case.ego.trajectory.v, 10.0)


@pytest.mark.parametrize(
    "rows, message",
    [
        ([_row(0), _row(1, ego_x="fast"), _row(2)], r"file .*run.csv, column #1 World_Position_X, row 6: 'fast' is not a number"),
        ([_row(0), _row(1)[:-20], _row(2)], r"row 6: \d+ fields, the header has 22"),
        ([_row(0), _row(0), _row(2)], r"column TimeStamp, row 6: time 0 s follows 0 s \(not increasing\)"),
        ([_row(0)], "the log has 1 step; at least 2 are needed"),
    ],
    ids=["not-a-number", "short-row", "time-back", "one-step"],
)
def test_a_broken_log_is_a_one_line_error_naming_row_and_column(tmp_path, rows, message):
    log = tmp_path / "run.csv"
    log.write_text(_log(rows))
    with pytest.raises(precrash.InputError, match=message) as caught:
        read_esmini_log(log)
    assert "\n" not in str(caught.value)
