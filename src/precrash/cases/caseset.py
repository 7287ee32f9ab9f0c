"""The struct-of-arrays case set that the engine consumes directly.

:class:`CaseSet` holds ``n`` validated cases resampled to the simulation grid (10 ms by
default): trajectories as ``(n, T)`` arrays padded with their last value, ``n_samples`` saying
how many of the ``T`` columns are recorded (:attr:`CaseSet.valid` is the mask), the footprint
sizes, friction, weights, and the view obstructions as flat vertex arrays with offsets.
Cases that fail validation are not in the arrays; they are listed in :attr:`CaseSet.rejected`
with their reason.
"""

from __future__ import annotations

import dataclasses
import hashlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numba as nb
import numpy as np

from ..errors import InputError
from ..geometry import first_overlap_index, unwrap
from .model import KIND_CODE, Case, Rejection, obstruction_shapes


def _case_key(case_id: str) -> int:
    """64-bit key of a case id (blake2b; stable across runs and machines)."""
    return int.from_bytes(hashlib.blake2b(str(case_id).encode("utf-8"), digest_size=8).digest(), "little")


#: The simulation step [s] (MODEL.md section 2): the grid case sets are laid on unless a
#: configuration asks for another; equal to the default of ``plant.dt_s`` (the cases layer is
#: below the systems: tests/test_one_default.py checks that they agree).
DEFAULT_DT_S = 0.01


@dataclass(frozen=True)
class Resampled:
    """One case on the simulation grid (the rows of a :class:`CaseSet`).

    ``contact``: index of the first grid sample at which the footprints overlap (touching
    counts), None when they never do.
    """

    t0: float
    ego: dict[str, np.ndarray]
    opp: dict[str, np.ndarray]
    mu_series: np.ndarray | None
    contact: int | None


def resample_case(case: Case, dt: float = DEFAULT_DT_S) -> Resampled:
    """Resample both trajectories of a validated case to the common grid ``t0 + k dt``.

    The grid starts at the later of the two first samples and ends at the last grid point not
    after the earlier of the two last samples. Headings are unwrapped before interpolation;
    speeds are clipped at 0 (small negative values are measurement noise).
    """
    ego_t, opp_t = case.ego.trajectory.t, case.opponent.trajectory.t
    t0 = float(max(ego_t[0], opp_t[0]))
    t_end = float(min(ego_t[-1], opp_t[-1]))
    n = int(np.floor((t_end - t0) / dt + 1e-6)) + 1
    grid = t0 + dt * np.arange(n)
    grid[-1] = min(grid[-1], t_end)  # guard against rounding past the recording

    def sample(trajectory) -> dict[str, np.ndarray]:
        t = trajectory.t
        first = int(np.searchsorted(t, t0 - 1e-9)) if t.shape[0] >= n else 0  # too few samples to be on the grid
        if t.shape[0] - first >= n and np.abs(t[first : first + n] - grid).max() < 1e-9:
            rows = slice(first, first + n)  # already on the grid: no interpolation
            return {
                "x": trajectory.x[rows].copy(),
                "y": trajectory.y[rows].copy(),
                "psi": unwrap(trajectory.psi)[rows],
                "v": np.maximum(trajectory.v[rows], 0.0),
                "a": trajectory.a[rows].copy(),
            }
        plain, columns = _interp_track(grid, t, trajectory.x, trajectory.y, trajectory.psi, trajectory.v, trajectory.a)
        if plain:
            return {"x": columns[0], "y": columns[1], "psi": columns[2], "v": np.maximum(columns[3], 0.0), "a": columns[4]}
        return {
            "x": np.interp(grid, t, trajectory.x),
            "y": np.interp(grid, t, trajectory.y),
            "psi": np.interp(grid, t, unwrap(trajectory.psi)),
            "v": np.maximum(np.interp(grid, t, trajectory.v), 0.0),
            "a": np.interp(grid, t, trajectory.a),
        }

    mu_series = None
    if case.mu_series is not None:
        mu_series = np.interp(grid, ego_t, case.mu_series)
    ego, opp = sample(case.ego.trajectory), sample(case.opponent.trajectory)
    contact = first_overlap_index(ego, opp, (case.ego.length_m, case.ego.width_m), (case.opponent.length_m, case.opponent.width_m))
    return Resampled(t0=t0, ego=ego, opp=opp, mu_series=mu_series, contact=contact)


