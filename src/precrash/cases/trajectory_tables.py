"""Cases from generic trajectory tables: CSV or Parquet, with a small mapping of units.

A trajectory-table source is a folder (or the mapping file of one) holding up to four tables,
each a ``<name>.csv`` or ``<name>.parquet`` file:

- ``cases``: ``case_id``, ``mu`` (road friction), optional ``weight`` (default 1), optional
  ``ego`` / ``opponent`` (participant names; default: the first participant of the case is
  the ego, the opponent the other one, or the first to touch the ego), any further columns
  are kept as case attributes;
- ``participants``: ``case_id``, ``participant``, ``kind`` (car, bicycle, motorcycle,
  pedestrian, truck, other), ``length``, ``width``, optional ``mass`` [kg], and
  ``ref_to_front`` (distance from the reference point forward to the front edge) unless the
  reference point is the centre;
- ``samples``: ``case_id``, ``participant``, ``t``, ``x``, ``y``, ``heading``, optional
  ``speed`` (along the heading) and ``acceleration`` (longitudinal); without them they are
  estimated from the positions (:mod:`~precrash.cases.kinematics`);
- ``obstructions`` (optional): ``case_id``, ``obstruction``, ``x``, ``y``: polygon vertices in
  row order.

The mapping file ``mapping.toml`` (optional) states units, the reference point, the largest gap,
column names and table files; where there is one, it names every unit and the reference point
(an empty or truncated one is an error listing what is missing; without a mapping file the
tables are in SI units, radians, about the centre)::

    [units]
    length = "m"            # m, cm, mm (lengths, positions, ref_to_front)
    time = "s"              # s, ms
    angle = "deg"           # rad, deg
    speed = "km/h"          # m/s, km/h, mph
    acceleration = "m/s2"   # m/s2, g
    [reference]
    point = "rear_axle"     # centre, centre_of_gravity, rear_axle, front_axle, front
    [sampling]
    max_gap_s = 0.5         # a longer step between samples rejects the case
    [tables]
    samples = "my_samples.parquet"   # file of a table, relative to the mapping file
    [columns.samples]
    x = "pos_x"             # precrash name = your column name

Heading is counter-clockwise from +x. Positions are moved from the reference point to the
geometric centre along the heading by ``ref_to_front - length / 2`` (for every named point the
``ref_to_front`` column says where it sits; ``front`` means the front edge, whose
``ref_to_front`` is 0 when the column is absent).

Sampling: uneven steps are fine (the case set interpolates to its 10 ms grid); a step longer
than ``max_gap_s`` or shorter than 1 µs rejects the case, naming the row. Limits as for PCM: a recording of more
than 600 s or a coordinate beyond 1e7 m rejects the case.

Bad input: a missing table or column, a duplicated column name, an unreadable file raise
:class:`~precrash.errors.InputError` naming the file; a bad value rejects its case only, with a
:class:`Rejection` that names file, table, case, column and row (row n is the n-th data row,
counting from 1, with the line of a CSV file it starts on).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, overload

import numpy as np
import pandas as pd

from ..errors import InputError, shown
from ..files import csv_line, load_toml
from ..limits import check_count, count_lines
from .kinematics import speed_and_acceleration
from .model import MU_MAX, PARTICIPANT_KINDS, Case, Participant, Rejection, Trajectory
from .pcm import MAX_COORDINATE_M, MAX_RECORDING_S
from .selection import opponent_index

MAPPING_FILE = "mapping.toml"
TABLES = ("cases", "participants", "samples", "obstructions")
SUFFIXES = (".csv", ".parquet")
#: Required columns per table (precrash names).
REQUIRED: dict[str, tuple[str, ...]] = {
    "cases": ("case_id", "mu"),
    "participants": ("case_id", "participant", "kind", "length", "width"),
    "samples": ("case_id", "participant", "t", "x", "y", "heading"),
    "obstructions": ("case_id", "obstruction", "x", "y"),
}
#: Columns that hold text (ids and names); every other named column is numeric.
TEXT_COLUMNS = frozenset({"case_id", "participant", "kind", "ego", "opponent", "obstruction"})
#: Optional columns precrash reads (others in ``cases`` become attributes).
OPTIONAL: dict[str, tuple[str, ...]] = {
    "cases": ("weight", "ego", "opponent"),
    "participants": ("mass", "ref_to_front"),
    "samples": ("speed", "acceleration"),
    "obstructions": (),
}
UNITS: dict[str, dict[str, float]] = {
    "length": {"m": 1.0, "cm": 0.01, "mm": 0.001},
    "time": {"s": 1.0, "ms": 0.001},
    "angle": {"rad": 1.0, "deg": math.pi / 180.0},
    "speed": {"m/s": 1.0, "km/h": 1.0 / 3.6, "mph": 0.44704},
    "acceleration": {"m/s2": 1.0, "g": 9.80665},
}
REFERENCE_POINTS = ("centre", "centre_of_gravity", "rear_axle", "front_axle", "front")
DEFAULT_MAX_GAP_S = 0.5
#: Largest heading [rad], speed [m/s] and acceleration [m/s^2] read (beyond: a unit error).
MAX_HEADING_RAD = 1e4
MAX_SPEED_MPS = 1e3
MAX_ACCELERATION_MPS2 = 1e3
#: Shortest step between two samples [s] (shorter ones are duplicates, not a recording).
MIN_STEP_S = 1e-6
#: Largest table file read [bytes] (a bound on memory before anything is parsed).
MAX_TABLE_BYTES = 2 * 1024**3


@dataclass(frozen=True)
class Mapping:
    """Units, reference point, sampling limit, table files and column names of a source."""

    scale: dict[str, float] = field(default_factory=lambda: {quantity: 1.0 for quantity in UNITS})
    units: dict[str, str] = field(default_factory=lambda: {q: next(iter(u)) for q, u in UNITS.items()})
    reference_point: str = "centre"
    max_gap_s: float = DEFAULT_MAX_GAP_S
    files: dict[str, str] = field(default_factory=dict)
    columns: dict[str, dict[str, str]] = field(default_factory=dict)

    def column(self, table: str, name: str) -> str:
        """The user's name of precrash's column ``name`` in ``table``."""
        return self.columns.get(table, {}).get(name, name)


def read_mapping(file: Path) -> Mapping:
    """The mapping of a ``mapping.toml`` file (see the module docstring)."""
    where = str(file)
    data = load_toml(file, 1_000_000, "mapping file")
    known_sections = {"units", "reference", "sampling", "tables", "columns"}
    unknown = set(data) - known_sections
    if unknown:
        raise InputError(f"unknown section(s) {', '.join(sorted(unknown))} (known: {', '.join(sorted(known_sections))})", file=where)
    section = lambda name: _table(data, name, where)  # noqa: E731
    units, scale = {}, {}
    given_units = section("units")
    missing = [f"[units] {q}" for q in UNITS if q not in given_units]
    for quantity, choices in UNITS.items():
        unit = given_units.pop(quantity, next(iter(choices)))
        if not isinstance(unit, str) or unit not in choices:  # a TOML table or array is no unit (nor hashable)
            raise InputError(f"[units] {quantity} = {unit!r} is not one of {', '.join(choices)}", file=where)
        units[quantity], scale[quantity] = unit, choices[unit]
    if given_units:
        raise InputError(f"[units]: unknown quantity {', '.join(sorted(given_units))} (known: {', '.join(UNITS)})", file=where)
    reference = section("reference")
    point = reference.get("point", "centre")
    if not isinstance(point, str) or point not in REFERENCE_POINTS:
        raise InputError(f"[reference] point = {point!r} is not one of {', '.join(REFERENCE_POINTS)}", file=where)
    if "point" not in reference:
        missing.append("[reference] point")
    if missing:  # a truncated mapping must not fall back to SI units silently
        raise InputError(f"the mapping does not state {', '.join(missing)}; a mapping.toml names every unit "
                         f"({', '.join(UNITS)}) and the reference point (a folder without one: SI units, the centre)", file=where)
    gap = section("sampling").get("max_gap_s", DEFAULT_MAX_GAP_S)
    if not isinstance(gap, (int, float)) or isinstance(gap, bool) or not 0.0 < gap <= MAX_RECORDING_S:
        raise InputError(f"[sampling] max_gap_s must be a number of seconds in (0, {MAX_RECORDING_S:g}], got {shown(gap)}", file=where)
    files = section("tables")
    for table, name in files.items():
        if table not in TABLES or not isinstance(name, str):
            raise InputError(f"[tables] {table} = {name!r}: tables are {', '.join(TABLES)}, each a file name", file=where)
    columns = section("columns")
    for table, renames in columns.items():
        if table not in TABLES or not isinstance(renames, dict) or not all(isinstance(v, str) for v in renames.values()):
            raise InputError(f"[columns.{table}] must map precrash column names to your column names (tables: {', '.join(TABLES)})", file=where)
    return Mapping(scale, units, point, float(gap), dict(files), {t: dict(r) for t, r in columns.items()})


def _table(data: dict, name: str, where: str) -> dict:
    value = data.get(name, {})
    if not isinstance(value, dict):
        raise InputError(f"[{name}] must be a table", file=where)
    return dict(value)


def write_mapping(file: Path, mapping: Mapping) -> None:
    """Write the units and reference point of ``mapping`` as a ``mapping.toml``."""
    lines = ["# precrash trajectory tables: units and reference point (see docs/data-formats.md)", "[units]"]
    lines += [f'{quantity} = "{unit}"' for quantity, unit in mapping.units.items()]
    lines += ["", "[reference]", f'point = "{mapping.reference_point}"', "", "[sampling]", f"max_gap_s = {mapping.max_gap_s!r}", ""]
    file.write_text("\n".join(lines), encoding="utf-8")


# -- locating and reading the tables ------------------------------------------------------------
def is_trajectory_tables(path: Path) -> bool:
    """Whether ``path`` is a trajectory-table folder or its mapping file."""
    if path.is_file():
        return path.suffix.lower() == ".toml"
    return (path / MAPPING_FILE).is_file() or any((path / f"samples{s}").is_file() for s in SUFFIXES)


def _locate(path: Path) -> tuple[Path, Mapping]:
    if path.is_file():
        return path.parent, read_mapping(path)
    mapping_file = path / MAPPING_FILE
    return path, read_mapping(mapping_file) if mapping_file.is_file() else Mapping()


def _table_file(folder: Path, table: str, mapping: Mapping) -> Path | None:
    if table in mapping.files:
        file = folder / mapping.files[table]
        if not file.is_file():
            raise InputError(f"the mapping names {mapping.files[table]!r} for table {table}; there is no such file", file=str(folder))
        return file
    found = [folder / f"{table}{suffix}" for suffix in SUFFIXES if (folder / f"{table}{suffix}").is_file()]
    if len(found) > 1:
        raise InputError(f"both {found[0].name} and {found[1].name}: keep one file per table", file=str(folder))
    return found[0] if found else None


def _read_frame(file: Path, table: str, mapping: Mapping) -> pd.DataFrame:
    """The table as a DataFrame of strings (CSV) or typed columns (Parquet), renamed to precrash's names."""
    where = str(file)
    size = file.stat().st_size
    if size > MAX_TABLE_BYTES:
        raise InputError(f"the table file has {size / 1e9:.1f} GB; at most {MAX_TABLE_BYTES / 1e9:.1f} GB are read", file=where, table=table)
    suffix = file.suffix.lower()
    try:
        if suffix == ".parquet":
            import pyarrow.parquet as pq

            names = list(pq.read_schema(file).names)
            _check_header(names, where, table)
            check_count("rows", pq.read_metadata(file).num_rows, "the table", file=where, table=table)
            frame = pq.read_table(file).to_pandas()
        elif suffix == ".csv":
            with file.open(newline="", encoding="utf-8-sig") as handle:
                header = next(csv.reader(handle), [])
            _check_header(header, where, table)
            check_count("rows", max(0, count_lines(file) - 1), "the table", file=where, table=table)  # before it is parsed
            frame = pd.read_csv(file, dtype=str, keep_default_na=False, encoding="utf-8-sig")
        else:
            raise InputError(f"a table file ends in .csv or .parquet, not {file.suffix!r}", file=where, table=table)
    except InputError:
        raise
    except (OSError, ValueError, UnicodeDecodeError, csv.Error, pd.errors.ParserError) as error:
        raise InputError(f"cannot read the table: {str(error).splitlines()[0] if str(error) else type(error).__name__}", file=where, table=table) from None
    except Exception as error:  # pyarrow raises its own error types for damaged files
        if type(error).__module__.startswith("pyarrow"):
            raise InputError(f"cannot read the Parquet table: {error}", file=where, table=table) from None
        raise
    renames = {user: ours for ours, user in mapping.columns.get(table, {}).items()}
    return frame.rename(columns=renames)


