"""The paper's tables from a study's outcome table.

Every share is in percent of *all* cases of a configuration, unweighted and weighted by the
case weights, with a 95 % interval (:mod:`precrash.analysis.metrics`). The cause columns are
the *primary* causes, which are exclusive, so a row's primary causes and the avoided share add
up to 100 %. Friction's overlap with the secondary causes (the paper's figures and its
Tables "V2X brake" and "AEB known friction" count it inside Ste and Opp a) is in the extra
columns "Fri & Ste" and "Fri & Opp a": the cases whose primary cause is Friction and that are
also flagged Steering or Opponent acceleration.

Weighted shares are shown (Markdown, HTML) only where the weights move some share of a table
outside its unweighted 95 % interval (:meth:`Table.weights_matter`); the CSV always has both.
The 2-stage table shows the largest cause pairs of the run (:func:`largest_pairs`), every
other pair in "other".

Tables read the outcome table of a study (``precrash.run_study(...).outcomes``) and need its
columns ``config``, ``label``, ``variant`` (``""`` for the paper's plain configurations),
``system``, ``sensor_set``, ``pb.ttc_threshold_s`` (the V2X TTC threshold; missing where it does
not apply), ``avoided``, ``weight``, ``cause`` (cause keys, labelled here by
:mod:`precrash.vocabulary`) and the ``flag_*`` columns.
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..analysis.metrics import share
from ..schema import config_rows
from ..systems.sensors import SENSOR_SETS
from ..vocabulary import AVOIDED, CAUSE_LABELS, SENSOR_SET_LABELS, SYSTEM_LABELS, cause_label

LABELS = CAUSE_LABELS
#: The V2X TTC threshold's column.
TTC = "pb.ttc_threshold_s"
#: The single-stage cause columns, in the paper's order, and the avoided column.
CAUSE_COLUMNS: tuple[str, ...] = tuple(LABELS.values())
#: Friction overlaps reported next to the primary causes.
OVERLAP_COLUMNS: dict[str, str] = {"Fri & Ste": "ste", "Fri & Opp a": "opp_a"}
#: How many cause pairs the 2-stage table shows (the largest of the run); the rest is "other".
TWO_STAGE_PAIRS = 6
OTHER = "other"
#: The sensor set the paper's cause tables use.
REFERENCE_SENSOR_SET = "1R1V"
SYSTEM_ORDER = ("none", "aeb", "v2x", "two-stage")
STAGE_OF = {"aeb": "aeb", "v2x": "pb"}
#: Long-form columns of every table (CSV).
SHARE_FIELDS = ("count", "n", "pct", "lo_pct", "hi_pct", "weighted_pct", "weighted_lo_pct", "weighted_hi_pct", "n_eff")


@dataclass(frozen=True)
class Table:
    """One table: a long-form frame (one row per cell) and the display order of rows and columns.

    ``frame`` columns: ``row``, ``column``, ``kind`` (``share``: the exclusive shares that add up
    to 100 %; ``overlap``: a subset of another column), ``config`` (the configuration of the row)
    and :data:`SHARE_FIELDS`.
    """

    name: str
    title: str
    note: str
    frame: pd.DataFrame
    rows: list[str]
    columns: list[str]
    row_header: str = ""
    overlap_columns: list[str] = field(default_factory=list)

    def cells(self, weighted: bool = False, digits: int = 1) -> pd.DataFrame:
        """Display cells 'x.x (lo–hi)' [%], rows x columns; '' where a cell has no value.

        Columns without any value in any row (e.g. a cause no configuration of the table can
        have) are left out.
        """
        prefix = "weighted_" if weighted else ""
        text = {}
        for record in self.frame.itertuples(index=False):
            value, lo, hi = (getattr(record, f"{prefix}{k}") for k in ("pct", "lo_pct", "hi_pct"))
            text[(record.row, record.column)] = (
                f"{value:.{digits}f} ({lo:.{digits}f}–{hi:.{digits}f})" if math.isfinite(value) else "–"
            )
        columns = [c for c in self.columns if any(text.get((r, c), "–") != "–" for r in self.rows)]
        return pd.DataFrame([[text.get((r, c), "") for c in columns] for r in self.rows], index=self.rows, columns=columns)

    def weights_matter(self) -> bool:
        """True when some weighted share lies outside the unweighted 95 % interval of its cell."""
        f = self.frame
        outside = (f["weighted_pct"] < f["lo_pct"] - 1e-9) | (f["weighted_pct"] > f["hi_pct"] + 1e-9)
        return bool(outside.fillna(False).any())

    def _weights_line(self) -> str:
        n_eff = self.frame["n_eff"].min() if len(self.frame) else math.nan
        n = self.frame["n"].min() if len(self.frame) else 0
        return (
            f"Weighted by the case weights (effective sample size {n_eff:,.0f} of {n:,}): every share lies inside "
            "its unweighted 95 % interval, so the weighted table is left out (its numbers are in the CSV)."
        )

    def to_markdown(self) -> str:
        parts = [f"## {self.title}", "", self.note, ""]
        for weighted in (False, True) if self.weights_matter() else (False,):
            heading = "Weighted by the case weights" if weighted else "Unweighted"
            parts += [f"**{heading}** — % of cases (95 % interval)", "", _markdown(self.cells(weighted), self.row_header), ""]
        if not self.weights_matter():
            parts += [self._weights_line(), ""]
        return "\n".join(parts)

    def to_html(self) -> str:
        parts = [f"<p class='note'>{html.escape(self.note)}</p>"]
        matter = self.weights_matter()
        for weighted in (False, True) if matter else (False,):
            heading = "Weighted by the case weights" if weighted else "Unweighted"
            parts.append(f"<p class='table-heading'>{heading} — % of cases (95 % interval)</p>")
            parts.append(_html_table(self._html_cells(weighted), self.row_header, self.overlap_columns))
        if not matter:
            parts.append(f"<p class='note'>{html.escape(self._weights_line())}</p>")
        return "\n".join(parts)

    def _html_cells(self, weighted: bool) -> pd.DataFrame:
        """Cells as HTML: the share, and its interval on a second, smaller line."""
        return self.cells(weighted).map(_html_cell)

    def write(self, directory: str | Path) -> list[Path]:
        """``NAME.md`` and ``NAME.csv`` in ``directory``."""
        return write_markdown_and_csv(directory, self.name, self.to_markdown(), self.frame)


def pct_decimals(n_cases: float) -> int:
    """Decimals of a percentage of ``n_cases`` cases: enough to tell one case more (100/n %), at
    least one (1000 cases: 1, 10,000: 2)."""
    if not n_cases or not math.isfinite(n_cases) or n_cases <= 100:
        return 1
    return max(1, math.ceil(math.log10(n_cases / 100.0) - 1e-12))


def rounded(frame: pd.DataFrame) -> pd.DataFrame:
    """A table as its CSV file holds it: each number to what it means, not float noise
    (``81.1``, not ``81.10000000000001``). Percentages (``*pct``, ``diff_pts``) to
    :func:`pct_decimals` of the row's ``n`` or ``n_cases`` (one decimal without one), shares of
    1 (``*_share*``) two decimals more, ``n_eff`` and persons or crashes a year to one decimal,
    speeds (``*_mps``) to 1 mm/s."""
    out = frame.copy()
    counts = next((out[c] for c in ("n", "n_cases") if c in out.columns), None)
    decimals = [pct_decimals(float(v)) for v in counts] if counts is not None else [1] * len(out)

    def by_row(column: str, extra: int) -> None:
        values = pd.to_numeric(out[column], errors="coerce")
        out[column] = [v if not math.isfinite(v) else round(float(v), d + extra) for v, d in zip(values, decimals)]

    for column in out.columns:
        if not pd.api.types.is_float_dtype(out[column]):
            continue
        if column.endswith("pct") or column == "diff_pts":
            by_row(column, 0)
        elif "_share" in column:
            by_row(column, 2)
        elif column == "n_eff" or "per_year" in column or column.startswith(("persons_", "spared")):
            out[column] = out[column].round(1)
        elif column.endswith("_mps"):
            out[column] = out[column].round(3)
    return out


def write_markdown_and_csv(directory: str | Path, name: str, markdown: str, frame: pd.DataFrame) -> list[Path]:
    """A table as ``NAME.md`` (for reading) and ``NAME.csv`` (its long form, :func:`rounded`) in ``directory``."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    md, csv = directory / f"{name}.md", directory / f"{name}.csv"
    md.write_text(markdown + "\n", encoding="utf-8")
    rounded(frame).to_csv(csv, index=False)
    return [md, csv]


