"""The table "paper vs this run": every published number next to this run's value.

For every number of ``precrash/data/paper_results.toml`` whose configuration the study holds
(:mod:`precrash.analysis.paper_results`), the row gives where the paper prints it, the
configuration and quantity, the paper's value, this run's value with its 95 % Wilson interval
(unweighted share of the cases, as the paper's % of 925 cases) and the difference in points.
When the run is on the synthetic default set, each row also says whether the number was a
calibration target of that set or held out (never used to fit); on any other case set (GIDAS,
a file) that column is left out, since nothing was calibrated on it.
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..analysis.metrics import share
from ..analysis.paper_results import config_key, paper_results, quantity_masks
from ..schema import config_rows
from .tables import SENSOR_SET_LABELS, SYSTEM_LABELS, TTC, configurations, write_markdown_and_csv

NAME = "paper_comparison"
TITLE = "Paper vs this run"
#: The acceptance limits the calibration of the default set is checked against [points].
TARGET_LIMIT_PTS = 2.0
HELD_OUT_LIMIT_PTS = 5.0
HELD_OUT_MAE_LIMIT_PTS = 3.0


def _configuration_text(system: str, sensor_set: str, ttc: float, variant: str) -> str:
    text = f"{SYSTEM_LABELS[system]} {SENSOR_SET_LABELS[sensor_set]}"
    if ttc > 0:
        text += f", V2X TTC {ttc:g} s"
    return text + (f" ({variant})" if variant else "")


@dataclass(frozen=True)
class PaperComparison:
    """One row per published number that the run can be compared on (module docstring).

    ``frame`` columns: ``where``, ``configuration``, ``quantity``, ``role`` (``target`` or
    ``held_out``; only meaningful with ``calibrated``), ``paper_pct``, ``run_pct``,
    ``run_lo_pct``, ``run_hi_pct``, ``diff_pts`` (run minus paper), ``paper_in_interval``.
    """

    frame: pd.DataFrame
    calibrated: bool

    def checks(self) -> dict[str, float]:
        """The acceptance figures: largest target error, held-out overall errors and MAE, held-out cause errors [points]."""
        f = self.frame
        out: dict[str, float] = {}
        targets = f[f["role"] == "target"]
        held = f[f["role"] == "held_out"]
        overall = held[held["where"].str.startswith("Table 3")]
        causes = held[~held["where"].str.startswith("Table 3") & (held["quantity"] != "Avoided")]
        if not targets.empty:
            out["targets_max_abs_pts"] = float(targets["diff_pts"].abs().max())
            out["targets_within_2"] = int((targets["diff_pts"].abs() <= TARGET_LIMIT_PTS).sum())
            out["targets_n"] = len(targets)
        if not overall.empty:
            out["overall_held_out_max_abs_pts"] = float(overall["diff_pts"].abs().max())
            out["overall_held_out_mae_pts"] = float(overall["diff_pts"].abs().mean())
            out["overall_held_out_within_5"] = int((overall["diff_pts"].abs() <= HELD_OUT_LIMIT_PTS).sum())
            out["overall_held_out_n"] = len(overall)
        if not causes.empty:
            out["causes_held_out_max_abs_pts"] = float(causes["diff_pts"].abs().max())
            out["causes_held_out_within_5"] = int((causes["diff_pts"].abs() <= HELD_OUT_LIMIT_PTS).sum())
            out["causes_held_out_n"] = len(causes)
        return out

    def summary_line(self) -> str:
        if not self.calibrated:
            d = self.frame["diff_pts"].abs()
            return (f"{len(d)} published numbers compared: {int((d <= HELD_OUT_LIMIT_PTS).sum())} within "
                    f"{HELD_OUT_LIMIT_PTS:g} points, mean absolute difference {d.mean():.1f}, largest {d.max():.1f}.")
        c = self.checks()
        parts = []
        if "targets_n" in c:
            parts.append(f"calibration targets: {c['targets_within_2']} of {c['targets_n']} within {TARGET_LIMIT_PTS:g} points "
                         f"(largest error {c['targets_max_abs_pts']:.1f})")
        if "overall_held_out_n" in c:
            parts.append(f"held-out avoided shares (Table 3): {c['overall_held_out_within_5']} of {c['overall_held_out_n']} "
                         f"within {HELD_OUT_LIMIT_PTS:g} points, mean absolute error {c['overall_held_out_mae_pts']:.1f}")
        if "causes_held_out_n" in c:
            parts.append(f"held-out cause shares: {c['causes_held_out_within_5']} of {c['causes_held_out_n']} within "
                         f"{HELD_OUT_LIMIT_PTS:g} points (largest error {c['causes_held_out_max_abs_pts']:.1f})")
        return "; ".join(parts) + "." if parts else ""

    def _display(self) -> pd.DataFrame:
        f = self.frame
        shown = pd.DataFrame({
            "Where": f["where"],
            "Configuration": f["configuration"],
            "Quantity": f["quantity"],
        })
        if self.calibrated:
            shown["Role"] = np.where(f["role"] == "target", "calibration target", "held out")
        shown["Paper %"] = f["paper_pct"].map(lambda v: f"{v:.1f}")
        shown["This run % (95 % interval)"] = [
            f"{v:.1f} ({lo:.1f}–{hi:.1f})" for v, lo, hi in zip(f["run_pct"], f["run_lo_pct"], f["run_hi_pct"])
        ]
        shown["Difference (points)"] = f["diff_pts"].map(lambda v: f"{v:+.1f}")
        return shown

    def note(self) -> str:
        text = ("Every published number of the paper whose configuration this run holds, next to this run's unweighted "
                "share of the cases with its 95 % Wilson interval; the difference is this run minus the paper. Ste and "
                "Opp a count, like the paper's figures, also the crashes with primary cause Friction flagged Steering or "
                "Opponent acceleration.")
        if self.calibrated:
            text += (" The synthetic default set was calibrated on the 18 'calibration target' numbers (Figures 4 and 5); "
                     "every 'held out' number was never used to fit it.")
        return text

    def to_markdown(self) -> str:
        shown = self._display()
        lines = [f"## {TITLE}", "", self.note(), "", self.summary_line(), "",
                 "| " + " | ".join(shown.columns) + " |", "|" + "|".join(["---"] * len(shown.columns)) + "|"]
        lines += ["| " + " | ".join(str(v) for v in row) + " |" for row in shown.itertuples(index=False)]
        return "\n".join(lines)

    def to_html(self) -> str:
        shown = self._display()
        head = "".join(f"<th>{html.escape(c)}</th>" for c in shown.columns)
        rows = []
        for row, role in zip(shown.itertuples(index=False), self.frame["role"]):
            cls = "target" if (self.calibrated and role == "target") else ""
            rows.append(f"<tr class='{cls}'>" + "".join(f"<td>{html.escape(str(v))}</td>" for v in row) + "</tr>")
        return (f"<p class='note'>{html.escape(self.note())}</p><p><strong>{html.escape(self.summary_line())}</strong></p>"
                f"<div class='table-scroll'><table><thead><tr>{head}</tr></thead><tbody>{''.join(rows)}</tbody></table></div>")

    def write(self, directory: str | Path) -> list[Path]:
        """``paper_comparison.md`` and ``paper_comparison.csv`` in ``directory``."""
        return write_markdown_and_csv(directory, NAME, self.to_markdown(), self.frame)


def paper_comparison(outcomes: pd.DataFrame, *, calibrated: bool) -> PaperComparison | None:
    """The comparison for a study's outcome table (None when it has none of the paper's configurations).

    ``calibrated``: the run is on the synthetic default set (mark targets and held-out numbers).
    """
    configs = configurations(outcomes)
    by_key: dict[tuple, int] = {}
    for c in configs.to_dict("records"):
        ttc = c.get(TTC)
        by_key.setdefault(config_key(c["system"], c["sensor_set"], math.nan if pd.isna(ttc) else ttc, c["variant"]), int(c["config"]))
    records = []
    groups: dict[int, list] = {}
    for result in paper_results():
        config = by_key.get(result.configuration_key)
        if config is not None:
            groups.setdefault(config, []).append(result)
    for config, results in groups.items():
        rows = config_rows(outcomes, config).reset_index(drop=True)
        masks = quantity_masks(rows, results[0].system, [r.quantity for r in results])
        for r in results:
            s = share(masks[r.quantity])
            ttc = -1.0 if math.isnan(r.v2x_ttc_s) else r.v2x_ttc_s
            records.append({
                "where": r.where,
                "configuration": _configuration_text(r.system, r.sensor_set, ttc, r.variant),
                "quantity": r.quantity,
                "role": r.role,
                "paper_pct": r.value_pct,
                "run_pct": s.pct,
                "run_lo_pct": s.lo_pct,
                "run_hi_pct": s.hi_pct,
                "diff_pts": s.pct - r.value_pct,
                "paper_in_interval": bool(s.lo_pct <= r.value_pct <= s.hi_pct),
                "config": config,
            })
    if not records:
        return None
    frame = pd.DataFrame(records)
    rank = {(r.where, _configuration_text(r.system, r.sensor_set, -1.0 if math.isnan(r.v2x_ttc_s) else r.v2x_ttc_s, r.variant), r.quantity): i
            for i, r in enumerate(paper_results())}
    frame["_rank"] = [rank[(w, c, q)] for w, c, q in zip(frame["where"], frame["configuration"], frame["quantity"])]
    frame = frame.sort_values("_rank").drop(columns="_rank").reset_index(drop=True)
    return PaperComparison(frame, calibrated)


def synthetic_notice() -> str:
    """The statement for the first screen of a report on the default set (HTML)."""
    from ..cases.synthetic.calibration import load_calibration

    record = load_calibration()
    search = record.get("search") or {}
    how = "its free population assumptions were set by hand"
    if search:
        worst = search.get("largest_final_error_pts")
        how = (f"its free population assumptions (who is the ego, behaviour and reaction shares, crash types and "
               f"variants, obstructions, friction bands) were calibrated with <code>precrash cases calibrate</code> "
               f"(seed {search.get('seed')}) on the paper's 18 published cause shares of Figures 4 and 5 (AEB 1R/1V, "
               f"V2X partial brake 2 s)" + (f", largest error {worst:.1f} points" if worst is not None else "") +
               f", with the TTE lateral acceleration {record['evade_lat_accel_mps2']:g} m/s²; every other number of "
               "the paper is held out (see 'Paper vs this run')")
    return ("<p><strong>The default case set is synthetic, not GIDAS.</strong> Its 1000 crashes are made up by "
            f"precrash's generator from public statistics and assumptions; {how}. Its results show what the model does "
            "on a population like the paper's; they are not GIDAS results. docs/synthetic-cases.md documents every "
            "assumption, its range and its calibrated value.</p>")
