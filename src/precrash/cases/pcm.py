"""GIDAS Pre-Crash-Matrix (PCM) cases from their tables, in both column layouts.

:func:`read_pcm` reads a PCM database from any container of :mod:`precrash.cases.pcm_tables`
(Access ``.mdb``/``.accdb``, SQLite, a folder of CSV tables) and makes one :class:`Case` per
PCM case (and, in PCM 5.0, per variation). The layout is detected from the column names of
``dynamics``:

- **legacy** GIDAS-PCM (as openPASS reads it): ``FALL``, ``BETNR``, ``STEP``, ``XPOS``,
  ``YPOS``, ``PSI``, ``VX``, ``AX``, ...; friction ``MUE`` and ``CGFRONT`` in
  ``participant_data``;
- **PCM 5.0**: ``CASEID``, ``PARTID``, ``VARIATIONID``, ``TIME``, ``POSX``, ``POSY``,
  ``POSPSI``, ``VX``, ``AX``, ..., friction ``MUE`` per sample.

Mapping (both layouts; SI units, rad):

- the ego is participant 1 (``ego_participant``); the opponent the only other participant,
  or, in a case with more, the one whose footprint touches the ego's first
  (``opponent_participant`` chooses);
- kind from the PCM type code (:data:`PCM_TYPES`): 0 car, 1 pedestrian, 2 motorcycle,
  3 bicycle, 4 truck; any other code rejects the case;
- the trajectory: t = STEP/TIME, heading psi = PSI/POSPSI, speed v = VX (longitudinal,
  vehicle frame), a = AX; positions are those of the centre of gravity and are shifted to the
  geometric centre along the heading by

  - legacy: ``CGFRONT - LENGTH / 2`` (CGFRONT = COG to front edge, MODEL.md section 1);
  - PCM 5.0, which has no CGFRONT: ``FRONTAXLEX - WHEELBASE / 2``, i.e. the centre is taken
    midway between the axles (equal front and rear overhangs). FRONTAXLEX is the front axle's
    x in the PCM vehicle frame whose origin is the position reference (the COG). Every
    fixture case satisfies CGFRONT = DISTCGFA + (LENGTH - WHEELBASE) / 2, so both layouts
    give the same centres. A ``CGFRONT`` column in PCM 5.0 ``participant_data`` is used when
    present;

- friction: legacy the ego's ``MUE`` of ``participant_data``; PCM 5.0 the ego's ``MUE`` at its
  last sample (the crash), with the series kept in ``Case.mu_series``;
- ``view_object`` lines become obstruction polygons (a repeated closing point is dropped);
  ``marks_*``, ``roadside``, ``objects`` and ``intended_course`` go to ``Case.scenery`` (for
  plots); ``global_data`` to ``Case.attributes["pcm_global_data"]``. Only
  ``participant_data`` and ``dynamics`` are required; a missing other table counts as empty.

Bad input: a missing table or required column, or a damaged container, is an
:class:`~precrash.errors.InputError` (nothing can be read). A bad value (not a number, empty,
not finite, an unknown type code, time not increasing, a case with one participant, an
obstruction with fewer than three distinct points) rejects its case only: the
:class:`Rejection` names file, table, case, column and row (rows count from 1 in stored
order; for a CSV table also the line the row starts on). When no case at all can be read, the reader raises.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError, shown
from ..files import csv_line
from .model import MAX_COORDINATE_M, MU_MAX, Case, Participant, Rejection, Trajectory, given_mass, validate_polygon
from .pcm_tables import RawTable, Tables, container_kind, read_tables
from .selection import opponent_index

#: PCM participant type codes (legacy TYPEPCM, PCM 5.0 PARTTYPE) and precrash's kinds.
PCM_TYPES: dict[int, str] = {0: "car", 1: "pedestrian", 2: "motorcycle", 3: "bicycle", 4: "truck"}
#: Longest recording accepted [s]: pre-crash recordings last seconds; longer means wrong time units.
MAX_RECORDING_S = 600.0
#: Largest id or code accepted (integers exact in a double).
_LARGEST_ID = 2.0**53
#: Tables kept as scenery polylines for plots (when present).
SCENERY_TABLES = ("marks_continuous", "marks_interrupted_long", "marks_interrupted_short", "roadside", "objects")


@dataclass(frozen=True)
class Layout:
    """Column names of one PCM layout (logical name -> column)."""

    name: str
    case: str
    participant: str
    participant_required: dict[str, str]
    participant_optional: dict[str, str]
    dynamics_required: dict[str, str]
    dynamics_optional: dict[str, str]
    line: tuple[str, str, str, str]  # line id, point id, x, y of polyline tables
    course: tuple[str, str, str, str]  # participant, point id, x, y of intended_course
    numeric_case_ids: bool


LEGACY = Layout(
    name="legacy",
    case="FALL",
    participant="BETNR",
    participant_required={"type": "TYPEPCM", "length": "LENGTH", "width": "WIDTH", "cgfront": "CGFRONT", "mu": "MUE"},
    participant_optional={"wheelbase": "WHEELBASE", "mass": "WEIGHT"},
    dynamics_required={"t": "STEP", "x": "XPOS", "y": "YPOS", "psi": "PSI", "v": "VX", "a": "AX"},
    dynamics_optional={},
    line=("LINENO", "POINTNO", "X", "Y"),
    course=("BETNR", "POINTNO", "X", "Y"),
    numeric_case_ids=True,
)

PCM5 = Layout(
    name="pcm5",
    case="CASEID",
    participant="PARTID",
    participant_required={"type": "PARTTYPE", "length": "LENGTH", "width": "WIDTH", "wheelbase": "WHEELBASE", "front_axle": "FRONTAXLEX"},
    participant_optional={"cgfront": "CGFRONT", "mass": "WEIGHT"},
    dynamics_required={"t": "TIME", "x": "POSX", "y": "POSY", "psi": "POSPSI", "v": "VX", "a": "AX", "mu": "MUE"},
    dynamics_optional={"variation": "VARIATIONID"},
    line=("LINEID", "POINTID", "POSX", "POSY"),
    course=("PARTID", "POINTID", "POSX", "POSY"),
    numeric_case_ids=False,
)

LAYOUTS = (LEGACY, PCM5)


def read_pcm(
    path: str | Path,
    *,
    ego_participant: int = 1,
    opponent_participant: int | None = None,
    variation: int | None = None,
    backend: str = "auto",
) -> tuple[list[Case], list[Rejection]]:
    """Cases and rejections of a PCM database (see the module docstring).

    Args:
        path: ``.mdb``/``.accdb``, ``.sqlite``/``.sqlite3``/``.db`` or a folder of CSV tables.
        ego_participant: participant number (BETNR / PARTID) of the ego.
        opponent_participant: participant number of the opponent (default: see above).
        variation: PCM 5.0 only: read this VARIATIONID only (default: every variation, each a
            case; variation 0 keeps the CASEID, variation k is ``CASEID-vk``).
        backend: Access reader, ``auto``, ``mdbtools`` or ``access-parser``.
    """
    path = Path(path)
    tables = read_tables(path, backend=backend)
    return cases_from_tables(
        tables,
        source=str(path),
        table_files=_table_files(path, tables),
        ego_participant=ego_participant,
        opponent_participant=opponent_participant,
        variation=variation,
    )


def _table_files(path: Path, tables: Tables) -> dict[str, str]:
    if container_kind(path) == "csv":
        return {name: str(path / f"{name}.csv") for name in tables}
    return {}


def detect_layout(tables: Tables, source: str = "") -> Layout:
    """The layout whose key columns ``dynamics`` has."""
    dynamics = tables.get("dynamics")
    if dynamics is None:
        raise InputError(f"no table dynamics (tables found: {', '.join(sorted(tables)) or 'none'})", file=source or None)
    for layout in LAYOUTS:
        if layout.case in dynamics.columns and layout.dynamics_required["t"] in dynamics.columns:
            return layout
    raise InputError(
        "dynamics has the key columns of neither PCM layout (legacy FALL, BETNR, STEP; PCM 5.0 CASEID, PARTID, TIME); "
        f"its columns: {', '.join(dynamics.columns)}",
        file=source or None,
        table="dynamics",
    )


def cases_from_tables(
    tables: Tables,
    *,
    source: str = "",
    table_files: dict[str, str] | None = None,
    ego_participant: int = 1,
    opponent_participant: int | None = None,
    variation: int | None = None,
) -> tuple[list[Case], list[Rejection]]:
    """Cases and rejections of PCM tables already read (``read_pcm`` without the container)."""
    reader = _Reader(tables, source, table_files or {}, ego_participant, opponent_participant, variation)
    return reader.run()


# -- values ------------------------------------------------------------------------------------
def _to_float(value: Any) -> float:
    if value is None or isinstance(value, bool):
        return math.nan if value is None else float(value)
    if isinstance(value, bytes):
        value = value.decode("utf-8", "replace")
    try:
        return float(value.strip() if isinstance(value, str) else value)
    except (TypeError, ValueError, OverflowError):
        return math.nan


def _floats(raw: list[Any]) -> np.ndarray:
    try:
        values = np.array(raw, dtype=np.float64)
        if values.shape == (len(raw),):
            return values
    except (TypeError, ValueError, OverflowError):
        pass
    return np.array([_to_float(v) for v in raw], dtype=np.float64).reshape(len(raw))


def _describe(value: Any) -> str:
    """How a bad raw value is named in a message."""
    if value is None or (isinstance(value, str) and not value.strip()):
        return "the value is empty"
    return f"{shown(value)} is not a finite number"


def _key(value: Any, numeric: bool) -> str | None:
    """The case id of a raw key value (None for an empty or unusable one)."""
    if value is None:
        return None
    if isinstance(value, bytes):
        value = value.decode("utf-8", "replace")
    if isinstance(value, str):
        text = value.strip()
        if not text:
            return None
        if not numeric:
            return text
        number = _to_float(text)
        return str(int(number)) if math.isfinite(number) and number.is_integer() else text
    number = _to_float(value)
    if not math.isfinite(number):
        return None
    return str(int(number)) if number.is_integer() else repr(number)


def _plain(value: Any) -> str | int | float | None:
    """A raw value as the same JSON-safe value from every container ("2", 2 and 2.0 -> 2)."""
    if value is None:
        return None
    if isinstance(value, bytes):
        value = value.decode("utf-8", "replace")
    number = _to_float(value)
    if not math.isfinite(number):
        return None if not isinstance(value, str) else value
    if isinstance(value, str) and value.strip() != value:
        return value
    return int(number) if number.is_integer() else number


def _label(case_id: str, variation: int) -> str:
    """The case id of a PCM case variation: the CASEID itself for variation 0."""
    return case_id if variation == 0 else f"{case_id}-v{variation}"


class _Table:
    """A raw table with its converted columns and its rows grouped by case."""

    def __init__(self, raw: RawTable, file: str, layout: Layout):
        self.raw, self.file, self.layout, self.name = raw, file, layout, raw.name
        self._numbers: dict[str, np.ndarray] = {}
        self.case_of_row = [_key(v, layout.numeric_case_ids) for v in raw.values.get(layout.case, [None] * raw.n_rows)]
        self.rows_of_case: dict[str, list[int]] = {}
        for index, case in enumerate(self.case_of_row):
            if case is not None:
                self.rows_of_case.setdefault(case, []).append(index)

    def require(self, columns) -> None:
        for column in columns:
            if column not in self.raw.columns:
                raise InputError(
                    f"missing column {column} in {self.name} ({self.layout.name} layout; columns: {', '.join(self.raw.columns)})",
                    file=self.file,
                    table=self.name,
                    column=column,
                )

    def has(self, column: str) -> bool:
        return column in self.raw.columns

    def numbers(self, column: str) -> np.ndarray:
        if column not in self._numbers:
            self._numbers[column] = _floats(self.raw.values[column])
        return self._numbers[column]

    def error(self, message: str, case: str | None, column: str | None, index: int | None) -> InputError:
        if index is None:
            return InputError(message, file=self.file, table=self.name, case=case, column=column)
        row = RawTable.row_number(index)
        return InputError(message, file=self.file, table=self.name, case=case, column=column, row=row, line=csv_line(self.file, row))

    def finite(self, column: str, rows: np.ndarray, case: str) -> np.ndarray:
        """Values of ``column`` at ``rows``; a non-finite one raises naming its row."""
        values = self.numbers(column)[rows]
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            index = int(rows[bad[0]])
            raise self.error(_describe(self.raw.values[column][index]), case, column, index)
        return values

    def integers(self, column: str, rows: np.ndarray, case: str) -> np.ndarray:
        values = self.finite(column, rows, case)
        bad = np.flatnonzero((values != np.round(values)) | (np.abs(values) > _LARGEST_ID))
        if bad.size:
            index = int(rows[bad[0]])
            raise self.error(f"{shown(self.raw.values[column][index])} is not a whole number below 2^53", case, column, index)
        return values.astype(np.int64)


@dataclass
class _Part:
    """One participant of one case: its participant_data row and its dynamics rows."""

    number: int
    row: int
    dynamics: dict[int, list[int]] = field(default_factory=dict)  # variation -> rows


class _Reader:
    def __init__(self, tables: Tables, source: str, files: dict[str, str], ego: int, opponent: int | None, variation: int | None):
        self.source = source
        self.layout = layout = detect_layout(tables, source)
        self.ego_number, self.opponent_number, self.variation = int(ego), opponent, variation

        def table(name: str) -> _Table | None:
            raw = tables.get(name)
            return _Table(raw, files.get(name, source), layout) if raw is not None else None

        def required(name: str) -> _Table:
            found = table(name)
            if found is None:
                raise InputError(f"no table {name} (tables found: {', '.join(sorted(tables))})", file=source or None)
            return found

        self.participants = required("participant_data")
        self.dynamics = required("dynamics")
        self.participants.require([layout.case, layout.participant, *layout.participant_required.values()])
        self.dynamics.require([layout.case, layout.participant, *layout.dynamics_required.values()])
        self.view = table("view_object")
        self.course = table("intended_course")
        self.global_data = table("global_data")
        self.scenery = {name: t for name in SCENERY_TABLES if (t := table(name)) is not None}
        for polylines in [self.view, *self.scenery.values()]:
            if polylines is not None:
                polylines.require([layout.case, *layout.line])
        if self.course is not None:
            self.course.require([layout.case, *layout.course])

    # -- all cases ---------------------------------------------------------------------------
    def run(self) -> tuple[list[Case], list[Rejection]]:
        cases: list[Case] = []
        rejected: list[Rejection] = []
        for table in (self.participants, self.dynamics):
            orphans = [i for i, case in enumerate(table.case_of_row) if case is None]
            if orphans:
                error = table.error(
                    f"{len(orphans)} row(s) without a usable {self.layout.case} belong to no case ({_describe(table.raw.values[self.layout.case][orphans[0]])})",
                    None,
                    self.layout.case,
                    orphans[0],
                )
                rejected.append(Rejection("", self.source, str(error)))
        case_ids = list(dict.fromkeys([*self.participants.rows_of_case, *self.dynamics.rows_of_case]))
        for case_id in case_ids:
            try:
                parts, variations = self._case(case_id)
            except InputError as error:
                rejected.append(Rejection(case_id, self.source, str(error)))
                continue
            for variation in variations:  # each variation is a case of its own
                try:
                    cases.append(self._variation(case_id, parts, variation))
                except InputError as error:
                    rejected.append(Rejection(_label(case_id, variation), self.source, str(error)))
        if not cases:
            if not rejected:
                raise InputError("the database holds no case", file=self.source or None)
            reasons = "; ".join(r.reason for r in rejected[:3]) + ("; ..." if len(rejected) > 3 else "")
            raise InputError(f"no case could be read ({len(rejected)} rejected): {reasons}", file=self.source or None)
        return cases, rejected

    # -- one case ----------------------------------------------------------------------------
    def _parts(self, case_id: str) -> dict[int, _Part]:
        layout, parts = self.layout, {}
        rows = np.array(self.participants.rows_of_case.get(case_id, []), dtype=np.int64)
        if rows.size == 0:
            raise self.participants.error("the case has dynamics but no participant_data rows", case_id, layout.participant, None)
        for index, number in zip(rows, self.participants.integers(layout.participant, rows, case_id)):
            if int(number) in parts:
                raise self.participants.error(f"participant {number} appears twice", case_id, layout.participant, int(index))
            parts[int(number)] = _Part(int(number), row=int(index))
        rows = np.array(self.dynamics.rows_of_case.get(case_id, []), dtype=np.int64)
        numbers = self.dynamics.integers(layout.participant, rows, case_id)
        column = layout.dynamics_optional.get("variation")
        if column and self.dynamics.has(column):
            variations = self.dynamics.integers(column, rows, case_id)
        else:
            variations = np.zeros(rows.shape[0], dtype=np.int64)
        for index, number, var in zip(rows, numbers, variations):
            part = parts.get(int(number))
            if part is None:
                raise self.dynamics.error(f"participant {number} has no participant_data row", case_id, layout.participant, int(index))
            part.dynamics.setdefault(int(var), []).append(int(index))
        return parts

    def _case(self, case_id: str) -> tuple[dict[int, _Part], list[int]]:
        """The participants of a case and the variations to read."""
        layout = self.layout
        parts = self._parts(case_id)
        if self.ego_number not in parts:
            raise self.participants.error(f"no participant {self.ego_number} (the ego); participants: {sorted(parts)}", case_id, layout.participant, None)
        if len(parts) < 2:
            raise self.participants.error(
                f"the case has one participant ({self.ego_number}); a crash needs two", case_id, layout.participant, parts[self.ego_number].row
            )
        ego_part = parts[self.ego_number]
        variations = sorted(ego_part.dynamics) if self.variation is None else [self.variation]
        if not variations:
            raise self.dynamics.error(f"participant {self.ego_number} (the ego) has no dynamics rows", case_id, layout.participant, None)
        return parts, variations

    def _variation(self, case_id: str, parts: dict[int, _Part], variation: int) -> Case:
        layout = self.layout
        ego_part = parts[self.ego_number]
        ego, ego_mu = self._participant(case_id, ego_part, variation)
        if self.opponent_number is not None:
            if self.opponent_number not in parts or self.opponent_number == self.ego_number:
                raise self.participants.error(f"no opponent participant {self.opponent_number}; participants: {sorted(parts)}", case_id, layout.participant, None)
            others = [parts[self.opponent_number]]
        else:
            others = [parts[n] for n in sorted(parts) if n != self.ego_number]
        candidates = [self._participant(case_id, part, variation)[0] for part in others]
        choice = opponent_index(ego, candidates)
        opponent, opponent_part = candidates[choice], others[choice]

        if layout is LEGACY:
            mu_row = ego_part.row
            mu = float(self.participants.finite(layout.participant_required["mu"], np.array([mu_row]), case_id)[0])
            mu_series = None
            if not 0.0 < mu <= MU_MAX:
                raise self.participants.error(f"friction {mu:g} out of (0, {MU_MAX:g}]", case_id, layout.participant_required["mu"], mu_row)
        else:
            assert ego_mu is not None  # PCM 5.0: friction is a required column of the dynamics
            mu_series = ego_mu
            bad = np.flatnonzero(~((mu_series > 0.0) & (mu_series <= MU_MAX)))
            if bad.size:
                index = ego_part.dynamics[variation][int(bad[0])]
                raise self.dynamics.error(f"friction {mu_series[bad[0]]:g} out of (0, {MU_MAX:g}]", case_id, layout.dynamics_required["mu"], index)
            mu = float(mu_series[-1])

        obstructions = self._obstructions(case_id)
        scenery = {name: [line for _, line, _ in self._lines(table, case_id)] for name, table in self.scenery.items()}
        scenery = {name: lines for name, lines in scenery.items() if lines}
        scenery.update(self._intended_course(case_id, {"ego": ego_part.number, "opponent": opponent_part.number}))
        attributes: dict[str, Any] = {
            "pcm_layout": layout.name,
            "pcm_case": case_id,
            "ego_participant": ego_part.number,
            "opponent_participant": opponent_part.number,
            "participants": len(parts),
        }
        for role, part in (("ego", ego_part), ("opponent", opponent_part)):
            attributes.update(self._mass(case_id, role, part))
        if layout is PCM5:
            attributes["pcm_variation"] = variation
        global_data = self._global_data(case_id)
        if global_data:
            attributes["pcm_global_data"] = global_data
        return Case(
            case_id=_label(case_id, variation),
            ego=ego,
            opponent=opponent,
            mu=mu,
            obstructions=tuple(obstructions),
            source=self.source,
            mu_series=mu_series,
            scenery=scenery,
            attributes=attributes,
        )

    def _participant(self, case_id: str, part: _Part, variation: int) -> tuple[Participant, np.ndarray | None]:
        """The participant (geometric-centre trajectory) and, in PCM 5.0, its friction series."""
        layout, table, one = self.layout, self.participants, np.array([part.row])
        code = int(table.integers(layout.participant_required["type"], one, case_id)[0])
        kind = PCM_TYPES.get(code)
        if kind is None:
            known = ", ".join(f"{k} {v}" for k, v in PCM_TYPES.items())
            raise table.error(f"unknown PCM type code {code} of participant {part.number} (known: {known})", case_id, layout.participant_required["type"], part.row)

        def size(name: str, optional: bool = False) -> float:
            column = layout.participant_required.get(name) or layout.participant_optional.get(name)
            if optional and (column is None or not table.has(column) or table.raw.values[column][part.row] is None):
                return math.nan  # an optional size that is absent or NULL is unknown
            assert column is not None  # every layout names the required sizes
            return float(table.finite(column, one, case_id)[0])

        length, width = size("length"), size("width")
        for name, value in (("length", length), ("width", width)):
            if value <= 0.0:
                raise table.error(f"{name} {value:g} m of participant {part.number} is not positive", case_id, layout.participant_required[name], part.row)
        wheelbase = size("wheelbase", optional=layout is LEGACY)
        cgfront_column = layout.participant_required.get("cgfront") or layout.participant_optional["cgfront"]
        if table.has(cgfront_column) and (layout is LEGACY or table.raw.values[cgfront_column][part.row] is not None):
            offset = size("cgfront") - length / 2.0  # COG -> geometric centre along the heading
        else:
            offset = size("front_axle") - wheelbase / 2.0  # centre midway between the axles

        rows = part.dynamics.get(variation, [])
        if len(rows) < 2:
            which = f"variation {variation}: " if layout is PCM5 else ""
            message = f"{which}participant {part.number} has {len(rows)} dynamics row(s); a trajectory needs at least 2"
            if not rows:  # nothing in dynamics: point at the participant's own row
                raise table.error(message, case_id, layout.participant, part.row)
            raise self.dynamics.error(message, case_id, layout.participant, rows[0])
        index = np.array(rows, dtype=np.int64)
        columns = {name: self.dynamics.finite(column, index, case_id) for name, column in layout.dynamics_required.items()}
        t = columns["t"]
        bad = np.flatnonzero(np.diff(t) <= 0.0)
        if bad.size:
            k = int(bad[0]) + 1
            raise self.dynamics.error(
                f"time is not increasing for participant {part.number}: {t[k]:g} s follows {t[k - 1]:g} s",
                case_id,
                layout.dynamics_required["t"],
                int(index[k]),
            )
        if t[-1] - t[0] > MAX_RECORDING_S:
            raise self.dynamics.error(
                f"participant {part.number} is recorded for {t[-1] - t[0]:g} s (more than {MAX_RECORDING_S:g} s: wrong time unit?)",
                case_id,
                layout.dynamics_required["t"],
                int(index[-1]),
            )
        for name in ("x", "y"):
            far = np.flatnonzero(np.abs(columns[name]) > MAX_COORDINATE_M)
            if far.size:
                value = columns[name][far[0]]
                raise self.dynamics.error(f"position {value:g} m is beyond {MAX_COORDINATE_M:g} m", case_id, layout.dynamics_required[name], int(index[far[0]]))
        psi = columns["psi"]
        trajectory = Trajectory(
            t=t,
            x=columns["x"] + offset * np.cos(psi),
            y=columns["y"] + offset * np.sin(psi),
            psi=psi,
            v=columns["v"],
            a=columns["a"],
        )
        participant = Participant(kind=kind, length_m=length, width_m=width, trajectory=trajectory, wheelbase_m=wheelbase)
        return participant, columns.get("mu")

    def _lines(self, table: _Table, case_id: str) -> list[tuple[int, np.ndarray, int]]:
        """(line id, (k, 2) points in point order, first row) of one case in a polyline table."""
        line_col, point_col, x_col, y_col = self.layout.line
        return self._polylines(table, case_id, line_col, point_col, x_col, y_col)

    def _polylines(self, table: _Table, case_id: str, line_col: str, point_col: str, x_col: str, y_col: str):
        rows = np.array(table.rows_of_case.get(case_id, []), dtype=np.int64)
        if rows.size == 0:
            return []
        lines = table.integers(line_col, rows, case_id)
        points = table.integers(point_col, rows, case_id)
        xy = np.column_stack([table.finite(x_col, rows, case_id), table.finite(y_col, rows, case_id)])
        out = []
        for line in dict.fromkeys(lines.tolist()):
            mine = np.flatnonzero(lines == line)
            order = mine[np.argsort(points[mine], kind="stable")]
            repeated = np.flatnonzero(np.diff(points[order]) == 0)
            if repeated.size:
                index = int(rows[order[repeated[0] + 1]])
                raise table.error(f"point {points[order[repeated[0]]]} of line {line} appears twice", case_id, point_col, index)
            out.append((int(line), xy[order], int(rows[order[0]])))
        return out

    def _obstructions(self, case_id: str) -> list[np.ndarray]:
        if self.view is None:
            return []
        polygons = []
        for number, (line, points, first_row) in enumerate(self._lines(self.view, case_id)):
            if points.shape[0] >= 2 and np.array_equal(points[0], points[-1]):
                points = points[:-1]  # explicitly closed ring
            try:
                validate_polygon(points, number)
            except InputError as error:
                raise self.view.error(f"line {line}: {error.message}", case_id, self.layout.line[0], first_row) from None
            polygons.append(points)
        return polygons

    def _mass(self, case_id: str, role: str, part: _Part) -> dict[str, Any]:
        """``<role>_mass_kg`` [kg] and ``<role>_mass_source`` from the participant's WEIGHT column;
        none when the column is absent, the value NULL or 0 (the injury module then uses a default)."""
        column, table = self.layout.participant_optional["mass"], self.participants
        if not table.has(column) or table.raw.values[column][part.row] is None:
            return {}
        try:
            mass = given_mass(float(table.finite(column, np.array([part.row]), case_id)[0]))
        except ValueError as error:
            raise table.error(f"participant {part.number}: {error}", case_id, column, part.row) from None
        if mass is None:
            return {}
        return {f"{role}_mass_kg": mass, f"{role}_mass_source": f"{table.name} column {column}"}

    def _intended_course(self, case_id: str, roles: dict[str, int]) -> dict[str, list[np.ndarray]]:
        if self.course is None:
            return {}
        part_col, point_col, x_col, y_col = self.layout.course
        lines = {line: points for line, points, _ in self._polylines(self.course, case_id, part_col, point_col, x_col, y_col)}
        return {f"intended_course_{role}": [lines[number]] for role, number in roles.items() if number in lines}

    def _global_data(self, case_id: str) -> dict[str, Any]:
        if self.global_data is None or self.layout.case not in self.global_data.raw.columns:
            return {}
        rows = self.global_data.rows_of_case.get(case_id)
        if not rows:
            return {}
        out = {}
        for column in self.global_data.raw.columns:
            if column == self.layout.case:
                continue
            out[column] = _plain(self.global_data.raw.values[column][rows[0]])
        return out