@nb.njit(cache=True)
def _interp_track(grid, t, x, y, psi, v, a):
    """(plain, (5, n) array): ``np.interp(grid, t, column)`` of the columns x, y,
    ``unwrap(psi)``, v and a, in one compiled pass, with NumPy's arithmetic: at a sample its
    value, between samples ``slope * (g - t[j]) + column[j]`` with ``slope`` the quotient of
    the differences, outside the recording the end values.

    ``plain`` is False (and the array unfilled) unless the columns have as many values as
    ``t``, ``t`` increases strictly and every value is finite, as in every validated case; the
    caller interpolates (or fails on) other recordings with NumPy itself.
    """
    m, n = t.shape[0], grid.shape[0]
    out = np.empty((5, n))
    if m < 2 or x.shape[0] != m or y.shape[0] != m or psi.shape[0] != m or v.shape[0] != m or a.shape[0] != m:
        return False, out
    for k in range(m):
        if not (np.isfinite(t[k]) and np.isfinite(x[k]) and np.isfinite(y[k]) and np.isfinite(psi[k])
                and np.isfinite(v[k]) and np.isfinite(a[k])):
            return False, out
        if k > 0 and not t[k] > t[k - 1]:
            return False, out
    for i in range(n):
        if not np.isfinite(grid[i]):
            return False, out
    unwrapped = _unwrap(psi)
    # the segment of each grid point: t[j] <= g < t[j + 1]; -1 at or before the first sample,
    # m - 1 at or after the last one (there: that end's value)
    segment = np.empty(n, dtype=np.int64)
    j = 0
    for i in range(n):
        g = grid[i]
        if g <= t[0]:
            segment[i] = -1
        elif g >= t[m - 1]:
            segment[i] = m - 1
        else:
            while j > 0 and t[j] > g:
                j -= 1
            while t[j + 1] <= g:
                j += 1
            segment[i] = j
    _interp_column(grid, t, x, segment, out[0])
    _interp_column(grid, t, y, segment, out[1])
    _interp_column(grid, t, unwrapped, segment, out[2])
    _interp_column(grid, t, v, segment, out[3])
    _interp_column(grid, t, a, segment, out[4])
    return True, out


@nb.njit(cache=True)
def _unwrap(psi):
    """:func:`~precrash.geometry.unwrap` of finite headings [rad], with its arithmetic (and its
    signs of zero: the running sum of turns starts from the first turn, and headings without
    a turn are kept as they are)."""
    m = psi.shape[0]
    turns = np.empty(m)
    turns[0] = 0.0
    any_turn = False
    for k in range(1, m):
        turns[k] = np.rint((psi[k] - psi[k - 1]) / (2.0 * np.pi))
        any_turn = any_turn or turns[k] != 0.0
    if not any_turn:
        return psi
    out = np.empty(m)
    out[0] = psi[0] - 2.0 * np.pi * 0.0
    total = 0.0
    for k in range(1, m):
        total = turns[k] if k == 1 else total + turns[k]
        out[k] = psi[k] - 2.0 * np.pi * total
    return out


@nb.njit(cache=True)
def _interp_column(grid, t, column, segment, out):
    """Fill ``out`` with ``np.interp(grid, t, column)``, given each grid point's segment."""
    m = t.shape[0]
    slopes = np.empty(m - 1)
    for k in range(m - 1):
        slopes[k] = (column[k + 1] - column[k]) / (t[k + 1] - t[k])
    for i in range(grid.shape[0]):
        j, g = segment[i], grid[i]
        if j < 0:
            out[i] = column[0]
        elif j == m - 1 or t[j] == g:
            out[i] = column[j]
        else:
            value = slopes[j] * (g - t[j]) + column[j]
            if np.isnan(value):  # as NumPy: from the other end, then the common value
                value = slopes[j] * (g - t[j + 1]) + column[j + 1]
                if np.isnan(value) and column[j] == column[j + 1]:
                    value = column[j]
            out[i] = value


