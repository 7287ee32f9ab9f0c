"""precrash's own error types.

Every error that reaches a user names what is wrong and where: the file, the case, the
table, the column and the row, as far as they are known. The CLI prints ``str(error)`` on one
line and exits with code 2; it never shows a traceback for these.
"""

from __future__ import annotations

import importlib.util


class PrecrashError(Exception):
    """Base class of every error precrash raises on purpose."""


class InputError(PrecrashError):
    """Bad input data: a file, a table, a case, a value.

    The location fields are optional; those that are given are printed in a fixed order
    (file, table, case, column, row) before the message. ``row`` is the n-th data row of the
    table, counting from 1; ``line`` the line of a text file (a CSV file's row n is on line
    n + 1, after the header), shown with the row as ``row 3 (line 4)``, or alone (an XML file).
    """

    def __init__(
        self,
        message: str,
        *,
        file: str | None = None,
        table: str | None = None,
        case: str | None = None,
        column: str | None = None,
        row: int | None = None,
        line: int | None = None,
    ) -> None:
        self.message = message
        self.file = file
        self.table = table
        self.case = case
        self.column = column
        self.row = row
        self.line = line
        super().__init__(self.__str__())

    def located(self, **where: object) -> InputError:
        """A copy with further location fields filled in (those already set are kept)."""
        fields = {k: getattr(self, k) for k in ("file", "table", "case", "column", "row", "line")}
        for key, value in where.items():
            if fields.get(key) is None:
                fields[key] = value
        return type(self)(self.message, **fields)

    def __str__(self) -> str:
        parts = []
        for key in ("file", "table", "case", "column", "row"):
            value = getattr(self, key)
            if value is not None:
                parts.append(f"{key} {value}")
        if self.line is not None:
            if self.row is not None:
                parts[-1] += f" (line {self.line})"
            else:
                parts.append(f"line {self.line}")
        where = ", ".join(parts)
        return f"{where}: {self.message}" if where else self.message


class ConfigurationError(PrecrashError):
    """An unknown system, sensor set or parameter, or a parameter value out of its range."""


def require_extra(module: str, what: str, extra: str) -> None:
    """Raise a one-line :class:`ConfigurationError` naming the ``pip install`` that brings
    ``module`` when it is not installed (``what`` needs the optional extra ``extra``)."""
    if importlib.util.find_spec(module) is None:
        raise ConfigurationError(f"{what} needs the optional extra {extra!r}: pip install 'precrash[{extra}]'")


def shown(value: object) -> str:
    """A value as a message shows it: numbers plainly (numpy's scalars as Python's, a float in its
    shortest exact form: ``1.5``, ``1e-07``, ``nan``; never ``np.float64(1.5)``), text quoted."""
    if type(value).__module__ == "numpy" and hasattr(value, "item"):
        value = value.item()
    return repr(value)
