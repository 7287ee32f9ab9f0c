"""Bad input gets one clear line naming where and what; the CLI exits 2; nothing is lost silently."""

import subprocess
import sys

import numpy as np
import pytest

import precrash
from cli_support import run_cli
from precrash.cases.builders import crossing_case
from precrash.cases.caseset import CaseSet
from precrash.cases.model import Participant, Trajectory
from precrash.cases.store import save_cases
from precrash.errors import ConfigurationError, InputError


def good(case_id="ok"):
    return crossing_case(case_id, 40, 30, duration_s=3.0)


def with_ego_column(case, column, row, value):
    columns = case.ego.trajectory.columns()
    columns[column] = columns[column].copy()
    columns[column][row] = value
    ego = Participant(case.ego.kind, case.ego.length_m, case.ego.width_m, Trajectory(**columns))
    return case.replace(ego=ego)


BAD = {
    "NaN in a trajectory": (lambda: with_ego_column(good("nan"), "x", 5, np.nan), ["case nan", "table ego trajectory", "column x", "row 6", "not a finite number"]),
    "time not increasing": (lambda: with_ego_column(good("time"), "t", 7, 0.0), ["case time", "column t", "row 8", "time is not increasing"]),
    "zero length": (lambda: good("zero").replace(opponent=Participant("car", 0.0, 1.8, good().opponent.trajectory)), ["case zero", "table opponent", "column length_m", "positive"]),
    "self-intersecting obstruction": (lambda: good("bowtie").replace(obstructions=(np.array([[0, 0], [4, 4], [4, 0], [0, 4]], float),)), ["case bowtie", "table obstructions", "row 1", "not a simple polygon"]),
    "obstruction with two points": (lambda: good("line").replace(obstructions=(np.array([[0, 0], [4, 4]], float),)), ["case line", "table obstructions", "2 distinct points"]),
    "unknown participant type": (lambda: good("kind").replace(opponent=Participant("tram", 20.0, 2.5, good().opponent.trajectory)), ["case kind", "table opponent", "column kind", "unknown participant kind 'tram'"]),
    "friction out of range": (lambda: good("mu").replace(mu=-0.1), ["case mu", "column mu"]),
}


@pytest.mark.parametrize("name", list(BAD))
def test_bad_case_is_rejected_with_its_location(name):
    build, words = BAD[name]
    cases = CaseSet.from_cases([good(), build()])
    assert list(cases.case_ids) == ["ok"]  # the good case still loads
    (rejection,) = cases.rejected
    for word in words:
        assert word in rejection.reason, rejection.reason
    assert "\n" not in rejection.reason
    with pytest.raises(InputError):
        CaseSet.from_cases([build()], strict=True)


def test_simulate_lists_rejections():
    outcomes = precrash.simulate([good(), BAD["NaN in a trajectory"][0]()], system="aeb")
    assert list(outcomes["case_id"]) == ["ok"]
    assert outcomes.precrash.rejected["case_id"].tolist() == ["nan"]


def test_unknown_names_are_configuration_errors():
    with pytest.raises(ConfigurationError, match="unknown system 'abs'; known: none, aeb, v2x, two-stage"):
        precrash.simulate([good()], system="abs")
    with pytest.raises(ConfigurationError, match="unknown sensor set"):
        precrash.simulate([good()], sensor_set="3R")
    with pytest.raises(ConfigurationError, match="unknown parameter 'aeb_jerk'; did you mean aeb_jerk_mps3"):
        precrash.simulate([good()], aeb_jerk=3)
    with pytest.raises(ConfigurationError, match="aeb.max_decel_mps2 = -1.0 is below its minimum 0.1"):
        precrash.simulate([good()], aeb_max_decel_mps2=-1.0)


def cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "precrash.cli", *args], capture_output=True, text=True, cwd=cwd, timeout=300)


def assert_clean_failure(result, *words):
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr + result.stdout
    line = result.stderr.strip().splitlines()[-1]
    assert line.startswith("error: ")
    for word in words:
        assert word in line, line


def test_cli_rejects_bad_cases_and_keeps_the_good(tmp_path):
    store = save_cases([good(), BAD["time not increasing"][0](), BAD["self-intersecting obstruction"][0]()], tmp_path / "mixed.npz", compact=False)
    out = tmp_path / "out.csv"
    result = cli("simulate", str(store), "--system", "aeb", "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert "avoided" in result.stdout and "of 1 " in result.stdout
    assert "rejected time: " in result.stderr and "rejected bowtie: " in result.stderr
    assert (tmp_path / "out.rejected.csv").read_text().count("\n") == 3


def test_cli_exit_code_2_when_nothing_is_usable(tmp_path):
    store = save_cases([BAD["NaN in a trajectory"][0]()], tmp_path / "bad.npz", compact=False)
    assert_clean_failure(cli("simulate", str(store)), "no usable case", "not a finite number")


def test_cli_exit_code_2_for_bad_names_and_files(tmp_path, capsys):
    """In this process (the subprocess tests above and below check the real entry point)."""
    def in_process(*args):
        code, out, err = run_cli(capsys, *args)
        return subprocess.CompletedProcess(args, code, out, err)

    assert_clean_failure(in_process("simulate", "default", "--system", "abs"), "unknown system")
    assert_clean_failure(in_process("simulate", "default", "--set", "aeb_jerk=3"), "unknown setting 'aeb_jerk'")
    assert_clean_failure(in_process("simulate", "default", "--set", "aeb.jerk_mps3=fast"), "expects a number")
    assert_clean_failure(in_process("simulate", str(tmp_path / "missing.mdb")), "no such file")
    broken = tmp_path / "broken.npz"
    broken.write_bytes(b"not a zip file at all")
    assert_clean_failure(in_process("simulate", str(broken)), "not a readable precrash case store")
    assert_clean_failure(in_process("simulate", "default", "--out", str(tmp_path / "x.xlsx")), "must end in .csv or .parquet")


def test_compact_store_refuses_non_finite_values(tmp_path):
    with pytest.raises(InputError, match="case nan, column x, row 6"):
        save_cases([BAD["NaN in a trajectory"][0]()], tmp_path / "bad.npz")


def test_cli_usage_errors_are_not_tracebacks():
    for args in ([], ["simulate"], ["simulate", "default", "--bogus"], ["cases"]):
        result = cli(*args)
        assert result.returncode == 2, (args, result.returncode)
        assert "Traceback" not in result.stdout + result.stderr
