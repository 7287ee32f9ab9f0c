"""The kernel alone on one and on two numba threads, per system, on the 1000 default cases.

Each system's configuration (1R/1V, V2X TTC 2 s) is run once to load the compiled kernel, then
seven times on each thread count, the counts taking turns; the best wall time of each is kept,
and the ratio one / two threads printed. Only the kernel (``engine.kernel.run_kernel``): no
outcome table, no causes. Quieter than ``benchmarks/engine.py``'s two-thread part, which shares a
run with the reference and the previous version.

Usage: ``python benchmarks/kernel_threads.py [--repeat 7]``
"""

from __future__ import annotations

import argparse
import os
import time

import numba
import numpy as np

import precrash
from precrash.engine.kernel import run_kernel
from precrash.systems.brakes import configure


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    repeat = parser.parse_args().repeat
    cases = precrash.load_cases("default")
    pairs, first = np.arange(len(cases), dtype=np.int64), np.zeros(len(cases), dtype=np.int64)
    print(f"load average {os.getloadavg()[0]:.2f}; {len(cases)} default cases")
    for system in ("aeb", "v2x", "two-stage"):
        config = configure(system, "1R1V", v2x_ttc_s=None if system == "aeb" else 2.0)
        run_kernel(cases, [config], pairs, first)
        best = {1: float("inf"), 2: float("inf")}
        for _ in range(repeat):
            for threads in best:
                numba.set_num_threads(threads)
                started = time.perf_counter()
                run_kernel(cases, [config], pairs, first)
                best[threads] = min(best[threads], time.perf_counter() - started)
        print(f"{system:10s} 1 thread {best[1]:.4f} s  2 threads {best[2]:.4f} s  ratio {best[1] / best[2]:.3f}")
    print(f"load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
