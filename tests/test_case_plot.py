"""The case picture: a matplotlib Figure that shows what it should."""

from __future__ import annotations

import io
import xml.etree.ElementTree as ET

import matplotlib.colors
import matplotlib.image
import numpy as np
import pytest
import shapely

import precrash
from case_pictures import AEB, SCENERY, obstructed_caseset
from precrash.figure_files import figure_bytes, save_figure
from precrash.report.case_plot import OBSTRUCTION_COLOUR, plot_case, story_figure
from precrash.report.case_story import case_story


@pytest.fixture(scope="module")
def obstructed_story():
    return case_story(obstructed_caseset(), "B1", AEB)


@pytest.fixture(scope="module")
def obstructed_png(obstructed_story):
    figure = story_figure(obstructed_story)
    png = figure_bytes(figure, "png", dpi=figure.dpi)  # the figure's own dpi: transforms map to these pixels
    return figure, matplotlib.image.imread(io.BytesIO(png), format="png")


def _pixels_at(figure, image, points: np.ndarray) -> np.ndarray:
    """RGB of the picture at data points of the bird's-eye axes."""
    display = figure.axes[0].transData.transform(points)
    height = image.shape[0]
    cols = np.round(display[:, 0]).astype(int)
    rows = np.round(height - display[:, 1]).astype(int)
    return image[rows, cols, :3]


def _grid_inside(shape, axes, step: float = 0.5) -> np.ndarray:
    xmin, xmax = axes.get_xlim()
    ymin, ymax = axes.get_ylim()
    xs, ys = np.meshgrid(np.arange(xmin, xmax, step), np.arange(ymin, ymax, step))
    points = np.stack([xs.ravel(), ys.ravel()], axis=1)
    return points[shapely.contains_xy(shape, points[:, 0], points[:, 1])]


def _is_colour(rgb: np.ndarray, colour: str) -> np.ndarray:
    return np.all(np.abs(rgb - np.array(matplotlib.colors.to_rgb(colour))) < 0.02, axis=1)


def test_png_shows_the_obstruction_inside_its_polygon(obstructed_png, obstructed_story):
    figure, image = obstructed_png
    building = shapely.Polygon(obstructed_story.obstructions[0])
    inside = _grid_inside(building.buffer(-0.8), figure.axes[0])
    assert inside.shape[0] > 200
    share_inside = _is_colour(_pixels_at(figure, image, inside), OBSTRUCTION_COLOUR).mean()
    assert share_inside > 0.9
    # and nowhere else: the open road on the other side of the ego's path has none of it
    xmin, xmax = figure.axes[0].get_xlim()
    ymin, ymax = figure.axes[0].get_ylim()
    elsewhere = _grid_inside(shapely.box(xmin, 6.0, xmax, ymax).difference(building.buffer(1.0)), figure.axes[0])
    assert elsewhere.shape[0] > 200
    assert _is_colour(_pixels_at(figure, image, elsewhere), OBSTRUCTION_COLOUR).mean() < 0.01


def test_png_shows_the_impact_footprints(obstructed_png, obstructed_story):
    """Inside the ego's footprint at impact the pixels are tinted, not white."""
    figure, image = obstructed_png
    sig = obstructed_story.signals
    from precrash.geometry import rectangle_corners

    impact = shapely.Polygon(rectangle_corners(sig["ego_x"][-1], sig["ego_y"][-1], sig["ego_psi"][-1], *obstructed_story.ego_size))
    inside = _grid_inside(impact.buffer(-0.25), figure.axes[0], step=0.1)
    assert inside.shape[0] > 50
    white = np.all(_pixels_at(figure, image, inside) > 0.98, axis=1)
    assert white.mean() < 0.05


def test_the_picture_names_the_moments_and_the_cause(obstructed_story):
    figure = story_figure(obstructed_story)
    assert figure._suptitle.get_text() == "Case B1: crash cause Det"
    legend = [text.get_text() for text in figure.axes[1].get_legend().get_texts()]
    for moment in obstructed_story.moments:
        assert any(f"{moment.t:.2f} s" in line and moment.label in line for line in legend), moment
    assert "view obstruction" in legend and "line of sight blocked here (at a key moment)" in legend
    assert "sight while blocked, every 0.25 s" in legend
    assert any(line.startswith("onboard cone at AEB activation") for line in legend)
    bands = [label.get_text() for label in figure.axes[-1].get_yticklabels()]
    assert bands[:2] == ["onboard: sight clear", "onboard: visible"]
    assert "AEB: no time to evade" in bands and "AEB: active" in bands
    # the scenery: every polyline of the case is drawn, whole, in its set's style
    from matplotlib.collections import LineCollection

    from precrash.report.case_plot import scenery_style

    drawn = {}
    for collection in figure.axes[0].collections:
        if isinstance(collection, LineCollection):
            for segment in collection.get_segments():
                drawn[tuple(np.round(segment, 6).ravel())] = collection
    for name, lines in SCENERY.items():
        for line in lines:
            collection = drawn[tuple(np.round(np.asarray(line, dtype=float), 6).ravel())]
            assert matplotlib.colors.same_color(collection.get_edgecolor()[0], scenery_style(name)["color"])
            assert collection.get_linewidth()[0] == scenery_style(name)["linewidth"]