@dataclass(frozen=True, eq=False)
class CaseSet:
    """Validated cases as arrays shaped ``(n_cases, n_steps)`` (see the module docstring).

    Attributes (all NumPy arrays, float64 unless noted):
        case_ids: (n,) str.
        dt: grid step [s].
        t0: (n,) time of the first grid sample [s].
        n_samples: (n,) int64, recorded samples on the grid.
        k_contact: (n,) int64, index of the recorded first contact (first overlapping sample;
            the last sample where the recording never overlaps, see ``contact_recorded``).
        contact_recorded: (n,) bool, whether the recorded footprints overlap at all.
        ego_x, ego_y, ego_psi, ego_v, ego_a: (n, T) ego recording [m, m, rad, m/s, m/s^2].
        ego_s: (n, T) arc length of the ego's recorded path [m].
        opp_x, opp_y, opp_psi, opp_v, opp_a: (n, T) opponent recording.
        ego_length, ego_width, opp_length, opp_width: (n,) footprint sizes [m].
        opp_kind: (n,) int64 code of :data:`~precrash.cases.model.KIND_CODE`.
        mu: (n,) road friction [-]; weight: (n,) expansion weight [-].
        poly_offsets: (n + 1,) int64; polygons of case i are ``poly_offsets[i]:poly_offsets[i+1]``.
        vertex_offsets: (P + 1,) int64; vertices of polygon p are ``vertex_offsets[p]:vertex_offsets[p+1]``.
        vertices: (V, 2) obstruction vertices [m].
        cases: the source :class:`Case` objects (scenery, attributes, provenance).
        rejected: cases that were not admitted, with reasons.
    """

    case_ids: np.ndarray
    dt: float
    t0: np.ndarray
    n_samples: np.ndarray
    k_contact: np.ndarray
    contact_recorded: np.ndarray
    ego_x: np.ndarray
    ego_y: np.ndarray
    ego_psi: np.ndarray
    ego_v: np.ndarray
    ego_a: np.ndarray
    ego_s: np.ndarray
    opp_x: np.ndarray
    opp_y: np.ndarray
    opp_psi: np.ndarray
    opp_v: np.ndarray
    opp_a: np.ndarray
    ego_length: np.ndarray
    ego_width: np.ndarray
    opp_length: np.ndarray
    opp_width: np.ndarray
    opp_kind: np.ndarray
    mu: np.ndarray
    weight: np.ndarray
    poly_offsets: np.ndarray
    vertex_offsets: np.ndarray
    vertices: np.ndarray
    cases: tuple[Case, ...] = ()
    rejected: tuple[Rejection, ...] = field(default=())

    # -- construction ------------------------------------------------------------------------
    @classmethod
    def from_cases(
        cls,
        cases: Iterable[Case],
        *,
        dt: float = DEFAULT_DT_S,
        rejected: Sequence[Rejection] = (),
        strict: bool = False,
        validated: bool = False,
        samples: Sequence[Resampled] | None = None,
    ) -> CaseSet:
        """Validate, resample and pack cases.

        A case that fails validation is rejected with its reason (or, with ``strict=True``, its
        error is raised). Duplicate case ids are rejected too: the second one is listed.
        ``validated``: every case has passed :meth:`Case.validate` already (as the paper filter's
        cases have), so it is not repeated. ``samples``: :func:`resample_case` ``(case, dt)`` of
        each case, in order, where the caller has them already (as the paper filter has).
        """
        admitted: list[Case] = []
        resampled: list[Resampled] = []
        rejections = list(rejected)
        seen: set[str] = set()
        cases = list(cases)
        if samples is not None and len(samples) != len(cases):
            raise ValueError(f"{len(samples)} samples for {len(cases)} cases")
        shapes = None if validated else obstruction_shapes(cases)
        for i, case in enumerate(cases):
            try:
                if shapes is not None:
                    case.validate(shapes[i])
                if case.case_id in seen:
                    raise InputError("duplicate case_id in the case set", case=case.case_id, file=case.source or None)
                sample = resample_case(case, dt) if samples is None else samples[i]
                if sample.ego["x"].shape[0] < 2:
                    raise InputError(
                        f"the recordings overlap for less than one {dt * 1000:g} ms step",
                        case=case.case_id,
                        file=case.source or None,
                    )
            except InputError as error:
                if strict:
                    raise
                rejections.append(Rejection(case.case_id, case.source, str(error)))
                continue
            seen.add(case.case_id)
            admitted.append(case)
            resampled.append(sample)
        return cls._pack(admitted, resampled, dt, tuple(rejections))

    @classmethod
    def _pack(cls, cases: list[Case], samples: list[Resampled], dt: float, rejected: tuple[Rejection, ...]) -> CaseSet:
        n = len(cases)
        lengths = np.array([s.ego["x"].shape[0] for s in samples], dtype=np.int64)
        width = int(lengths.max()) if n else 1

        def padded(part: str, name: str) -> np.ndarray:
            out = np.empty((n, width))
            for i, s in enumerate(samples):
                column = getattr(s, part)[name]
                out[i, : column.shape[0]] = column
                out[i, column.shape[0] :] = column[-1]
            return out

        arrays = {f"{prefix}_{name}": padded(part, name) for prefix, part in (("ego", "ego"), ("opp", "opp")) for name in ("x", "y", "psi", "v", "a")}
        # the padding repeats the last sample: its steps are 0, and the running sum stays put
        ego_s = np.zeros((n, width))
        np.cumsum(np.hypot(np.diff(arrays["ego_x"], axis=1), np.diff(arrays["ego_y"], axis=1)), axis=1, out=ego_s[:, 1:])
        recorded = np.array([s.contact is not None for s in samples], dtype=bool)
        k_contact = np.array([lengths[i] - 1 if s.contact is None else s.contact for i, s in enumerate(samples)], dtype=np.int64)
        poly_offsets = [0]
        vertex_offsets = [0]
        vertices: list[np.ndarray] = []
        for case in cases:
            for polygon in case.obstructions:
                vertices.append(polygon)
                vertex_offsets.append(vertex_offsets[-1] + polygon.shape[0])
            poly_offsets.append(len(vertex_offsets) - 1)
        return cls(
            case_ids=np.array([c.case_id for c in cases], dtype=object),
            dt=float(dt),
            t0=np.array([s.t0 for s in samples], dtype=np.float64),
            n_samples=lengths,
            k_contact=k_contact,
            contact_recorded=recorded,
            ego_s=ego_s,
            ego_length=np.array([c.ego.length_m for c in cases], dtype=np.float64),
            ego_width=np.array([c.ego.width_m for c in cases], dtype=np.float64),
            opp_length=np.array([c.opponent.length_m for c in cases], dtype=np.float64),
            opp_width=np.array([c.opponent.width_m for c in cases], dtype=np.float64),
            opp_kind=np.array([KIND_CODE[c.opponent.kind] for c in cases], dtype=np.int64),
            mu=np.array([c.mu for c in cases], dtype=np.float64),
            weight=np.array([c.weight for c in cases], dtype=np.float64),
            poly_offsets=np.array(poly_offsets, dtype=np.int64),
            vertex_offsets=np.array(vertex_offsets, dtype=np.int64),
            vertices=np.concatenate(vertices).astype(np.float64) if vertices else np.zeros((0, 2)),
            cases=tuple(cases),
            rejected=rejected,
            **arrays,
        )

    # -- views -------------------------------------------------------------------------------
    def __len__(self) -> int:
        return int(self.case_ids.shape[0])

    @property
    def n_steps(self) -> int:
        """Padded number of grid samples T."""
        return int(self.ego_x.shape[1])

    @property
    def valid(self) -> np.ndarray:
        """(n, T) bool: which columns are recorded samples."""
        return np.arange(self.n_steps)[None, :] < self.n_samples[:, None]

    @property
    def case_keys(self) -> np.ndarray:
        """(n,) uint64 keys of the case ids, for per-case random draws independent of order."""
        keys = self.__dict__.get("_case_keys")
        if keys is None:
            keys = np.array([_case_key(c) for c in self.case_ids], dtype=np.uint64)
            object.__setattr__(self, "_case_keys", keys)
        return keys

    @property
    def opp_s(self) -> np.ndarray:
        """(n, T) arc length of the opponent's recorded path [m] (the path of the ``intent``
        prediction): 0 at the first sample, the sum of the straight steps after it."""
        arc = self.__dict__.get("_opp_s")
        if arc is None:
            steps = np.hypot(np.diff(self.opp_x, axis=1), np.diff(self.opp_y, axis=1))
            arc = np.concatenate([np.zeros((len(self), 1)), np.cumsum(steps, axis=1)], axis=1)
            object.__setattr__(self, "_opp_s", arc)
        return arc

    @property
    def t_contact(self) -> np.ndarray:
        """(n,) recorded time of first contact t_c [s]."""
        return self.t0 + self.dt * self.k_contact

    def index_of(self, case_id: str) -> int:
        hits = np.flatnonzero(self.case_ids == str(case_id))
        if not hits.size:
            rejected = [r for r in self.rejected if r.case_id == str(case_id)]
            if rejected:
                raise InputError(f"case {case_id!r} was rejected: {rejected[0].reason}")
            ids = [str(c) for c in self.case_ids]
            examples = ", ".join(ids[:3]) + (f", ... {ids[-1]}" if len(ids) > 3 else "")
            raise InputError(f"no case {case_id!r} in this case set of {len(self)} cases; its ids look like {examples or '(none)'}")
        return int(hits[0])

    def obstructions_of(self, i: int) -> list[np.ndarray]:
        """Obstruction polygons of case i as (k, 2) arrays."""
        first, last = self.poly_offsets[i], self.poly_offsets[i + 1]
        return [self.vertices[self.vertex_offsets[p] : self.vertex_offsets[p + 1]] for p in range(first, last)]

    def subset(self, indices: Sequence[int] | np.ndarray) -> CaseSet:
        """The cases at ``indices`` (in that order) as a new case set.

        The arrays are sliced, not rebuilt: the result equals packing those cases afresh
        (trajectories padded to the longest of them, the same contact indices and arc lengths),
        without validating, resampling and detecting contact again.
        """
        index = np.asarray(indices, dtype=np.int64).reshape(-1)
        width = int(self.n_samples[index].max()) if index.size else 1
        per_case: dict[str, Any] = {}
        for spec in dataclasses.fields(self):
            value = getattr(self, spec.name)
            if spec.name in ("poly_offsets", "vertex_offsets", "vertices") or not isinstance(value, np.ndarray):
                continue
            per_case[spec.name] = value[index, :width] if value.ndim == 2 else value[index]
        polygons = [np.arange(self.poly_offsets[i], self.poly_offsets[i + 1]) for i in index]
        chosen = np.concatenate(polygons).astype(np.int64) if polygons else np.zeros(0, dtype=np.int64)
        poly_offsets = np.concatenate([[0], np.cumsum([len(p) for p in polygons], dtype=np.int64)]).astype(np.int64)
        sizes = self.vertex_offsets[chosen + 1] - self.vertex_offsets[chosen]
        vertex_offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        blocks = [self.vertices[self.vertex_offsets[q] : self.vertex_offsets[q + 1]] for q in chosen]
        return dataclasses.replace(
            self,
            **per_case,
            poly_offsets=poly_offsets,
            vertex_offsets=vertex_offsets,
            vertices=np.concatenate(blocks) if blocks else np.zeros((0, 2)),
            cases=tuple(self.cases[i] for i in index),
        )

    def __iter__(self):
        return iter(self.cases)
