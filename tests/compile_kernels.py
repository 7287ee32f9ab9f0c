"""Compile (or load from numba's cache) the kernel's specialisations before the tests start.

``python tests/compile_kernels.py batch`` compiles the batch kernel, ``... record`` the recording
mode, each for ``cv`` and for the sampled prediction models. The conftest runs the two in
parallel processes once, before pytest-xdist's workers start: otherwise, on a fresh checkout,
both workers compile the same specialisations at the same time (each about a minute of CPU).
Split by mode the two took about 43 s on two cores and split by model 55 s (measured before the
cv kernels stopped compiling the sampled geometry).
"""

from __future__ import annotations

import sys

import numpy as np

from precrash.cases.caseset import CaseSet
from precrash.cases.sources import default_cases
from precrash.engine.kernel import record_pair, run_kernel
from precrash.systems.brakes import configure


def main(part: str) -> None:
    cases = CaseSet.from_cases(default_cases()[:1], dt=0.01)
    for model in ("cv", "route"):  # route: any model but cv takes the sampled specialisation
        config = configure("two-stage", "1R1V", settings={"prediction.model": model})
        if part == "batch":
            run_kernel(cases, [config], np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64))
        else:
            record_pair(cases, 0, config)


if __name__ == "__main__":
    main(sys.argv[1])
