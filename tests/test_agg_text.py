"""The Agg canvas that draws and measures each text once per process (precrash.agg_text)."""

from __future__ import annotations

import io

import matplotlib.image
import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg, RendererAgg
from matplotlib.figure import Figure
from matplotlib.font_manager import FontProperties

from precrash.agg_text import AVAILABLE, TextCacheCanvas, TextCacheRenderer
from precrash.figure_files import figure_bytes

TEXTS = [("Tg (5.35 s) ygj", 7.5, 0), ("speed\n[km/h]", 10, 90), ("\u2212100", 10, 0), ("Case SYN0001: crash cause Det", 13, 0),
         ("AEB: ego a \u2264 -2 m/s\u00b2", 7, 0)]


def _figure(texts=TEXTS) -> Figure:
    figure = Figure(figsize=(4.0, 3.0), dpi=90)
    for i, (text, size, angle) in enumerate(texts):
        figure.text(0.1 + 0.15 * (i % 2), 0.1 + 0.17 * i, text, fontsize=size, rotation=angle)
    return figure


def _ink(canvas_class, texts=TEXTS) -> np.ndarray:
    figure = _figure(texts)
    canvas = canvas_class(figure)
    canvas.draw()
    return 255 - np.asarray(canvas.buffer_rgba())[..., 0].astype(int)  # black text on white


def _box(ink: np.ndarray) -> tuple[int, int, int, int]:
    rows, cols = np.nonzero(ink > 40)
    return rows.min(), rows.max(), cols.min(), cols.max()


def test_the_pinned_matplotlib_has_what_the_cache_draws_with_and_pngs_use_it():
    assert AVAILABLE
    figure = _figure()
    figure_bytes(figure, "png")
    assert isinstance(figure.canvas, TextCacheCanvas)


@pytest.mark.parametrize("text, size, angle", TEXTS)
def test_each_text_is_drawn_where_and_as_matplotlib_draws_it(text, size, angle):
    own, cached = _ink(FigureCanvasAgg, [(text, size, angle)]), _ink(TextCacheCanvas, [(text, size, angle)])
    assert own.sum() > 1000
    assert np.abs(np.array(_box(own)) - np.array(_box(cached))).max() <= 2  # within two pixels
    assert abs(cached.sum() - own.sum()) < 0.03 * own.sum()  # the same glyphs: as much ink


def test_extents_are_matplotlibs():
    mine, theirs = TextCacheRenderer(100, 100, 90), RendererAgg(100, 100, 90)
    for text, size, _ in TEXTS:
        for line in text.split("\n"):
            prop = FontProperties(size=size)
            assert mine.get_text_width_height_descent(line, prop, False) == theirs.get_text_width_height_descent(line, prop, False)
    bigger = FontProperties(size=20)
    assert mine.get_text_width_height_descent("speed", bigger, False)[0] > mine.get_text_width_height_descent("speed", FontProperties(size=10), False)[0]


def test_cached_texts_give_the_same_png_every_time_and_mathtext_still_works():
    first = figure_bytes(_figure(), "png", dpi=90)
    assert figure_bytes(_figure(), "png", dpi=90) == first  # the shared bitmaps are never changed by drawing them
    figure = _figure([("$x^2 + \\mu g$", 12, 0)])
    image = matplotlib.image.imread(io.BytesIO(figure_bytes(figure, "png", dpi=90)), format="png")
    assert isinstance(figure.canvas, TextCacheCanvas)
    assert (image[..., 0] < 0.5).sum() > 50  # drawn by matplotlib's mathtext
