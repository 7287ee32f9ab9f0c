"""Engine throughput: case-steps per second of the kernel, the reference, and the previous version.

A case-step is one 10 ms step of one (case, configuration) pair, counted until the run ends
(impact, or t_c + 3 s). Printed, all measured in this one run on the same cases:

- the kernel on one thread (per core), on two threads (and the ratio to one) and on all threads,
  per system;
- the reference on a subset of the same cases, and the kernel / reference ratio;
- the previous version (a git revision, checked out into a temporary folder and run in a
  subprocess on the same case store): its kernel alone (``engine.kernel.run_kernel``, where it
  has that entry point) and its ``precrash.simulate``, each with the ratio of this version to it
  on one and on two threads. ``precrash.simulate`` also makes the outcome table (causes, and
  since issue 16 the injury columns), so its ratio mixes the engine with the table work;
- per prediction model (``--models``, all five by default) and system: the kernel on one thread,
  its case-steps per second as a share of ``cv``'s, the previous version's kernel on the same
  model (best of 3, in a subprocess), and the reference on ``--sampled-reference-cases`` cases.
  ``--models-only`` skips the rest.

Usage: ``python benchmarks/engine.py [--source default] [--baseline REV] [--reference-cases 40] [--models ca ctrv] [--models-only]``
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SYSTEMS = ("aeb", "v2x", "two-stage")

# What the previous version runs, through its public API only (stable across versions).
_BASELINE_SCRIPT = r"""
import json, sys, time
import numba, numpy as np, precrash
source, system, threads = sys.argv[1], sys.argv[2], int(sys.argv[3])
numba.set_num_threads(threads)
cases = precrash.load_cases(source)
precrash.simulate(cases.subset(range(2)) if hasattr(cases, "subset") else cases, system=system)  # compile
best = float("inf")
for _ in range(3):
    start = time.perf_counter()
    out = precrash.simulate(cases, system=system, sensor_set="1R1V", v2x_ttc_s=2.0)
    best = min(best, time.perf_counter() - start)
result = {"seconds": best, "avoided": int(out["avoided"].sum())}
try:  # the kernel alone, where the version has the same entry point (every version since the kernel)
    from precrash.engine.kernel import run_kernel
    from precrash.systems.brakes import configure
    config = configure(system, "1R1V", v2x_ttc_s=2.0)
    pairs, zeros = np.arange(len(cases), dtype=np.int64), np.zeros(len(cases), dtype=np.int64)
    run_kernel(cases, [config], pairs, zeros)
    kernel_best = float("inf")
    for _ in range(7):
        start = time.perf_counter()
        run_kernel(cases, [config], pairs, zeros)
        kernel_best = min(kernel_best, time.perf_counter() - start)
    result["kernel_seconds"] = kernel_best
except (ImportError, TypeError, AttributeError):
    pass
print(json.dumps(result))
"""

# The previous version's kernel on one prediction model (one thread).
_MODEL_BASELINE_SCRIPT = r"""
import json, sys, time
import numba, numpy as np, precrash
from precrash.engine.kernel import run_kernel
from precrash.systems.brakes import configure
source, systems, model = sys.argv[1], sys.argv[2].split(","), sys.argv[3]
numba.set_num_threads(1)
cases = precrash.load_cases(source)
pairs, zeros = np.arange(len(cases), dtype=np.int64), np.zeros(len(cases), dtype=np.int64)
result = {}
for system in systems:
    config = configure(system, "1R1V", v2x_ttc_s=2.0, prediction_model=model)
    run_kernel(cases, [config], pairs, zeros)
    best = float("inf")
    for _ in range(3):
        start = time.perf_counter()
        run_kernel(cases, [config], pairs, zeros)
        best = min(best, time.perf_counter() - start)
    result[system] = best
