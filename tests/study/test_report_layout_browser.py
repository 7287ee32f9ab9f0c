"""The paper study's report on a laptop screen: no table wider than a 1366 px window."""

from __future__ import annotations

import pytest

from browser_support import open_page
from precrash.report.figures import draw_and_save, figure_jobs
from precrash.results import run_study
from precrash.study import preset
from precrash.study.model import study_from_dict

LAPTOP = (1366, 768)


@pytest.fixture(scope="module")
def paper_report(tmp_path_factory, case_store):
    """The paper preset's whole grid (23 configurations) on the first 24 default cases, its report written."""
    data = preset("paper").model_dump(mode="json")
    data["cases"] = {"source": case_store, "paper_filter": False}
    out = tmp_path_factory.mktemp("paper-report")
    results = run_study(study_from_dict(data), out=out, workers=1, progress=False, report=False)
    # the study's figures less the 23 cause charts (test_figures_report draws those)
    jobs = {n: j for n, j in figure_jobs(results.outcomes, tuple(results.parameters)).items() if not n.startswith("causes-")}
    figures = {name: draw_and_save(job, out / "figures", name) for name, job in jobs.items()}
    return results.write_report(out / "report.html", figures=figures)


@pytest.mark.browser
def test_no_table_of_the_paper_report_is_wider_than_a_laptop_window(chromium, paper_report):
    page = open_page(chromium, paper_report, viewport=LAPTOP)
    assert page.errors == [] and page.requests == []
    # open every collapsed part, so that its tables are laid out and measured too
    page.evaluate("document.querySelectorAll('details').forEach(d => d.open = true)")
    tables = page.evaluate(
        "Array.from(document.querySelectorAll('table')).map(t => {const r = t.getBoundingClientRect();"
        " return {id: t.closest('[id]').id, width: r.width, right: r.right}})"
    )
    assert len(tables) >= 6  # overall, three cause tables, other configurations, summary
    too_wide = [t for t in tables if t["width"] > LAPTOP[0] or t["right"] > LAPTOP[0]]
    assert too_wide == []
    assert page.evaluate("document.documentElement.scrollWidth") <= LAPTOP[0]
    # headers wrap instead of widening the table; no column is all empty or 'nan'
    texts = page.evaluate("Array.from(document.querySelectorAll('td')).map(td => td.textContent.trim())")
    assert "nan" not in texts
    assert page.evaluate("getComputedStyle(document.querySelector('thead th')).whiteSpace") == "normal"


@pytest.mark.browser
def test_the_summary_is_collapsible_and_the_weighted_tables_are_left_out(chromium, paper_report):
    text = paper_report.read_text(encoding="utf-8")
    summary = text[text.index("<section id='summary'>"):text.index("<section id='study-file'>")]
    assert "<details" in summary and "<summary>Show the 23 configurations</summary>" in summary
    # the default cases' weights are nearly uniform: no share moves outside its interval
    assert "Weighted by the case weights —" not in text and "weighted table is left out" in text


def _docs_study() -> dict:
    """The study file of docs/study.md (the largest study of the docs: 45 configurations)."""
    import re
    import tomllib
    from pathlib import Path

    text = (Path(__file__).parents[2] / "docs" / "study.md").read_text(encoding="utf-8")
    blocks = [tomllib.loads(b) for b in re.findall(r"```toml\n(.*?)```", text, flags=re.S)]
    return next(b for b in blocks if "sweep" in b)


@pytest.mark.browser
def test_the_largest_study_of_the_docs_fits_a_laptop_window(chromium, tmp_path, case_store):
    from precrash.report.benefit import SECTION_ID, SECTION_TITLE
    from precrash.report.html import Section

    data = _docs_study()
    data["cases"] = {"source": case_store, "case_ids": ["SYN0001", "SYN0002", "SYN0003", "SYN0004"]}
    results = run_study(study_from_dict(data), out=tmp_path / "docs-study", workers=1, progress=False, report=False)
    assert results.manifest["n_configurations"] == 45
    # every section a written report has; the figures left out (their images scale to the page)
    extra = [Section(SECTION_ID, SECTION_TITLE, ""), Section("case-pictures", "Cases, one per crash cause", "")]
    report = results.write_report(tmp_path / "report.html", figures={}, extra_sections=extra)
    page = open_page(chromium, report, viewport=LAPTOP)
    assert page.errors == [] and page.requests == []
    page.evaluate("document.querySelectorAll('details').forEach(d => d.open = true)")
    nav = page.evaluate("(() => {const r = document.querySelector('nav').getBoundingClientRect(); return {right: r.right, n: document.querySelectorAll('nav a').length}})()")
    assert nav["n"] >= 10 and nav["right"] <= LAPTOP[0]
    links = page.evaluate("Array.from(document.querySelectorAll('nav a')).map(a => a.getBoundingClientRect().right)")
    assert max(links) <= LAPTOP[0]
    assert page.evaluate("document.documentElement.scrollWidth") <= LAPTOP[0]
