"""Wall time of ``load_cases("default")`` with and without the paper filter, warm, in this tree
and (``--baseline REV``) in a git revision, extracted with ``git archive`` as
``load_identity.py`` does.

Each version runs in subprocesses of its own, taking turns (the machine may be shared: the
turns see the same load); each load is timed without freeing the previous case set. Prints
the best and the median of the loads [s] and the ratio of the bests.

Usage: ``python benchmarks/load_default.py [--baseline REV] [--repeat N] [--rounds R]``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def measure(repeat: int) -> dict[str, list[float]]:
    """Seconds of each of ``repeat`` warm loads, with the paper filter and without."""
    import precrash

    precrash.load_cases("default", paper_filter=True)  # imports, compiled functions, page cache
    times: dict[str, list[float]] = {"paper": [], "plain": []}
    for _ in range(repeat):
        for label in times:
            started = time.perf_counter()
            cases = precrash.load_cases("default", paper_filter=label == "paper")
            times[label].append(time.perf_counter() - started)
            del cases  # freed outside the timed part
    return times


def _run(src: Path, repeat: int, cache: Path) -> dict[str, list[float]]:
    env = dict(os.environ, PYTHONPATH=str(src), NUMBA_CACHE_DIR=str(cache))
    done = subprocess.run([sys.executable, __file__, "--measure", str(repeat)], env=env, check=True, capture_output=True, text=True)
    return json.loads(done.stdout.splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", help="git revision to compare with")
    parser.add_argument("--repeat", type=int, default=5, help="loads per process [5]")
    parser.add_argument("--rounds", type=int, default=3, help="processes per version, taking turns [3]")
    parser.add_argument("--measure", type=int, help=argparse.SUPPRESS)  # the subprocess
    args = parser.parse_args()
    if args.measure:
        print(json.dumps(measure(args.measure)))
        return
    with tempfile.TemporaryDirectory() as tmp:
        trees = {"this tree": ROOT / "src"}
        if args.baseline:
            base = Path(tmp) / "base"
            base.mkdir()
            archive = subprocess.run(["git", "-C", str(ROOT), "archive", args.baseline, "src"], capture_output=True, check=True)
            subprocess.run(["tar", "-x", "-C", str(base)], input=archive.stdout, check=True)
            trees = {args.baseline: base / "src", **trees}
        times: dict[str, dict[str, list[float]]] = {name: {"paper": [], "plain": []} for name in trees}
        for _ in range(args.rounds):
            for name, src in trees.items():
                for label, values in _run(src, args.repeat, Path(tmp) / f"numba-{len(name)}").items():
                    times[name][label].extend(values)
    for name, by_label in times.items():
        shown = ", ".join(f"{label} best {min(v):.3f} median {statistics.median(v):.3f}" for label, v in by_label.items())
        print(f"{name}: {shown}")
    if args.baseline:
        old, new = times[args.baseline], times["this tree"]
        print("ratio of the bests: " + ", ".join(f"{label} {min(old[label]) / min(new[label]):.2f}x" for label in old))


if __name__ == "__main__":
    main()