print(json.dumps(result))
"""


def case_steps(cases, outcomes, post_crash_s: float = 3.0) -> int:
    """Simulated steps of every (case, configuration) row of an outcome table."""
    n = len(cases)
    t0 = np.tile(cases.t0, len(outcomes) // n)
    k_contact = np.tile(cases.k_contact, len(outcomes) // n)
    crashed = ~outcomes["avoided"].to_numpy()
    impact_steps = np.rint((outcomes["t_impact_s"].to_numpy() - t0) / cases.dt) + 1
    end_steps = k_contact + round(post_crash_s / cases.dt) + 1
    return int(np.where(crashed, impact_steps, end_steps).sum())


def time_kernel(cases, system: str, threads: int, repeats: int = 7, model: str = "cv") -> tuple[float, int]:
    """Best wall time of the kernel alone over all cases, and the case-steps it simulated."""
    import numba

    from precrash.engine import kernel
    from precrash.simulation import simulate_configurations
    from precrash.systems.brakes import configure

    numba.set_num_threads(threads)
    config = configure(system, "1R1V", v2x_ttc_s=2.0, prediction_model=model)
    pairs = np.arange(len(cases), dtype=np.int64)
    zeros = np.zeros(len(cases), dtype=np.int64)
    kernel.run_kernel(cases, [config], pairs, zeros)  # compile / warm the cache
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        kernel.run_kernel(cases, [config], pairs, zeros)
        best = min(best, time.perf_counter() - start)
    outcomes = simulate_configurations(cases, [config], causes=False)
    return best, case_steps(cases, outcomes)


def time_simulate(cases, system: str, repeats: int = 3, threads: int = 1) -> float:
    """Best wall time of the public precrash.simulate (kernel, outcome table and causes)."""
    import numba

    import precrash

    numba.set_num_threads(threads)
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        precrash.simulate(cases, system=system, sensor_set="1R1V", v2x_ttc_s=2.0, progress=False)
        best = min(best, time.perf_counter() - start)
    return best


def time_reference(cases, system: str, model: str = "cv") -> tuple[float, int]:
    import precrash

    start = time.perf_counter()
    outcomes = precrash.simulate(cases, system=system, sensor_set="1R1V", v2x_ttc_s=2.0, engine="reference", progress=False,
                                 prediction_model=model)
    return time.perf_counter() - start, case_steps(cases, outcomes)


def previous_revision() -> str | None:
    """The last commit before HEAD that changed the engine."""
    out = subprocess.run(["git", "-C", str(ROOT), "log", "--format=%H", "-n", "2", "--", "src/precrash/engine"],
                         capture_output=True, text=True)
    revisions = out.stdout.split()
    return revisions[1] if len(revisions) > 1 else None


def time_baseline(revision: str, store: Path, system: str, threads: int = 1, model: str | None = None) -> dict | None:
    """Run the previous version's kernel on the same store in a subprocess (with ``model``: the
    kernel alone on that prediction model, one thread, for every system: ``system`` is then
    a comma-separated list, and the answer maps each to its seconds)."""
    with tempfile.TemporaryDirectory() as folder:
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", revision, "src"], capture_output=True)
        if archive.returncode != 0:
            return None
        subprocess.run(["tar", "-x", "-C", folder], input=archive.stdout, check=True)
        env = dict(os.environ, PYTHONPATH=str(Path(folder) / "src"), NUMBA_CACHE_DIR=str(Path(folder) / "numba-cache"))
        command = ([sys.executable, "-c", _MODEL_BASELINE_SCRIPT, str(store), system, model] if model else
                   [sys.executable, "-c", _BASELINE_SCRIPT, str(store), system, str(threads)])
        result = subprocess.run(command, capture_output=True, text=True, env=env)
        if result.returncode != 0:
            print(f"  baseline {revision[:10]} failed: {result.stderr.strip().splitlines()[-1] if result.stderr else '?'}")
            return None
        return json.loads(result.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--source", default="default")
    parser.add_argument("--baseline", default=None, help="git revision to compare with (default: the previous engine change)")
    parser.add_argument("--reference-cases", type=int, default=40)
    parser.add_argument("--models", nargs="*", default=["cv", "ca", "ctrv", "route", "intent"], help="prediction models to time")
    parser.add_argument("--sampled-reference-cases", type=int, default=3, help="reference cases per sampled model (slow)")
    parser.add_argument("--models-only", action="store_true", help="time only the prediction models")
    args = parser.parse_args()

    import numba

    import precrash
    from precrash.cases.store import save_cases

    cases = precrash.load_cases(args.source)
    cores = numba.config.NUMBA_NUM_THREADS
    print(f"{len(cases)} cases from {args.source}; {cores} threads available")
    reference_cases = cases.subset(range(min(args.reference_cases, len(cases))))
    revision = args.baseline or previous_revision()
    with tempfile.TemporaryDirectory() as folder:
        store = save_cases(cases.cases, Path(folder) / "cases.npz", compact=False)
        for system in () if args.models_only else SYSTEMS:
            one_s, steps = time_kernel(cases, system, 1)
            two_s, _ = time_kernel(cases, system, min(2, cores))
            all_s, _ = time_kernel(cases, system, cores)
            api_s = time_simulate(cases, system)
            api2_s = time_simulate(cases, system, threads=min(2, cores))
            ref_s, ref_steps = time_reference(reference_cases, system)
            kernel_rate, reference_rate = steps / one_s, ref_steps / ref_s
            print(f"{system:>9}: kernel {kernel_rate / 1e6:6.2f} M case-steps/s on 1 thread, {steps / all_s / 1e6:6.2f} M on {cores}; "
                  f"reference {reference_rate / 1e3:6.1f} k case-steps/s; kernel/reference {kernel_rate / reference_rate:6.0f}x (1 thread); "
                  f"precrash.simulate {api_s * 1e3:7.1f} ms (1 thread)")
            print(f"{'':>11}kernel on 2 threads {steps / two_s / 1e6:6.2f} M case-steps/s: {one_s / two_s:4.2f}x one thread")
            numba.set_num_threads(1)
            if revision:
                for threads, mine, kernel_mine in ((1, api_s, one_s), (min(2, cores), api2_s, two_s)):
                    baseline = time_baseline(revision, store, system, threads)
                    if baseline is None:
                        continue
                    plural = "s" if threads > 1 else ""
                    if "kernel_seconds" in baseline:
                        print(f"{'':>11}previous version {revision[:10]}: kernel {baseline['kernel_seconds'] * 1e3:7.1f} ms "
                              f"({threads} thread{plural}), this version {kernel_mine * 1e3:7.1f} ms: "
                              f"{baseline['kernel_seconds'] / kernel_mine:5.2f}x as fast")
                    print(f"{'':>11}previous version {revision[:10]}: precrash.simulate {baseline['seconds'] * 1e3:7.1f} ms "
                          f"({threads} thread{plural}), this version {mine * 1e3:7.1f} ms: "
                          f"{baseline['seconds'] / mine:5.2f}x as fast")
        print("prediction models (kernel on 1 thread over all cases, best of 3; its rate as a share of cv's; the previous "
              f"version {revision[:10] if revision else '-'} on the same model; the reference on the first "
              f"{args.sampled_reference_cases} cases for the other models, {len(reference_cases)} for cv):")
        cv_rate: dict[str, float] = {}
        for model in args.models:
            previous = time_baseline(revision, store, ",".join(SYSTEMS), model=model) if revision else None
            for system in SYSTEMS:
                seconds, steps = time_kernel(cases, system, 1, repeats=3, model=model)
                rate = steps / seconds
                if model == "cv":
                    cv_rate[system] = rate
                versus_cv = f"{rate / cv_rate[system]:5.2f} of cv" if system in cv_rate else "  (cv not timed)"
                before = (f"previous {previous[system] * 1e3:8.1f} ms: {previous[system] / seconds:6.2f}x as fast"
                          if previous else "previous: -")
                few = reference_cases if model == "cv" else cases.subset(range(min(args.sampled_reference_cases, len(cases))))
                ref_s, ref_steps = time_reference(few, system, model)
                print(f"  {model:>6} {system:>9}: kernel {rate / 1e6:7.3f} M case-steps/s ({seconds * 1e3:8.1f} ms), {versus_cv}; "
                      f"{before}; reference {ref_steps / ref_s / 1e3:6.2f} k case-steps/s", flush=True)


if __name__ == "__main__":
    main()
