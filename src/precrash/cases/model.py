"""The case model: one recorded two-vehicle crash (MODEL.md section 1).

A :class:`Case` is what a source adapter (PCM, openPASS, OpenSCENARIO, synthetic, Euro NCAP)
produces: the two participants with their recorded trajectories, the road friction, the view
obstructions, and what is kept for plotting. It is immutable. :meth:`Case.validate` checks it
once, at the edge, and raises :class:`~precrash.errors.InputError` naming the case, the part
(the table), the column and the row of the first inconsistency.

Units are SI; angles in radians; world frame x/y with heading psi counter-clockwise from +x.
Positions are those of the **geometric centre** of the participant's footprint rectangle.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numba as nb
import numpy as np

from ..errors import InputError, shown
from ..geometry import first_overlap_index

#: Participant kinds precrash knows. The engine simulates any of them as a rectangle; the
#: paper's case filter admits an ego ``car`` and an opponent ``car`` or ``bicycle``.
PARTICIPANT_KINDS: tuple[str, ...] = ("car", "bicycle", "motorcycle", "pedestrian", "truck", "other")
#: Integer code of each kind, as the kernel sees it.
KIND_CODE: dict[str, int] = {kind: code for code, kind in enumerate(PARTICIPANT_KINDS)}
#: Kinds whose V2X antenna sits at half their length (MODEL.md section 3: bicycle 1/2).
TWO_WHEELERS: frozenset[str] = frozenset({"bicycle", "motorcycle"})

#: Largest plausible road friction coefficient [-].
MU_MAX = 2.0
#: Largest negative speed tolerated as measurement noise [m/s]; it is clipped to 0.
SPEED_NOISE_MPS = 0.05
#: Largest length or width of a participant [m]: road vehicles are at most about 25 m long; the
#: bound keeps the footprint arithmetic finite whatever a source says.
MAX_SIZE_M = 100.0
#: Largest mass of a participant a reader accepts [kg]: heavy trucks are about 40 t.
MAX_MASS_KG = 100_000.0


def given_mass(mass_kg: float) -> float | None:
    """A participant's mass as a source states it [kg]: None for 0 (the placeholder of sources
    that do not know it, e.g. the Euro NCAP pedestrian catalog); ValueError outside [0, MAX_MASS_KG]."""
    if not 0.0 <= mass_kg <= MAX_MASS_KG:  # NaN fails too
        raise ValueError(f"mass {mass_kg:g} kg is not in [0, {MAX_MASS_KG:g}] kg (0: unknown)")
    return mass_kg if mass_kg > 0.0 else None

#: Largest coordinate of a trajectory [m] (every reader checks it too, naming its own row).
MAX_COORDINATE_M = 1e7
#: Largest heading [rad] (unwrapped: 1,600 turns), speed [m/s] and |acceleration| [m/s^2] of a
#: trajectory; beyond them a value is a unit error or damage, not a recording.
MAX_HEADING_RAD = 1e4
MAX_SPEED_MPS = 1e3
MAX_ACCELERATION_MPS2 = 1e3
#: Largest expansion weight of a case [-] (the real crashes one case stands for).
MAX_WEIGHT = 1e6

TRAJECTORY_COLUMNS: tuple[str, ...] = ("t", "x", "y", "psi", "v", "a")


def _as_vector(values: Any) -> np.ndarray:
    array = np.array(values, dtype=np.float64)
    return array.reshape(-1) if array.ndim != 1 else array


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Recorded motion of one participant.

    Attributes:
        t: time [s], strictly increasing.
        x, y: position of the geometric centre [m].
        psi: heading [rad], counter-clockwise from +x (need not be unwrapped).
        v: speed along the heading [m/s], >= 0.
        a: longitudinal acceleration [m/s^2].
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    psi: np.ndarray
    v: np.ndarray
    a: np.ndarray

    def __post_init__(self) -> None:
        for name in TRAJECTORY_COLUMNS:
            object.__setattr__(self, name, _as_vector(getattr(self, name)))

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def duration_s(self) -> float:
        return float(self.t[-1] - self.t[0]) if len(self) else 0.0

    def columns(self) -> dict[str, np.ndarray]:
        return {name: getattr(self, name) for name in TRAJECTORY_COLUMNS}


@dataclass(frozen=True, eq=False)
class Participant:
    """One participant: its kind, footprint rectangle and recorded trajectory.

    Attributes:
        kind: one of :data:`PARTICIPANT_KINDS`.
        length_m, width_m: footprint rectangle around the geometric centre [m].
        trajectory: the recorded motion.
        wheelbase_m: wheelbase [m] (kept for sources and plots; NaN when unknown).
    """

    kind: str
    length_m: float
    width_m: float
    trajectory: Trajectory
    wheelbase_m: float = math.nan


@dataclass(frozen=True, eq=False)
class Case:
    """One recorded two-vehicle crash.

    Attributes:
        case_id: identifier, unique within a case set.
        ego: the participant that carries the system under test (a passenger car).
        opponent: the other participant.
        mu: road friction coefficient at the time of the crash [-].
        obstructions: static view obstructions, each an (k, 2) array of polygon vertices
            (closed implicitly: the first vertex is not repeated at the end).
        weight: expansion weight of the case [-].
        source: the file (or generator) the case came from.
        mu_series: friction per ego sample where the source gives it (PCM 5.0), else None.
        scenery: polylines kept for plotting, e.g. ``{"roadside": [array (k, 2), ...]}``.
        attributes: free descriptive metadata (crash type, generator parameters, ...).
    """

    case_id: str
    ego: Participant
    opponent: Participant
    mu: float
    obstructions: tuple[np.ndarray, ...] = ()
    weight: float = 1.0
    source: str = ""
    mu_series: np.ndarray | None = None
    scenery: dict[str, list[np.ndarray]] = field(default_factory=dict)
    attributes: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "case_id", str(self.case_id))
        polygons = []
        for polygon in self.obstructions:
            vertices = np.array(polygon, dtype=np.float64)
            if vertices.ndim == 2 and vertices.shape[0] >= 2 and np.array_equal(vertices[0], vertices[-1]):
                vertices = vertices[:-1]  # explicitly closed ring: drop the repeated first point
            polygons.append(vertices)
        object.__setattr__(self, "obstructions", tuple(polygons))
        if self.mu_series is not None:
            object.__setattr__(self, "mu_series", _as_vector(self.mu_series))

    def replace(self, **changes: Any) -> Case:
        """A copy with some fields changed."""
        return replace(self, **changes)

    def validate(self, shapes: Sequence[ShapeChecks | None] | None = None) -> Case:
        """Check the case; return it unchanged or raise :class:`InputError` with the location.

        ``shapes``: the shapely checks of its obstructions where the caller has them already
        (:func:`obstruction_shapes`, which finds them for many cases at once).
        """
        try:
            self._validate(shapes)
        except InputError as error:
            raise error.located(case=self.case_id, file=self.source or None) from None
        return self

    def _validate(self, shapes: Sequence[ShapeChecks | None] | None) -> None:
        if not self.case_id.strip():
            raise InputError("the case has an empty case_id")
        for role in ("ego", "opponent"):
            _validate_participant(getattr(self, role), role)
        if self.ego.kind != "car":
            raise InputError(f"the ego must be a passenger car ('car'), not {self.ego.kind!r}", table="ego")
        if not (math.isfinite(self.mu) and 0.0 < self.mu <= MU_MAX):
            raise InputError(f"road friction mu must be in (0, {MU_MAX}], got {shown(self.mu)}", column="mu")
        if not (math.isfinite(self.weight) and 0.0 < self.weight <= MAX_WEIGHT):
            raise InputError(f"expansion weight must be a positive number of at most {MAX_WEIGHT:g}, got {shown(self.weight)}", column="weight")
        ego_t, opp_t = self.ego.trajectory.t, self.opponent.trajectory.t
        start, end = max(ego_t[0], opp_t[0]), min(ego_t[-1], opp_t[-1])
        if end <= start:
            raise InputError(
                f"the recordings of ego ({ego_t[0]:g}..{ego_t[-1]:g} s) and opponent "
                f"({opp_t[0]:g}..{opp_t[-1]:g} s) do not overlap in time",
                column="t",
            )
        _validate_apart_at_start(self, start)
        if self.mu_series is not None:
            series = self.mu_series
            if series.shape[0] != len(self.ego.trajectory):
                raise InputError(
                    f"mu_series has {series.shape[0]} values for {len(self.ego.trajectory)} ego samples",
                    column="mu_series",
                )
            bad = np.flatnonzero(~(np.isfinite(series) & (series > 0.0) & (series <= MU_MAX)))
            if bad.size:
                raise InputError(f"friction {shown(series[bad[0]])} out of (0, {MU_MAX}]", column="mu_series", row=int(bad[0]) + 1)
        for index, polygon in enumerate(self.obstructions):
            validate_polygon(polygon, index, None if shapes is None else shapes[index])


def _validate_apart_at_start(case: Case, start: float) -> None:
    """Reject footprints that already overlap at the first common sample: such a recording
    starts inside the crash, so there is nothing to simulate (MODEL.md section 1). The same
    overlap test (touching counts) as the paper filter's search for the first contact."""
    sizes = [(part.length_m, part.width_m) for part in (case.ego, case.opponent)]
    if first_overlap_index(_pose_at(case.ego.trajectory, start), _pose_at(case.opponent.trajectory, start), *sizes) is not None:
        raise InputError(
            f"the footprints of ego and opponent already overlap at the first common sample (t = {start:g} s): "
            "the recording must start before the crash",
            column="t",
        )


