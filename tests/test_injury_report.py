"""The report's benefit section: the table, the baseline, the files and the case-set statement."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import precrash
from precrash.report.benefit import (
    MADE_BASELINE,
    MEASURE,
    benefit_runs,
    benefit_table,
    display_table,
    masses_note,
    write_benefit,
)
from precrash.study.model import study_from_dict

IDS = [f"SYN{i:04d}" for i in range(1, 61)]


def study(systems, source="default"):
    return study_from_dict({"name": "benefit", "cases": {"source": source, "case_ids": IDS},
                            "sweep": [{"label": "overall", "systems": systems, "v2x_ttc_s": [2.0]}]})


@pytest.fixture(scope="module")
def with_none():
    return precrash.run_study(study(["none", "aeb", "two-stage"]), workers=1, progress=False, report=False)


@pytest.fixture(scope="module")
def without_none():
    return precrash.run_study(study(["aeb", "two-stage"]), workers=1, progress=False, report=False)


def test_the_baseline_is_the_none_run_whether_the_study_has_one_or_not(with_none, without_none):
    runs, baseline, how = benefit_runs(with_none)
    assert "study's configuration" in how
    assert (runs.loc[runs["config"] == baseline, "system"].astype(str) == "none").all()
    made_runs, made, made_how = benefit_runs(without_none)
    assert made == MADE_BASELINE and "made for this section" in made_how
    a = benefit_table(runs, baseline, n_boot=300, seed=5)
    b = benefit_table(made_runs, made, n_boot=300, seed=5)
    # the same cases without a system: the same baseline counts
    assert a.iloc[0][f"{MEASURE}_with"] == pytest.approx(b.iloc[0][f"{MEASURE}_with"], rel=1e-12)
    assert a.iloc[0][f"{MEASURE}_spared"] == 0 and a.iloc[0]["avoided_share"] == 0
    # the AEB rows agree too (the same runs, the same seeded resamples)
    row_a = a[a["system"] == "aeb"].iloc[0]
    row_b = b[b["system"] == "aeb"].iloc[0]
    for column in (f"{MEASURE}_spared", f"{MEASURE}_spared_lo", "avoided_share_hi"):
        assert row_a[column] == pytest.approx(row_b[column], rel=1e-12), column


def test_the_table_counts_persons_a_year_with_intervals(with_none):
    runs, baseline, _ = benefit_runs(with_none)
    table = benefit_table(runs, baseline, n_boot=400, seed=7)
    assert table.iloc[0]["config"] == baseline and len(table) == 3
    weights = runs[runs["config"] == baseline]["weight"].to_numpy()
    assert table.iloc[0]["weight_total"] == pytest.approx(weights.sum())
    for row in table.iloc[1:].itertuples(index=False):
        d = row._asdict()
        assert d[f"{MEASURE}_spared"] == pytest.approx(d[f"{MEASURE}_without"] - d[f"{MEASURE}_with"])
        assert d[f"{MEASURE}_spared_lo"] <= d[f"{MEASURE}_spared"] <= d[f"{MEASURE}_spared_hi"]
        assert d["avoided_share_lo"] <= d["avoided_share"] <= d["avoided_share_hi"]
        assert d["avoided_per_year"] == pytest.approx(d["avoided_share"] * d["weight_total"])
    shown = display_table(table, baseline)
    assert shown.iloc[0]["#"] == "baseline" and shown.iloc[0]["Deaths spared / year (95 %)"] == "–"
    assert "(" in shown.iloc[1]["Deaths spared / year (95 %)"]
    # the 2-stage cascade spares at least the AEB's share here (it contains an AEB)
    by_system = table.set_index("system")
    assert by_system.loc["two-stage", f"{MEASURE}_spared"] >= by_system.loc["aeb", f"{MEASURE}_spared"] - 1e-9
    assert np.isnan(by_system.loc["aeb", "killed_cyclist_spared"])  # no function: not a number


def test_the_files_and_the_section_say_which_case_set(with_none, tmp_path):
    section = write_benefit(with_none, tmp_path / "benefit", n_boot=200)
    names = {p.name for p in (tmp_path / "benefit").iterdir()}
    assert {"benefit.csv", "benefit.md", "benefit-per-year.png", "benefit-per-year.svg", "risk-curves.png",
            "risk-curves.svg", "section.html"} <= names
    body = section.read_text(encoding="utf-8")
    assert "not GIDAS" in body and "<code>default</code>" in body
    assert "Joksch 1993" in body and "MAIS2+" in body  # what is counted and what is not
    assert "Masses: every case&#x27;s own (drawn from the documented car-fleet" in body  # the default set's drawn masses
    table = pd.read_csv(tmp_path / "benefit" / "benefit.csv")
    assert table["system"].iloc[0] == "none" and table[f"{MEASURE}_spared"].iloc[0] == 0
    assert f"{MEASURE}_spared_hi" in table and len(table) == 3


def test_the_report_has_the_benefit_section(with_none, tmp_path):
    with_none.write_outputs(tmp_path, gallery=False)
    page = (tmp_path / "report.html").read_text(encoding="utf-8")
    assert "id='benefit'" in page and "not GIDAS" in page
    assert (tmp_path / "tables" / "benefit" / "benefit.csv").is_file()


def test_the_masses_note_counts_the_cases_that_used_a_default(with_none):
    runs, baseline, _ = benefit_runs(with_none)
    assert masses_note(runs, baseline, "default").startswith("Masses: every case's own (drawn")
    flagged = runs.copy()
    first = flagged.index[flagged["config"] == baseline][:7]
    flagged.loc[first, "mass_defaulted"] = True
    note = masses_note(flagged, baseline, "pcm.csv")
    assert note.startswith("Masses: 53 of 60 cases give both (given by the case source); 7 use the documented default")


@pytest.mark.usefixtures("drawing_cache_off")
def test_the_drawing_pool_writes_the_same_benefit_files(with_none, tmp_path):
    """The report writer draws the benefit figures in its pool: the same files as drawn here."""
    from precrash.report.benefit import finish_benefit, submit_benefit
    from precrash.report.drawing import Drawer

    write_benefit(with_none, tmp_path / "here", n_boot=200)
    with Drawer(2) as pool:
        pending = submit_benefit(with_none, pool, n_boot=200)
        finish_benefit(pending, tmp_path / "pool")
    here = sorted(p.name for p in (tmp_path / "here").iterdir())
    assert here == sorted(p.name for p in (tmp_path / "pool").iterdir()) and "risk-curves.svg" in here
    for name in here:
        assert (tmp_path / "here" / name).read_bytes() == (tmp_path / "pool" / name).read_bytes(), name
