"""Limits on how much one load reads, each configurable by an environment variable.

A limit is checked by counting before the data are parsed where the format allows it (lines of a
CSV file, rows in a Parquet footer), so a file beyond it costs a scan, not the memory of its
parse. The error names the file, the count, the limit and the variable that raises it.

=================  ======================  ==========  ==========================================
limit              variable                default     what it counts
=================  ======================  ==========  ==========================================
rows               ``PRECRASH_MAX_ROWS``   2,000,000   data rows of one table (trajectory tables,
                                                       PCM CSV tables)
cases              ``PRECRASH_MAX_CASES``  100,000     cases of one source
elements           ``PRECRASH_MAX_XML_``   1,000,000   elements of one XML file (OpenSCENARIO,
                   ``ELEMENTS``                        openPASS): about 330,000 trajectory points,
                                                       which parse in at most about 1 GB
=================  ======================  ==========  ==========================================
"""

from __future__ import annotations

import os

from .errors import ConfigurationError, InputError

#: limit -> (environment variable, default).
LIMITS: dict[str, tuple[str, int]] = {"rows": ("PRECRASH_MAX_ROWS", 2_000_000), "cases": ("PRECRASH_MAX_CASES", 100_000),
                                      "elements": ("PRECRASH_MAX_XML_ELEMENTS", 1_000_000)}


def limit(name: str) -> int:
    """The limit ``name`` (its environment variable, else its default)."""
    variable, default = LIMITS[name]
    raw = os.environ.get(variable)
    if raw is None or not raw.strip():
        return default
    try:
        value = int(raw.strip().replace("_", ""))
    except ValueError:
        value = 0
    if value < 1:
        raise ConfigurationError(f"{variable} must be a positive integer, got {raw[:40]!r}")
    return value


def check_count(name: str, count: int, what: str, **where) -> None:
    """Raise :class:`InputError` (located by ``where``) when ``count`` is over the limit ``name``."""
    most = limit(name)
    if count > most:
        raise InputError(f"{what} has {count:,} {name}; at most {most:,} are read (set {LIMITS[name][0]} to raise the limit)", **where)


def count_lines(path, block: int = 1 << 20) -> int:
    """Line breaks in a file, counted in blocks (constant memory)."""
    lines = 0
    with open(path, "rb") as stream:
        while chunk := stream.read(block):
            lines += chunk.count(b"\n")
    return lines
