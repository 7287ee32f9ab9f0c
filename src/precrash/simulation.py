"""Simulating case sets: batching, progress, the outcome table and its cause columns.

The layer above the engine and the analysis: it runs the kernel (or the reference) over
(case x configuration) pairs and classifies the crash causes of the outcomes.

:func:`simulate` is the public entry point (one configuration); :func:`simulate_configurations`
runs several at once. Both return the outcome table of :mod:`precrash.schema`: one row per
(case, configuration), with the configuration's id in ``config``. Two more tables come with it,
through the ``precrash`` accessor of the returned DataFrame::

    outcomes = precrash.simulate("default", system="aeb")
    outcomes.precrash.configurations   # one row per configuration: label and every setting
    outcomes.precrash.rejected         # cases that were not simulated: case_id, source, reason

(:func:`configurations_table` and :func:`rejected_table` make them from the inputs as well.)
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
import pandas as pd

from .analysis import counterfactual as cf
from .analysis.causes import classify_outcomes
from .cases.caseset import CaseSet
from .cases.sources import load_cases
from .engine import kernel as K
from .engine.layout import N_OUT, OUTPUT_INDEX, STAGE_NAMES, SUMMARY_FIELDS
from .engine.reference import simulate_case
from .injury.columns import case_masses_of, injury_columns
from .injury.risk import RiskRegistry
from .progress import progress_bar
from .schema import COUNTERFACTUAL_COLUMNS, conform, setting_dtype
from .systems.brakes import Configuration, configure
from .systems.parameters import SETTINGS

#: Outcome columns that both engines' output rows hold (layout.OUTPUT_FIELDS), by name.
_ENGINE_FIELDS = ("t_impact_s", "ego_impact_speed_mps", "opp_impact_speed_mps", "rel_impact_speed_mps",
                  "impact_angle_deg", "t_pb_s", "t_aeb_s")
#: Pairs per kernel call: small enough for a live progress bar, large enough that every thread
#: keeps busy to the end of a call (the kernel schedules the pairs of a call dynamically).
CHUNK_PAIRS = 4096
#: Columns of the rejected-cases table.
REJECTED_COLUMNS = ("case_id", "source", "reason")


def as_caseset(cases, dt: float) -> CaseSet:
    """A case set on the grid ``dt`` from any source or case set."""
    if isinstance(cases, CaseSet):
        if abs(cases.dt - dt) < 1e-12:
            return cases
        return CaseSet.from_cases(cases.cases, dt=dt, rejected=cases.rejected)
    return load_cases(cases, dt=dt)


def _summary_columns() -> list[str]:
    return [f"{stage}_{name}" for stage in STAGE_NAMES for name in SUMMARY_FIELDS]


def _kernel_rows(cases: CaseSet, configs: Sequence[Configuration], show_progress, case_major: bool = False) -> np.ndarray:
    """The engine's rows of every (configuration, case) pair, configuration-major.

    The kernel gets :data:`CHUNK_PAIRS` pairs a call, configuration-major; with ``case_major``
    each call holds whole cases with every configuration (``CHUNK_PAIRS // len(configs)`` cases,
    at least one), so that all the samples of one case run in one call. Each pair is simulated
    on its own, so the rows are the same either way."""
    n_cases, n_configs = len(cases), len(configs)
    n_pairs = n_cases * n_configs
    if case_major:
        pair_case, pair_config = np.divmod(np.arange(n_pairs, dtype=np.int64), n_configs)
        step = max(1, CHUNK_PAIRS // n_configs) * n_configs
    else:
        pair_config, pair_case = np.divmod(np.arange(n_pairs, dtype=np.int64), n_cases)
        step = CHUNK_PAIRS
    out = np.empty((n_pairs, N_OUT))
    with progress_bar(n_pairs, "simulating", unit="runs", enabled=show_progress) as bar:
        for start in range(0, n_pairs, step):
            stop = min(start + step, n_pairs)
            out[start:stop] = K.run_kernel(cases, list(configs), pair_case[start:stop], pair_config[start:stop])
            bar.advance(stop - start)
    if case_major:  # back to configuration-major rows
        rows = np.empty_like(out)
        rows[pair_config * n_cases + pair_case] = out
        return rows
    return out


def _reference_pairs(cases: CaseSet, configs: list[Configuration], pair_case: np.ndarray, pair_config: np.ndarray) -> np.ndarray:
    """The reference engine over (case, configuration) pairs (the kernel's ``run_kernel`` signature)."""
    out = np.full((len(pair_case), N_OUT), np.nan)
    for p, (i, c) in enumerate(zip(pair_case, pair_config)):
        out[p] = simulate_case(cases, int(i), configs[int(c)], record=False).row
    return out


def _counterfactual_columns(cases: CaseSet, configs: Sequence[Configuration], raw: np.ndarray, engine: str) -> list[dict]:
    """The counterfactual columns of every configuration with ``causes.counterfactual`` (docs/causes.md):
    one search over all their crashes, with the engine the outcomes came from."""
    n = len(cases)
    crashes: list[cf.Crash] = []
    for c, config in enumerate(configs):
        if config.causes.counterfactual and (config.has_aeb or config.has_pb):
            block = raw[c * n : (c + 1) * n]
            crashes += [cf.crash_of(block[i], int(i), c, float(cases.t0[i]), cases.dt)
                        for i in np.flatnonzero(block[:, OUTPUT_INDEX["avoided"]] < 0.5)]
    columns = [{col.name: pd.array([None] * n, dtype=col.dtype) for col in COUNTERFACTUAL_COLUMNS} for _ in configs]
    if not crashes:
        return columns
    runner = K.run_kernel if engine == "kernel" else _reference_pairs
    for crash, answer in zip(crashes, cf.explain(cases, list(configs), crashes, runner)):
        target = columns[crash.config]
        target["cf_runs"][crash.case] = answer.runs
        for name, saved in answer.saved.items():
            target[f"cf_saved_{name}"][crash.case] = saved
        for name, crashed in answer.replay_crash.items():
            target[f"cf_replay_crash_{name}"][crash.case] = crashed
        target["cf_order"][crash.case] = answer.order
        target["cf_sets"][crash.case] = cf.set_text(answer.sets)
    return columns


def _reference_rows(cases: CaseSet, configs: Sequence[Configuration], show_progress) -> np.ndarray:
    out = np.full((len(cases) * len(configs), N_OUT), np.nan)
    with progress_bar(len(out), "simulating (reference)", unit="runs", enabled=show_progress) as bar:
        for c, config in enumerate(configs):
            for i in range(len(cases)):
                out[c * len(cases) + i] = simulate_case(cases, i, config, record=False).row
                bar.advance(1)
    return out


def simulate_configurations(
    cases,
    configs: Iterable[Configuration],
    *,
    engine: str = "kernel",
    progress: bool | None = None,
    causes: bool = True,
    injury: RiskRegistry | None = None,
    case_major: bool = False,
) -> pd.DataFrame:
    """Simulate every case with every configuration; one row per (configuration, case).

    ``injury``: the registry whose functions give the risk columns (default: the project's,
    :func:`precrash.injury.published.default_registry`; a study passes its choices).
    ``case_major``: the kernel runs every configuration of a case in one call (a sensitivity
    study's samples); the rows are the same."""
    configs = list(configs)
    if not configs:
        raise ValueError("no configuration to simulate")
    dt = configs[0].plant.dt_s
    if any(abs(c.plant.dt_s - dt) > 1e-12 for c in configs):
        raise ValueError("all configurations of one run must share plant.dt_s")
    cases = as_caseset(cases, dt)
    if engine == "kernel":
        raw = _kernel_rows(cases, configs, progress, case_major)
    elif engine == "reference":
        raw = _reference_rows(cases, configs, progress)
    else:
        raise ValueError(f"unknown engine {engine!r} (kernel or reference)")
    counterfactual = _counterfactual_columns(cases, configs, raw, engine)
    frames = []
    n = len(cases)
    summary_columns = _summary_columns()
    baseline = cases.ego_v[np.arange(n), cases.k_contact]
    masses = case_masses_of(cases)  # for the injury columns, computed after the engine
    case_ids = cases.case_ids.astype(str)
    for c, config in enumerate(configs):
        block = raw[c * n : (c + 1) * n]
        columns: dict[str, Any] = {
            "case_id": case_ids, "config": np.full(n, c, dtype=np.int64),
            "system": np.full(n, config.system, dtype=object), "sensor_set": np.full(n, config.sensor_set, dtype=object),
            "avoided": block[:, OUTPUT_INDEX["avoided"]] > 0.5,
        }
        columns.update((name, block[:, OUTPUT_INDEX[name]]) for name in _ENGINE_FIELDS)
        columns["ego_speed_at_tc_mps"] = baseline
        columns["speed_reduction_mps"] = baseline - columns["ego_impact_speed_mps"]
        columns["weight"] = cases.weight
        columns.update((name, block[:, OUTPUT_INDEX[name]]) for name in summary_columns)
        frame = pd.DataFrame(columns)  # one construction, not a column at a time
        parts = [frame, classify_outcomes(frame, config, cases.mu)] if causes else [frame]
        parts.append(injury_columns(frame, masses, injury))
        parts.append(pd.DataFrame(counterfactual[c]))
        frames.append(pd.concat(parts, axis=1))
    outcomes = conform(pd.concat(frames, ignore_index=True))  # the schema's dtypes, once for all configurations
    attach(outcomes, configurations_table(configs), rejected_table(cases))
    return outcomes


# -- the tables that come with an outcome table ----------------------------------------------------
def configurations_table(configs: Sequence[Configuration]) -> pd.DataFrame:
    """One row per configuration: ``config`` (its position), system, sensor set, label and every
    setting under its flat name (missing where it does not apply to the system)."""
    columns: dict[str, Any] = {
        "config": np.arange(len(configs), dtype=np.int64),
        "system": [c.system for c in configs], "sensor_set": [c.sensor_set for c in configs],
        "label": [c.label() for c in configs],
    }
    for name, spec in SETTINGS.items():
        values = [c.value(name) if c.applies(name) else None for c in configs]
        columns[name] = pd.array(values, dtype=setting_dtype(spec.kind))
    return conform(pd.DataFrame(columns))


def rejected_table(cases: CaseSet) -> pd.DataFrame:
    """The cases that were not simulated, with the reason (columns :data:`REJECTED_COLUMNS`)."""
    return pd.DataFrame([r.as_dict() for r in cases.rejected], columns=list(REJECTED_COLUMNS)).astype("string")


_TABLES: dict[int, tuple[weakref.ref, dict[str, pd.DataFrame]]] = {}


def attach(outcomes: pd.DataFrame, configurations: pd.DataFrame, rejected: pd.DataFrame) -> None:
    """Keep the configurations and rejected tables for ``outcomes.precrash`` (for as long as the frame lives)."""
    key = id(outcomes)
    _TABLES[key] = (weakref.ref(outcomes, lambda _: _TABLES.pop(key, None)), {"configurations": configurations, "rejected": rejected})


@pd.api.extensions.register_dataframe_accessor("precrash")
class OutcomeTables:
    """``outcomes.precrash.configurations`` and ``outcomes.precrash.rejected`` of an outcome
    table returned by :func:`simulate` or :func:`simulate_configurations` (a copy or a slice of it
    is a new frame and has none)."""

    def __init__(self, frame: pd.DataFrame):
        self._frame = frame

    def _table(self, name: str) -> pd.DataFrame:
        entry = _TABLES.get(id(self._frame))
        if entry is None or entry[0]() is not self._frame:
            raise AttributeError(f"this frame has no {name} table: only the table precrash.simulate returned has one")
        return entry[1][name]

    @property
    def configurations(self) -> pd.DataFrame:
        return self._table("configurations")

    @property
    def rejected(self) -> pd.DataFrame:
        return self._table("rejected")


def simulate(
    cases="default",
    system: str = "two-stage",
    sensor_set: str = "1R1V",
    *,
    v2x_ttc_s: float | None = None,
    friction_known: bool | None = None,
    tte: bool | None = None,
    engine: str = "kernel",
    progress: bool | None = None,
    **parameters: Any,
) -> pd.DataFrame:
    """Simulate every case with one braking system; returns the outcome table.

    Args:
        cases: a source (``"default"``, a file, ...) or a :class:`CaseSet`.
        system: ``none``, ``aeb``, ``v2x`` or ``two-stage``.
        sensor_set: ``1V``, ``1R1V`` or ``5R1V``.
        v2x_ttc_s: TTC threshold of the V2X partial brake [s].
        friction_known: the stopping-distance plan knows mu.
        tte: whether the AEB waits for "no time to evade".
        engine: ``kernel`` (fast) or ``reference`` (the plain oracle).
        progress: show a progress bar (default: when a terminal is attached).
        **parameters: any setting in its Python spelling (``aeb_ttc_threshold_s=1.0``, see
            :mod:`precrash.systems.parameters`).

    The DataFrame's ``precrash`` accessor holds the configurations and the rejected cases
    (see the module docstring).
    """
    config = configure(system, sensor_set, v2x_ttc_s=v2x_ttc_s, friction_known=friction_known, tte=tte, **parameters)
    return simulate_configurations(cases, [config], engine=engine, progress=progress)


def summary_line(outcomes: pd.DataFrame) -> str:
    """'avoided N of M (x.x %)' for an outcome table."""
    total = len(outcomes)
    avoided = int(outcomes["avoided"].sum())
    share = 100.0 * avoided / total if total else math.nan
    return f"avoided {avoided} of {total} ({share:.1f} %)"
