"""Every pool works with the ``spawn`` start method (the only one on Windows, macOS's default),
forced here by PRECRASH_START_METHOD (issue 28, section 4)."""

from __future__ import annotations

import os
import subprocess
import sys

import pandas as pd
import pytest
import tomli_w

from precrash import load_results, run_study
from precrash.errors import ConfigurationError
from precrash.parallel import START_METHOD_VARIABLE, process_context, start_method


def test_the_variable_chooses_the_start_method(monkeypatch):
    monkeypatch.setenv(START_METHOD_VARIABLE, "spawn")
    assert start_method() == "spawn" and process_context().get_start_method() == "spawn"
    monkeypatch.setenv(START_METHOD_VARIABLE, "fork")  # unsafe after numba's threads: refused
    with pytest.raises(ConfigurationError, match="PRECRASH_START_METHOD=fork"):
        start_method()
    monkeypatch.delenv(START_METHOD_VARIABLE)
    assert start_method() == ("forkserver" if sys.platform != "win32" else "spawn")


@pytest.mark.xdist_group("study-cli")
def test_a_study_runs_end_to_end_with_spawned_pools(tmp_path, case_store):
    """The process executor's workers and the drawing pool, both spawned: the outcomes of a run
    in this process, and a complete report."""
    study = tmp_path / "small.toml"
    study.write_text(tomli_w.dumps({
        "name": "small", "cases": {"source": case_store, "case_ids": ["SYN0001", "SYN0002", "SYN0003", "SYN0004"]},
        "sweep": [{"label": "aeb", "systems": ["aeb"], "sensor_sets": ["1R1V"]}],
    }))
    env = dict(os.environ, **{START_METHOD_VARIABLE: "spawn", "PRECRASH_DRAWING_CACHE": "off"})
    out = tmp_path / "spawned"
    done = subprocess.run([sys.executable, "-m", "precrash", "-vv", "run", str(study), "--out", str(out), "--executor", "processes",
                           "--workers", "2", "--chunk-size", "2"], capture_output=True, text=True, env=env, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    # The process executor and the drawing pool (and nothing else) asked for a pool's context.
    assert done.stderr.count("pools start their processes by spawn") >= 2 and "forkserver" not in done.stderr
    assert "Traceback" not in done.stderr
    spawned = load_results(out)
    assert spawned.manifest["executor"]["workers"] == 2
    assert (out / "report.html").is_file() and list((out / "figures").glob("*.png"))
    here = run_study(study, workers=1, progress=False)
    pd.testing.assert_frame_equal(spawned.runs, here.runs, check_exact=True)
