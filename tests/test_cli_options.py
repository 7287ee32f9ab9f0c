"""The command line checks its option values before any work and names numbers by what they count."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from precrash.cases.sources import default_cases
from precrash.cases.store import save_cases
from precrash.cli import main


def cli(*args: str) -> int:
    try:
        main(list(args))
    except SystemExit as exit_:
        return exit_.code
    return 0


@pytest.mark.parametrize(
    "option, value, message",
    [("--chunk-size", "0", "--chunk-size must be at least 1"), ("--workers", "0", "--workers must be at least 1"),
     ("--executor", "spark", "--executor must be local, processes or dask")],
)  # fmt: skip
def test_run_rejects_bad_option_values_before_any_work(tmp_path, capsys, option, value, message):
    out = tmp_path / "results"
    assert cli("run", "--preset", "paper", "--out", str(out), option, value) == 2
    error = capsys.readouterr().err
    assert error.startswith("error: ") and message in error
    assert not out.exists()  # nothing was planned, loaded or written


def test_a_missing_case_source_of_a_study_file_is_named_by_its_absolute_path(tmp_path, capsys, monkeypatch):
    folder = tmp_path / "studies"
    folder.mkdir()
    (folder / "s.toml").write_text(
        'name = "s"\n[cases]\nsource = "missing.npz"\n[[sweep]]\nlabel = "a"\nsystems = ["aeb"]\nsensor_sets = ["1R1V"]\n'
    )
    monkeypatch.chdir(tmp_path)
    assert cli("run", "studies/s.toml", "--out", str(tmp_path / "out")) == 2
    error = capsys.readouterr().err
    assert str((folder / "missing.npz").resolve()) in error


def test_run_counts_runs_per_second_and_help_shows_no_bool(tmp_path, capsys):
    store = tmp_path / "three.npz"
    save_cases(default_cases()[:3], store)
    study = tmp_path / "s.toml"
    study.write_text(
        f'name = "s"\n[cases]\nsource = "{store.name}"\n[[sweep]]\nlabel = "a"\nsystems = ["aeb", "v2x"]\nsensor_sets = ["1R1V"]\n'
    )
    assert cli("run", str(study), "--out", str(tmp_path / "out"), "--workers", "1") == 0
    printed = capsys.readouterr().out
    assert "3 cases x 2 configurations = 6 runs" in printed and "runs/s" in printed and "cases/s" not in printed
    help_text = subprocess.run([sys.executable, "-m", "precrash.cli", "run", "--help"], capture_output=True, text=True,
                               env={"COLUMNS": "160", "PATH": ""}).stdout
    restart = next(line for line in help_text.splitlines() if "--restart" in line)
    assert "<bool>" not in restart


def test_the_reference_engine_reports_progress_without_a_terminal(tmp_path):
    store = tmp_path / "two.npz"
    save_cases(default_cases()[:2], store)
    result = subprocess.run(
        [sys.executable, "-m", "precrash.cli", "simulate", str(store), "--system", "aeb", "--engine", "reference"],
        capture_output=True, text=True, cwd=Path(__file__).parent,
    )
    assert result.returncode == 0, result.stderr
    lines = [line for line in result.stderr.splitlines() if line.startswith("simulating (reference): ")]
    assert lines and lines[-1].startswith("simulating (reference): 2 of 2 runs (100 %)")


def test_simulate_rejects_a_bad_engine_before_loading_cases(capsys):
    assert cli("simulate", "no-such-source.npz", "--engine", "fast") == 2
    assert "--engine must be kernel or reference" in capsys.readouterr().err


def test_the_chunk_size_help_names_the_default_the_executor_uses():
    """The CLI writes the default out (importing the executors would slow ``--help``): it must stay true."""
    import inspect

    from precrash.cli import run_command
    from precrash.study.executors import DEFAULT_CHUNK_SIZE

    assert f"[default {DEFAULT_CHUNK_SIZE}]" in inspect.signature(run_command).parameters["chunk_size"].default.help
