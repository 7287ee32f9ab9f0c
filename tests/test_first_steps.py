"""What a new user trips over, each through the command line (issue 28, section 3)."""

from __future__ import annotations

import sys

import pandas as pd
import pytest
import tomli_w

from cli_support import run_cli


def one_error_line(code: int, err: str) -> str:
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith("error: "), err
    assert "Traceback" not in err
    return lines[0]


def test_export_without_the_export_extra_says_what_to_install(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "scenariogeneration", None)  # as where the extra is not installed
    line = one_error_line(*run_cli(capsys, "export", "default", "--case", "SYN0001", "--out", str(tmp_path / "runs"))[::2])
    assert "pip install 'precrash[export]'" in line and "--format" in line
    assert not (tmp_path / "runs").exists()
    # The tables need no extra.
    code, out, err = run_cli(capsys, "export", "default", "--case", "SYN0001", "--format", "csv", "--out", str(tmp_path / "runs"))
    assert code == 0, err
    assert list((tmp_path / "runs").rglob("*.csv"))


def test_simulate_takes_case_ids_as_export_does(tmp_path, capsys):
    out = tmp_path / "two.csv"
    code, _, err = run_cli(capsys, "simulate", "default", "--system", "aeb", "--case", "SYN0003", "--case", "SYN0001", "--out", str(out))
    assert code == 0, err
    assert sorted(pd.read_csv(out)["case_id"]) == ["SYN0001", "SYN0003"]
    line = one_error_line(*run_cli(capsys, "simulate", "default", "--case", "SYN9999")[::2])
    assert "SYN9999" in line


def test_why_names_only_the_settings_of_the_system(capsys):
    code, out, err = run_cli(capsys, "simulate", "default", "--system", "aeb", "--case", "SYN0005", "--why", "SYN0005")
    assert code == 0, err
    header = out.splitlines()[1]
    assert header.startswith("case SYN0005: AEB 1R/1V") and "V2X" not in header, out
    code, out, err = run_cli(capsys, "simulate", "default", "--system", "two-stage", "--case", "SYN0005", "--why", "SYN0005")
    assert code == 0, err
    assert "V2X TTC 2 s" in out.splitlines()[1]


def test_a_family_the_protocol_lacks_is_a_protocol_error(tmp_path, capsys):
    line = one_error_line(*run_cli(capsys, "ncap", "--protocol", "2023", "--family", "CMCscp", "--out", str(tmp_path))[::2])
    assert line.startswith("error: the Euro NCAP 2023 protocol has no family CMCscp (a family of the 2026 protocol)"), line
    assert "file " not in line and "CCCscp, CCFtap" in line
    line = one_error_line(*run_cli(capsys, "ncap", "--protocol", "2026", "--family", "XYZ", "--out", str(tmp_path))[::2])
    assert line.startswith("error: the Euro NCAP 2026 protocol has no family or range 'XYZ'"), line


@pytest.mark.xdist_group("study-cli")
def test_run_says_the_set_is_synthetic_and_what_a_rerun_repaired(tmp_path, capsys):
    study = tmp_path / "tiny.toml"
    study.write_text(tomli_w.dumps({
        "name": "tiny", "cases": {"source": "default", "case_ids": ["SYN0001", "SYN0002", "SYN0003"]},
        "sweep": [{"label": "aeb", "systems": ["aeb"], "sensor_sets": ["1R1V"]}],
    }))
    out = tmp_path / "results"
    code, text, err = run_cli(capsys, "run", str(study), "--out", str(out), "--workers", "1")
    assert code == 0, err
    assert "the synthetic default set" in text and "not GIDAS" in text
    # Shares to what they mean: 3 cases, one decimal of percent; no float noise in any table.
    summary = (out / "summary.csv").read_text()
    assert "33.3," in summary or "66.7," in summary or ",0.0," in summary, summary
    for csv in [out / "summary.csv", *sorted((out / "tables").rglob("*.csv"))]:
        frame = pd.read_csv(csv)
        for column in [c for c in frame.columns if c.endswith("pct")]:
            values = frame[column].dropna()
            assert (values == values.round(1)).all(), (csv.name, column, values.tolist())
    (out / "outcomes" / "part-00000.parquet").write_bytes(b"damaged")
    (out / "summary.csv").unlink()
    code, text, err = run_cli(capsys, "run", str(study), "--out", str(out), "--workers", "1")
    assert code == 0, err
    first = text.splitlines()[0]
    assert "repaired outcomes/part-00000.parquet damaged, summary.csv missing (every other stored file verified)" in first, text
    assert "3 runs simulated" in first
    code, text, err = run_cli(capsys, "run", str(study), "--out", str(out), "--workers", "1")
    assert code == 0, err
    assert "already simulated (every stored file verified)" in text and "repaired" not in text


def test_messages_show_numbers_plainly_and_name_the_row_and_its_line(tmp_path, capsys):
    import shutil
    from pathlib import Path

    folder = tmp_path / "tables"
    shutil.copytree(Path(__file__).parent / "data" / "trajectory-tables", folder)
    lines = (folder / "samples.csv").read_text().splitlines()
    assert lines[3].startswith("A1,car,0.2,")
    lines[3] = lines[3].replace("A1,car,0.2,", "A1,car,0.05,")
    lines.insert(1, "")  # a blank line: data row 3 is now on line 5
    (folder / "samples.csv").write_text("\n".join(lines) + "\n")
    code, out, err = run_cli(capsys, "cases", "list", str(folder))
    assert code == 0, err
    rejected = [line for line in out.splitlines() if line.startswith("A1 ")]
    assert len(rejected) == 1 and "np." not in rejected[0], out
    assert "column t, row 3 (line 5): time is not increasing for participant 'car': 0.05 s follows 0.1 s" in rejected[0], rejected


@pytest.mark.xdist_group("study-cli")
def test_ctrl_c_early_in_a_run_is_the_clean_message_alone(tmp_path):
    """SIGINT to the whole process group (as a terminal's Ctrl-C) while the cases load and the
    drawing pool's forkserver imports matplotlib: no child prints a KeyboardInterrupt of its own."""
    import os
    import signal
    import subprocess

    study = tmp_path / "two.toml"
    study.write_text(tomli_w.dumps({"name": "two", "cases": {"source": "default"},
                                    "sweep": [{"label": "a", "systems": ["aeb", "two-stage"], "sensor_sets": ["1R1V"]}]}))
    env = dict(os.environ, PRECRASH_DRAWING_CACHE="off")
    run = subprocess.Popen([sys.executable, "-m", "precrash", "-v", "run", str(study), "--out", str(tmp_path / "out"), "--workers", "2"],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True, env=env)
    assert run.stderr is not None
    seen = []
    for line in run.stderr:  # the drawing pool's server is started before the cases are read
        seen.append(line)
        if line.startswith("INFO: read "):
            break
    os.killpg(run.pid, signal.SIGINT)
    out, rest = run.communicate(timeout=300)
    err = "".join(seen) + rest
    assert run.returncode == 130, (run.returncode, out, err)
    assert "interrupted; the finished chunks are kept in" in err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