def _markdown(cells: pd.DataFrame, row_header: str) -> str:
    header = [row_header] + list(cells.columns)
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(["---"] + [":-:"] * len(cells.columns)) + "|"]
    for row, values in cells.iterrows():
        lines.append("| " + " | ".join([str(row)] + list(values)) + " |")
    return "\n".join(lines)


def _html_cell(text: str) -> str:
    value, _, interval = text.partition(" (")
    if not interval:
        return html.escape(text)
    return f"{html.escape(value)}<br><span class='ci'>{html.escape(interval.rstrip(')'))}</span>"


def _html_table(cells: pd.DataFrame, row_header: str, overlap_columns: list[str]) -> str:
    """A table of already escaped HTML cells."""
    head = "".join(
        f"<th class='{'overlap' if c in overlap_columns else ''}'>{html.escape(str(c))}</th>" for c in cells.columns
    )
    rows = []
    for row, values in cells.iterrows():
        tds = "".join(f"<td class='{'overlap' if c in overlap_columns else ''}'>{v}</td>" for c, v in values.items())
        rows.append(f"<tr><th>{html.escape(str(row))}</th>{tds}</tr>")
    return (
        f"<div class='table-scroll'><table><thead><tr><th>{html.escape(row_header)}</th>{head}</tr></thead>"
        f"<tbody>{''.join(rows)}</tbody></table></div>"
    )


