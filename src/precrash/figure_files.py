"""Writing matplotlib figures, reproducibly: the same figure gives the same bytes.

The one place that turns a figure into PNG, SVG or PDF bytes or files (case-set plots, case
pictures, the Euro NCAP grids, the study's figures). No timestamps or software versions are
written into the files, and SVG element ids are drawn from a fixed salt. PNGs (and the layout
engine's measurements) are made on an Agg canvas that draws and measures each text once per
process (:mod:`precrash.agg_text`).
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: File formats :func:`save_figure` and :func:`figure_bytes` write.
FORMATS = ("png", "svg", "pdf")
#: Metadata left out of each format (None removes a key matplotlib would write).
_METADATA = {"png": {"Software": None}, "svg": {"Date": None, "Creator": None}, "pdf": {"CreationDate": None, "Creator": None}}
#: zlib level of PNG files: 3 encodes the report's figures and pictures in about 60 % of the time
#: of Pillow's default 6, for files about 9 % larger (the same pixels).
PNG_COMPRESS_LEVEL = 3


def new_figure(**options: Any) -> Figure:
    """A matplotlib ``Figure(**options)`` (``figsize`` in inches). matplotlib's figure machinery
    is imported here, on first use, so that a process that only hands figures to a drawing pool
    (the study's main process) does not load it (about 0.4 s)."""
    from matplotlib.figure import Figure

    return Figure(**options)


def figure_bytes(figure: Figure, fmt: str = "png", dpi: int = 110, *, salt: str = "precrash", svg_text: bool = True) -> bytes:
    """The figure encoded as ``fmt`` (png, svg or pdf) at ``dpi`` [dots per inch].

    ``salt`` seeds the SVG element ids; with ``svg_text`` an SVG keeps its text as text
    (searchable, drawn in the viewer's fonts), else text is drawn as paths (looks the same
    everywhere). Raises ValueError for another format.
    """
    import matplotlib

    if fmt not in FORMATS:
        raise ValueError(f"unknown figure format {fmt!r} (known: {', '.join(FORMATS)})")
    buffer = io.BytesIO()
    with matplotlib.rc_context({"svg.fonttype": "none" if svg_text else "path", "svg.hashsalt": salt}):
        if fmt == "png":
            _text_cache_canvas(figure)
            figure.savefig(buffer, format=fmt, dpi=dpi, metadata=_METADATA[fmt], pil_kwargs={"compress_level": PNG_COMPRESS_LEVEL})
        else:
            figure.savefig(buffer, format=fmt, dpi=dpi, metadata=_METADATA[fmt])
    return buffer.getvalue()


def _text_cache_canvas(figure: Figure) -> None:
    """Give the figure an Agg canvas that draws its texts from the process's cache
    (:mod:`precrash.agg_text`), unless it has one already."""
    from .agg_text import AVAILABLE, TextCacheCanvas

    if AVAILABLE and not isinstance(figure.canvas, TextCacheCanvas):
        TextCacheCanvas(figure)


def save_figure(figure: Figure, path: str | Path, dpi: int = 110, *, salt: str = "precrash", svg_text: bool = True) -> Path:
    """Write the figure to ``path`` (folders made as needed); the format comes from its suffix
    (.png, .svg or .pdf). Options as :func:`figure_bytes`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(figure_bytes(figure, path.suffix.lower().lstrip("."), dpi=dpi, salt=salt, svg_text=svg_text))
    return path


def figure_formats_bytes(figure: Figure, name: str, formats: Sequence[str] = ("png", "svg"), dpi: int = 200, *,
                         svg_text: bool = False) -> dict[str, bytes]:
    """The figure encoded in each format (options as :func:`figure_bytes`, SVG ids salted by ``name``).

    A figure with a layout engine is laid out once, at ``dpi``, before the first format, and then
    drawn once per format without an engine. (Saved with an engine, even a placeholder one,
    matplotlib draws the whole figure once more before each format only to find the layout.)
    """
    lay_out_once(figure, dpi)
    return {fmt: figure_bytes(figure, fmt, dpi=dpi, salt=name, svg_text=svg_text) for fmt in formats}


def lay_out_once(figure: Figure, dpi: float) -> None:
    """Run the figure's layout engine (if any) now, for a raster of ``dpi`` dots per inch, and
    remove it: the axes keep the positions it found, and saving draws the figure only once.

    The engine runs on the Agg renderer at ``dpi``, as matplotlib's own pass before a PNG of
    that resolution does, so the layout (and a PNG's pixels) are the same as when the figure is
    saved with its engine.
    """
    import matplotlib

    engine = figure.get_layout_engine()
    if engine is None:
        return
    if figure.axes and type(engine).__name__ != "PlaceHolderLayoutEngine":
        _text_cache_canvas(figure)
        figure.dpi = dpi
        try:
            engine.execute(figure)
        except ValueError:  # as Figure.draw does: a layout that cannot be found leaves the axes where they are
            pass
    with matplotlib.rc_context({"figure.autolayout": False, "figure.constrained_layout.use": False}):
        figure.set_layout_engine(None)


def save_figure_formats(figure: Figure, directory: str | Path, name: str, formats: Sequence[str] = ("png", "svg"),
                        dpi: int = 200, *, svg_text: bool = False) -> list[Path]:
    """Write ``NAME.<format>`` for each format into ``directory``; SVG ids salted by ``name``
    (see :func:`figure_formats_bytes`)."""
    paths = []
    for fmt, data in figure_formats_bytes(figure, name, formats, dpi, svg_text=svg_text).items():
        path = Path(directory) / f"{name}.{fmt}"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)
        paths.append(path)
    return paths