def _check_header(names: list[str], where: str, table: str) -> None:
    seen: set[str] = set()
    for name in names:
        if name in seen:
            shown = name if len(name) <= 40 else name[:37] + "..."
            raise InputError(f"column name {shown!r} appears twice in the header", file=where, table=table, column=shown)
        seen.add(name)


@dataclass
class _Table:
    """One table: its file, columns as arrays, and the rows of each case."""

    name: str
    file: str
    frame: pd.DataFrame
    rows_by_case: dict[str, np.ndarray]
    _texts: dict[str, np.ndarray] = field(default_factory=dict)
    _numbers: dict[str, np.ndarray] = field(default_factory=dict)

    def text(self, column: str) -> np.ndarray:
        """The column as stripped strings (computed once)."""
        if column not in self._texts:
            self._texts[column] = self.frame[column].astype(str).str.strip().to_numpy() if column in self.frame else np.array([], dtype=object)
        return self._texts[column]

    def numeric(self, column: str) -> np.ndarray:
        """The column as float64, NaN where a cell is not a number (computed once)."""
        if column not in self._numbers:
            self._numbers[column] = pd.to_numeric(self.frame[column], errors="coerce").to_numpy(dtype=np.float64)
        return self._numbers[column]

    def error(self, message: str, case: str | None = None, column: str | None = None, row: int | None = None) -> InputError:
        if row is None:
            return InputError(message, file=self.file, table=self.name, case=case, column=column)
        return InputError(message, file=self.file, table=self.name, case=case, column=column, row=row + 1, line=csv_line(self.file, row + 1))