# -- selecting configurations -------------------------------------------------------------------
def configurations(outcomes: pd.DataFrame) -> pd.DataFrame:
    """One row per configuration (its identifying columns), in study order."""
    keys = ["config", "sweep", "label", "variant", "system", "sensor_set", TTC, "plant.friction_known", "aeb.use_tte"]
    keys = [k for k in keys if k in outcomes.columns]
    return outcomes.drop_duplicates("config")[keys].sort_values("config").reset_index(drop=True)


def _plain(configs: pd.DataFrame) -> pd.DataFrame:
    return configs[configs["variant"] == ""]


def _reference(configs: pd.DataFrame) -> pd.DataFrame:
    """The configurations of the reference sensor set (or of the first one present)."""
    if configs.empty:
        return configs
    present = configs["sensor_set"].unique()
    chosen = REFERENCE_SENSOR_SET if REFERENCE_SENSOR_SET in present else present[0]
    return configs[configs["sensor_set"] == chosen]


def _ttc_label(value: float) -> str:
    return f"{value:g} s"


def _long(records: list[dict]) -> pd.DataFrame:
    columns = ["row", "column", "kind", "config", *SHARE_FIELDS]
    return pd.DataFrame(records, columns=columns)


def _cell(row: str, column: str, kind: str, config: int, mask: np.ndarray, weights: np.ndarray) -> dict:
    return {"row": row, "column": column, "kind": kind, "config": int(config), **share(mask, weights).as_dict()}


