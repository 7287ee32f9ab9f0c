"""Raw tables of a PCM database, from whatever container holds them.

A GIDAS Pre-Crash-Matrix database is a set of relational tables. This module reads them, as
they are, from the containers they arrive in, into :class:`RawTable` objects (column names and
raw values, nothing interpreted yet); :mod:`precrash.cases.pcm` makes cases of them.

Containers:

- a Microsoft Access database (``.mdb`` Jet3/Jet4, ``.accdb`` ACE), read without Microsoft
  software: with mdbtools (``mdb-export``) when it is installed (0.05 s against 0.39 s for the
  38 259 values of the PCM 5.0 fixture), else with the pip-installed pure-Python
  ``access-parser``;
- an SQLite database (``.sqlite``, ``.sqlite3``, ``.db``), opened read-only;
- a folder of CSV files, one per table, named ``<table>.csv``, as ``mdb-export`` writes them
  (comma separated, header line, text quoted, NULL as an empty field).

Table names are matched case-insensitively and kept in lower case; column names are kept in
upper case. Rows keep their stored order; :attr:`RawTable.row_number` numbers them from 1.

A damaged container is an :class:`~precrash.errors.InputError`: an Access file whose size is
not a whole number of pages (a truncated copy), a table mdbtools reports trouble with (it can
exit 0 with rows missing, so its stderr and the catalog row count are checked), any exception
of access-parser while it parses a table.
"""

from __future__ import annotations

import contextlib
import csv
import io
import logging
import shutil
import sqlite3
import subprocess
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..files import csv_line
from ..limits import check_count

#: Access back ends: ``auto`` (mdbtools when installed, else access-parser), or one of them.
ACCESS_BACKENDS = ("auto", "mdbtools", "access-parser")
#: File suffixes of the containers.
ACCESS_SUFFIXES = (".mdb", ".accdb")
SQLITE_SUFFIXES = (".sqlite", ".sqlite3", ".db")

#: Page size of an Access file by the version byte at offset 0x14 (0 = Jet3, else Jet4/ACE).
_JET3_PAGE = 2048
_JET4_PAGE = 4096
_ACCESS_MAGIC = (b"Standard Jet DB", b"Standard ACE DB")
#: Seconds one mdbtools call may take before the file counts as unreadable.
_MDBTOOLS_TIMEOUT_S = 600


@dataclass(frozen=True)
class RawTable:
    """One table as stored: column names and raw values (str, int, float, bytes or None).

    Attributes:
        name: table name, lower case.
        columns: column names, upper case, in stored order.
        values: one list of raw values per column (all of length :attr:`n_rows`).
    """

    name: str
    columns: tuple[str, ...]
    values: dict[str, list[Any]]

    @property
    def n_rows(self) -> int:
        return len(next(iter(self.values.values()))) if self.values else 0

    @staticmethod
    def row_number(index: int) -> int:
        """The 1-based row number of the row at ``index`` (for messages)."""
        return index + 1

    @classmethod
    def from_rows(cls, name: str, columns: Iterable[str], rows: Iterable[Iterable[Any]], *, file: str | None = None) -> RawTable:
        """Build a table from row tuples (each as long as ``columns``); a column name given twice
        (compared as stored: stripped, upper case) is an error naming it."""
        columns = tuple(str(c).strip().upper() for c in columns)
        _refuse_doubled(columns, name, file)
        values: dict[str, list[Any]] = {c: [] for c in columns}
        lists = [values[c] for c in columns]
        for row in rows:
            for target, value in zip(lists, row):
                target.append(value)
        return cls(name.lower(), columns, values)

    @classmethod
    def from_columns(cls, name: str, values: dict[str, list[Any]]) -> RawTable:
        """Build a table from per-column lists (columns must be of equal length)."""
        _refuse_doubled(tuple(str(k).strip().upper() for k in values), name, None)
        upper = {str(k).strip().upper(): list(v) for k, v in values.items()}
        lengths = {len(v) for v in upper.values()}
        if len(lengths) > 1:
            raise InputError(f"columns of table {name} have different lengths {sorted(lengths)}", table=name)
        return cls(name.lower(), tuple(upper), upper)


Tables = dict[str, RawTable]


def _refuse_doubled(columns: tuple[str, ...], table: str, file: str | None) -> None:
    seen: set[str] = set()
    for column in columns:
        if column in seen:
            raise InputError("the column name appears twice in the table's header", file=file, table=table.lower(), column=column)
        seen.add(column)


