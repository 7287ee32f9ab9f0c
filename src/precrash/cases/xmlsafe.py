"""Safe XML parsing for the openPASS and OpenSCENARIO readers.

Files are parsed with ``defusedxml``: no document type definitions, no entity expansion, no
external references, nothing fetched from a network. Element tags are compared without their
namespace, so namespaced and plain files read alike.

Bounds, checked before anything is built from the file: at most :data:`MAX_XML_BYTES` per
file, :data:`MAX_DEPTH` levels of nesting, :data:`MAX_ELEMENTS` elements and
:data:`MAX_TOKEN_CHARS` characters per attribute value or text (an openPASS series of 600 s at
1 ms fits). A file beyond them is one :class:`~precrash.errors.InputError` naming it.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from xml.etree.ElementTree import Element, ParseError, TreeBuilder

import defusedxml
import defusedxml.ElementTree as SafeTree

from ..errors import InputError
from ..files import read_bounded
from ..limits import LIMITS, check_count, limit

#: Largest XML file read [bytes].
MAX_XML_BYTES = 64 * 1024**2
#: Deepest nesting of elements (OpenSCENARIO needs about 15).
MAX_DEPTH = 100
#: Most elements in one file, by default (``PRECRASH_MAX_XML_ELEMENTS``, :mod:`precrash.limits`).
MAX_ELEMENTS = LIMITS["elements"][1]
#: Longest attribute value or element text [characters].
MAX_TOKEN_CHARS = 16 * 1024**2


def parse_xml(path: str | Path) -> Element:
    """The root element of an XML file (raises InputError for a bad, unsafe or oversized file)."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_XML_BYTES:
            raise InputError(f"the XML file has {size / 1024**2:.0f} MiB; at most {MAX_XML_BYTES // 1024**2} MiB are read", file=str(path))
        return _bounded_parse(path)
    except FileNotFoundError:
        raise InputError("no such file", file=str(path)) from None
    except LookupError as error:  # an encoding Python does not know
        raise InputError(f"cannot read the XML file: {error}", file=str(path)) from None
    except (MemoryError, RecursionError) as error:
        raise InputError(f"the XML file is too large or too deeply nested to read ({type(error).__name__})", file=str(path)) from None
    except ParseError as error:
        line = error.position[0] if getattr(error, "position", None) else None
        raise InputError(f"not well-formed XML: {error}", file=str(path), line=line) from None
    except defusedxml.DefusedXmlException as error:
        raise InputError(f"unsafe XML refused (DTDs, entities and external references are not read): {error}", file=str(path)) from None
    except (OSError, UnicodeDecodeError, ValueError) as error:
        raise InputError(f"cannot read the XML file: {error}", file=str(path)) from None


class _BoundedBuilder(TreeBuilder):
    """A tree builder that refuses too deep nesting, too many elements and too long tokens."""

    def __init__(self, file: str):
        super().__init__()
        self.file, self.depth, self.count = file, 0, 0
        self.most = limit("elements")

    def start(self, tag, attrs):
        self.depth += 1
        self.count += 1
        if self.depth > MAX_DEPTH:
            raise InputError(f"elements nest more than {MAX_DEPTH} levels deep", file=self.file)
        if self.count > self.most:
            check_count("elements", self.count, "the XML file", file=self.file)
        for name, value in attrs.items():
            if len(value) > MAX_TOKEN_CHARS:
                raise InputError(f"attribute {local(name)} of <{local(tag)}> has {len(value):,} characters (at most {MAX_TOKEN_CHARS:,})", file=self.file)
        return super().start(tag, attrs)

    def end(self, tag):
        self.depth -= 1
        element = super().end(tag)
        if element.text is not None and len(element.text) > MAX_TOKEN_CHARS:
            raise InputError(f"the text of <{local(tag)}> has {len(element.text):,} characters (at most {MAX_TOKEN_CHARS:,})", file=self.file)
        return element


def _bounded_parse(path: Path) -> Element:
    """Parse the whole file in one feed (expat re-scans a long token at every chunk boundary,
    which makes a 17 MB attribute read in chunks take 30 s) with the bounds of the module."""
    data = read_bounded(path, MAX_XML_BYTES, "XML file")  # counted as read: a link to a device or a growing file stops here
    parser = SafeTree.XMLParser(target=_BoundedBuilder(str(path)), forbid_dtd=True, forbid_entities=True, forbid_external=True)
    parser.feed(data)
    return parser.close()


def local(tag: str) -> str:
    """A tag without its namespace."""
    return tag.rsplit("}", 1)[-1] if isinstance(tag, str) else ""


def children(element: Element, name: str | None = None) -> list[Element]:
    """Direct children, optionally only those with the (local) tag ``name``."""
    return [c for c in element if isinstance(c.tag, str) and (name is None or local(c.tag) == name)]


def child(element: Element, name: str) -> Element | None:
    """The first direct child with the (local) tag ``name``, or None."""
    for candidate in element:
        if isinstance(candidate.tag, str) and local(candidate.tag) == name:
            return candidate
    return None


def descendants(element: Element, name: str) -> Iterator[Element]:
    """Every element below ``element`` (itself included) with the (local) tag ``name``."""
    for candidate in element.iter():
        if isinstance(candidate.tag, str) and local(candidate.tag) == name:
            yield candidate


def path_to(element: Element | None, *names: str) -> Element | None:
    """Follow a chain of child tags; None where one is missing."""
    for name in names:
        if element is None:
            return None
        element = child(element, name)
    return element
