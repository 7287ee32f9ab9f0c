"""Figures (every file written and non-empty) and the self-contained HTML report."""

from __future__ import annotations

import html
import re
import xml.etree.ElementTree as ElementTree

import pytest

from browser_support import open_page
from precrash.report.figures import avoidance_vs_ttc, cause_bands, figure_jobs, flag_shares, impact_speed
from precrash.report.html import Section
from precrash.results import StudyResults
from precrash.vocabulary import cause_label

#: pytest-xdist (make test: --dist loadgroup): the paper-like study (study/conftest.py) and its written report are made once, on one worker.
pytestmark = pytest.mark.xdist_group("paper-like")

#: The configurations drawn here (drawing every one of the study would only take longer).
DRAWN = [
    "AEB 1R/1V", "V2X partial brake 1R/1V, V2X TTC 2 s", "2-stage brake 1R/1V, V2X TTC 2 s",
    "2-stage brake 1R/1V, V2X TTC 1.25 s", "AEB 1R/1V (known friction, no TTE)",
]  # fmt: skip


@pytest.fixture(scope="module")
def written(paper_like, tmp_path_factory):
    """Summary, tables, figures and report.html of a part of the paper-like study."""
    folder = tmp_path_factory.mktemp("written")
    outcomes = paper_like.outcomes[paper_like.outcomes["label"].isin(DRAWN)].reset_index(drop=True)
    results = StudyResults(outcomes, paper_like.study, paper_like.manifest, folder)
    timings = results.write_outputs()
    assert set(timings) == {"tables_s", "figures_s", "gallery_s", "report_s"}
    return results


def test_every_figure_is_written_as_png_and_svg(written):
    folder = written.directory / "figures"
    names = list(figure_jobs(written.outcomes))
    assert names[:2] == ["avoidance-vs-v2x-ttc", "impact-speed"]
    assert len(names) == 2 + len(DRAWN)
    for name in names:
        png, svg = folder / f"{name}.png", folder / f"{name}.svg"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
        assert svg.stat().st_size > 10_000
        assert ElementTree.parse(svg).getroot().tag.endswith("svg")


def test_cause_bands_are_the_primary_causes_and_stack_to_100_percent(paper_like):
    outcomes = paper_like.outcomes
    tables = paper_like.tables()
    for config, rows in outcomes.groupby("config"):
        bands = cause_bands(rows)
        assert sum(b.hi - b.lo for b in bands.bands) == pytest.approx(100.0)
        assert all(a.hi == pytest.approx(b.lo) for a, b in zip(bands.bands, bands.bands[1:]))  # no overlap
        assert bands.shares["Avoided"] == pytest.approx(100 * rows["avoided"].mean())
        # the numbers of the chart are those of the cause tables
        for table in tables.values():
            frame = table.frame[(table.frame["config"] == config) & (table.frame["kind"] == "share")]
            for cell in frame.itertuples():
                if cell.column in bands.shares and cell.column != "other":  # "other": each chart its own largest pairs
                    assert bands.shares[cell.column] == pytest.approx(cell.pct), (table.name, cell.column)


def test_flags_are_counted_in_their_own_panel(paper_like):
    rows = paper_like.outcomes[paper_like.outcomes["label"] == "AEB 1R/1V"]
    flags = flag_shares(rows)
    assert list(flags) == ["aeb"]
    assert flags["aeb"]["Ste"] == pytest.approx(100 * rows["flag_aeb_ste"].mean())
    assert cause_bands(rows).shares["Ste"] == pytest.approx(100 * (rows["cause"] == "ste").mean())
    two_stage = paper_like.outcomes[paper_like.outcomes["label"] == "2-stage brake 1R/1V, V2X TTC 2 s"]
    assert list(flag_shares(two_stage)) == ["aeb", "pb"]


