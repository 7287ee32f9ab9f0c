"""The ranked tables of docs/sensitivity.md from two results folders of the `assumptions` preset.

    precrash sensitivity assumptions --out results/assumptions
    python docs/make_sensitivity_tables.py results/assumptions [results/assumptions-oat]

The second folder, where given, is the same preset one at a time (``method = "oat"``; see
docs/sensitivity.md); its rank and swing are shown next to the Sobol' indices.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd


def _indices(folder: str) -> pd.DataFrame:
    return pd.read_csv(Path(folder) / "tables" / "sensitivity.csv")


def ranked_tables(sobol: pd.DataFrame, oat: pd.DataFrame | None) -> str:
    parts = []
    for config, rows in sobol[(sobol["output"] == "avoided") & ~sobol["weighted"]].groupby("config", sort=True):
        rows = rows[rows["applies"]].sort_values(["rank", "factor"])
        parts.append(f"**{rows['label'].iloc[0]}**: avoided {rows['value'].iloc[0]:.1f} % at the base configuration.\n")
        head = "| rank | factor | range | ST | S1 |" + (" one at a time: at low / high [%] | swing [pp] | rank |" if oat is not None else "")
        parts.append(head)
        parts.append("|" + "---|" * (head.count("|") - 1))
        for r in rows.itertuples():
            line = f"| {r.rank} | {r.factor} | {r.low:g} to {r.high:g} | {r.ST:.3f} ± {r.ST_conf:.3f} | {r.S1:.3f} ± {r.S1_conf:.3f} |"
            if oat is not None:
                o = oat[(oat["config"] == config) & (oat["output"] == "avoided") & ~oat["weighted"] & (oat["factor"] == r.factor)].iloc[0]
                line += f" {o.value_low:.1f} / {o.value_high:.1f} | {o.swing:.1f} | {o['rank']} |"
            parts.append(line)
        parts.append("")
    return "\n".join(parts)


def main() -> None:
    sobol = _indices(sys.argv[1])
    oat = _indices(sys.argv[2]) if len(sys.argv) > 2 else None
    print(ranked_tables(sobol, oat))


if __name__ == "__main__":
    main()