def _pose_at(trajectory: Trajectory, t: float) -> dict[str, np.ndarray]:
    """x, y [m] and psi [rad] at time ``t`` [s], as arrays of one sample (headings unwrapped
    before they are interpolated)."""
    columns = (trajectory.x, trajectory.y, trajectory.psi)
    if trajectory.t[0] == t:  # the first sample: what the interpolation gives there, without its cost
        at_t = [values[:1] for values in columns]
    else:
        at_t = [np.interp([t], trajectory.t, values) for values in (columns[0], columns[1], np.unwrap(columns[2]))]
    return {name: np.asarray(values, dtype=np.float64) for name, values in zip(("x", "y", "psi"), at_t)}


def _validate_participant(participant: Participant, role: str) -> None:
    if participant.kind not in PARTICIPANT_KINDS:
        raise InputError(
            f"unknown participant kind {participant.kind!r} (known: {', '.join(PARTICIPANT_KINDS)})",
            table=role,
            column="kind",
        )
    for name in ("length_m", "width_m"):
        value = getattr(participant, name)
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
            raise InputError(f"{name} must be a positive length, got {shown(value)}", table=role, column=name)
        if value > MAX_SIZE_M:
            raise InputError(f"{name} {value:g} m is more than {MAX_SIZE_M:g} m", table=role, column=name)
    trajectory = t = participant.trajectory
    if _plausible(t.t, t.x, t.y, t.psi, t.v, t.a, MAX_COORDINATE_M, SPEED_NOISE_MPS, MAX_HEADING_RAD, MAX_SPEED_MPS, MAX_ACCELERATION_MPS2):
        return  # the checks below would all pass: they are run to find the first failing one
    table = f"{role} trajectory"
    n = len(trajectory)
    for name in TRAJECTORY_COLUMNS:
        column = getattr(trajectory, name)
        if column.shape[0] != n:
            raise InputError(f"column has {column.shape[0]} values, column t has {n}", table=table, column=name)
        if not np.isfinite(column).all():
            row = int(np.flatnonzero(~np.isfinite(column))[0])
            raise InputError(f"value {shown(column[row])} is not a finite number", table=table, column=name, row=row + 1)
        if name in ("x", "y") and (far := np.flatnonzero(np.abs(column) > MAX_COORDINATE_M)).size:
            raise InputError(f"position {column[far[0]]:g} m is beyond {MAX_COORDINATE_M:g} m", table=table, column=name, row=int(far[0]) + 1)
        bound = {"psi": (MAX_HEADING_RAD, "heading", "rad"), "v": (MAX_SPEED_MPS, "speed", "m/s"), "a": (MAX_ACCELERATION_MPS2, "acceleration", "m/s^2")}.get(name)
        if bound is not None and (far := np.flatnonzero(np.abs(column) > bound[0])).size:
            raise InputError(f"{bound[1]} {column[far[0]]:g} {bound[2]} is beyond {bound[0]:g} {bound[2]}", table=table, column=name, row=int(far[0]) + 1)
    if n < 2:
        raise InputError(f"a trajectory needs at least 2 samples, got {n}", table=table)
    steps = np.diff(trajectory.t)
    if steps.min() <= 0.0:
        row = int(np.flatnonzero(steps <= 0.0)[0]) + 1
        raise InputError(
            f"time is not increasing: {trajectory.t[row]:g} s follows {trajectory.t[row - 1]:g} s",
            table=table,
            column="t",
            row=row + 1,
        )
    if trajectory.v.min() < -SPEED_NOISE_MPS:
        row = int(np.flatnonzero(trajectory.v < -SPEED_NOISE_MPS)[0])
        raise InputError(
            f"speed {trajectory.v[row]:g} m/s is negative (reversing is not modelled)",
            table=table,
            column="v",
            row=row + 1,
        )