def _load_table(folder: Path, table: str, mapping: Mapping, required: bool) -> _Table | None:
    file = _table_file(folder, table, mapping)
    if file is None:
        if required:
            raise InputError(f"no {table} table ({table}.csv or {table}.parquet)", file=str(folder))
        return None
    frame = _read_frame(file, table, mapping)
    missing = [name for name in REQUIRED[table] if name not in frame.columns]
    if missing:
        raise InputError(
            f"missing column(s) {', '.join(missing)} (the table has {_shown(frame.columns) or 'no columns'})",
            file=str(file),
            table=table,
        )
    ids = frame["case_id"].astype(str).str.strip().to_numpy()
    order = np.argsort(ids, kind="stable")
    keys, starts = np.unique(ids[order], return_index=True)
    groups = np.split(order, starts[1:]) if ids.size else []
    return _Table(table, str(file), frame, {str(k): g for k, g in zip(keys, groups)})


def _shown(names, most: int = 12) -> str:
    """Column names for a message: each cut to 40 characters, at most ``most`` of them."""
    shown = [str(n) if len(str(n)) <= 40 else str(n)[:37] + "..." for n in list(names)[:most]]
    return ", ".join(shown) + (f", ... ({len(names)} columns)" if len(names) > most else "")


@overload
def _numbers(table: _Table, column: str, rows: np.ndarray, case: str, scale: float = 1.0, optional: Literal[False] = False) -> np.ndarray: ...
@overload
def _numbers(table: _Table, column: str, rows: np.ndarray, case: str, scale: float = 1.0, *, optional: bool) -> np.ndarray | None: ...
def _numbers(table: _Table, column: str, rows: np.ndarray, case: str, scale: float = 1.0, optional: bool = False) -> np.ndarray | None:
    """Finite numbers of ``column`` at ``rows`` times ``scale``, or an error naming the first bad row."""
    if column not in table.frame.columns:
        if optional:
            return None
        raise table.error(f"missing column {column}", case=case, column=column)
    values = table.numeric(column)[rows]
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        cells = table.frame[column].iloc[rows]
        raw = cells.iloc[bad[0]]
        if optional and all(pd.isna(cell) or str(cell).strip() == "" for cell in cells):
            return None  # an optional column left empty for this case
        raise table.error(f"{str(raw)!r} is not a finite number", case=case, column=column, row=int(rows[bad[0]]))
    return values * scale


