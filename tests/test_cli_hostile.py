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
