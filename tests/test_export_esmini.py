"""Exported runs played in a real OpenSCENARIO player (issue 28): esmini 3.6.0.

Every exported ``.xosc`` of the chosen cases, with systems ``none`` and ``two-stage`` (1R1V), is
played headless at esmini's fixed 10 ms step with ``--collision`` and precrash's
``PLAY_OPTIONS`` (``--pline_interpolation segment --traj_filter 0``: esmini's defaults blend
headings near the vertices and merge vertices closer than 10 cm), and its ``--csv_logger`` output
read with :mod:`precrash.cases.esmini`:

- esmini's first contact of Ego and Opponent is precrash's impact time within one step, and a
  run precrash avoids is collision-free in esmini;
- the centre of each entity's box as esmini places it is within 1 cm of the exported tables
  from the first step on (tables linearly interpolated to esmini's steps, as esmini follows a
  polyline).

Default run: the default set's first 20 cases and 10 Euro NCAP 2026 points (among them the
three runs the issue saw collide in esmini although precrash avoids them); the slow test plays
the first 200 default cases and every 2026 point. Skipped, saying why, where esmini does not run.
"""

from __future__ import annotations

import os
import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from precrash.cases.esmini import ESMINI_ENV, read_esmini_log, run_esmini
from precrash.cases.sources import load_cases, read_source
from precrash.export import export_runs, run_label
from precrash.simulation import simulate_configurations
from precrash.systems.brakes import configure

ESMINI = Path(os.environ.get(ESMINI_ENV) or Path(__file__).resolve().parents[1] / ".." / "shared" / "tools" / "esmini" / "esmini")
CONFIGS = [configure("none", "1R1V"), configure("two-stage", "1R1V")]
STEP_S = 0.01
POSITION_TOLERANCE_M = 0.01
NCAP_POINTS = ["2026-CCCscp-near-20-20", "2026-CCCscp-near-20-40", "2026-CCCscp-far-40-40", "2026-CMCscp-far-20-60",
               "2026-CMCscp-near-50-40", "2026-CMFtap-10-60", "2026-CBNA-60-IL75", "2026-CBNAO-40-IL50", "2026-CBFA-10-IL50",
               "2026-CBFA-20-IL50"]


def _esmini_runs() -> str | None:
    """Why esmini cannot be used here (None: it runs)."""
    if not ESMINI.is_file():
        return f"no esmini at {ESMINI} (set {ESMINI_ENV})"
    try:
        done = subprocess.run([str(ESMINI), "--version"], capture_output=True, timeout=30)
    except OSError as error:
        return f"esmini at {ESMINI} does not run: {error}"
    # esmini 3.6 prints its build lines and exits 255 for --version
    return None if b"esmini" in done.stdout else f"esmini at {ESMINI} does not run (exit {done.returncode}: {done.stderr[:200]!r})"


pytestmark = pytest.mark.skipif(_esmini_runs() is not None, reason=str(_esmini_runs()))