# -- the reader ---------------------------------------------------------------------------------
def read_trajectory_tables(path: str | Path) -> tuple[list[Case], list[Rejection]]:
    """The cases of a trajectory-table folder or mapping file (see the module docstring)."""
    path = Path(path)
    if not path.exists():
        raise InputError("no such file or folder", file=str(path))
    folder, mapping = _locate(path)
    tables = {name: _load_table(folder, name, mapping, required=name != "obstructions") for name in TABLES}
    cases_table = tables["cases"]
    assert cases_table is not None
    ids = cases_table.text("case_id")
    cases: list[Case] = []
    rejected: list[Rejection] = []
    seen: set[str] = set()
    for row, case_id in enumerate(ids):
        if case_id in seen:
            rejected.append(Rejection(case_id, str(folder), str(cases_table.error("duplicate case_id", case_id, "case_id", row))))
            continue
        seen.add(case_id)
        try:
            if not case_id:
                raise cases_table.error("empty case_id", column="case_id", row=row)
            cases.append(_case(case_id, row, tables, mapping, str(folder)))
        except InputError as error:
            rejected.append(Rejection(case_id, str(folder), str(error)))
    for name in ("participants", "samples", "obstructions"):
        table = tables[name]
        if table is None:
            continue
        for orphan in sorted(set(table.rows_by_case) - seen):
            first = int(table.rows_by_case[orphan][0])
            rejected.append(Rejection(orphan, str(folder), str(table.error("the case is not in the cases table", orphan, "case_id", first))))
    if not cases and not rejected:
        raise InputError("the cases table has no rows", file=cases_table.file, table="cases")
    return cases, rejected


