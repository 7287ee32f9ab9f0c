"""Where the time of the main job goes: `precrash run --preset paper`, cold and warm, phase by phase.

Measured side by side, in one run of this script, for this working tree and for a previous git
revision (``--baseline REV``, default ``HEAD~1``; ``make profile`` compares with ec96011, the
version before the speed work), each run in a fresh output folder. The two versions take turns
(this cold, previous cold, this warm, ...), so that a change in the machine's load during the
measurement falls on both; the load average is printed before and after, since on a shared
machine the numbers are only comparable within one run of this script:

- ``cold``: an empty numba cache (as after ``pip install`` in a fresh clone: every kernel compiles)
  and an empty drawing cache (:mod:`precrash.report.drawing_cache`, in the version's own folder);
- ``warm``: the same caches again (a second ``make run`` with a new output folder: the figures and
  pictures are read from the drawing cache);
- ``drawn``: warm, with the drawing cache off (every figure and picture drawn, as for new results);
- ``rerun``: the warm run's folder once more (a finished study re-run in place);
- start-up: ``precrash --help`` and ``python -c "import precrash"``, best of three.

Besides the wall time, each run's CPU time [s] is summed over its whole process tree (the
command, the drawing pool's forkserver and workers), read from ``/proc`` every 50 ms (Linux;
a process's last 50 ms may be missed). On a machine that other work shares, the CPU time is
the steadier measure: wall / CPU tells how much of the two cores the run got.

Phases are read from the ``timings`` of each run's ``manifest.json`` (the runner's own
stopwatch); ``wall`` is the whole command as a user waits for it. The previous revision runs from
an extracted ``git archive`` with this environment's installed dependencies on ``PYTHONPATH``.

Usage: ``python benchmarks/run_profile.py [--baseline REV] [--skip-baseline] [--repeat N]``
(``--repeat``: the warm run N times, best kept).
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

ROOT = Path(__file__).resolve().parents[1]
#: The runs of each version, in the order they are made.
RUNS = ("cold", "warm", "drawn", "rerun")
PHASES = ("load_cases_s", "simulate_s", "tables_s", "figures_s", "gallery_s", "report_s")


_TICKS = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


def _proc_stats() -> dict[int, tuple[int, float]]:
    """pid -> (parent pid, CPU seconds so far: user + system) of every process (Linux ``/proc``)."""
    stats = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                text = Path(f"/proc/{entry}/stat").read_text()
            except OSError:
                continue
            fields = text[text.rfind(")") + 2:].split()
            stats[int(entry)] = (int(fields[1]), (int(fields[11]) + int(fields[12])) / _TICKS)
    return stats


def _run_watched(command: list[str], env: dict[str, str], cwd: Path) -> tuple[subprocess.CompletedProcess, float | None]:
    """Run a command; the CPU seconds of its process tree (None without ``/proc``)."""
    if not Path("/proc/self/stat").is_file():
        return subprocess.run(command, env=env, cwd=cwd, capture_output=True, text=True), None
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        process = subprocess.Popen(command, env=env, cwd=cwd, stdout=out, stderr=err, text=True)
        tree, cpu = {process.pid}, {}
        while process.poll() is None:
            stats = _proc_stats()
            grown = True
            while grown:  # descendants: children of the tree's processes, down any depth
                new = {pid for pid, (parent, _) in stats.items() if parent in tree and pid not in tree}
                tree |= new
                grown = bool(new)
            cpu.update({pid: stats[pid][1] for pid in tree if pid in stats})
            time.sleep(0.05)
        out.seek(0)
        err.seek(0)
        return subprocess.CompletedProcess(command, process.returncode, out.read(), err.read()), sum(cpu.values())


def _run(command: list[str], env: dict[str, str], cwd: Path, cpu: list[float] | None = None) -> float | str:
    """Wall seconds of a command, or the last line of its error (an earlier version may crash
    where this one does not: the previous revision's re-run of a finished study did). The CPU
    seconds of its process tree are appended to ``cpu`` when given."""
    start = time.perf_counter()
    if cpu is None:
        result = subprocess.run(command, env=env, cwd=cwd, capture_output=True, text=True)
    else:
        result, used = _run_watched(command, env, cwd)
        if used is not None:
            cpu.append(used)
    elapsed = time.perf_counter() - start
    if result.returncode != 0:
        lines = (result.stderr or result.stdout).strip().splitlines()
        return f"failed (exit {result.returncode}: {lines[-1] if lines else '?'})"
    return elapsed


def _best_of(command: list[str], env: dict[str, str], cwd: Path, repeats: int = 3) -> float | str:
    times = [_run(command, env, cwd) for _ in range(repeats)]
    numbers = [t for t in times if isinstance(t, float)]
    return min(numbers) if numbers else times[0]


def _seconds(value: float | str) -> str:
    return f"{value:6.2f} s" if isinstance(value, float) else value


def _phases(out: Path) -> dict[str, float]:
    try:
        timings = json.loads((out / "manifest.json").read_text()).get("timings", {})
    except (OSError, ValueError):
        return {}
    return {name: float(timings[name]) for name in PHASES if isinstance(timings.get(name), (int, float))}


class Version:
    """One source tree under measurement: its environment, its work folder and its results."""

    def __init__(self, label: str, source_root: Path, work: Path):
        self.label, self.work = label, work
        # both caches in the version's own folder (a version that has no drawing cache ignores it)
        self.env = dict(os.environ, PYTHONPATH=str(source_root / "src"), NUMBA_CACHE_DIR=str(work / "numba-cache"),
                        PRECRASH_DRAWING_CACHE=str(work / "drawing-cache"))
        self.env.pop("PRECRASH_REQUIRE_BROWSER", None)
        # the console script of either version, without depending on a `python -m precrash` entry point
        self.cli = [sys.executable, "-c", "import sys; from precrash.cli import main; sys.argv[0] = 'precrash'; main()"]
        self.runs: dict[str, object] = {"label": label}

    def run(self, name: str, out: Path) -> dict[str, object]:
        cpu: list[float] = []
        env = dict(self.env, PRECRASH_DRAWING_CACHE="off") if name == "drawn" else self.env
        wall = _run([*self.cli, "run", "--preset", "paper", "--out", str(out)], env, self.work, cpu)
        return {"wall_s": wall, "cpu_s": cpu[0] if cpu else None, **(_phases(out) if name != "rerun" else {})}

    def measure(self, name: str, repeat: int = 1) -> None:
        """``cold`` (empty numba and drawing caches), ``warm`` (best of ``repeat``, each in a new
        folder), ``drawn`` (warm with the drawing cache off: every figure and picture drawn) or
        ``rerun`` (the last warm folder once more); start-up times with the last."""
        if name == "cold":
            self.runs["cold"] = self.run("cold", self.work / "cold")
        elif name == "drawn":
            self.runs["drawn"] = self.run("drawn", self.work / "drawn")
        elif name == "warm":
            tries = [self.run("warm", self.work / f"warm-{i}") for i in range(repeat)]
            timed = [t for t in tries if isinstance(t["wall_s"], float)]
            self.runs["warm"] = min(timed, key=lambda t: t["wall_s"]) if timed else tries[0]
            cpus = [t["cpu_s"] for t in tries if isinstance(t["cpu_s"], float)]
            self.runs["warm"]["cpu_s"] = min(cpus) if cpus else None  # the least CPU of the tries
            self.last_warm = self.work / f"warm-{repeat - 1}"
        else:
            self.runs["rerun"] = self.run("rerun", self.last_warm)
            self.runs["help_s"] = _best_of([*self.cli, "--help"], self.env, self.work)
            self.runs["import_s"] = _best_of([sys.executable, "-c", "import precrash"], self.env, self.work)


def previous_revision() -> str:
    """``HEAD~1``: the commit before this working tree's."""
    out = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD~1"], capture_output=True, text=True, check=True)
    return out.stdout.strip()


def extract(revision: str, folder: Path) -> Path:
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", revision, "src"], capture_output=True, check=True)
    subprocess.run(["tar", "-x", "-C", str(folder)], input=archive.stdout, check=True)
    return folder


def _line(name: str, runs: dict) -> str:
    cells = [f"{name:>24}"]
    for run in RUNS:
        cpu = runs[run].get("cpu_s")
        cells.append(f"{run} {_seconds(runs[run]['wall_s'])}" + (f" (CPU {cpu:5.1f} s)" if isinstance(cpu, float) else ""))
    cells.append(f"--help {_seconds(runs['help_s'])}")
    cells.append(f"import {_seconds(runs['import_s'])}")
    return "  ".join(cells)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default=None, help="git revision to compare with [HEAD~1]")
    parser.add_argument("--skip-baseline", action="store_true")
    parser.add_argument("--repeat", type=int, default=1, help="warm runs per version (best kept) [1]")
    args = parser.parse_args()
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = Path(tmp)
        (tmp_path / "this").mkdir()
        versions = [Version("this working tree", ROOT, tmp_path / "this")]
        if not args.skip_baseline:
            revision = args.baseline or previous_revision()
            (tmp_path / "base").mkdir()
            versions.append(Version(f"previous {revision[:10]}", extract(revision, tmp_path / "base"), tmp_path / "base"))
        for name in RUNS:
            for version in versions:
                version.measure(name, args.repeat)
        results = [v.runs for v in versions]
    print(f"precrash run --preset paper on the default set (1000 cases x 23 configurations); wall-clock seconds; "
          f"{os.cpu_count()} cores, load average {load_before[0]:.1f} before, {os.getloadavg()[0]:.1f} after")
    for runs in results:
        print(_line(str(runs["label"]), runs))
        for run in ("cold", "warm", "drawn"):
            phases = {k: v for k, v in runs[run].items() if k not in ("wall_s", "cpu_s")}
            print(f"{'':>26}{run} phases: " + ", ".join(f"{k[:-2]} {v:.1f}" for k, v in phases.items()))
    if len(results) == 2:
        this, base = results
        for run in RUNS:
            old, new = base[run]["wall_s"], this[run]["wall_s"]
            if isinstance(old, float) and isinstance(new, float):
                old_cpu, new_cpu = base[run].get("cpu_s"), this[run].get("cpu_s")
                cpu = (f"; CPU {old_cpu:.1f} s -> {new_cpu:.1f} s" if isinstance(old_cpu, float) and isinstance(new_cpu, float) else "")
                print(f"{run}: this version {old / new:5.2f}x as fast as the previous one{cpu}")
            else:
                print(f"{run}: previous {_seconds(old)}, this version {_seconds(new)}")


if __name__ == "__main__":
    main()