# -- cause categories of one configuration ------------------------------------------------------
def cause_labels(rows: pd.DataFrame) -> np.ndarray:
    """The ``cause`` column's display labels as a plain str array ('' for avoided cases)."""
    keys = rows["cause"].astype("object")
    return np.array(["" if pd.isna(key) else cause_label(key) for key in keys], dtype=str)


def single_stage_masks(rows: pd.DataFrame, stage: str) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Exclusive masks per primary cause and Avoided; and Friction's overlap masks."""
    cause = cause_labels(rows)
    exclusive = {label: cause == label for label in CAUSE_COLUMNS}
    exclusive[AVOIDED] = rows["avoided"].to_numpy(dtype=bool)
    friction = cause == LABELS["fri"]
    overlaps = {name: friction & rows[f"flag_{stage}_{flag}"].to_numpy(dtype=bool) for name, flag in OVERLAP_COLUMNS.items()}
    return exclusive, overlaps


def largest_pairs(outcomes: pd.DataFrame, configs: pd.DataFrame, k: int = TWO_STAGE_PAIRS) -> tuple[str, ...]:
    """The ``k`` most frequent 2-stage cause pairs over the configurations ``configs`` (ties by name)."""
    rows = outcomes[outcomes["config"].isin(configs["config"])]
    labels = pd.Series(cause_labels(rows))
    counts = labels[labels != ""].value_counts()
    ordered = sorted(counts.index, key=lambda label: (-counts[label], label))
    return tuple(ordered[:k])


def two_stage_masks(rows: pd.DataFrame, groups: tuple[str, ...]) -> dict[str, np.ndarray]:
    """Exclusive masks for the given cause pairs, 'other' crashes and Avoided."""
    cause = cause_labels(rows)
    avoided = rows["avoided"].to_numpy(dtype=bool)
    masks = {group: cause == group for group in groups}
    masks[OTHER] = ~avoided & ~np.logical_or.reduce([masks[g] for g in groups])
    masks[AVOIDED] = avoided
    return masks


# -- the tables ---------------------------------------------------------------------------------
def overall_table(outcomes: pd.DataFrame) -> Table | None:
    """Avoided share per sensor set (rows) x system and V2X TTC threshold (columns)."""
    plain = _plain(configurations(outcomes))
    if plain.empty:
        return None
    records, columns = [], []
    order = plain.assign(
        _s=plain["system"].map(list(SYSTEM_ORDER).index).astype(int), _t=-plain[TTC].astype(float).fillna(np.inf)
    ).sort_values(["_s", "_t", "config"])
    for _, config in order.iterrows():
        column = SYSTEM_LABELS[config.system]
        if not pd.isna(config[TTC]):
            column += f", {_ttc_label(config[TTC])}"
        if column not in columns:
            columns.append(column)
        rows = config_rows(outcomes, config.config)
        row = SENSOR_SET_LABELS[config.sensor_set]
        records.append(_cell(row, column, "share", config.config, rows["avoided"].to_numpy(dtype=bool), rows["weight"].to_numpy()))
    present = set(plain["sensor_set"])
    return Table(
        name="overall",
        title="Overall crash avoidance",
        note="Avoided crashes in % of the cases, per sensor set and system; for the V2X partial brake and "
        "the 2-stage brake per V2X TTC threshold. Road friction unknown to the system (as the paper's "
        "Table 'Overall results').",
        frame=_long(records),
        rows=[SENSOR_SET_LABELS[s] for s in SENSOR_SETS if s in present],
        columns=columns,
        row_header="Sensor set",
    )


def other_configurations_table(outcomes: pd.DataFrame) -> Table | None:
    """Avoided share of every configuration that is not one of the plain grid (variants)."""
    configs = configurations(outcomes)
    variants = configs[configs["variant"] != ""]
    if variants.empty:
        return None
    records = []
    for _, config in variants.iterrows():
        rows = config_rows(outcomes, config.config)
        records.append(_cell(config.label, AVOIDED, "share", config.config, rows["avoided"].to_numpy(dtype=bool), rows["weight"].to_numpy()))
    return Table(
        name="other_configurations",
        title="Other configurations",
        note="Avoided crashes in % of the cases for the configurations outside the plain grid "
        "(known friction, no TTE, other model parameters).",
        frame=_long(records),
        rows=list(variants["label"]),
        columns=[AVOIDED],
        row_header="Configuration",
    )