def play_exports(cases, tmp_path: Path) -> list[dict]:
    """Export ``cases`` with :data:`CONFIGS`, play every file in esmini; per run the deviations."""
    export_runs(cases, None, CONFIGS, tmp_path, formats=("xosc", "parquet"))
    outcomes = simulate_configurations(cases, CONFIGS, progress=False, causes=False)
    tables, _ = read_source(str(tmp_path / "tables"))  # one format: written into tables/ itself
    by_id = {case.case_id: case for case in tables}
    jobs = []
    for config, (_, frame) in zip(CONFIGS, outcomes.groupby("config", sort=False)):
        frame = frame.set_index("case_id")
        for case_id in cases.case_ids:
            jobs.append((run_label(config), str(case_id), frame.loc[case_id]))

    def play(job):
        label, case_id, outcome = job
        xosc = tmp_path / "xosc" / label / f"{case_id}.xosc"
        log = read_esmini_log(run_esmini(xosc, tmp_path / "logs" / label / f"{case_id}.csv", esmini=ESMINI))
        table = by_id[f"{case_id}@{label}"]
        worst = 0.0
        for name, participant in (("Ego", table.ego), ("Opponent", table.opponent)):
            tr = participant.trajectory
            inside = (log.t >= tr.t[0] - 1e-9) & (log.t <= tr.t[-1] + 1e-9)
            assert inside[0], (case_id, label, "esmini starts before the recording")
            cx, cy = log.entities[name].centres()
            dev = np.hypot(cx[inside] - np.interp(log.t[inside], tr.t, tr.x), cy[inside] - np.interp(log.t[inside], tr.t, tr.y))
            worst = max(worst, float(dev.max()))
        return {"label": label, "case_id": case_id, "avoided": bool(outcome["avoided"]), "t_impact_s": float(outcome["t_impact_s"]),
                "esmini_contact_s": log.first_contact_s("Ego", "Opponent"), "position_m": worst}

    (tmp_path / "logs").mkdir()
    for config in CONFIGS:
        (tmp_path / "logs" / run_label(config)).mkdir()
    with ThreadPoolExecutor(max_workers=2) as pool:  # esmini runs in its own process
        return list(pool.map(play, jobs))


def _check(runs: list[dict]) -> None:
    contact_off = [r for r in runs if not r["avoided"] and not abs(r["esmini_contact_s"] - r["t_impact_s"]) <= STEP_S + 1e-9]
    collides = [r for r in runs if r["avoided"] and np.isfinite(r["esmini_contact_s"])]
    displaced = [r for r in runs if r["position_m"] > POSITION_TOLERANCE_M]
    assert not contact_off, contact_off
    assert not collides, collides
    assert not displaced, displaced
    # both outcomes are played (a check that cannot fail one way would prove nothing)
    assert any(r["avoided"] for r in runs) and any(not r["avoided"] for r in runs)


def test_exported_runs_collide_in_esmini_when_and_only_when_precrash_says(tmp_path):
    default = load_cases("default").subset(range(20))
    ncap = load_cases("ncap:2026", case_ids=NCAP_POINTS)
    runs = play_exports(default, tmp_path / "default") + play_exports(ncap, tmp_path / "ncap")
    assert len(runs) == 2 * (20 + len(NCAP_POINTS))
    _check(runs)
    issue = {(r["case_id"], r["label"]): r for r in runs}
    for case_id in ("SYN0003", "2026-CBFA-20-IL50", "2026-CCCscp-near-20-40"):  # esmini saw contacts here before
        run = issue[(case_id, "two-stage_1R1V")]
        assert run["avoided"] and np.isnan(run["esmini_contact_s"]), run


def test_the_old_convention_is_caught(tmp_path):
    # the box centre moved by half a wheelbase (the footprint 1.3 m ahead, as the old export had
    # it in esmini): the same comparison reports the displacement
    cases = load_cases("default").subset([0])
    export_runs(cases, None, CONFIGS[:1], tmp_path, formats=("xosc",))
    xosc = tmp_path / "xosc" / "none" / f"{cases.case_ids[0]}.xosc"
    text = xosc.read_text()
    ahead = text.split('<Center x="', 1)[1].split('"', 1)[0]
    xosc.write_text(text.replace(f'<Center x="{ahead}"', f'<Center x="{2 * float(ahead)!r}"', 1))
    log = read_esmini_log(run_esmini(xosc, tmp_path / "log.csv", esmini=ESMINI))
    tr = cases.cases[0].ego.trajectory
    cx, _ = log.entities["Ego"].centres()
    assert abs(cx[0] - tr.x[0]) > 1.0


@pytest.mark.slow
def test_every_ncap_point_and_200_default_cases_in_esmini(tmp_path):
    runs = play_exports(load_cases("default").subset(range(200)), tmp_path / "default") + play_exports(load_cases("ncap:2026"), tmp_path / "ncap")
    _check(runs)
