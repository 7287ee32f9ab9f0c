"""CPU time of drawing the main job's case pictures and study figures, this tree against another.

    python benchmarks/drawing.py                        # against the previous commit (HEAD~1)
    python benchmarks/drawing.py --baseline REV --rounds 3 --pictures 18

What is drawn is what ``precrash run --preset paper`` draws: the gallery's case pictures (the
stories :func:`precrash.report.writer.submit_pictures` hands to the drawing pool: one case per
crash cause of the AEB, V2X and two-stage 1R/1V configurations, PNG at 90 dpi with its animated
page left out), every study figure of :func:`precrash.report.figures.figure_jobs` (PNG and SVG at
200 dpi, as the figures stage writes them) and the benefit section's two figures.

The stories and the study's outcomes are made once, here (a ``paper`` run without report, into a
temporary folder, or ``--results`` of an earlier one), and pickled. Each round, each tree draws
every item once, in the order above, in a fresh subprocess (``PYTHONPATH`` set to its ``src``),
as a worker of the drawing pool does; first it draws one picture and one figure at another
resolution (fonts found, matplotlib's caches filled, but no text of the measured resolutions
kept). An item's time is its least CPU time (:func:`time.process_time`) [s] over ``--rounds``
rounds; the trees take turns, so a change in the machine's load falls on both. (Drawing the same
item again in one process would measure it with all of its texts cached, which no run does.)
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from run_profile import extract, previous_revision

ROOT = Path(__file__).resolve().parents[1]


def _stories(results) -> list:
    """The stories the gallery of ``results`` draws (as the report writer picks them)."""
    from precrash.report.writer import submit_pictures

    class Recorder:
        def __init__(self):
            self.stories = []

        def submit(self, function, story, *args):
            self.stories.append(story)
            return None

    recorder = Recorder()
    submit_pictures(results, recorder)
    return recorder.stories


def prepare(folder: Path, results_dir: str | None) -> Path:
    """Pickle (stories, outcomes, parameters, results folder) for the workers; returns the file."""
    from precrash.results import load_results, run_study
    from precrash.study import preset

    if results_dir is None:
        results_dir = str(folder / "paper")
        run_study(preset("paper"), out=results_dir, report=False, progress=False)
    results = load_results(results_dir)
    data = {"stories": _stories(results), "outcomes": results.outcomes, "parameters": tuple(results.parameters), "results": results_dir}
    path = folder / "inputs.pkl"
    path.write_bytes(pickle.dumps(data))
    return path


def _cpu(function) -> float:
    started = time.process_time()
    function()
    return time.process_time() - started


def worker(inputs: Path, pictures: int) -> dict:
    """Draw each item once in this process (the tree on ``sys.path``); returns name -> CPU [s]."""
    import precrash
    from precrash.figure_files import figure_bytes, figure_formats_bytes
    from precrash.report.benefit import benefit_figure, benefit_runs, benefit_table, risk_curve_figure
    from precrash.report.case_plot import story_figure
    from precrash.report.figures import figure_jobs, render_figure
    from precrash.results import load_results

    data = pickle.loads(inputs.read_bytes())
    stories = data["stories"][:pictures]
    jobs = figure_jobs(data["outcomes"], data["parameters"])
    results = load_results(data["results"])
    runs, baseline, _ = benefit_runs(results)
    table = benefit_table(runs, baseline)
    figure_bytes(story_figure(stories[0]), "png", dpi=72)  # warm-up at other resolutions
    function, args = next(iter(jobs.values()))
    figure_bytes(function(*args), "png", dpi=100)
    times = {}
    for i, story in enumerate(stories):
        times[f"picture {i:02d} {story.config.system} {story.case_id}"] = _cpu(lambda s=story: figure_bytes(story_figure(s), "png", dpi=90))
    for name, job in jobs.items():
        times[f"figure {name}"] = _cpu(lambda j=job, n=name: render_figure(j, n))
    times["figure benefit-per-year"] = _cpu(lambda: figure_formats_bytes(benefit_figure(table, baseline), "benefit-per-year"))
    times["figure risk-curves"] = _cpu(lambda: figure_formats_bytes(risk_curve_figure(runs, baseline), "risk-curves"))
    return {"precrash": str(Path(precrash.__file__).parent), "times": times}


def _run_worker(src: str, inputs: Path, pictures: int) -> dict:
    env = dict(os.environ, PYTHONPATH=src)
    out = subprocess.run([sys.executable, __file__, "--worker", str(inputs), "--pictures", str(pictures)],
                         env=env, check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default=None, help="git revision to compare with [HEAD~1]")
    parser.add_argument("--results", default=None, help="an earlier paper run's results folder (else one is made)")
    parser.add_argument("--rounds", type=int, default=3, help="rounds of (baseline, this tree), least CPU kept [3]")
    parser.add_argument("--pictures", type=int, default=18, help="case pictures to draw (of the gallery's) [18]")
    parser.add_argument("--worker", type=Path, default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker is not None:
        print(json.dumps(worker(args.worker, args.pictures)))
        return
    with tempfile.TemporaryDirectory() as tmp:
        inputs = prepare(Path(tmp), args.results)
        revision = args.baseline or previous_revision()
        (Path(tmp) / "baseline").mkdir()
        trees = {"baseline": str(extract(revision, Path(tmp) / "baseline") / "src"), "this": str(ROOT / "src")}
        print(f"baseline: {revision}")
        best: dict[str, dict[str, float]] = {label: {} for label in trees}
        print(f"load average {os.getloadavg()[0]:.1f} before")
        for _ in range(args.rounds):
            for label, src in trees.items():
                result = _run_worker(src, inputs, args.pictures)
                print(f"{label}: precrash from {result['precrash']}")
                for name, value in result["times"].items():
                    best[label][name] = min(best[label].get(name, float("inf")), value)
        print(f"load average {os.getloadavg()[0]:.1f} after")
    print(f"least CPU of {args.rounds} rounds, each item drawn once a round [s]")
    print(f"{'item':<58} {'baseline':>9} {'this':>9} {'ratio':>6}")
    sums = {"picture": [0.0, 0.0, 0], "figure": [0.0, 0.0, 0]}
    for name, base in best["baseline"].items():
        mine = best["this"].get(name, float("nan"))
        print(f"{name[:58]:<58} {base:9.3f} {mine:9.3f} {base / mine:6.2f}")
        kind = name.split()[0]
        sums[kind][0] += base
        sums[kind][1] += mine
        sums[kind][2] += 1
    for kind, (base, mine, n) in sums.items():
        if n:
            print(f"{kind + 's: ' + str(n) + ', mean per item':<58} {base / n:9.3f} {mine / n:9.3f} {base / mine:6.2f}")


if __name__ == "__main__":
    main()