def _case(case_id: str, row: int, tables: dict[str, _Table | None], mapping: Mapping, folder: str) -> Case:
    cases_table, participants = tables["cases"], tables["participants"]
    assert cases_table is not None and participants is not None  # required tables: _load_table raises when missing
    rows = np.array([row])
    mu = float(_numbers(cases_table, "mu", rows, case_id)[0])
    if not 0.0 < mu <= MU_MAX:
        raise cases_table.error(f"road friction {mu:g} is out of (0, {MU_MAX:g}]", case_id, "mu", row)
    weight_values = _numbers(cases_table, "weight", rows, case_id, optional=True)
    weight = 1.0 if weight_values is None else float(weight_values[0])
    if weight <= 0.0:
        raise cases_table.error(f"weight {weight:g} must be positive", case_id, "weight", row)
    part_rows = participants.rows_by_case.get(case_id)
    if part_rows is None or part_rows.size < 2:
        raise participants.error(f"the case has {0 if part_rows is None else part_rows.size} participants; a crash needs two", case_id)
    names = participants.text("participant")[part_rows]
    if len(set(names)) != len(names):
        duplicate = next(n for i, n in enumerate(names) if n in names[:i])
        raise participants.error(f"participant {duplicate!r} is listed twice", case_id, "participant", int(part_rows[list(names).index(duplicate, 1)]))
    built = {str(name): _participant(case_id, str(name), int(r), tables, mapping) for name, r in zip(names, part_rows)}
    chosen = {role: str(cases_table.frame[role].iloc[row]).strip() if role in cases_table.frame else "" for role in ("ego", "opponent")}
    for role, name in chosen.items():
        if name and name not in built:
            raise cases_table.error(f"{role} {name!r} is not a participant of the case (participants: {', '.join(built)})", case_id, role, row)
    ego_name = chosen["ego"] or str(names[0])
    others = [chosen["opponent"]] if chosen["opponent"] else [n for n in built if n != ego_name]
    if others == [ego_name]:
        raise cases_table.error("the opponent is the ego", case_id, "opponent", row)
    ego, mass = built[ego_name]
    candidates = [built[n][0] for n in others]
    opponent_name = others[opponent_index(ego, candidates)]
    opponent, opponent_mass = built[opponent_name]
    known = set(REQUIRED["cases"]) | set(OPTIONAL["cases"])
    attributes: dict[str, Any] = {
        str(column): _attribute_value(cases_table.frame[column].iloc[row]) for column in cases_table.frame.columns if column not in known
    }
    attributes.update(source_format="trajectory-tables", ego_participant=ego_name, opponent_participant=opponent_name)
    for role, value in (("ego", mass), ("opponent", opponent_mass)):
        if value is not None:
            attributes[f"{role}_mass_kg"] = value
    return Case(
        case_id=case_id,
        ego=ego,
        opponent=opponent,
        mu=mu,
        weight=weight,
        obstructions=_obstructions(case_id, tables["obstructions"], mapping),
        source=folder,
        attributes=attributes,
    )