def container_kind(path: Path) -> str:
    """``access``, ``sqlite`` or ``csv`` for a path (raises InputError for anything else)."""
    if path.is_dir():
        return "csv"
    suffix = path.suffix.lower()
    if suffix in ACCESS_SUFFIXES:
        return "access"
    if suffix in SQLITE_SUFFIXES:
        return "sqlite"
    raise InputError(f"not a PCM container (expected {', '.join(ACCESS_SUFFIXES + SQLITE_SUFFIXES)} or a folder of CSV tables)", file=str(path))


def read_tables(path: str | Path, *, backend: str = "auto") -> Tables:
    """All tables of a PCM container, by lower-case name (see the module docstring).

    Args:
        path: the database file or CSV folder.
        backend: for Access files, one of :data:`ACCESS_BACKENDS`.
    """
    path = Path(path)
    if not path.exists():
        raise InputError("no such file or folder", file=str(path))
    kind = container_kind(path)
    if kind == "csv":
        return _read_csv_folder(path)
    if kind == "sqlite":
        return _read_sqlite(path)
    if backend not in ACCESS_BACKENDS:
        raise InputError(f"unknown Access back end {backend!r} (known: {', '.join(ACCESS_BACKENDS)})", file=str(path))
    _check_access_file(path)
    use_mdbtools = backend == "mdbtools" or (backend == "auto" and mdbtools_available())
    if backend == "mdbtools" and not mdbtools_available():
        raise InputError("mdbtools is not installed (mdb-export, mdb-tables, mdb-count not on PATH)", file=str(path))
    return _read_mdbtools(path) if use_mdbtools else _read_access_parser(path)


# -- Access --------------------------------------------------------------------------------------
def _check_access_file(path: Path) -> None:
    """Reject what is not an Access file, or is a truncated one (size not a whole page count)."""
    with path.open("rb") as handle:
        header = handle.read(0x15)
    if len(header) < 0x15 or header[4:19] not in _ACCESS_MAGIC:
        raise InputError("not a Microsoft Access database (no Jet/ACE signature)", file=str(path))
    page = _JET3_PAGE if header[0x14] == 0 else _JET4_PAGE
    size = path.stat().st_size
    if size % page:
        raise InputError(
            f"the file is truncated or damaged: {size} bytes is not a whole number of {page}-byte pages", file=str(path)
        )


def mdbtools_available() -> bool:
    """Whether the mdbtools programs precrash uses are on PATH."""
    return all(shutil.which(tool) for tool in ("mdb-tables", "mdb-export", "mdb-count"))


def _run_tool(args: list[str], path: Path, table: str | None = None) -> str:
    try:
        done = subprocess.run(args, capture_output=True, timeout=_MDBTOOLS_TIMEOUT_S, check=False)
    except (OSError, subprocess.TimeoutExpired) as error:
        raise InputError(f"{args[0]} failed: {error}", file=str(path), table=table) from None
    stderr = done.stderr.decode("utf-8", "replace").strip()
    if done.returncode != 0 or stderr:  # mdb-export can exit 0 and still drop pages: stderr says so
        message = stderr.splitlines()[0] if stderr else f"exit code {done.returncode}"
        raise InputError(f"{args[0]} cannot read it: {message}", file=str(path), table=table)
    return done.stdout.decode("utf-8", "replace")


def _read_mdbtools(path: Path) -> Tables:
    names = [n for n in _run_tool(["mdb-tables", "-1", str(path)], path).splitlines() if n.strip()]
    tables: Tables = {}
    for name in names:
        text = _run_tool(["mdb-export", str(path), name], path, name)
        table = _parse_csv_text(text, name, str(path))
        expected = _run_tool(["mdb-count", str(path), name], path, name).strip()
        if expected.isdigit() and int(expected) != table.n_rows:
            raise InputError(f"mdb-export returned {table.n_rows} of {expected} rows: the file is damaged", file=str(path), table=name)
        tables[name.lower()] = table
    return tables


class _LogRecords(logging.Handler):
    """Collects what access-parser logs: it logs, and skips, the records it cannot parse."""

    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.messages.append(record.getMessage())


