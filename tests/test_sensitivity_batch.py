"""A sensitivity study's samples of one case run in one kernel call, with the rows of the plain machinery."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from precrash import run_sensitivity, simulation
from precrash.cases.sources import default_cases
from precrash.engine import kernel
from precrash.simulation import simulate_configurations
from precrash.study.executors import plan_case_chunks, plan_chunks
from precrash.study.model import study_from_dict
from precrash.study.plan import plan_samples

CASE_IDS = [f"SYN{i:04d}" for i in range(1, 13)]
STUDY = {
    "name": "one-call",
    "cases": {"source": "default", "case_ids": CASE_IDS},
    "sweep": [{"label": "base", "systems": ["aeb", "two-stage"], "sensor_sets": ["1R1V"]}],
    "sensitivity": {"method": "oat", "factor": [
        {"settings": "evasion.lat_accel_mps2", "low": 2.0, "high": 6.0},
        {"settings": "v2x.range_m", "low": 40, "high": 80},
        {"settings": ["aeb.delay_s", "pb.delay_s"], "low": 0.08, "high": 0.2},
    ]},
}


@pytest.fixture
def kernel_calls(monkeypatch):
    """The case ids and configuration indices of every kernel call, at most 30 pairs a call (not
    4096), so that a chunk's pairs take several calls."""
    monkeypatch.setattr(simulation, "CHUNK_PAIRS", 30)
    calls: list[tuple[np.ndarray, np.ndarray]] = []
    original = kernel.run_kernel

    def counted(cases, configs, pair_case, pair_config):
        calls.append((cases.case_ids.astype(str)[pair_case], np.asarray(pair_config).copy()))
        return original(cases, configs, pair_case, pair_config)

    monkeypatch.setattr(kernel, "run_kernel", counted)
    return calls


def calls_per_case(calls) -> dict[str, set[int]]:
    spread: dict[str, set[int]] = {}
    for k, (case_ids, _) in enumerate(calls):
        for case_id in case_ids:
            spread.setdefault(str(case_id), set()).add(k)
    return spread


@pytest.mark.parametrize("workers, chunk_size", [(1, 60), (2, None)])
def test_the_samples_of_one_case_run_in_one_kernel_call(kernel_calls, workers, chunk_size):
    study = study_from_dict(STUDY)
    n_configs = len(plan_samples(study).planned)
    results = run_sensitivity(study, workers=workers, chunk_size=chunk_size, progress=False)
    per_chunk = max(1, chunk_size // n_configs) if chunk_size else len(CASE_IDS)  # whole cases a chunk
    assert results.run.manifest["n_chunks"] == -(-len(CASE_IDS) // per_chunk) > (1 if chunk_size else 0)
    calls_of: dict[str, list[int]] = {}
    for k, (case_ids, pair_config) in enumerate(kernel_calls):
        for case_id in np.unique(case_ids):
            calls_of.setdefault(str(case_id), []).append(k)
            assert sorted(pair_config[case_ids == case_id]) == list(range(n_configs)), case_id  # every sample, once
    assert sorted(calls_of) == CASE_IDS
    assert all(len(calls) == 1 for calls in calls_of.values()), calls_of
    assert len(results.run.runs) == len(CASE_IDS) * n_configs


def test_case_major_kernel_calls_give_the_rows_of_configuration_major_ones(kernel_calls):
    configs = [p.configuration for p in plan_samples(study_from_dict(STUDY)).planned]
    chosen = default_cases()[: len(CASE_IDS)]
    plain = simulate_configurations(chosen, configs, progress=False)
    plain_calls = list(kernel_calls)
    kernel_calls.clear()
    by_case = simulate_configurations(chosen, configs, progress=False, case_major=True)
    pd.testing.assert_frame_equal(by_case, plain)
    n_pairs = len(CASE_IDS) * len(configs)
    assert len(plain_calls) == -(-n_pairs // 30) and max(map(len, calls_per_case(plain_calls).values())) > 1
    assert len(kernel_calls) == -(-len(CASE_IDS) // (30 // len(configs)))  # whole cases a call
    assert all(len(calls) == 1 for calls in calls_per_case(kernel_calls).values())


def test_case_chunks_tile_every_run_once_and_keep_whole_cases():
    for n_cases, n_configs, size in ((1000, 1155, 100_000), (7, 3, 4), (5, 2, 1000)):
        chunks = plan_case_chunks(n_cases, n_configs, size)
        assert all(c.configs == tuple(range(n_configs)) for c in chunks)
        assert [c.case_start for c in chunks[1:]] == [c.case_stop for c in chunks[:-1]]
        assert chunks[0].case_start == 0 and chunks[-1].case_stop == n_cases
        assert sum(c.n_runs for c in chunks) == n_cases * n_configs
    assert len(plan_case_chunks(1000, 1155, 100_000)) == 12  # 86 cases x 1155 samples a chunk
    assert len(plan_chunks(1000, 1155)) == 1155  # a plain study's chunks are as before