def _attribute_value(value: Any) -> Any:
    """A cell of an attribute column: a number where it reads as one, else the text."""
    if isinstance(value, (np.integer, np.floating)):
        return value.item()
    text = str(value).strip()
    try:
        number = float(text)
    except ValueError:
        return text
    return int(number) if number.is_integer() and "." not in text and "e" not in text.lower() else number


def _participant(case_id: str, name: str, row: int, tables: dict[str, _Table | None], mapping: Mapping) -> tuple[Participant, float | None]:
    table, samples = tables["participants"], tables["samples"]
    assert table is not None and samples is not None  # required tables: _load_table raises when missing
    rows = np.array([row])
    kind = str(table.frame["kind"].iloc[row]).strip().lower()
    if kind not in PARTICIPANT_KINDS:
        raise table.error(f"unknown kind {kind!r} (known: {', '.join(PARTICIPANT_KINDS)})", case_id, "kind", row)
    metre = mapping.scale["length"]
    length, width = (float(_numbers(table, column, rows, case_id, metre)[0]) for column in ("length", "width"))
    for column, value in (("length", length), ("width", width)):
        if not 0.0 < value <= 100.0:
            raise table.error(f"{column} {value:g} m is not a footprint size in (0, 100] m", case_id, column, row)
    mass_values = _numbers(table, "mass", rows, case_id, optional=True)
    mass = None if mass_values is None else float(mass_values[0])
    shift = _centre_shift(table, row, case_id, length, mapping)
    sample_rows = samples.rows_by_case.get(case_id, np.zeros(0, dtype=np.int64))
    sample_rows = sample_rows[samples.text("participant")[sample_rows] == name]
    trajectory = _trajectory(samples, sample_rows, case_id, name, shift, mapping)
    return Participant(kind=kind, length_m=length, width_m=width, trajectory=trajectory), mass


def _centre_shift(table: _Table, row: int, case_id: str, length: float, mapping: Mapping) -> float:
    """Distance from the reference point forward to the geometric centre [m]."""
    point = mapping.reference_point
    if point == "centre":
        return 0.0
    values = _numbers(table, "ref_to_front", np.array([row]), case_id, mapping.scale["length"], optional=point == "front")
    to_front = 0.0 if values is None else float(values[0])
    if not -length <= to_front <= 2.0 * length:
        raise table.error(f"ref_to_front {to_front:g} m puts the {point} far outside the {length:g} m footprint", case_id, "ref_to_front", row)
    return to_front - length / 2.0