def test_svg_keeps_its_text_and_png_is_a_png(obstructed_story, tmp_path):
    figure = story_figure(obstructed_story)
    svg = save_figure(figure, tmp_path / "case.svg")
    root = ET.parse(svg).getroot()
    assert root.tag.endswith("svg")
    assert "Case B1: crash cause Det" in svg.read_text(encoding="utf-8")
    png = save_figure(figure, tmp_path / "case.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ValueError, match="unknown figure format"):
        figure_bytes(figure, "gif")


def test_plot_case_is_the_public_notebook_entry_point():
    assert precrash.plot_case is plot_case
    figure = precrash.plot_case("default", "SYN0004", system="aeb", sensor_set="1V")
    assert figure._suptitle.get_text() == "Case SYN0004: crash cause Fri"
    assert "sensor set 1V" in figure.axes[0].get_title()
    replay = precrash.plot_case("default", "SYN0004", system="none")
    assert len(replay.axes) == 3  # bird's-eye view, its zoom and speed: nothing else exists without a system


def test_unknown_case_is_a_clear_error():
    with pytest.raises(precrash.InputError, match="no case X999"):
        precrash.plot_case("default", "X999")


def test_the_overview_has_a_zoom_on_the_conflict_zone_a_scale_bar_and_a_north_arrow(obstructed_story):
    from matplotlib.offsetbox import AnchoredOffsetbox

    from precrash.report.case_plot import scale_length, view_limits, zoom_limits

    figure = story_figure(obstructed_story)
    overview, zoom = figure.axes[:2]
    assert zoom.get_title().startswith("conflict zone")
    ov, zl = view_limits(obstructed_story), zoom_limits(obstructed_story)
    assert zl[1] - zl[0] < ov[1] - ov[0] and zl[0] >= ov[0] - 1e-9 and zl[1] <= ov[1] + 1e-9  # inside, and closer
    for axes in (overview, zoom):
        bars = [a for a in axes.artists if isinstance(a, AnchoredOffsetbox)]
        assert len(bars) == 1
        assert any(t.get_text() == "N" for t in axes.texts)
    assert scale_length(100.0) == 20 and scale_length(12.0) == 2


@pytest.mark.parametrize("system, cone, v2x", [("aeb", True, False), ("v2x", False, True), ("two-stage", True, True)])
def test_the_legend_names_only_what_the_system_has(system, cone, v2x):
    from precrash.report.case_plot import story_of

    figure = story_figure(story_of("default", "SYN0005", system=system))
    labels = [t.get_text() for axes in figure.axes[:2] if axes.get_legend() for t in axes.get_legend().get_texts()]
    assert any(label.startswith("onboard cone") for label in labels) == cone
    assert any(label.startswith("V2X range") for label in labels) == v2x


@pytest.mark.parametrize("system", ["aeb", "v2x", "two-stage"])
def test_the_fixed_layout_cuts_nothing_and_lines_the_panels_up(system):
    """Every axes with its tick labels, labels, title and legend lies inside the picture, no two
    axes overlap, and the left edges of the overview and the time series line up."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from precrash.report.case_plot import story_of

    figure = story_figure(story_of("default", "SYN0010", system=system))
    assert figure.get_layout_engine() is None  # laid out once, by story_figure
    renderer = FigureCanvasAgg(figure).get_renderer()
    figure.draw(renderer)
    page = figure.bbox
    for axes in figure.axes:
        box = axes.get_tightbbox(renderer)
        assert page.x0 - 0.5 <= box.x0 and box.x1 <= page.x1 + 0.5 and page.y0 - 0.5 <= box.y0 and box.y1 <= page.y1 + 0.5, axes
    boxes = [axes.get_position() for axes in figure.axes]
    for i, one in enumerate(boxes):
        for other in boxes[i + 1:]:
            assert not one.overlaps(other) or min(one.x1, other.x1) - max(one.x0, other.x0) < 1e-9 or min(one.y1, other.y1) - max(one.y0, other.y0) < 1e-9
    lefts = {round(axes.get_position().x0, 9) for axes in [figure.axes[0], *figure.axes[2:]]}
    assert len(lefts) == 1
    assert all(text.get_window_extent(renderer).y1 <= page.y1 + 0.5 for text in figure.texts)  # the headline


def test_each_axis_makes_only_the_ticks_it_shows(obstructed_story):
    """Few round ticks per axis, none made outside the view (matplotlib would make and hide them)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from precrash.report.case_plot import MAP_TICK_BINS, TIME_TICK_BINS, VALUE_TICK_BINS

    figure = story_figure(obstructed_story)
    FigureCanvasAgg(figure).draw()
    overview, zoom, *series = figure.axes
    limits = [(overview.xaxis, MAP_TICK_BINS), (overview.yaxis, MAP_TICK_BINS), (zoom.xaxis, MAP_TICK_BINS), (zoom.yaxis, MAP_TICK_BINS)]
    limits += [(ax.xaxis, TIME_TICK_BINS) for ax in series] + [(ax.yaxis, VALUE_TICK_BINS) for ax in series[:-1]]
    for axis, bins in limits:
        low, high = sorted(axis.get_view_interval())
        locations = axis.get_majorticklocs()
        assert 3 <= len(locations) <= bins + 1, (axis, locations)
        assert all(low - 1e-9 * (high - low) <= t <= high + 1e-9 * (high - low) for t in locations)
        assert len(axis.majorTicks) <= bins + 1  # none made beyond the view (those made for the first layout stay)
    assert len(series[-1].yaxis.majorTicks) == len(series[-1].get_yticklabels())  # the bands: one tick per label
