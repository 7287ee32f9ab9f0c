"""Runs out: the simulated runs of chosen cases as trajectory tables and OpenSCENARIO files.

:func:`simulated_trajectories` is the one place that turns (cases, configuration) into the
trajectories of the runs, as :class:`~precrash.cases.model.Case` objects:

- system ``none``: the **recorded case** itself, its samples as the source gave them (a run
  without a system replays the recording; the export keeps the whole recording, not only the
  part before the impact, so that the exported case can be simulated again with any system);
- any other system: the ego of the closed-loop run in the kernel's recording mode
  (:func:`~precrash.engine.kernel.record_pair`, the code path of the batch run and of the case
  pictures; 10 ms steps from the first common sample to the impact or the end of the run) and
  the opponent as recorded over the same steps (extrapolated at its last speed past its
  recording, as the engine does). Attributes name the system and the
  outcome (``avoided``, ``t_impact_s``, ``t_pb_s``, ``t_aeb_s``).

:func:`export_runs` writes them: trajectory tables (``tables/parquet`` and ``tables/csv``, the
layout of :mod:`~precrash.cases.trajectory_tables`, readable as a case source) and one
OpenSCENARIO file per case and configuration (``xosc/<label>/<case>.xosc``, label ``none`` or
system and sensor set such as ``aeb_1R1V``; :mod:`~precrash.cases.xosc_writer`). With several
configurations, table case ids are ``<case>@<label>``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from .cases.caseset import CaseSet
from .cases.model import Case, Trajectory
from .errors import InputError


def simulated_trajectories(cases: CaseSet, case_ids: Iterable[str] | None, config) -> list[Case]:
    """The runs of ``case_ids`` (all cases when None) with ``config`` as cases (see the module docstring)."""
    ids = [str(c) for c in (cases.case_ids if case_ids is None else case_ids)]
    known = {str(c): i for i, c in enumerate(cases.case_ids)}
    missing = [c for c in ids if c not in known]
    if missing:
        example = ", ".join(map(str, list(cases.case_ids[:3])))
        raise InputError(f"no case {', '.join(missing[:5])} in the case set (its ids look like {example})")
    if config.system == "none":
        return [cases.cases[known[c]].replace(attributes=dict(cases.cases[known[c]].attributes, system="none")) for c in ids]
    from .analysis.story import outcome_of, signals_of
    from .engine.kernel import record_pair

    runs = []
    for case_id in ids:
        i = known[case_id]
        row, record = record_pair(cases, i, config)
        runs.append(_run_case(cases.cases[i], signals_of(record, ()), outcome_of(row), cases.t0[i], cases.dt, config))
    return runs


def _run_case(case: Case, signals: dict[str, np.ndarray], outcome: dict, t0: float, dt: float, config) -> Case:
    steps = len(signals["t"])
    t = t0 + dt * np.arange(steps)  # the grid exactly as the case set builds it
    ego_a = np.asarray(signals["ego_a"], dtype=np.float64) if "ego_a" in signals else np.zeros(steps)
    if ego_a.shape[0] < steps:
        ego_a = np.concatenate([ego_a, np.full(steps - ego_a.shape[0], np.nan)])
    # the impact step records states only (its acceleration is blank): the one before holds
    for k in np.flatnonzero(~np.isfinite(ego_a)):
        ego_a[k] = ego_a[k - 1] if k > 0 else 0.0
    ego = Trajectory(t=t, x=signals["ego_x"], y=signals["ego_y"], psi=signals["ego_psi"], v=signals["ego_v"], a=ego_a)
    opponent = Trajectory(t=t, x=signals["opp_x"], y=signals["opp_y"], psi=signals["opp_psi"], v=signals["opp_v"], a=signals["opp_a"])
    outcome = {key: _plain(outcome.get(key)) for key in ("avoided", "t_impact_s", "t_pb_s", "t_aeb_s")}
    return case.replace(
        ego=case.ego.__class__(case.ego.kind, case.ego.length_m, case.ego.width_m, ego, case.ego.wheelbase_m),
        opponent=case.opponent.__class__(case.opponent.kind, case.opponent.length_m, case.opponent.width_m, opponent, case.opponent.wheelbase_m),
        mu_series=None,
        attributes=dict(case.attributes, system=config.system, sensor_set=config.sensor_set, **outcome),
    )


def run_label(config) -> str:
    """``none``, or the system and sensor set, e.g. ``two-stage_1R1V`` (folder names, id suffixes)."""
    return "none" if config.system == "none" else f"{config.system}_{config.sensor_set}"


def _plain(value):
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if value is None:
        return math.nan
    return float(value)


def export_runs(
    cases: CaseSet,
    case_ids: Sequence[str] | None,
    configs: Sequence,
    out: str | Path,
    *,
    formats: Sequence[str] = ("parquet", "csv", "xosc"),
) -> dict[str, list[Path]]:
    """Write the runs of ``case_ids`` with each configuration into ``out``; the files by kind."""
    from .cases.trajectory_tables import case_tables, write_trajectory_tables
    from .cases.xosc_writer import safe_name, write_xosc

    out = Path(out)
    unknown = set(formats) - {"parquet", "csv", "xosc"}
    if unknown or not formats:
        raise InputError(f"unknown export format {', '.join(sorted(unknown)) or '(none)'} (parquet, csv, xosc)")
    all_runs: list[Case] = []
    written: dict[str, list[Path]] = {"tables": [], "xosc": []}
    names: set[tuple[str, str]] = set()  # (configuration label, file name)
    for config in configs:
        runs = simulated_trajectories(cases, case_ids, config)
        for run in runs:
            if "xosc" in formats:
                name = safe_name(run.case_id)
                if (run_label(config), name) in names:  # two ids with one slug: keep both files
                    name = f"{name}-{len(names)}"
                names.add((run_label(config), name))
                written["xosc"].append(write_xosc(run, out / "xosc" / run_label(config) / f"{name}.xosc", description=run.case_id))
        if len(configs) > 1:
            runs = [run.replace(case_id=f"{run.case_id}@{run_label(config)}") for run in runs]
        all_runs.extend(runs)
    table_formats = tuple(f for f in formats if f in ("parquet", "csv"))
    if table_formats:
        written["tables"] = write_trajectory_tables(case_tables(all_runs), out / "tables", formats=table_formats if len(table_formats) > 1 else table_formats)
    return written
