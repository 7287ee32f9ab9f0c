"""The counterfactual causes on the default set (paper filter) for the paper's AEB 1R/1V, V2X 2 s and
2-stage (1R/1V, V2X 2 s) systems, with the paper preset's settings (evasion 3.0 m/s^2): the cost in
runs and time, the saved shares, the agreement matrices and the not-classified table, as Markdown.

Each configuration is timed twice in this process, warm (the kernel compiled by a first small run):
without the option, then with it; the difference is the cost of the re-simulations.

Usage: ``python benchmarks/counterfactual_default.py [--engine-check N]`` (N: also compare the
reference engine's counterfactual columns with the kernel's on N crashes of each configuration).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pandas as pd

import precrash
from precrash import schema
from precrash.report.counterfactual import counterfactual_tables
from precrash.report.tables import _markdown
from precrash.simulation import simulate_configurations
from precrash.systems.brakes import configure

SETTINGS = {"evasion.lat_accel_mps2": 3.0}
SYSTEMS = (("aeb", {}), ("v2x", {"pb.ttc_threshold_s": 2.0}), ("two-stage", {"pb.ttc_threshold_s": 2.0}))
CF = [c.name for c in schema.COUNTERFACTUAL_COLUMNS]


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--engine-check", type=int, default=0)
    args = parser.parse_args()
    cases = precrash.load_cases("default", paper_filter=True)
    print(f"case set: default (synthetic, not GIDAS), paper filter: {len(cases)} cases")
    configs = [configure(system, "1R1V", settings={**SETTINGS, **extra, "causes.counterfactual": True}) for system, extra in SYSTEMS]
    simulate_configurations(cases.subset(range(20)), configs, progress=False)  # compile
    frames = []
    for c, config in enumerate(configs):
        plain = config.with_settings({"causes.counterfactual": False})
        started = time.perf_counter()
        simulate_configurations(cases, [plain], progress=False)
        base = time.perf_counter() - started
        started = time.perf_counter()
        frame = simulate_configurations(cases, [config], progress=False)
        total = time.perf_counter() - started
        crashes = frame[~frame["avoided"]]
        runs = int(crashes["cf_runs"].sum())
        orders = crashes["cf_order"].value_counts(dropna=False).to_dict()
        print(f"\n{config.label()}: {len(crashes)} crashes, {runs} re-simulations ({runs / max(len(crashes), 1):.1f} a crash, "
              f"most {int(crashes['cf_runs'].max())}); orders {orders}; without the option {base:.2f} s, with it "
              f"{total:.2f} s (+{total - base:.2f} s)")
        frame["config"] = c
        frame["label"] = config.label(ignore=("evasion.lat_accel_mps2", "causes.counterfactual"))
        frame["variant"] = ""
        frame["pb.ttc_threshold_s"] = config.pb.ttc_threshold_s if config.has_pb else np.nan
        frames.append(frame)
        if args.engine_check:
            chosen = np.flatnonzero(~frame["avoided"].to_numpy())[: args.engine_check]
            subset = cases.subset(chosen)
            started = time.perf_counter()
            kernel = simulate_configurations(subset, [config], progress=False)
            reference = simulate_configurations(subset, [config], engine="reference", progress=False)
            pd.testing.assert_frame_equal(kernel[CF], reference[CF])
            print(f"  reference engine: the same cf_* columns on {len(chosen)} crashes ({time.perf_counter() - started:.1f} s)")
    outcomes = pd.concat(frames, ignore_index=True)
    for table in counterfactual_tables(outcomes):
        print(f"\n### {table.title}\n")
        print(_markdown(table.cells(digits=1), table.row_header))


if __name__ == "__main__":
    main()
