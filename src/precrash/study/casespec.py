"""The case set of a study: how every process loads it, and a fingerprint that proves it is the same.

Workers (local processes or Dask workers) load the case set themselves, once each, from a
:class:`CaseSpec`; the fingerprint they compute must equal the one of the process that planned
the run, so that no chunk is ever simulated on other cases than the study's.
"""

from __future__ import annotations

import hashlib
import threading
from dataclasses import dataclass

import numpy as np

from ..cases.caseset import CaseSet
from ..cases.sources import load_cases
from ..errors import PrecrashError

#: CaseSet arrays that determine the simulation (everything the kernel reads, plus ids and weights).
_FINGERPRINT_ARRAYS = (
    "t0", "n_samples", "k_contact", "contact_recorded",
    "ego_x", "ego_y", "ego_psi", "ego_v", "ego_a", "ego_s",
    "opp_x", "opp_y", "opp_psi", "opp_v", "opp_a",
    "ego_length", "ego_width", "opp_length", "opp_width", "opp_kind",
    "mu", "weight", "poly_offsets", "vertex_offsets", "vertices",
)  # fmt: skip


@dataclass(frozen=True)
class CaseSpec:
    """Everything needed to load a study's case set: source, filter, case ids, grid step [s], and
    how the source is read (``via``, ``esmini``: see :func:`~precrash.cases.sources.load_cases`)."""

    source: str
    paper_filter: bool
    case_ids: tuple[str, ...] | None
    dt_s: float
    via: str | None = None
    esmini: str | None = None

    def load(self) -> CaseSet:
        return load_cases(self.source, paper_filter=self.paper_filter, dt=self.dt_s, case_ids=self.case_ids, via=self.via, esmini=self.esmini)


def fingerprint(cases: CaseSet) -> str:
    """SHA-256 over the case ids, the grid step and every array the engine reads."""
    digest = hashlib.sha256()
    digest.update("\n".join(map(str, cases.case_ids)).encode())
    digest.update(np.float64(cases.dt).tobytes())
    for name in _FINGERPRINT_ARRAYS:
        array = np.ascontiguousarray(getattr(cases, name))
        digest.update(name.encode())
        digest.update(str(array.shape).encode())
        digest.update(array.tobytes())
    return digest.hexdigest()


class _Cache:
    """One loaded case set per process (shared by the threads of a Dask worker)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._spec: CaseSpec | None = None
        self._cases: CaseSet | None = None
        self._fingerprint = ""
        self._subsets: dict[tuple[int, int], CaseSet] = {}

    def get(self, spec: CaseSpec, expected_fingerprint: str) -> CaseSet:
        with self._lock:
            if self._spec != spec:
                cases = spec.load()
                self._spec, self._cases, self._fingerprint, self._subsets = spec, cases, fingerprint(cases), {}
            if self._fingerprint != expected_fingerprint:
                raise PrecrashError(
                    f"the cases loaded from {spec.source!r} in this worker differ from those the run was planned with "
                    "(is the source the same file on every machine?)"
                )
            assert self._cases is not None  # loaded together with self._spec above
            return self._cases

    def block(self, spec: CaseSpec, expected_fingerprint: str, start: int, stop: int) -> CaseSet:
        """Cases ``start:stop`` of the study's case set (kept for the next chunk with the same block)."""
        cases = self.get(spec, expected_fingerprint)
        if start == 0 and stop == len(cases):
            return cases
        with self._lock:
            if (start, stop) not in self._subsets:
                self._subsets[(start, stop)] = cases.subset(np.arange(start, stop))
            return self._subsets[(start, stop)]

    def prime(self, spec: CaseSpec, cases: CaseSet, cases_fingerprint: str) -> None:
        """Use an already loaded case set (the in-process executor)."""
        with self._lock:
            self._spec, self._cases, self._fingerprint, self._subsets = spec, cases, cases_fingerprint, {}


#: The process-wide cache.
CASES = _Cache()


def study_cases(results) -> CaseSet:
    """The case set of a study run (a :class:`~precrash.study.results.StudyRun`): the one this
    process holds already (simulated just now), else loaded and checked against the run's
    fingerprint, when the manifest has one."""
    from .sweep import plan_configurations

    source = results.study.cases
    spec = CaseSpec(source.source, source.paper_filter, tuple(source.case_ids) if source.case_ids is not None else None,
                    plan_configurations(results.study)[0].configuration.plant.dt_s, source.via, source.esmini)
    expected = results.manifest.get("cases_fingerprint")
    return CASES.get(spec, expected) if expected else spec.load()
