"""The counterfactual cause tables, beside the rule-based ones (docs/causes.md).

They read the ``cf_*`` columns that a configuration with ``causes.counterfactual = true`` fills
(:mod:`precrash.analysis.counterfactual`). Every share is in % of the configuration's *crashes*
(not of all its cases), with a 95 % interval:

- ``counterfactual_saved``: per configuration, the share of crashes each single removal saves,
  and the shares that need a pair, a triple, or more than the bound of three removals;
- ``counterfactual_agreement_<configuration>``: the agreement matrix, one row per rule-based
  primary cause (for the 2-stage brake its largest pairs, the rest in "other"): which share of
  that row's crashes each removal saves;
- ``counterfactual_not_classified``: what the crashes the rules leave "not classified" turn out
  to need: the share of them per smallest saving set.
"""

from __future__ import annotations

import re

import numpy as np
import pandas as pd

from ..schema import COUNTERFACTUAL_REMOVALS, config_rows
from ..vocabulary import CAUSE_LABELS, NO_SYSTEM_KEY
from .tables import OTHER, Table, _cell, _long, cause_labels, configurations, largest_pairs

#: Display labels of the removals.
REMOVAL_LABELS: dict[str, str] = {
    "det": CAUSE_LABELS["det"], "tte": CAUSE_LABELS["tte"], "ttc": CAUSE_LABELS["ttc"], "ego_a": CAUSE_LABELS["ego_a"],
    "fri_known": "Fri (μ known)", "fri_1": "Fri (μ = 1)", "ste": CAUSE_LABELS["ste"], "opp_a": CAUSE_LABELS["opp_a"],
}
PAIR, TRIPLE, BEYOND = "needs a pair", "needs a triple", "not within 3"
NO_CONFLICT = "no crash without a system"
#: The columns of the saved and agreement tables.
COLUMNS = [*REMOVAL_LABELS.values(), f"{REMOVAL_LABELS['ste']}: {NO_CONFLICT}", f"{REMOVAL_LABELS['opp_a']}: {NO_CONFLICT}",
           PAIR, TRIPLE, BEYOND]
#: Most rows of a not-classified table (the rest in "other").
MAX_SET_ROWS = 8

_NOTE = ("Counterfactual re-simulation: every crash simulated again with one cause removed (Det: the sensors see "
         "the opponent from the start; TTE, TTC, Ego a: the condition switched off; Fri (μ known): the plan knows the "
         "friction; Fri (μ = 1): the road's friction 1; Ste: both paths straight from the start of the TTC window; "
         "Opp a: the opponent's speed held once known). In % of the configuration's crashes; the single removals "
         "overlap (a crash may be saved by several). 'Ste: no crash without a system' (and Opp a's): the part of "
         "those saved whose changed case does not crash even with no system fitted. Where no single removal saves "
         "a crash, pairs and then triples are tried (docs/causes.md).")


def _with_counterfactuals(outcomes: pd.DataFrame) -> pd.DataFrame:
    """The configurations whose crashes have counterfactual answers."""
    if "cf_runs" not in outcomes.columns:
        return configurations(outcomes).iloc[:0]
    present = outcomes.loc[outcomes["cf_runs"].notna(), "config"].unique()
    configs = configurations(outcomes)
    return configs[configs["config"].isin(present)]


def _crashes(outcomes: pd.DataFrame, config: int) -> pd.DataFrame:
    rows = config_rows(outcomes, config)
    return rows[~rows["avoided"].to_numpy(dtype=bool)]


def _saved(rows: pd.DataFrame, removal: str) -> np.ndarray:
    return rows[f"cf_saved_{removal}"].fillna(False).to_numpy(dtype=bool)


def outcome_masks(rows: pd.DataFrame) -> dict[str, np.ndarray]:
    """Per column of the saved table: the crashes of ``rows`` each single removal saves, and those
    whose smallest saving set is a pair, a triple, or beyond the bound."""
    order = rows["cf_order"].astype("Float64").to_numpy(dtype=float, na_value=np.nan)
    masks = {REMOVAL_LABELS[r]: _saved(rows, r) for r in COUNTERFACTUAL_REMOVALS}
    for r in ("ste", "opp_a"):  # saved because the crash itself is gone: no crash even without a system
        gone = ~rows[f"cf_replay_crash_{r}"].fillna(True).to_numpy(dtype=bool)
        masks[f"{REMOVAL_LABELS[r]}: {NO_CONFLICT}"] = _saved(rows, r) & gone
    masks[PAIR], masks[TRIPLE], masks[BEYOND] = order == 2, order == 3, np.isnan(order)
    return masks


