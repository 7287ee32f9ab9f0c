"""The paper's tables: layout, shares that add up, intervals, weights."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from precrash.analysis.metrics import kish_effective_n, share, wilson_interval
from precrash.report.tables import AVOIDED, CAUSE_COLUMNS, TWO_STAGE_PAIRS, Table, cause_labels, paper_tables
from precrash.vocabulary import CAUSE_LABELS

#: pytest-xdist (make test: --dist loadgroup): the paper-like study (study/conftest.py) and its written report are made once, on one worker.
pytestmark = pytest.mark.xdist_group("paper-like")


def test_wilson_interval_matches_the_textbook_values():
    # Wilson (1927): p = 0.5 of n = 10 gives [0.2366, 0.7634]; 0 of 20 gives [0, z^2 / (n + z^2)].
    assert wilson_interval(0.5, 10) == pytest.approx((0.236593, 0.763407), abs=1e-6)
    assert wilson_interval(0.0, 20) == pytest.approx((0.0, 1.959964**2 / (20 + 1.959964**2)), abs=1e-6)
    assert all(math.isnan(v) for v in wilson_interval(0.5, 0))


def test_kish_effective_n():
    assert kish_effective_n(np.ones(40)) == pytest.approx(40)
    assert kish_effective_n(np.array([1.0, 1.0, 1.0, 9.0])) == pytest.approx(144 / 84)


def test_weighted_share_uses_the_weights_and_kish_n():
    mask = np.array([True, False, False, False])
    weights = np.array([3.0, 1.0, 1.0, 1.0])
    s = share(mask, weights)
    assert (s.count, s.n, s.pct, s.weighted_pct) == (1, 4, 25.0, 50.0)
    lo, hi = wilson_interval(0.5, kish_effective_n(weights))
    assert (s.weighted_lo_pct, s.weighted_hi_pct) == pytest.approx((100 * lo, 100 * hi))


def test_the_study_has_every_table_of_the_paper(paper_like):
    tables = paper_like.tables()
    assert list(tables) == ["overall", "causes_v2x", "causes_two_stage", "aeb_friction", "other_configurations"]
    overall = tables["overall"]
    assert overall.rows == ["1V", "1R/1V"]
    assert overall.columns == [
        "AEB", "V2X partial brake, 2 s", "V2X partial brake, 1.5 s", "V2X partial brake, 1.25 s",
        "2-stage brake, 2 s", "2-stage brake, 1.5 s", "2-stage brake, 1.25 s",
    ]  # fmt: skip
    assert tables["causes_v2x"].rows == ["2 s", "1.5 s", "1.25 s"]
    two_stage = tables["causes_two_stage"]
    assert two_stage.columns[-2:] == ["other", AVOIDED] and 1 <= len(two_stage.columns) - 2 <= TWO_STAGE_PAIRS
    assert tables["aeb_friction"].rows == ["UF/TTE", "KF"]
    assert tables["other_configurations"].rows == [
        "AEB 1R/1V (known friction, no TTE)", "AEB 1R/1V (aeb.ttc_threshold_s=1, onboard.delay_s=0.25)",
    ]  # fmt: skip


def test_overall_cells_are_the_avoided_share_of_each_configuration(paper_like):
    outcomes = paper_like.outcomes
    frame = paper_like.tables()["overall"].frame
    cell = frame[(frame["row"] == "1R/1V") & (frame["column"] == "2-stage brake, 1.5 s")].iloc[0]
    rows = outcomes[(outcomes["label"] == "2-stage brake 1R/1V, V2X TTC 1.5 s")]
    assert cell["count"] == rows["avoided"].sum() and cell["n"] == len(rows) == 24
    assert cell["pct"] == pytest.approx(100 * rows["avoided"].mean())
    assert cell["lo_pct"] <= cell["pct"] <= cell["hi_pct"]


@pytest.mark.parametrize("weighted", [False, True])
def test_the_shares_of_each_cause_table_add_up_to_100(paper_like, weighted):
    outcomes = paper_like.outcomes.copy()
    # Uneven weights, so that the weighted shares differ from the unweighted ones.
    outcomes["weight"] = 1.0 + (outcomes["case_index"] % 5).to_numpy()
    tables = paper_tables(outcomes)
    column = "weighted_pct" if weighted else "pct"
    for name in ("causes_v2x", "causes_two_stage", "aeb_friction"):
        frame = tables[name].frame
        sums = frame[frame["kind"] == "share"].groupby("row")[column].sum()
        assert sums.to_numpy() == pytest.approx(100.0), name
        assert len(sums) == len(tables[name].rows)
    assert not np.allclose(tables["causes_v2x"].frame["pct"], tables["causes_v2x"].frame["weighted_pct"])


def test_friction_overlaps_are_part_of_friction(paper_like):
    frame = paper_like.tables()["aeb_friction"].frame.set_index(["row", "column"])
    for row in ("UF/TTE", "KF"):
        assert frame.loc[(row, "Fri & Ste"), "count"] <= frame.loc[(row, "Fri"), "count"]
        assert frame.loc[(row, "Fri & Opp a"), "count"] <= frame.loc[(row, "Fri"), "count"]
    # Known friction: the AEB plans with mu g, so Friction is never the cause; no TTE: never TTE.
    assert frame.loc[("KF", "Fri"), "count"] == 0 and frame.loc[("KF", "TTE"), "count"] == 0


def test_cause_table_counts_match_the_cause_column(paper_like):
    outcomes = paper_like.outcomes
    frame = paper_like.tables()["causes_v2x"].frame
    rows = outcomes[outcomes["label"] == "V2X partial brake 1R/1V, V2X TTC 1.25 s"]
    counts = rows["cause"].value_counts()  # cause keys; the tables show their labels
    assert str(rows["cause"].dtype) == "category" and set(rows["cause"].dropna()) <= set(CAUSE_LABELS)
    for key, label in CAUSE_LABELS.items():
        assert label in CAUSE_COLUMNS
        cell = frame[(frame["row"] == "1.25 s") & (frame["column"] == label)].iloc[0]
        assert cell["count"] == counts.get(key, 0)


def test_tables_are_written_as_markdown_and_csv(paper_like):
    folder = paper_like.directory / "tables"
    for name, table in paper_like.tables().items():
        markdown = (folder / f"{name}.md").read_text()
        assert markdown.startswith(f"## {table.title}")
        assert "| " + " | ".join([table.row_header, *table.columns]) + " |" in markdown
        assert ("**Weighted by the case weights**" in markdown) == table.weights_matter()
        written = pd.read_csv(folder / f"{name}.csv")
        assert len(written) == len(table.frame) and {"pct", "lo_pct", "hi_pct", "weighted_pct"} <= set(written.columns)


def test_the_summary_has_one_row_per_configuration(paper_like):
    summary = pd.read_csv(paper_like.directory / "summary.csv")
    assert len(summary) == paper_like.outcomes["config"].nunique() == 16
    assert (summary["n_cases"] == 24).all()
    assert summary["avoided_pct"].tolist() == pytest.approx(paper_like.summary()["avoided_pct"].tolist())


def test_the_two_stage_table_shows_the_largest_pairs_of_the_run(paper_like):
    outcomes = paper_like.outcomes
    table = paper_like.tables()["causes_two_stage"]
    configs = table.frame["config"].unique()
    labels = pd.Series(cause_labels(outcomes[outcomes["config"].isin(configs)]))
    counts = labels[labels != ""].value_counts()
    pairs = table.columns[:-2]
    assert list(pairs) == sorted(counts.index, key=lambda c: (-counts[c], c))[: len(pairs)]
    # every pair left out is at most as frequent as the smallest one shown
    assert all(counts[c] <= counts[pairs[-1]] for c in counts.index if c not in pairs)
    other = table.frame[table.frame["column"] == "other"]
    for row in other.itertuples():
        shown = cause_labels(outcomes[outcomes["config"] == row.config])
        assert row.count == ((shown != "") & ~np.isin(shown, list(pairs))).sum()


def _table(weighted_pct: float) -> Table:
    frame = pd.DataFrame([{"row": "r", "column": "c", "kind": "share", "config": 0, "count": 50, "n": 100, "pct": 50.0,
                           "lo_pct": 40.4, "hi_pct": 59.6, "weighted_pct": weighted_pct, "weighted_lo_pct": 40.0,
                           "weighted_hi_pct": 70.0, "n_eff": 90.0}])
    return Table("t", "T", "note", frame, ["r"], ["c", "empty"], row_header="R")


def test_weighted_tables_only_where_the_weights_move_a_share_outside_its_interval():
    inside, outside = _table(55.0), _table(61.0)
    assert not inside.weights_matter() and outside.weights_matter()
    assert "Weighted by the case weights</p>" not in inside.to_html()
    assert "effective sample size 90 of 100" in inside.to_html()
    assert outside.to_html().count("<table>") == 2 and inside.to_html().count("<table>") == 1
    assert "**Weighted by the case weights**" in outside.to_markdown()


def test_columns_without_any_value_are_left_out():
    table = _table(55.0)
    assert list(table.cells().columns) == ["c"]
    assert "empty" not in table.to_html() and "empty" not in table.to_markdown()