_CAUSE_NOTE = (
    "Primary crash cause in % of the cases (Det: Detection, TTE: no time to evade, TTC: TTC threshold, "
    "Ego a: ego acceleration, Fri: Friction, Ste: Steering, Opp a: opponent acceleration, N. c.: not "
    "classified); primary causes and Avoided add up to 100 %. 'Fri & Ste' and 'Fri & Opp a' are the cases "
    "with primary cause Friction that are also flagged Steering or Opponent acceleration (a part of Fri)."
)


def _single_stage_table(outcomes, selected: pd.DataFrame, name, title, row_header, row_of) -> Table | None:
    """Primary causes (and Friction overlaps) of single-stage configurations, one row each."""
    if selected.empty:
        return None
    records, rows_order = [], []
    for _, config in selected.iterrows():
        rows = config_rows(outcomes, config.config)
        row = row_of(config)
        rows_order.append(row)
        weights = rows["weight"].to_numpy()
        exclusive, overlaps = single_stage_masks(rows, STAGE_OF[config.system])
        records += [_cell(row, c, "share", config.config, m, weights) for c, m in exclusive.items()]
        records += [_cell(row, c, "overlap", config.config, m, weights) for c, m in overlaps.items()]
    return Table(
        name=name,
        title=title,
        note=_CAUSE_NOTE,
        frame=_long(records),
        rows=rows_order,
        columns=[*CAUSE_COLUMNS, AVOIDED, *OVERLAP_COLUMNS],
        row_header=row_header,
        overlap_columns=list(OVERLAP_COLUMNS),
    )




def v2x_causes_table(outcomes: pd.DataFrame) -> Table | None:
    """Crash causes of the V2X partial brake per V2X TTC threshold (paper: Table 'V2X brake')."""
    configs = _reference(_plain(configurations(outcomes)).query("system == 'v2x'"))
    configs = configs.sort_values(TTC, ascending=False)
    sensor = SENSOR_SET_LABELS[configs["sensor_set"].iloc[0]] if not configs.empty else ""
    return _single_stage_table(
        outcomes, configs, "causes_v2x", f"Crash causes of the V2X partial brake ({sensor})",
        "V2X TTC", lambda c: _ttc_label(c[TTC]),
    )


def aeb_friction_table(outcomes: pd.DataFrame) -> Table | None:
    """AEB with unknown friction and TTE (UF/TTE) against known friction without TTE (KF)."""
    configs = configurations(outcomes)
    aeb = configs[configs["system"] == "aeb"]
    plain = _reference(aeb[aeb["variant"] == ""])
    if plain.empty:
        return None
    sensor_set = plain["sensor_set"].iloc[0]
    known = aeb[(aeb["sensor_set"] == sensor_set) & (aeb["variant"] == "known friction, no TTE")]
    if known.empty:
        return None
    selected = pd.concat([plain.iloc[:1], known.iloc[:1]])
    names = {int(plain["config"].iloc[0]): "UF/TTE", int(known["config"].iloc[0]): "KF"}
    return _single_stage_table(
        outcomes, selected, "aeb_friction",
        f"AEB {SENSOR_SET_LABELS[sensor_set]}: unknown friction with TTE (UF/TTE) vs known friction without TTE (KF)",
        "AEB", lambda c: names[c.config],
    )