def _trajectory(samples: _Table, rows: np.ndarray, case_id: str, name: str, shift: float, mapping: Mapping) -> Trajectory:
    if rows.size < 2:
        raise samples.error(f"participant {name!r} has {rows.size} samples; at least 2 are needed", case_id)
    t = _numbers(samples, "t", rows, case_id, mapping.scale["time"])
    steps = np.diff(t)
    if (bad := np.flatnonzero(steps < MIN_STEP_S)).size:
        k = int(bad[0]) + 1
        what = "is not increasing" if steps[k - 1] <= 0.0 else f"steps by less than {MIN_STEP_S:g} s"
        raise samples.error(f"time {what} for participant {name!r}: {shown(t[k])} s follows {shown(t[k - 1])} s", case_id, "t", int(rows[k]))
    if (gap := np.flatnonzero(steps > mapping.max_gap_s)).size:
        k = int(gap[0]) + 1
        raise samples.error(
            f"a gap of {steps[k - 1]:g} s in the samples of participant {name!r} (more than max_gap_s = {mapping.max_gap_s:g} s)",
            case_id, "t", int(rows[k]),
        )
    if t[-1] - t[0] > MAX_RECORDING_S:
        raise samples.error(f"participant {name!r} is recorded for {t[-1] - t[0]:g} s (more than {MAX_RECORDING_S:g} s: wrong time unit?)", case_id, "t")
    x, y = (_numbers(samples, column, rows, case_id, mapping.scale["length"]) for column in ("x", "y"))
    for column, values in (("x", x), ("y", y)):
        if (far := np.flatnonzero(np.abs(values) > MAX_COORDINATE_M)).size:
            raise samples.error(f"position {values[far[0]]:g} m is beyond {MAX_COORDINATE_M:g} m", case_id, column, int(rows[far[0]]))
    psi = _numbers(samples, "heading", rows, case_id, mapping.scale["angle"])
    x, y = x + shift * np.cos(psi), y + shift * np.sin(psi)
    v = _numbers(samples, "speed", rows, case_id, mapping.scale["speed"], optional=True)
    a = _numbers(samples, "acceleration", rows, case_id, mapping.scale["acceleration"], optional=True)
    for column, series, limit, unit in (("heading", psi, MAX_HEADING_RAD, "rad"), ("speed", v, MAX_SPEED_MPS, "m/s"), ("acceleration", a, MAX_ACCELERATION_MPS2, "m/s^2")):
        if series is not None and (far := np.flatnonzero(np.abs(series) > limit)).size:
            raise samples.error(f"{column} {series[far[0]]:g} {unit} is beyond {limit:g} {unit}", case_id, column, int(rows[far[0]]))
    if v is None:
        v, estimated_a = speed_and_acceleration(t, x, y, psi)
        a = estimated_a if a is None else a
    elif a is None:
        a = np.gradient(v, t)
    if (backwards := np.flatnonzero(v < -0.05)).size:
        row = int(rows[backwards[0]])
        raise samples.error(f"speed {v[backwards[0]]:g} m/s is negative (reversing is not modelled)", case_id, "speed", row)
    return Trajectory(t=t, x=x, y=y, psi=psi, v=v, a=a)


def _obstructions(case_id: str, table: _Table | None, mapping: Mapping) -> tuple[np.ndarray, ...]:
    if table is None or case_id not in table.rows_by_case:
        return ()
    rows = table.rows_by_case[case_id]
    names = table.text("obstruction")[rows]
    x, y = (_numbers(table, column, rows, case_id, mapping.scale["length"]) for column in ("x", "y"))
    polygons: list[np.ndarray] = []
    for name in dict.fromkeys(names):
        mine = names == name
        polygon = np.column_stack([x[mine], y[mine]])
        from .model import validate_polygon

        try:
            validate_polygon(polygon[:-1] if len(polygon) > 1 and np.array_equal(polygon[0], polygon[-1]) else polygon, len(polygons))
        except InputError as error:
            raise table.error(f"obstruction {name!r}: {error.message}", case_id, "x", int(rows[np.flatnonzero(mine)[0]])) from None
        polygons.append(polygon)
    return tuple(polygons)