def _read_access_parser(path: Path) -> Tables:
    try:
        from access_parser import AccessParser
    except ImportError as error:  # pragma: no cover - a dependency of precrash
        raise InputError(f"access-parser is not installed ({error})", file=str(path)) from None
    logger = logging.getLogger("access_parser")
    records = _LogRecords()
    saved = logger.handlers[:], logger.propagate, logger.level
    logger.handlers, logger.propagate, logger.level = [records], False, logging.WARNING
    try:
        with contextlib.redirect_stdout(io.StringIO()):  # it also prints diagnostics
            try:
                database = AccessParser(str(path))
            except Exception as error:  # noqa: BLE001 - any failure of the parser means: unreadable
                raise InputError(f"access-parser cannot open it: {type(error).__name__}: {error}", file=str(path)) from None
            _raise_logged(records, path, None)
            tables: Tables = {}
            for name in database.catalog:
                if name.startswith("MSys"):
                    continue  # Access system tables
                tables[name.lower()] = _access_parser_table(database, name, path)
                _raise_logged(records, path, name)
    finally:
        logger.handlers, logger.propagate, logger.level = saved
    return tables


def _raise_logged(records: _LogRecords, path: Path, table: str | None) -> None:
    if records.messages:
        raise InputError(f"access-parser cannot read it: {records.messages[0]}", file=str(path), table=table)


def _access_parser_table(database, name: str, path: Path) -> RawTable:
    try:
        definition = database.get_table(name)
        # parse_table() puts the variable-length columns last: take the stored order from the definition
        ordered = sorted(definition.columns.values(), key=lambda column: column.column_index)
        columns = [column.col_name_str for column in ordered]
        expected = int(definition.table_header.number_of_rows)
        parsed = database.parse_table(name)
    except Exception as error:  # noqa: BLE001
        raise InputError(f"access-parser cannot read the table: {type(error).__name__}: {error}", file=str(path), table=name) from None
    values = {column: list(parsed.get(column, [])) for column in columns}
    lengths = {len(v) for v in values.values()} or {0}
    if lengths != {expected}:
        found = ", ".join(str(n) for n in sorted(lengths))
        raise InputError(f"access-parser read {found} of {expected} rows: the file is damaged", file=str(path), table=name)
    return RawTable.from_columns(name, values)


# -- SQLite --------------------------------------------------------------------------------------
def _read_sqlite(path: Path) -> Tables:
    uri = f"{path.resolve().as_uri()}?mode=ro"
    try:
        connection = sqlite3.connect(uri, uri=True)
    except sqlite3.Error as error:
        raise InputError(f"cannot open the SQLite database: {error}", file=str(path)) from None
    try:
        names = [row[0] for row in connection.execute("SELECT name FROM sqlite_master WHERE type IN ('table', 'view') ORDER BY rowid")]
        tables: Tables = {}
        for name in names:
            if name.startswith("sqlite_"):
                continue
            quoted = '"' + name.replace('"', '""') + '"'
            cursor = connection.execute(f"SELECT * FROM {quoted}")
            columns = [d[0] for d in cursor.description]
            tables[name.lower()] = RawTable.from_rows(name, columns, cursor.fetchall(), file=str(path))
    except sqlite3.Error as error:
        raise InputError(f"not a readable SQLite database: {error}", file=str(path)) from None
    finally:
        connection.close()
    return tables


# -- CSV -----------------------------------------------------------------------------------------
def _read_csv_folder(path: Path) -> Tables:
    files = sorted(path.glob("*.csv")) + sorted(path.glob("*.CSV"))
    if not files:
        raise InputError("the folder holds no CSV tables (<table>.csv)", file=str(path))
    tables: Tables = {}
    for file in files:
        try:
            text = file.read_text(encoding="utf-8-sig")
        except (OSError, UnicodeDecodeError) as error:
            raise InputError(f"cannot read the CSV table: {error}", file=str(file)) from None
        check_count("rows", max(0, text.count("\n") - 1), "the CSV table", file=str(file))
        tables[file.stem.lower()] = _parse_csv_text(text, file.stem, str(file))
    return tables


def _parse_csv_text(text: str, name: str, file: str) -> RawTable:
    """A table from CSV text as mdb-export writes it: header line, NULL = empty field."""
    try:
        rows = list(csv.reader(io.StringIO(text, newline="")))
    except csv.Error as error:
        raise InputError(f"not valid CSV: {error}", file=file, table=name) from None
    if not rows or not any(cell.strip() for cell in rows[0]):
        raise InputError("the CSV table has no header line", file=file, table=name)
    header, body = rows[0], [row for row in rows[1:] if row]
    for index, row in enumerate(body):
        if len(row) != len(header):
            raise InputError(
                f"the row has {len(row)} fields, the header {len(header)}", file=file, table=name, row=RawTable.row_number(index),
                line=csv_line(file, RawTable.row_number(index)),
            )
    return RawTable.from_rows(name, header, ([cell if cell != "" else None for cell in row] for row in body), file=file)
