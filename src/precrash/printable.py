"""Text from input files made safe for where it is shown: a terminal line, an XML picture.

Case ids, participant names and values come from files a user may not have written. Printed
raw, an id such as ``"\\x1b]0;T\\x07\\x1b[2J"`` retitles and clears the terminal; drawn into an SVG,
a control character makes a file no XML parser accepts. :func:`printable` writes every control
character (C0, DEL, C1) and every unpaired surrogate as its Python escape (``\\x1b``), and
:func:`capped` shortens a line to a bounded length, saying how long it was.
"""

from __future__ import annotations

import re

#: Longest error or warning line the command line prints [characters].
MAX_LINE_CHARS = 2000

_UNSAFE = re.compile("[\x00-\x09\x0b-\x1f\x7f-\x9f\ud800-\udfff\ufffe\uffff]")
_UNSAFE_OR_BREAK = re.compile("[\x00-\x1f\x7f-\x9f\ud800-\udfff\ufffe\uffff]")


def _escape(match: re.Match) -> str:
    code = ord(match.group())
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}"


def printable(text: object, *, lines: bool = False) -> str:
    """``text`` with its control characters escaped (``\\x1b``), tabs and line breaks included;
    with ``lines`` (a text of several lines meant as such) the line breaks are kept."""
    return (_UNSAFE if lines else _UNSAFE_OR_BREAK).sub(_escape, str(text))


def capped(text: str, limit: int = MAX_LINE_CHARS) -> str:
    """``text`` cut to ``limit`` characters, with how many there were."""
    if len(text) <= limit:
        return text
    return f"{text[:limit]}... ({len(text):,} characters in all)"
