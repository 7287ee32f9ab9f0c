"""Runs per second of a sensitivity study against the plain study machinery on the same samples.

    python benchmarks/sensitivity.py                     # assumptions preset, N = 8, first 250 default cases
    python benchmarks/sensitivity.py --samples 32 --cases 1000

Three ways through the same configurations (the design points of the ``assumptions`` preset,
with Saltelli's N = ``--samples``, on the first ``--cases`` cases of the default set), each after
a warm-up that loads numba's compiled kernel, on numba's threads, one per core:

- ``sensitivity``: ``precrash.run_sensitivity`` in memory: planning, simulating through the
  study runner and executor (chunks of every sample x a block of cases,
  :func:`~precrash.study.executors.plan_case_chunks`, the kernel called case-major), and the
  indices (SALib);
- ``study machinery``: the same configurations through the study's threaded executor alone
  (:class:`~precrash.study.executors.ThreadedExecutor` over :func:`~precrash.study.executors.plan_chunks`,
  the kernel called configuration-major), as ``precrash run`` simulates a study of as many
  configurations;
- ``one call``: ``precrash.simulation.simulate_configurations`` on every configuration at once.

It also counts the kernel's calls (``engine.kernel.run_kernel``) of the sensitivity run: pairs
per call, and how many calls the samples of one case are spread over.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from precrash.cases.sources import default_cases
from precrash.cases.store import save_cases
from precrash.engine import kernel
from precrash.results import run_sensitivity
from precrash.simulation import simulate_configurations
from precrash.study import preset
from precrash.study.casespec import CASES, CaseSpec, fingerprint
from precrash.study.executors import Job, ThreadedExecutor, plan_chunks
from precrash.study.plan import plan_samples


def study_on(store: str, samples: int):
    study = preset("assumptions")
    sensitivity = study.sensitivity.model_copy(update={"samples": samples})
    return study.model_copy(update={"cases": study.cases.model_copy(update={"source": store, "paper_filter": False}),
                                    "sensitivity": sensitivity})


class KernelCalls:
    """Wraps ``run_kernel`` to record the (case, config) pairs of each call."""

    def __init__(self):
        self.calls: list[tuple[np.ndarray, np.ndarray]] = []
        self._original = kernel.run_kernel

    def __enter__(self):
        def counted(cases, configs, pair_case, pair_config, *args, **kwargs):
            self.calls.append((np.asarray(pair_case).copy(), np.asarray(pair_config).copy()))
            return self._original(cases, configs, pair_case, pair_config, *args, **kwargs)

        kernel.run_kernel = counted
        return self

    def __exit__(self, *exc):
        kernel.run_kernel = self._original


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=8, help="Saltelli's N (a power of 2) [8]")
    parser.add_argument("--cases", type=int, default=250, help="the first this many cases of the default set [250]")
    parser.add_argument("--workers", type=int, default=os.cpu_count(), help="numba threads [all cores]")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        store = str(save_cases(default_cases()[: args.cases], Path(tmp) / "cases.npz"))
        study = study_on(store, args.samples)
        plan = plan_samples(study)
        configs = [p.configuration for p in plan.planned]
        spec = CaseSpec(store, False, None, configs[0].plant.dt_s)
        cases = spec.load()
        runs = len(cases) * len(configs)
        simulate_configurations(default_cases()[:2], configs[:1], progress=False)  # warm-up: numba's cached kernel
        print(f"assumptions preset, N = {args.samples}: {len(plan.bases)} base configurations, {len(configs)} configurations "
              f"x {len(cases)} cases = {runs:,} runs; {args.workers} threads, load average {os.getloadavg()[0]:.1f} before")

        started = time.perf_counter()
        with KernelCalls() as calls:
            results = run_sensitivity(study, workers=args.workers, progress=False)
        sensitivity_s = time.perf_counter() - started
        simulate_s = results.run.manifest["timings"]["simulate_s"]

        job = Job(spec, fingerprint(cases), tuple(configs))
        CASES.prime(spec, cases, job.fingerprint)
        started = time.perf_counter()
        for _ in ThreadedExecutor(args.workers).run(job, plan_chunks(len(cases), len(configs))):
            pass
        machinery_s = time.perf_counter() - started

        started = time.perf_counter()
        simulate_configurations(cases, configs, progress=False)
        one_call_s = time.perf_counter() - started

        print(f"{'way':>36} {'s':>8} {'runs/s':>10}")
        for name, seconds in (("sensitivity (whole, with indices)", sensitivity_s), ("sensitivity (simulating)", simulate_s),
                              ("study machinery (threaded executor)", machinery_s), ("one simulate_configurations call", one_call_s)):
            print(f"{name:>36} {seconds:8.2f} {runs / seconds:10,.0f}")
        sizes = np.array([len(c) for c, _ in calls.calls])
        spread = {}
        for k, (case, _) in enumerate(calls.calls):
            for i in np.unique(case):
                spread.setdefault(int(i), set()).add(k)
        per_case = np.array([len(v) for v in spread.values()])
        per_call_configs = np.array([len(np.unique(c)) for _, c in calls.calls])
        print(f"kernel calls of the sensitivity run: {len(sizes)}, pairs per call {sizes.min()} to {sizes.max()} "
              f"(mean {sizes.mean():.0f}), configurations per call {per_call_configs.min()} to {per_call_configs.max()}; "
              f"the samples of one case are spread over {per_case.min()} to {per_case.max()} calls")
        print(f"load average {os.getloadavg()[0]:.1f} after")


if __name__ == "__main__":
    main()