def two_stage_causes_table(outcomes: pd.DataFrame) -> Table | None:
    """Crash causes of the 2-stage brake per V2X TTC threshold (paper: Table '2-stage brake')."""
    configs = _reference(_plain(configurations(outcomes)).query("system == 'two-stage'"))
    if configs.empty:
        return None
    configs = configs.sort_values(TTC, ascending=False)
    pairs = largest_pairs(outcomes, configs)
    records, rows_order = [], []
    for _, config in configs.iterrows():
        rows = config_rows(outcomes, config.config)
        row = _ttc_label(config[TTC])
        rows_order.append(row)
        weights = rows["weight"].to_numpy()
        records += [_cell(row, c, "share", config.config, m, weights) for c, m in two_stage_masks(rows, pairs).items()]
    sensor = SENSOR_SET_LABELS[configs["sensor_set"].iloc[0]]
    return Table(
        name="causes_two_stage",
        title=f"Crash causes of the 2-stage brake ({sensor})",
        note=f"Pairs of primary causes (AEB cause & V2X partial-brake cause; 'x2' when both agree) in % of the "
        f"cases: the {len(pairs)} most frequent pairs of these configurations, largest first; 'other' holds every "
        "other pair. A row adds up to 100 %.",
        frame=_long(records),
        rows=rows_order,
        columns=[*pairs, OTHER, AVOIDED],
        row_header="V2X TTC",
    )


def paper_tables(outcomes: pd.DataFrame) -> dict[str, Table]:
    """Every table whose configurations the study holds, by name."""
    builders = (overall_table, v2x_causes_table, two_stage_causes_table, aeb_friction_table, other_configurations_table)
    tables = {}
    for build in builders:
        table = build(outcomes)
        if table is not None:
            tables[table.name] = table
    return tables


# -- per-configuration summary ------------------------------------------------------------------
def summary_table(outcomes: pd.DataFrame, parameters: list[str] | None = None) -> pd.DataFrame:
    """One row per configuration: avoided share with intervals and impact-speed figures.

    Columns: the configuration's identifying columns (and the swept ``parameters``), ``n_cases``,
    ``n_avoided``, ``avoided_pct`` with ``avoided_lo_pct``/``avoided_hi_pct`` (Wilson 95 %),
    ``avoided_weighted_pct`` with its interval (Wilson with Kish's n_eff), ``n_eff``,
    ``mean_ego_impact_speed_mps`` and ``mean_speed_reduction_mps`` (over the remaining crashes;
    the reduction is against the recorded ego speed at first contact).
    """
    parameters = [p for p in (parameters or []) if p in outcomes.columns]
    records = []
    for _, config in configurations(outcomes).iterrows():
        rows = config_rows(outcomes, config.config)
        avoided = rows["avoided"].to_numpy(dtype=bool)
        s = share(avoided, rows["weight"].to_numpy())
        crashed = rows[~avoided]
        record = config.to_dict()
        for name in parameters:
            record[name] = rows[name].iloc[0]
        record.update(
            n_cases=s.n,
            n_avoided=s.count,
            avoided_pct=s.pct,
            avoided_lo_pct=s.lo_pct,
            avoided_hi_pct=s.hi_pct,
            avoided_weighted_pct=s.weighted_pct,
            avoided_weighted_lo_pct=s.weighted_lo_pct,
            avoided_weighted_hi_pct=s.weighted_hi_pct,
            n_eff=s.n_eff,
            mean_ego_impact_speed_mps=float(crashed["ego_impact_speed_mps"].mean()) if len(crashed) else math.nan,
            mean_speed_reduction_mps=float(crashed["speed_reduction_mps"].mean()) if len(crashed) else math.nan,
        )
        records.append(record)
    return pd.DataFrame(records)


__all__ = [
    "AVOIDED",
    "CAUSE_COLUMNS",
    "Table",
    "aeb_friction_table",
    "configurations",
    "largest_pairs",
    "other_configurations_table",
    "overall_table",
    "paper_tables",
    "single_stage_masks",
    "summary_table",
    "two_stage_causes_table",
    "two_stage_masks",
    "v2x_causes_table",
]