def saved_table(outcomes: pd.DataFrame) -> Table | None:
    """The share of crashes each removal saves, one row per configuration."""
    configs = _with_counterfactuals(outcomes)
    if configs.empty:
        return None
    records, rows_order = [], []
    for _, config in configs.iterrows():
        rows = _crashes(outcomes, config.config)
        label = f"{config.label} ({len(rows)} crashes)"
        rows_order.append(label)
        weights = rows["weight"].to_numpy()
        records += [_cell(label, column, "overlap", config.config, mask, weights) for column, mask in outcome_masks(rows).items()]
    return Table(name="counterfactual_saved", title="Counterfactual causes: crashes saved by removing one cause",
                 note=_NOTE, frame=_long(records), rows=rows_order,
                 columns=COLUMNS, row_header="Configuration")


def _slug(text: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")


def agreement_table(outcomes: pd.DataFrame, config: pd.Series) -> Table:
    """Rule-based primary cause (rows) against the counterfactual answers (columns) of one configuration."""
    rows = _crashes(outcomes, config.config)
    labels = cause_labels(rows)
    if config.system == "two-stage":
        groups = list(largest_pairs(outcomes, configurations(outcomes).query(f"config == {int(config.config)}")))
        labels = np.where(np.isin(labels, groups), labels, OTHER)
        groups += [OTHER] if (labels == OTHER).any() else []
    else:
        groups = [label for key, label in CAUSE_LABELS.items() if key != NO_SYSTEM_KEY and (labels == label).any()]
    records, rows_order = [], []
    for group in groups:
        members = rows[labels == group]
        row = f"{group} ({len(members)})"
        rows_order.append(row)
        weights = members["weight"].to_numpy()
        records += [_cell(row, column, "overlap", config.config, mask, weights) for column, mask in outcome_masks(members).items()]
    return Table(name=f"counterfactual_agreement_{_slug(config.label)}",
                 title=f"Rule-based vs counterfactual causes: {config.label}",
                 note="Rows: the rule-based primary cause (with its number of crashes); columns: the share of that "
                      "row's crashes that each removal saves, and of those that need a pair, a triple or more. " + _NOTE,
                 frame=_long(records), rows=rows_order, columns=COLUMNS,
                 row_header="Rule-based cause")


def not_classified_table(outcomes: pd.DataFrame) -> Table | None:
    """What the crashes the rules leave "not classified" need: their smallest saving sets."""
    configs = _with_counterfactuals(outcomes)
    records, columns = [], []
    for _, config in configs.iterrows():
        rows = _crashes(outcomes, config.config)
        keys = rows["cause"].astype(object).to_numpy()
        stage_nc = np.array([isinstance(k, str) and "nc" in k.split("&") for k in keys])
        members = rows[stage_nc]
        if members.empty:
            continue
        column = f"{config.label} ({len(members)})"
        columns.append(column)
        sets = members["cf_sets"].astype(object).fillna("").to_numpy()
        named = np.array([_sets_label(s) for s in sets])
        counts = pd.Series(named).value_counts()
        kept = list(counts.index[:MAX_SET_ROWS])
        named = np.where(np.isin(named, kept), named, OTHER)
        weights = members["weight"].to_numpy()
        records += [_cell(label, column, "share", config.config, named == label, weights) for label in sorted(set(named))]
    if not records:
        return None
    frame = _long(records)
    order = frame.groupby("row")["count"].sum().sort_values(ascending=False).index.tolist()
    return Table(name="counterfactual_not_classified", title="What the crashes without a rule-based cause need",
                 note="The crashes whose rule-based cause is 'not classified' (for the 2-stage brake: of either stage), "
                      "by the smallest set of removals that saves them ('|' between equally small sets; "
                      f"'{BEYOND}': none of at most three). In % of those crashes. " + _NOTE,
                 frame=frame, rows=order, columns=columns, row_header="Smallest saving set")


def _sets_label(text: str) -> str:
    if not text:
        return BEYOND
    return " | ".join(" + ".join(REMOVAL_LABELS[r] for r in combo.split("+")) for combo in text.split("|"))


def counterfactual_tables(outcomes: pd.DataFrame) -> list[Table]:
    """Every counterfactual table the outcomes hold (none without ``cf_*`` answers)."""
    tables = [t for t in (saved_table(outcomes), not_classified_table(outcomes)) if t is not None]
    for _, config in _with_counterfactuals(outcomes).iterrows():
        tables.append(agreement_table(outcomes, config))
    return tables


def saved_chart_data(outcomes: pd.DataFrame) -> pd.DataFrame | None:
    """What :func:`saved_chart` draws: the saved table's single-removal cells (row, column, pct, lo_pct, hi_pct)."""
    table = saved_table(outcomes)
    if table is None:
        return None
    frame = table.frame[table.frame["column"].isin(list(REMOVAL_LABELS.values()))]
    return frame[["row", "column", "pct", "lo_pct", "hi_pct"]].reset_index(drop=True)

