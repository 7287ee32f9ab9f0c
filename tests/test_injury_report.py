"""The report's benefit section: the table, the baseline, the files and the case-set statement."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import precrash
from precrash.report.benefit import (
    DEFAULT_SET,
    FIGURES,
    MADE_BASELINE,
    benefit_runs,
    benefit_table,
    display_table,
    masses_note,
    write_benefit,
)
from precrash.report.tables import rounded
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


def _row(table, system, severity="fatal", population="car_occupant"):
    return table[(table["system"] == system) & (table["severity"] == severity) & (table["population"] == population)].iloc[0]


def test_the_baseline_is_the_none_run_whether_the_study_has_one_or_not(with_none, without_none):
    runs, baseline, how = benefit_runs(with_none)
    assert "study's configuration" in how
    assert (runs.loc[runs["config"] == baseline, "system"].astype(str) == "none").all()
    made_runs, made, made_how = benefit_runs(without_none)
    assert made == MADE_BASELINE and "made for this section" in made_how
    a = benefit_table(runs, baseline, n_boot=300, seed=5)
    b = benefit_table(made_runs, made, n_boot=300, seed=5)
    # the same cases without a system: the same baseline counts
    for severity in ("MAIS2+", "MAIS3+", "fatal"):
        assert _row(a, "none", severity)["persons_with"] == pytest.approx(_row(b, "none", severity)["persons_with"], rel=1e-12)
    assert _row(a, "none")["spared"] == 0 and _row(a, "none")["avoided_share"] == 0
    # the AEB rows agree too (the same runs, the same seeded resamples)
    for column in ("spared", "spared_lo", "spared_avoided_hi", "avoided_share_hi"):
        assert _row(a, "aeb")[column] == pytest.approx(_row(b, "aeb")[column], rel=1e-12), column


def test_the_table_counts_persons_a_year_with_intervals(with_none):
    runs, baseline, _ = benefit_runs(with_none)
    table = benefit_table(runs, baseline, n_boot=400, seed=7)
    assert len(table) == 3 * 3 * 2 and table.iloc[0]["config"] == baseline
    assert (table["case_set"] == DEFAULT_SET).all()
    weights = runs[runs["config"] == baseline]["weight"].to_numpy()
    assert table["weight_total"].to_numpy() == pytest.approx(weights.sum())
    for d in table[table["config"] != baseline].to_dict("records"):
        assert d["avoided_share_lo"] <= d["avoided_share"] <= d["avoided_share_hi"]
        assert d["avoided_per_year"] == pytest.approx(d["avoided_share"] * d["weight_total"])
        if d["population"] == "cyclist" and d["severity"] != "fatal":
            assert np.isnan(d["spared"]) and d["functions"] == "no function registered"
            continue
        assert d["spared"] == pytest.approx(d["persons_without"] - d["persons_with"])
        assert d["spared"] == pytest.approx(d["spared_avoided"] + d["spared_mitigated"])
        assert d["spared"] <= d["persons_without"]
        for column in ("persons_with", "spared", "spared_avoided", "spared_mitigated"):
            assert d[f"{column}_lo"] <= d[column] <= d[f"{column}_hi"], column
    assert "all crash modes (no side curve registered)" in _row(table, "aeb")["functions"]
    assert "conservative stand-in" in _row(table, "aeb", population="cyclist")["functions"]
    for severity in ("MAIS2+", "MAIS3+", "fatal"):
        shown = display_table(table, baseline, severity)
        assert shown.iloc[0]["#"] == "baseline" and len(shown) == 3
        spared = "Car occupants: spared / year (95 %)"
        assert shown.iloc[0][spared] == "–" and "(" in shown.iloc[1][spared]
        assert any(DEFAULT_SET in c for c in shown.columns)
    # the 2-stage cascade spares at least the AEB's share here (it contains an AEB)
    assert _row(table, "two-stage")["spared"] >= _row(table, "aeb")["spared"] - 1e-9


def test_the_files_and_the_section_say_which_case_set(with_none, tmp_path):
    section = write_benefit(with_none, tmp_path / "benefit", n_boot=200)
    names = {p.name for p in (tmp_path / "benefit").iterdir()}
    assert {"benefit.csv", "benefit.parquet", "benefit.md", "section.html"} <= names
    assert {f"{f}.{e}" for f in FIGURES for e in ("png", "svg")} <= names and len(FIGURES) == 4
    body = section.read_text(encoding="utf-8")
    assert "not GIDAS" in body and "<code>default</code>" in body
    for text in ("Wang 2022", "Rosén and Sander 2009", "MAIS2+", "MAIS3+", "all crash modes (no side curve registered)",
                 "public implementations of Rosén and Sander (2009), Wang (2022)",
                 "as quoted by public implementations"):
        assert text in body or html_escaped(text) in body, text
    assert "Masses: every case&#x27;s own (drawn from the documented car-fleet" in body  # the default set's drawn masses
    table = pd.read_csv(tmp_path / "benefit" / "benefit.csv")
    parquet = pd.read_parquet(tmp_path / "benefit" / "benefit.parquet")
    assert list(parquet.columns) == list(table.columns) and len(parquet) == len(table) == 18
    # the Parquet file keeps full precision; the CSV file holds each number to what it means
    np.testing.assert_array_equal(rounded(parquet)["spared"].to_numpy(float), table["spared"].to_numpy(float))
    assert not np.array_equal(parquet["spared"].to_numpy(float), table["spared"].to_numpy(float), equal_nan=True)
    assert table["system"].iloc[0] == "none" and table["spared"].iloc[0] == 0
    assert (parquet["case_set"] == DEFAULT_SET).all()
    markdown = (tmp_path / "benefit" / "benefit.md").read_text(encoding="utf-8")
    assert markdown.count(f"per year ({DEFAULT_SET})") == 3


def html_escaped(text: str) -> str:
    import html

    return html.escape(text)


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


def test_a_study_that_chooses_joksch_counts_deaths_with_it(with_none):
    chosen = {f"car_occupant/{i}/fatal": "joksch1993" for i in ("frontal", "near_side", "far_side", "rear")}
    data = study(["none", "aeb", "two-stage"]).resolved()
    results = precrash.run_study(study_from_dict({**data, "injury": chosen}), workers=1, progress=False, report=False)
    from precrash.injury import JOKSCH_1993

    out = results.outcomes
    car_car = (out["population_opp"].astype(str) == "car_occupant") & ~out["avoided"]
    for who in ("ego", "opp"):
        np.testing.assert_allclose(out.loc[car_car, f"risk_killed_{who}"],
                                   JOKSCH_1993(3.6 * out.loc[car_car, f"delta_v_{who}_mps"]), rtol=1e-12)
    # the other severities and the cyclists keep the registry's order: the same as the plain study
    for column in ("risk_mais3_ego", "risk_killed_opp"):
        plain = with_none.outcomes.loc[~car_car, column] if column.endswith("opp") else with_none.outcomes[column]
        mine = out.loc[~car_car, column] if column.endswith("opp") else out[column]
        np.testing.assert_array_equal(mine.to_numpy(), plain.to_numpy())
    table = results.benefit(n_boot=100)
    assert _row(table, "aeb")["functions"] == "Joksch 1993, every impact direction"
    assert _row(table, "aeb", "MAIS3+")["functions"].startswith("frontal impacts: Wang 2022, frontal")
    assert results.study.study_hash() != with_none.study.study_hash()