def test_impact_speed_curves_differ_in_style(paper_like):
    figure = impact_speed(paper_like.outcomes)
    for axes in figure.axes:
        styles = [(line.get_linestyle(), line.get_linewidth(), line.get_color()) for line in axes.get_lines()]
        assert len(styles) >= 2 and len(set(styles)) == len(styles)


def test_every_line_of_the_avoidance_figure_has_a_band(paper_like):
    axes = avoidance_vs_ttc(paper_like.outcomes).axes[0]
    labelled = [line for line in axes.get_lines() if not line.get_label().startswith("_")]
    assert any(label.get_label().startswith("AEB") for label in labelled)
    assert len(axes.collections) == len(labelled)  # one fill_between per line, the AEB's included


def test_the_report_is_one_self_contained_page(written):
    page = (written.directory / "report.html").read_text()
    for section in ("overview", "overall", "causes", "other-configurations", "figures", "benefit", "summary", "study-file", "rejected", "manifest"):
        assert f"<section id='{section}'>" in page
    assert "id='table-causes_v2x'" in page and "id='figure-impact-speed'" in page
    images = re.findall(r"<img [^>]*src='([^']*)'", page)
    assert len(images) == 2 + len(DRAWN) + 4  # and the benefit section's four figures (one per severity, the risk curves)
    assert all(src.startswith("data:image/png;base64,") for src in images)
    assert not re.search(r"(src|href)=['\"](https?:)?//", page)
    assert "<link" not in page and "<script" not in page
    assert html.escape('label = "scanlon"') in page  # the study file


def test_the_report_takes_extra_sections_and_lists_rejected_cases(written, tmp_path):
    rejected = [{"case_id": "B7", "source": "db.mdb", "reason": "opponent is a tram"}]
    results = StudyResults(written.outcomes, written.study, {**written.manifest, "rejected": rejected}, written.directory)
    extra = Section("case-pictures", "Case pictures", "<p>pictures here</p>")
    path = results.write_report(tmp_path / "report.html", extra_sections=[extra])
    page = path.read_text()
    assert page.index("<section id='figures'>") < page.index("<section id='case-pictures'>") < page.index("<section id='summary'>")
    assert "opponent is a tram" in page and "B7" in page
    with pytest.raises(ValueError, match="used twice"):
        results.write_report(tmp_path / "again.html", extra_sections=[Section("figures", "x", "")])


def test_report_has_one_picture_per_cause_of_the_paper_figures(written):
    text = (written.directory / "report.html").read_text(encoding="utf-8")
    assert "<section id='case-pictures'>" in text
    for label in ("AEB 1R/1V", "V2X partial brake 1R/1V, V2X TTC 2 s", "2-stage brake 1R/1V, V2X TTC 2 s"):
        rows = written.outcomes[written.outcomes["label"] == label]
        causes = rows["cause"].dropna().value_counts()
        assert len(causes) > 0
        for cause in causes.index[:6]:
            assert f": {html.escape(cause_label(cause))} (" in text, (label, cause)
    pages = sorted((written.directory / "cases").glob("case-*.html"))
    assert pages and all(f'href="cases/{page.name}"' in text for page in pages)


@pytest.mark.browser
def test_report_works_in_a_browser(chromium, written, tmp_path):
    report = open_page(chromium, written.directory / "report.html")
    assert report.errors == [] and report.requests == []
    widths = report.image_widths()
    assert len(widths) > 10 and min(widths) > 0  # every figure and case picture decodes
    report.screenshot(tmp_path / "report.png")
    assert (tmp_path / "report.png").stat().st_size > 50_000
    link = report.page.locator('#case-pictures a[href^="cases/"]').first
    with report.page.expect_navigation():
        link.click()
    assert report.page.url.endswith(".html") and "/cases/case-" in report.page.url
    assert report.errors == [] and report.requests == []
    # the case page it opens is the animation: its slider moves through the frames
    before = int(report.page.input_value("#slider"))
    report.page.focus("#slider")
    report.page.keyboard.press("End")
    assert int(report.page.input_value("#slider")) > before
