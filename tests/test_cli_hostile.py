"""Hostile input through the command line (issue 32): no wrong result, no traceback, no hang,
nothing silent. Each test goes through the real entry point (``precrash.cli.main``; a subprocess
where the process itself is the point)."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys

import pytest

from cli_support import run_cli
from precrash.engine import kernel
from precrash.errors import ConfigurationError
from precrash.systems.brakes import configure
from precrash.systems.components import MAX_DELAY_S, MAX_POST_CRASH_S, Plant
from precrash.systems.parameters import SETTINGS


def one_line_error(code: int, out: str, err: str, *words: str) -> str:
    """The error line of a clean failure (exit 2, one line, no traceback), checked for ``words``."""
    assert code == 2, (code, out, err)
    assert "Traceback" not in out + err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    for word in words:
        assert word in lines[0], lines[0]
    return lines[0]


# -- 1. every setting has bounds at both ends; the kernel's step counts follow from them ------------
def test_every_number_setting_has_both_bounds():
    for spec in SETTINGS.values():
        if spec.kind in (int, float):
            assert spec.minimum is not None and spec.maximum is not None, spec.name
            assert math.isfinite(spec.minimum) and math.isfinite(spec.maximum) and spec.minimum < spec.maximum, spec.name


def test_the_kernels_step_counts_follow_from_the_bounds():
    shortest = SETTINGS["plant.dt_s"].minimum
    assert kernel.MAX_DELAY_STEPS == math.ceil(MAX_DELAY_S / shortest - 1e-9)
    assert kernel.MAX_POST_CRASH_STEPS == round(MAX_POST_CRASH_S / shortest)
    assert max(kernel.MAX_DELAY_STEPS, kernel.MAX_POST_CRASH_STEPS) < 2**31  # exact in float64, any int
    extreme = configure("two-stage", dt_s=shortest, post_crash_s=MAX_POST_CRASH_S, onboard_delay_s=MAX_DELAY_S, v2x_delay_s=MAX_DELAY_S)
    g, _ = kernel.pack_configuration(extreme)
    assert g[kernel.G_ONB_STEPS] == g[kernel.G_V2X_STEPS] == kernel.MAX_DELAY_STEPS
    # a configuration built around the validation is still refused before the kernel runs
    sneaky = dataclasses.replace(configure("aeb"), plant=Plant.model_construct(**{**Plant().model_dump(), "post_crash_s": 1e17}))
    with pytest.raises(ConfigurationError, match="plant.post_crash_s gives"):
        kernel.pack_configuration(sneaky)


@pytest.mark.parametrize("args, name", [
    (["--set", "plant.post_crash_s=1e17"], "plant.post_crash_s"),
    (["--set", "plant.post_crash_s=1e7"], "plant.post_crash_s"),
    (["--set", "onboard.delay_s=1e17"], "onboard.delay_s"),
    (["--set", "onboard.delay_s=1e308"], "onboard.delay_s"),
    (["--set", "v2x.delay_s=1e308"], "v2x.delay_s"),
    (["--v2x-ttc", "1e308"], "pb.ttc_threshold_s"),
    (["--set", "aeb.ego_accel_threshold_mps2=-1e300"], "aeb.ego_accel_threshold_mps2"),
])
def test_a_setting_out_of_its_range_is_one_line_naming_it_and_its_range(capsys, args, name):
    line = one_line_error(*run_cli(capsys, "simulate", "default", "--system", "aeb", *args), name, "(range ")
    assert len(line) < 200


def test_the_longest_delays_and_post_crash_time_agree_in_both_engines():
    """At the bounds (no overflow, no wrap): the kernel and the reference give one outcome."""
    import precrash
    from precrash.cases.builders import crossing_case

    case = crossing_case("edge", 40, 30, duration_s=3.0)
    runs = {engine: precrash.simulate([case], system="two-stage", engine=engine, post_crash_s=MAX_POST_CRASH_S,
                                      onboard_delay_s=MAX_DELAY_S, v2x_delay_s=MAX_DELAY_S, aeb_delay_s=MAX_DELAY_S)
            for engine in ("kernel", "reference")}
    kernel_row, reference_row = (runs[e].iloc[0] for e in ("kernel", "reference"))
    assert not bool(kernel_row["avoided"])  # every system sees the opponent 10 s late: the crash happens
    assert kernel_row["avoided"] == reference_row["avoided"] and kernel_row["cause"] == reference_row["cause"]
    assert abs(kernel_row["ego_impact_speed_mps"] - reference_row["ego_impact_speed_mps"]) < 1e-6


# -- 2. tracebacks: each is now one line ----------------------------------------------------------------
HUGE_INTEGER = "9" * 5000
DATA = __import__("pathlib").Path(__file__).parent / "data"


def test_a_toml_integer_of_thousands_of_digits_is_one_line(capsys, tmp_path):
    study = tmp_path / "huge.toml"
    study.write_text(f'name = "x"\nseed = {HUGE_INTEGER}\n')
    line = one_line_error(*run_cli(capsys, "run", str(study), "--out", str(tmp_path / "out")), str(study), "digits")
    assert len(line) < 400 and not (tmp_path / "out").exists()
    tables = copy_tree(DATA / "trajectory-tables", tmp_path / "tt")
    (tables / "mapping.toml").write_text(f"n = {HUGE_INTEGER}\n")
    one_line_error(*run_cli(capsys, "cases", "info", str(tables)), "mapping.toml", "digits")


def copy_tree(source, target):
    import shutil

    shutil.copytree(source, target)
    return target


def test_an_output_name_longer_than_the_file_system_allows_is_one_line_before_any_work(capsys, tmp_path, monkeypatch):
    import precrash.cases.sources as sources

    monkeypatch.setattr(sources, "load_cases", lambda *a, **k: pytest.fail("loaded cases before checking --out"))
    for out in (tmp_path / ("a" * 300 + ".csv"), tmp_path / ("b" * 300) / "x.csv"):
        one_line_error(*run_cli(capsys, "simulate", "default", "--out", str(out)), "longer than the file system allows")
    one_line_error(*run_cli(capsys, "show", "default", "SYN0001", "--out", str(tmp_path / ("c" * 300 + ".svg"))), "longer than")


def test_an_output_on_a_file_system_that_refuses_files_is_one_line_before_any_work(capsys, monkeypatch):
    import precrash.cases.sources as sources

    monkeypatch.setattr(sources, "load_cases", lambda *a, **k: pytest.fail("loaded cases before checking --out"))
    one_line_error(*run_cli(capsys, "simulate", "default", "--out", "/proc/x.csv"), "/proc/x.csv", "cannot be written")
    one_line_error(*run_cli(capsys, "cases", "convert", "default", "/proc/x/y.npz"), "/proc/x/y.npz")


def test_a_scenario_path_of_5000_characters_in_an_openpass_case_is_one_line(capsys, tmp_path):
    case = copy_tree(DATA / "openpass-1000232", tmp_path / "case")
    config = case / "simulationConfig.xml"
    text = config.read_text()
    start, end = text.index("<OpenScenarioFile>") + len("<OpenScenarioFile>"), text.index("</OpenScenarioFile>")
    config.write_text(text[:start] + "s" * 5000 + text[end:])
    line = one_line_error(*run_cli(capsys, "cases", "info", str(case)), "simulationConfig.xml", "not a usable path")
    assert len(line) < 600


def test_an_unreachable_scheduler_is_one_line_before_the_folder_is_made(capsys, tmp_path):
    out = tmp_path / "out"
    one_line_error(*run_cli(capsys, "run", "--preset", "paper", "--scheduler", "tcp://127.0.0.1:1", "--out", str(out)),
                   "tcp://127.0.0.1:1", "no Dask scheduler reachable")
    assert not out.exists()


# -- 3. what is not a regular file is refused; limits hold for what is read --------------------------
def run_precrash(*args, cwd=None, timeout=120):
    """The real ``precrash`` process (a FIFO that is opened would block it: the timeout fails the test)."""
    result = subprocess.run([sys.executable, "-m", "precrash.cli", *args], capture_output=True, text=True, cwd=cwd, timeout=timeout)
    return result.returncode, result.stdout, result.stderr


def test_a_fifo_is_refused_as_source_output_and_study_source(tmp_path):
    import os

    fifo = tmp_path / "f.sqlite"
    os.mkfifo(fifo)
    one_line_error(*run_precrash("cases", "info", str(fifo), timeout=60), "f.sqlite", "FIFO")
    out_fifo = tmp_path / "o.csv"
    os.mkfifo(out_fifo)
    one_line_error(*run_precrash("simulate", "default", "--out", str(out_fifo), timeout=60), "o.csv", "FIFO")
    study = tmp_path / "study.toml"
    study.write_text(f'name = "fifo"\n[cases]\nsource = "{fifo}"\n[[sweep]]\nlabel = "s"\nsystems = ["aeb"]\n')
    one_line_error(*run_precrash("run", str(study), "--out", str(tmp_path / "out"), timeout=60), "f.sqlite", "FIFO")


def test_a_link_to_a_device_named_like_a_case_file_is_refused(capsys, tmp_path):
    (tmp_path / "z.xosc").symlink_to("/dev/urandom")
    one_line_error(*run_cli(capsys, "cases", "info", str(tmp_path / "z.xosc")), "z.xosc", "character device")
    folder = tmp_path / "folder"
    folder.mkdir()
    (folder / "a.xosc").symlink_to("/dev/zero")
    one_line_error(*run_cli(capsys, "cases", "info", str(folder)), "a.xosc", "character device")


def test_a_size_limit_counts_what_is_read_not_what_the_file_says():
    import os

    from precrash.errors import InputError
    from precrash.files import read_bounded

    assert os.stat("/proc/self/status").st_size == 0  # a file that says it is empty
    with pytest.raises(InputError, match="more than 100 bytes"):
        read_bounded("/proc/self/status", 100)
    assert read_bounded("/proc/self/status", 1 << 20).startswith(b"Name:")


def test_rows_and_cases_beyond_their_limit_are_one_line_naming_the_variable(capsys, tmp_path, monkeypatch):
    tables = copy_tree(DATA / "trajectory-tables", tmp_path / "tt")
    monkeypatch.setenv("PRECRASH_MAX_ROWS", "10")
    one_line_error(*run_cli(capsys, "cases", "info", str(tables)), "samples.csv", "at most 10 are read", "PRECRASH_MAX_ROWS")
    monkeypatch.delenv("PRECRASH_MAX_ROWS")
    monkeypatch.setenv("PRECRASH_MAX_CASES", "1")
    one_line_error(*run_cli(capsys, "cases", "info", str(tables)), "2 cases", "PRECRASH_MAX_CASES")
    monkeypatch.setenv("PRECRASH_MAX_CASES", "many")
    one_line_error(*run_cli(capsys, "cases", "info", str(tables)), "PRECRASH_MAX_CASES must be a positive integer")


# -- 4. terminal and markup injection ---------------------------------------------------------------------
ESCAPES = "\x1b]0;T\x07\x1b[2J"


@pytest.fixture(scope="module")
def hostile_store(tmp_path_factory):
    from precrash.cases.builders import crossing_case
    from precrash.cases.store import save_cases

    good = [crossing_case(case_id, 40, 30, duration_s=3.0) for case_id in (ESCAPES, "\x1b[31mred", "tab\there", "ok")]
    bad = crossing_case("\x1b[2Jbad", 40, 30, duration_s=3.0).replace(mu=-1.0)
    return save_cases([*good, bad], tmp_path_factory.mktemp("hostile") / "hostile.npz", compact=False)


def test_escape_codes_in_ids_are_escaped_wherever_printed(capsys, hostile_store, tmp_path):
    code, out, err = run_cli(capsys, "cases", "list", str(hostile_store))
    assert code == 0 and "\x1b" not in out + err and "\x07" not in out and "\\x1b]0;T\\x07\\x1b[2J" in out and "tab\\x09here" in out
    code, out, err = run_cli(capsys, "simulate", str(hostile_store), "--system", "aeb")
    assert code == 0 and "rejected \\x1b[2Jbad" in err and "\x1b" not in out + err
    line = one_line_error(*run_cli(capsys, "show", str(hostile_store), "\x1b[32mmissing", "--out", str(tmp_path / "x.svg")), "no case")
    assert "\x1b" not in line and "\\x1b[32mmissing" in line


def test_show_with_an_escape_code_id_writes_valid_svg(capsys, hostile_store, tmp_path):
    import xml.etree.ElementTree as ET

    out = tmp_path / "red.svg"
    code, stdout, err = run_cli(capsys, "show", str(hostile_store), "\x1b[31mred", "--out", str(out))
    assert code == 0 and "\x1b" not in stdout + err, err
    ET.parse(out)  # raises for a control character in the text
    assert "\\x1b[31mred" in out.read_text()


def test_error_lines_are_capped(capsys, tmp_path):
    line = one_line_error(*run_cli(capsys, "cases", "info", str(tmp_path / ("p" * 20000))), "characters")
    assert len(line) < 2500


# -- 5. silent changes of meaning -------------------------------------------------------------------------
@pytest.mark.parametrize("text, missing", [
    ("", "[units] length, [units] time, [units] angle, [units] speed, [units] acceleration, [reference] point"),
    ('[units]\nlength = "m"\ntime = "s"\nangle = "deg"\n', "[units] speed, [units] acceleration, [reference] point"),
])
def test_an_empty_or_truncated_mapping_is_an_error_saying_what_is_missing(capsys, tmp_path, text, missing):
    tables = copy_tree(DATA / "trajectory-tables", tmp_path / "tt")
    (tables / "mapping.toml").write_text(text)
    one_line_error(*run_cli(capsys, "cases", "info", str(tables)), "mapping.toml", f"does not state {missing}")


@pytest.mark.parametrize("column, value, words", [
    ("heading", "1e308", ["column psi", "heading 1e+308 rad is beyond"]),
    ("weight", "1e24", ["column weight", "at most 1e+06"]),
])
def test_physically_impossible_values_reject_their_case(capsys, tmp_path, column, value, words):
    from precrash.cases.builders import crossing_case
    from precrash.cases.store import save_cases

    case = crossing_case("odd", 40, 30, duration_s=3.0)
    if column == "weight":
        case = case.replace(weight=float(value))
    else:
        columns = case.ego.trajectory.columns()
        columns["psi"] = columns["psi"].copy()
        columns["psi"][3] = float(value)
        from precrash.cases.model import Participant, Trajectory

        case = case.replace(ego=Participant(case.ego.kind, case.ego.length_m, case.ego.width_m, Trajectory(**columns)))
    store = save_cases([case, crossing_case("fine", 40, 30, duration_s=3.0)], tmp_path / "s.npz", compact=False)
    code, out, err = run_cli(capsys, "cases", "list", str(store))
    assert code == 0 and "odd  rejected:" in out, out
    rejected = [line for line in out.splitlines() if line.startswith("odd")][0]
    for word in words:
        assert word in rejected, rejected


def test_openpass_case_ids_come_from_folder_names_only_when_unambiguous(tmp_path):
    import precrash

    ids = []
    for name in ("a", "b"):
        case = copy_tree(DATA / "openpass-1000232", tmp_path / "2024" / name)
        ids.append(precrash.load_cases(str(case)).case_ids[0])
    assert ids == ["a", "b"]
    nested = copy_tree(DATA / "openpass-1000232", tmp_path / "3000001" / "0-0-0" / "Default" / "configs")
    assert list(precrash.load_cases(str(nested)).case_ids) == ["3000001"]  # openPASS's own layout


def test_a_folder_mixing_formats_is_an_error_naming_them(capsys, tmp_path):
    import shutil

    mixed = copy_tree(DATA / "trajectory-tables", tmp_path / "mixed")
    shutil.copy(DATA / "pcm" / "pcm_v5_csv" / "dynamics.csv", mixed)
    shutil.copy(DATA / "openpass-1000232" / "sceneryConfiguration.xml", mixed)
    one_line_error(*run_cli(capsys, "cases", "info", str(mixed)), "mixes trajectory tables and an openPASS case and PCM CSV tables")


def test_simulate_and_show_refuse_to_write_through_a_link(capsys, tmp_path):
    target = tmp_path / "elsewhere.csv"
    target.write_text("keep")
    (tmp_path / "o.csv").symlink_to(target)
    one_line_error(*run_cli(capsys, "simulate", "default", "--out", str(tmp_path / "o.csv")), "symbolic link")
    (tmp_path / "o.svg").symlink_to(tmp_path / "elsewhere.svg")
    one_line_error(*run_cli(capsys, "show", "default", "SYN0001", "--out", str(tmp_path / "o.svg")), "symbolic link")
    assert target.read_text() == "keep" and not (tmp_path / "elsewhere.svg").exists()


def test_export_and_compare_check_their_folder_before_any_work(capsys, tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    one_line_error(*run_cli(capsys, "export", "default", "--format", "csv", "--out", str(blocker / "x")), "is a file")
    one_line_error(*run_cli(capsys, "export", "default", "--out", str(tmp_path / ("e" * 300))), "longer than the file system allows")
    one_line_error(*run_cli(capsys, "compare", str(tmp_path), str(tmp_path), "--out", str(blocker)), "is a file, not a folder")
