"""A matplotlib Agg canvas that draws and measures text once per process, for the report's PNGs.

Matplotlib 3.11's Agg renderer lays each text out (HarfBuzz shaping, every glyph loaded and
hinted) once to measure it and again to draw it, and then renders the glyphs one by one in
Python: about 0.1 ms per character at the report's sizes, the largest single cost of a case
picture (tick labels, legends, band labels). The pictures and figures of one run repeat most of
their texts, so :class:`TextCacheCanvas` keeps, for this process,

- each text's extent (width, height, descent [px]) by (font, size, dpi, hinting, text), and
- each text's rendered bitmap (the whole line, drawn by FreeType in one pass) and its offset,

and places the bitmap at the pixel nearest to where matplotlib would start the line (the glyph
shapes are FreeType's, with the same font, size and hinting; a text may sit a pixel from where
matplotlib's own renderer puts it, which places each glyph to a 64th of a pixel). Rotated
text, mathtext and texts with font features or a language set are drawn by matplotlib as usual.

The font object (matplotlib's cached FT2Font of the text's font files and their fallbacks) is
part of each key, so a change of font settings in the same process is never served from the cache.
"""

from __future__ import annotations

import functools

import numpy as np
from matplotlib.backends import _backend_agg
from matplotlib.backends.backend_agg import FigureCanvasAgg, RendererAgg, get_hinting_flag

#: Whether this matplotlib has the renderer internals the cache draws with (3.11 has; the
#: declared lowest, 3.9, too). Where it has not, :mod:`precrash.figure_files` keeps matplotlib's canvas.
AVAILABLE = hasattr(RendererAgg, "_prepare_font") and hasattr(getattr(_backend_agg, "RendererAgg", None), "draw_text_image")

#: Texts whose extents and bitmaps are kept (each bitmap a few kB at most).
CACHE_SIZE = 4096


@functools.lru_cache(maxsize=CACHE_SIZE)
def _extent(font, text: str, size_pt: float, dpi: float, flags) -> tuple[float, float, float]:
    """(width, height, descent) [px] of one unrotated line of ``text``."""
    font.clear()
    font.set_size(size_pt, dpi)
    font.set_text(text, 0.0, flags=flags)
    width, height = font.get_width_height()
    return width / 64.0, height / 64.0, font.get_descent() / 64.0


@functools.lru_cache(maxsize=CACHE_SIZE)
def _bitmap(font, text: str, size_pt: float, dpi: float, flags, antialiased: bool) -> tuple[np.ndarray, float, float, float]:
    """(bitmap (rows, columns) of coverage 0-255, its left and top offsets from the pen [px],
    the line's descent [px]) of one unrotated line of ``text``; the bitmap is shared by every
    draw of the text (Agg only reads it)."""
    font.clear()
    font.set_size(size_pt, dpi)
    font.set_text(text, 0.0, flags=flags)
    font.draw_glyphs_to_bitmap(antialiased=antialiased)
    left, top = font.get_bitmap_offset()
    image = np.array(font.get_image(), dtype=np.uint8, copy=True)
    return image, left / 64.0, top / 64.0, font.get_descent() / 64.0


def _plain(ismath, mtext) -> bool:
    """Whether a text is drawn from the cache: no mathtext, no font features or language."""
    if ismath:
        return False
    return mtext is None or not (mtext.get_fontfeatures() or mtext.get_language())


class TextCacheRenderer(RendererAgg):
    """:class:`RendererAgg` whose plain text extents and bitmaps come from this process's cache."""

    def get_text_width_height_descent(self, s, prop, ismath):
        if ismath:
            return super().get_text_width_height_descent(s, prop, ismath)
        font = self._prepare_font(prop)
        return _extent(font, s, float(prop.get_size_in_points()), float(self.dpi), get_hinting_flag())

    def draw_text(self, gc, x, y, s, prop, angle, ismath=False, mtext=None):
        if angle != 0 or not _plain(ismath, mtext):
            return super().draw_text(gc, x, y, s, prop, angle, ismath=ismath, mtext=mtext)
        font = self._prepare_font(prop)
        image, left, top, descent = _bitmap(font, s, float(prop.get_size_in_points()), float(self.dpi), get_hinting_flag(),
                                            bool(gc.get_antialiased()))
        if image.size == 0:
            return None
        # (x, y): the start of the line's baseline, y downwards; Agg takes the bitmap's left
        # column and the row below its bottom (the bitmap's top lies ``top`` above the pen,
        # whose line is ``descent`` deep)
        self._renderer.draw_text_image(image, round(x + left), round(y + top + descent) + 1, 0.0, gc)
        return None


class TextCacheCanvas(FigureCanvasAgg):
    """:class:`FigureCanvasAgg` that draws with a :class:`TextCacheRenderer`."""

    def get_renderer(self):
        width, height = self.get_width_height(physical=True)
        key = width, height, self.figure.dpi
        if getattr(self, "_lastKey", None) != key:
            self.renderer = TextCacheRenderer(width, height, self.figure.dpi)
            self._lastKey = key
        return self.renderer