# -- the writer ---------------------------------------------------------------------------------
def case_tables(cases) -> dict[str, pd.DataFrame]:
    """The four tables of ``cases`` in precrash's own units (SI, rad, reference point the centre).

    Participants are named ``ego`` and ``opponent``; scalar attributes become extra columns of
    ``cases`` (a name clashing with a precrash column gets the prefix ``attr_``).
    """
    case_rows, participant_rows, sample_frames, obstruction_rows = [], [], [], []
    reserved = set(REQUIRED["cases"]) | set(OPTIONAL["cases"])
    for case in cases:
        row: dict[str, Any] = {"case_id": case.case_id, "mu": case.mu, "weight": case.weight, "ego": "ego", "opponent": "opponent"}
        for key, value in case.attributes.items():
            if isinstance(value, (str, int, float, bool, np.integer, np.floating)) and not key.endswith("_mass_kg"):
                row[f"attr_{key}" if key in reserved else key] = value.item() if isinstance(value, np.generic) else value
        case_rows.append(row)
        for role, participant in (("ego", case.ego), ("opponent", case.opponent)):
            mass = case.attributes.get(f"{role}_mass_kg")
            participant_rows.append({
                "case_id": case.case_id, "participant": role, "kind": participant.kind,
                "length": participant.length_m, "width": participant.width_m, "mass": math.nan if mass is None else float(mass),
            })
            tr = participant.trajectory
            sample_frames.append(pd.DataFrame({
                "case_id": case.case_id, "participant": role, "t": tr.t, "x": tr.x, "y": tr.y,
                "heading": tr.psi, "speed": tr.v, "acceleration": tr.a,
            }))
        for number, polygon in enumerate(case.obstructions, start=1):
            for vx, vy in polygon:
                obstruction_rows.append({"case_id": case.case_id, "obstruction": str(number), "x": float(vx), "y": float(vy)})
    frames = {
        "cases": pd.DataFrame(case_rows),
        "participants": pd.DataFrame(participant_rows),
        "samples": pd.concat(sample_frames, ignore_index=True) if sample_frames else pd.DataFrame(columns=list(REQUIRED["samples"])),
        "obstructions": pd.DataFrame(obstruction_rows, columns=list(REQUIRED["obstructions"])),
    }
    return frames


def write_trajectory_tables(frames: dict[str, pd.DataFrame], folder: str | Path, formats: tuple[str, ...] = ("parquet", "csv")) -> list[Path]:
    """Write the tables (as :func:`case_tables` makes them) and a ``mapping.toml`` into ``folder``.

    With both formats the CSV files go to ``folder/csv`` and the Parquet files to
    ``folder/parquet`` (each a source of its own); with one format straight into ``folder``.
    Floats are written with 17 significant digits (CSV) so that they read back exactly.
    """
    folder = Path(folder)
    written = []
    for fmt in formats:
        if fmt not in ("parquet", "csv"):
            raise InputError(f"unknown table format {fmt!r} (parquet or csv)")
        target = folder / fmt if len(formats) > 1 else folder
        target.mkdir(parents=True, exist_ok=True)
        for name, frame in frames.items():
            if name == "obstructions" and frame.empty:
                continue
            file = target / f"{name}.{fmt}"
            if fmt == "csv":
                frame.to_csv(file, index=False, float_format="%.17g")
            else:
                frame.to_parquet(file, index=False)
            written.append(file)
        write_mapping(target / MAPPING_FILE, Mapping())
        written.append(target / MAPPING_FILE)
    return written
