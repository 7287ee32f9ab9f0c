"""Compile (or load from numba's cache) the kernel's specialisations before the tests start.

``python tests/compile_kernels.py batch`` compiles the batch kernel, ``... record`` the recording
mode, each for ``cv`` and for the sampled prediction models
(:func:`precrash.engine.compile_ahead.compile_kernel`). The conftest runs the two in parallel
processes once, before pytest-xdist's workers start: otherwise, on a fresh checkout, both workers
compile the same specialisations at the same time (each about a minute of CPU).
"""

from __future__ import annotations

import sys

from precrash.engine.compile_ahead import compile_kernel


def main(part: str) -> None:
    for kind in ("cv", "sampled"):
        compile_kernel(f"{part}:{kind}")


if __name__ == "__main__":
    main(sys.argv[1])