@nb.njit(cache=True)
def _plausible(t, x, y, psi, v, a, max_coordinate, speed_noise, max_heading, max_speed, max_accel):
    """Whether a trajectory (its columns, :data:`TRAJECTORY_COLUMNS`) passes every check of
    :func:`_validate_participant`, in one compiled pass: columns of one length, at least 2
    samples, finite values, positions within ``max_coordinate`` [m], time increasing, speeds
    not below ``-speed_noise`` [m/s], headings, speeds and accelerations within their bounds."""
    n = t.shape[0]
    if n < 2 or x.shape[0] != n or y.shape[0] != n or psi.shape[0] != n or v.shape[0] != n or a.shape[0] != n:
        return False
    for i in range(n):
        if not (np.isfinite(t[i]) and np.isfinite(x[i]) and np.isfinite(y[i]) and np.isfinite(psi[i])
                and np.isfinite(v[i]) and np.isfinite(a[i])):
            return False
        if abs(x[i]) > max_coordinate or abs(y[i]) > max_coordinate or v[i] < -speed_noise:
            return False
        if abs(psi[i]) > max_heading or v[i] > max_speed or abs(a[i]) > max_accel:
            return False
        if i > 0 and t[i] - t[i - 1] <= 0.0:
            return False
    return True


#: What shapely finds of an obstruction polygon: the area of its convex hull [m^2], and
#: whether it is valid (simple).
ShapeChecks = tuple[float, bool]


