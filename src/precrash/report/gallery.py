"""Pictures of the cases that matter, for the study report: one case per crash cause.

:func:`case_gallery` draws the stories that :func:`precrash.analysis.story.gallery_stories`
chose from an outcome table: for each configuration and each crash cause that occurs with it,
the picture of one case with that cause (the first in case order, most frequent cause first).
It only draws: the stories come from the engine run that made the outcomes' causes. Each picture comes back as a
:class:`GalleryItem` holding PNG or SVG bytes, ready to embed (``data_uri``, ``html``);
:func:`gallery_html` is the body of a report section holding them all, one heading per
configuration.
"""

from __future__ import annotations

import base64
import hashlib
import html
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from ..analysis.story import representatives  # noqa: F401  (docs/make_pictures.py picks with it)
from ..files import write_atomic
from ..systems.brakes import Configuration
from ..vocabulary import cause_label
from .case_story import SYSTEM_TITLES, GalleryChoice

_MIME = {"png": "image/png", "svg": "image/svg+xml"}
#: File formats the case pictures are offered in (defined here, not in :mod:`.case_plot`, which
#: imports matplotlib: the process that only hands pictures to a drawing pool does not load it).
FIGURE_FORMATS = tuple(_MIME)


@dataclass(frozen=True)
class GalleryItem:
    """One picture of the gallery.

    Attributes:
        title: e.g. "AEB, 1R1V: Det (14 crashes), case X002".
        case_id: the case drawn.
        cause: the crash cause key it stands for (the outcome table's ``cause``).
        count: how many crashes of this configuration have that cause.
        config: the configuration it was simulated with.
        image: the picture, PNG or SVG bytes.
        fmt: "png" or "svg".
        page: file name of the case's animated HTML page, relative to the report (when
            :func:`case_gallery` wrote one), else None.
    """

    title: str
    case_id: str
    cause: str
    count: int
    config: Configuration
    image: bytes
    fmt: str
    page: str | None = None

    @property
    def mime(self) -> str:
        return _MIME[self.fmt]

    @property
    def data_uri(self) -> str:
        """The picture as a ``data:`` URI for an ``<img src=...>`` (works offline)."""
        return f"data:{self.mime};base64,{base64.b64encode(self.image).decode('ascii')}"

    def html(self) -> str:
        """A ``<figure>`` with the picture inline and the title as its caption."""
        title = html.escape(self.title)
        link = f' (<a href="{html.escape(self.page)}">animated page</a>)' if self.page else ""
        return f'<figure class="case-picture"><img src="{self.data_uri}" alt="{title}" style="max-width:100%"><figcaption>{title}{link}</figcaption></figure>'


def file_slug(text: str) -> str:
    """A file-name-safe form of a title or case id."""
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-") or "case"


def page_name(config_title: str, case_id: str) -> str:
    """The file name of a case's page: safe slugs (at most 40 characters each) and a short hash
    of the exact configuration and case id, so that ids that slug alike (``X/1``, ``x 1``) or
    long ones never share a page, and no id can name a path outside the folder."""
    digest = hashlib.sha256(f"{config_title}\0{case_id}".encode("utf-8", "surrogatepass")).hexdigest()[:10]
    return f"case-{file_slug(config_title)[:40].strip('-')}-{file_slug(case_id)[:40].strip('-') or 'case'}-{digest}.html"


def configuration_title(config: Configuration) -> str:
    """System and the settings that tell configurations apart, in a few words."""
    parts = [SYSTEM_TITLES[config.system] if config.system != "two-stage" else "2-stage"]
    if config.has_aeb:
        parts.append(config.sensor_set)
    if config.has_pb:
        parts.append(f"V2X TTC {config.pb.ttc_threshold_s:g} s")
    if config.plant.friction_known:
        parts.append("friction known")
    if config.has_aeb and not config.aeb.use_tte:
        parts.append("no TTE")
    return ", ".join(parts)


def draw_picture(story, fmt: str, dpi: int, page: bool) -> tuple[bytes, bytes | None]:
    """One case's picture (``fmt`` bytes at ``dpi``) and, with ``page``, its animated page (UTF-8
    HTML); a drawing job (:mod:`precrash.report.drawing`)."""
    from ..figure_files import figure_bytes
    from .case_page import case_page
    from .case_plot import story_figure

    image = figure_bytes(story_figure(story), fmt, dpi=dpi)
    return image, case_page(story).encode("utf-8") if page else None


class PendingGallery:
    """The pictures of :func:`case_gallery`, handed to a drawer and not yet written."""

    def __init__(self, choices: Iterable[tuple[Configuration, Sequence[GalleryChoice]]], drawer, fmt: str, dpi: int, pages: bool):
        if fmt not in FIGURE_FORMATS:
            raise ValueError(f"unknown picture format {fmt!r} (known: {', '.join(FIGURE_FORMATS)})")
        self.fmt = fmt
        self._items = []
        for config, chosen in choices:
            for choice in chosen:
                case_id = choice.story.case_id
                noun = "crash" if choice.count == 1 else "crashes"
                title = f"{configuration_title(config)}: {cause_label(choice.cause)} ({choice.count} {noun}), case {case_id}"
                page = page_name(configuration_title(config), str(case_id)) if pages else None
                pending = drawer.submit(draw_picture, choice.story, fmt, dpi, pages)
                self._items.append((title, case_id, choice.cause, choice.count, config, page, pending))

    def items(self, pages_dir: str | Path | None = None) -> list[GalleryItem]:
        """The gallery's items once drawn; each case's page is written into ``pages_dir``."""
        items = []
        for title, case_id, cause, count, config, page, pending in self._items:
            image, page_html = pending.result()
            if page is not None and page_html is not None and pages_dir is not None:
                Path(pages_dir).mkdir(parents=True, exist_ok=True)
                write_atomic(Path(pages_dir) / page, page_html)
            items.append(GalleryItem(title, case_id, cause, count, config, image, self.fmt, page if pages_dir is not None else None))
        return items


def case_gallery(
    choices: Iterable[tuple[Configuration, Sequence[GalleryChoice]]],
    *,
    fmt: str = "png",
    dpi: int = 90,
    pages_dir: str | Path | None = None,
    drawer=None,
) -> list[GalleryItem]:
    """One picture per (configuration, crash cause); see the module docstring.

    Args:
        choices: per configuration, its chosen stories
            (:func:`precrash.analysis.story.gallery_stories`).
        fmt: "png" or "svg".
        dpi: resolution of PNG pictures.
        pages_dir: also write each case's animated HTML page into this folder (next to the
            report), named by :func:`page_name`; the items link to them.
        drawer: a :class:`~precrash.report.drawing.Drawer` to draw in (default: this process).
    """
    if drawer is None:
        from .drawing import Drawer

        with Drawer(1) as inline:
            return PendingGallery(choices, inline, fmt, dpi, pages_dir is not None).items(pages_dir)
    return PendingGallery(choices, drawer, fmt, dpi, pages_dir is not None).items(pages_dir)


def gallery_html(items: Sequence[GalleryItem], heading_level: int = 3) -> str:
    """HTML of all pictures, grouped under one heading per configuration (in the items' order)."""
    if not items:
        return "<p>No crash to show: every case was avoided.</p>"
    parts: list[str] = []
    current = None
    for item in items:
        heading = configuration_title(item.config)
        if heading != current:
            parts.append(f"<h{heading_level}>{html.escape(heading)}</h{heading_level}>")
            current = heading
        parts.append(item.html())
    return "\n".join(parts)