def obstruction_shapes(cases: Sequence[Case]) -> list[list[ShapeChecks | None]]:
    """:data:`ShapeChecks` of every obstruction of every case (per case, per obstruction), in
    a few vectorised shapely calls: the geometries are those :func:`validate_polygon` makes,
    one at a time. None for a polygon that it rejects before it asks shapely (one that is not
    a finite (k >= 3, 2) float array within the coordinate bound)."""
    import shapely

    polygons_of = [case.obstructions if isinstance(case, Case) else () for case in cases]  # a non-case fails later, as it did
    out: list[list[ShapeChecks | None]] = [[None] * len(polygons) for polygons in polygons_of]
    where = [(i, j) for i, polygons in enumerate(polygons_of) for j, p in enumerate(polygons)
             if p.dtype == np.float64 and p.ndim == 2 and p.shape[0] >= 3 and p.shape[1] == 2]
    if not where:
        return out
    polygons = [polygons_of[i][j] for i, j in where]
    sizes = np.array([p.shape[0] for p in polygons])
    coords = np.concatenate(polygons)
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    inside = np.logical_and.reduceat((np.abs(coords) <= MAX_COORDINATE_M).all(axis=1), starts)  # NaN fails too
    shapes = shapely.polygons(shapely.linearrings(coords, indices=np.repeat(np.arange(len(polygons)), sizes)))
    area = shapely.area(shapely.convex_hull(shapes))
    valid = shapely.is_valid(shapes)
    for (i, j), ok, hull, simple in zip(where, inside.tolist(), area.tolist(), valid.tolist()):
        out[i][j] = (hull, simple) if ok else None
    return out


def validate_polygon(polygon: np.ndarray, index: int, shape: ShapeChecks | None = None) -> None:
    """Check one obstruction polygon (number ``index``): finite, within the coordinate bound, >= 3
    distinct points, area, simple. ``shape``: shapely's findings, where the caller has them
    (:func:`obstruction_shapes`)."""
    from shapely.geometry import Polygon
    from shapely.validation import explain_validity

    table = "obstructions"
    number = index + 1  # messages count rows (and obstructions) from 1
    if polygon.ndim != 2 or polygon.shape[1] != 2:
        raise InputError(f"obstruction {number} must be an array of (x, y) vertices", table=table, row=number)
    plain = polygon.dtype == np.float64  # the usual: one test, and the points as Python floats at once
    if not (plain and (np.abs(polygon) <= MAX_COORDINATE_M).all()):  # NaN fails too
        bad = np.flatnonzero(~np.isfinite(polygon).all(axis=1))
        if bad.size:
            raise InputError(f"obstruction {number} has a non-finite vertex {int(bad[0]) + 1}", table=table, row=number)
        far = np.flatnonzero((np.abs(polygon) > MAX_COORDINATE_M).any(axis=1))
        if far.size:
            raise InputError(f"obstruction {number} has vertex {int(far[0]) + 1} beyond {MAX_COORDINATE_M:g} m", table=table, row=number)
    points = polygon.tolist() if plain else [(float(x), float(y)) for x, y in polygon]
    distinct = len(set(map(tuple, points)))
    if distinct < 3:
        raise InputError(
            f"obstruction {number} has {distinct} distinct points; a polygon needs at least 3",
            table=table,
            row=number,
        )
    if shape is None:
        geometry = Polygon(polygon)
        shape = (geometry.convex_hull.area, geometry.is_valid)
    if shape[0] <= 1e-9:
        raise InputError(f"obstruction {number} has zero area (its points are collinear)", table=table, row=number)
    if not shape[1]:
        reason = explain_validity(Polygon(polygon))
        raise InputError(f"obstruction {number} is not a simple polygon: {reason}", table=table, row=number)


@dataclass(frozen=True)
class Rejection:
    """A case that was not admitted, with the reason (part of every result)."""

    case_id: str
    source: str
    reason: str

    def as_dict(self) -> dict[str, str]:
        return {"case_id": self.case_id, "source": self.source, "reason": self.reason}
