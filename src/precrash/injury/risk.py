"""Injury risk functions as a component with a registry of slots.

A *slot* is (population, impact, severity): who is hurt, in which impact, at which severity.
A slot holds, in a stated order, the published risk functions registered for it -- each with
its citation, domain, where and how its coefficients were read and how sure that is, the label
it carries in every table and figure, and the values (printed in the source or computed from
its coefficients) that a test reproduces -- or it stays empty with the reason. The first
function of a slot serves it unless a study chooses another (``injury.<slot> = "<id>"``,
:meth:`RiskRegistry.choose`). Nothing is ever invented: an empty slot gives NaN.

Two forms: :class:`LogisticRisk` (P = 1 / (1 + exp(-(b0 + b1 x)))) and :class:`PowerRisk`
(P = min(1, (x / x_ref) ** k), the form of Joksch's rule of thumb). The coefficients are kept in
the unit of their source (``source_unit``, e.g. mph); the stimulus a function is called with is
always in km/h, and the function converts. The project's registry is
:func:`precrash.injury.published.default_registry`; a user who holds a function (e.g. from GIDAS
membership) registers it with :meth:`RiskRegistry.register`, and :func:`verify_printed_values`
checks it against its values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd

#: Populations and the impact types each distinguishes.
POPULATIONS: dict[str, tuple[str, ...]] = {
    # A car occupant (the driver) in a collision with another car; impact type from the PDOF.
    "car_occupant": ("frontal", "near_side", "far_side", "rear"),
    # A car occupant in a collision with a bicycle.
    "car_occupant_vs_cyclist": ("any",),
    # A cyclist struck by (or striking) a car.
    "cyclist": ("any",),
}
SEVERITIES = ("MAIS2+", "MAIS3+", "fatal")
#: Spellings of a severity in a study file's keys (``injury.car_occupant.frontal.mais3``).
SEVERITY_ALIASES = {"mais2": "MAIS2+", "mais2+": "MAIS2+", "mais3": "MAIS3+", "mais3+": "MAIS3+",
                    "fatal": "fatal", "killed": "fatal"}
#: The stimuli a risk function may take (all in km/h); the participant table provides each of them.
STIMULI = ("delta_v_kmh", "car_impact_speed_kmh", "closing_speed_kmh")
#: km/h per unit of a source's stimulus: a function keeps its coefficients in its source's unit.
KMH_PER_UNIT = {"km/h": 1.0, "mph": 1.609344, "m/s": 3.6}


@dataclass(frozen=True)
class RiskSlot:
    population: str
    impact: str
    severity: str

    def __post_init__(self) -> None:
        if self.population not in POPULATIONS:
            raise ValueError(f"unknown population {self.population!r}")
        if self.impact not in POPULATIONS[self.population]:
            raise ValueError(f"population {self.population!r} has no impact type {self.impact!r}")
        if self.severity not in SEVERITIES:
            raise ValueError(f"unknown severity {self.severity!r}")

    @property
    def key(self) -> str:
        return f"{self.population}/{self.impact}/{self.severity}"

    @classmethod
    def parse(cls, key: str) -> RiskSlot:
        """A slot from ``population/impact/severity`` (severity also ``mais2``, ``mais3``, ``killed``)."""
        parts = str(key).split("/")
        if len(parts) != 3:
            raise ValueError(f"a slot is population/impact/severity, not {key!r}")
        population, impact, severity = parts
        return cls(population, impact, SEVERITY_ALIASES.get(severity.lower(), severity))


@dataclass(frozen=True)
class Citation:
    authors: str
    year: int | None  # None where the pages read did not show it
    title: str
    venue: str


@dataclass(frozen=True)
class PrintedValue:
    """A check value: risk ``risk`` (0..1) at stimulus ``x`` [``unit``], and where it is.

    ``computed``: worked out from the coefficients by whoever read them (the project's reference
    file), not printed in the source: it checks the transcription and the unit, not the source.
    """

    x: float
    risk: float
    where: str
    tolerance: float = 0.005  # absolute, on the risk; printed values are rounded
    #: When set, the stimulus at which the function reaches ``risk`` must also lie within this
    #: of ``x`` (needed where the risk saturates, e.g. a power law's risk of 1 at its reference).
    x_tolerance: float | None = None
    unit: str = "km/h"
    computed: bool = False

    @property
    def x_kmh(self) -> float:
        return self.x * KMH_PER_UNIT[self.unit]


def _check_function(function) -> None:
    if function.stimulus not in STIMULI:
        raise ValueError(f"unknown stimulus {function.stimulus!r}")
    if function.source_unit not in KMH_PER_UNIT:
        raise ValueError(f"unknown unit {function.source_unit!r} (one of {', '.join(KMH_PER_UNIT)})")
    if not function.printed and not function.provenance:
        raise ValueError("a risk function needs at least one value printed in its source to check, "
                         "or a provenance note saying how its coefficients were checked instead")


@dataclass(frozen=True)
class LogisticRisk:
    """P = 1 / (1 + exp(-(b0 + b1 * x))) with x the stimulus in the source's unit ``source_unit``.

    Called with the stimulus in km/h (every stimulus of :data:`STIMULI` is), it converts:
    x = stimulus / (km/h per ``source_unit``). ``fixed_covariates`` says at which values further
    covariates of the published model were fixed and folded into ``b0``, or is empty.
    ``provenance`` says how the coefficients were read and cross-checked and how sure that is.
    """

    b0: float
    b1: float
    stimulus: str
    citation: Citation
    domain: str  # stimulus range, population, impact type of the source's data
    where_read: str  # where the coefficients were read
    printed: tuple[PrintedValue, ...]
    fixed_covariates: str = ""
    source_unit: str = "km/h"
    id: str = ""
    provenance: str = ""
    confidence: str = ""

    def __post_init__(self) -> None:
        _check_function(self)

    def __call__(self, x) -> np.ndarray:
        z = self.b0 + self.b1 * (np.asarray(x, dtype=np.float64) / KMH_PER_UNIT[self.source_unit])
        return 1.0 / (1.0 + np.exp(-z))

    def stimulus_at(self, risk: float) -> float:
        """The stimulus [km/h] at which the risk equals ``risk`` (e.g. the 50 % point)."""
        return (math.log(risk / (1.0 - risk)) - self.b0) / self.b1 * KMH_PER_UNIT[self.source_unit]


@dataclass(frozen=True)
class PowerRisk:
    """P = min(1, (x / x_ref) ** exponent) for x >= 0, with x the stimulus in its unit.

    The risk reaches 1 at ``x_ref`` and stays there (a rule of thumb, not a fitted
    probability model: it says nothing above ``x_ref``).
    """

    x_ref: float  # in km/h, the unit of the stimulus
    exponent: float
    stimulus: str
    citation: Citation
    domain: str
    where_read: str
    printed: tuple[PrintedValue, ...]
    fixed_covariates: str = ""
    source_unit: str = "km/h"
    id: str = ""
    provenance: str = ""
    confidence: str = ""

    def __post_init__(self) -> None:
        _check_function(self)
        if not self.x_ref > 0 or not self.exponent > 0:
            raise ValueError("x_ref and exponent must be positive")

    def __call__(self, x) -> np.ndarray:
        ratio = np.maximum(np.asarray(x, dtype=np.float64), 0.0) / self.x_ref
        return np.minimum(1.0, ratio**self.exponent)

    def stimulus_at(self, risk: float) -> float:
        """The stimulus at which the risk equals ``risk`` (0 < risk <= 1)."""
        return self.x_ref * risk ** (1.0 / self.exponent)


#: The function types a slot may hold.
RiskFunction = LogisticRisk | PowerRisk


@dataclass(frozen=True)
class Candidate:
    """A publication found for a slot whose coefficients could not be read (documentation)."""

    citation: Citation
    printed: str  # the values found printed (e.g. in the abstract), as text with units
    why_not: str


@dataclass(frozen=True)
class Registered:
    """A function in a slot, with the label it carries there in every table and figure."""

    function: RiskFunction
    label: str

    @property
    def id(self) -> str:
        return self.function.id


@dataclass(frozen=True)
class SlotEntry:
    """A slot: its functions in the registry's order, the chosen one (default: the first), or
    the reason it is empty and the publications found for it."""

    slot: RiskSlot
    functions: tuple[Registered, ...] = ()
    chosen: str = ""  # id of the function that serves the slot; "" is the first
    reason: str = ""  # why the slot is empty
    candidates: tuple[Candidate, ...] = field(default=())

    @property
    def serving(self) -> Registered | None:
        """The function that serves the slot (the chosen one, else the first), or None."""
        for registered in self.functions:
            if self.chosen and registered.id == self.chosen:
                return registered
        return self.functions[0] if self.functions else None

    @property
    def function(self) -> RiskFunction | None:
        serving = self.serving
        return serving.function if serving is not None else None

    @property
    def ids(self) -> tuple[str, ...]:
        return tuple(r.id for r in self.functions)


class RiskRegistry:
    """Slot -> its published risk functions in order (the serving one first), or why it is empty."""

    def __init__(self, entries: dict[str, SlotEntry]) -> None:
        self._entries = dict(entries)

    def slots(self) -> list[RiskSlot]:
        return [entry.slot for entry in self._entries.values()]

    def entry(self, slot: RiskSlot | str) -> SlotEntry:
        key = slot.key if isinstance(slot, RiskSlot) else slot
        if key not in self._entries:
            raise KeyError(f"no slot {key!r}")
        return self._entries[key]

    def function(self, slot: RiskSlot | str) -> RiskFunction | None:
        """The function that serves the slot, or None where it is empty."""
        return self.entry(slot).function

    def label(self, slot: RiskSlot | str) -> str:
        """The serving function's label in this slot ("" where it is empty)."""
        serving = self.entry(slot).serving
        return serving.label if serving is not None else ""

    def register(self, slot: RiskSlot, function: RiskFunction, label: str = "", *, choose: bool = False) -> RiskRegistry:
        """A new registry with ``function`` last in ``slot`` (first where the slot was empty), after
        it reproduces its check values; ``choose``: it serves the slot. ``label``: how tables name it
        (default: its citation). The function's ``id`` must be new in the slot."""
        failures = verify_printed_values(function)
        if failures:
            raise ValueError(f"{slot.key}: the function does not reproduce its source: " + "; ".join(failures))
        entry = self._entries[slot.key]
        if choose and not function.id:
            raise ValueError(f"{slot.key}: a function that is to be chosen needs an id")
        if function.id in entry.ids:
            raise ValueError(f"{slot.key} holds a function with the id {function.id!r} already")
        label = label or f"{function.citation.authors} ({function.citation.year})"
        entries = dict(self._entries)
        entries[slot.key] = replace(entry, functions=(*entry.functions, Registered(function, label)), reason="",
                                    chosen=function.id if choose else entry.chosen)
        return RiskRegistry(entries)

    def choose(self, choices: dict[str, str]) -> RiskRegistry:
        """A new registry in which function ``id`` serves each slot of ``choices`` (slot key -> id;
        severities also as ``mais2``, ``mais3``, ``killed``). An unknown slot or an id the slot does
        not hold is a ValueError naming them and what there is."""
        entries = dict(self._entries)
        for key, function_id in choices.items():
            try:
                slot = RiskSlot.parse(key)
            except ValueError as error:
                raise ValueError(f"{key}: {error}; slots: {', '.join(self._entries)}") from None
            entry = entries[slot.key]
            if function_id not in entry.ids:
                held = ", ".join(entry.ids) or "none (the slot is empty)"
                raise ValueError(f"{slot.key} holds no function {function_id!r}; it holds {held}")
            entries[slot.key] = replace(entry, chosen=function_id)
        return RiskRegistry(entries)

    def choices(self) -> dict[str, str]:
        """Slot key -> the id of the function that serves it (filled slots only)."""
        return {key: e.serving.id for key, e in self._entries.items() if e.serving is not None}

    def filled(self) -> list[RiskSlot]:
        return [e.slot for e in self._entries.values() if e.functions]

    def empty(self) -> list[RiskSlot]:
        return [e.slot for e in self._entries.values() if not e.functions]

    def table(self) -> pd.DataFrame:
        """One row per slot: the serving function (id, label, citation, stimulus, unit of its
        coefficients), the slot's functions in order, or the reason it is empty (docs/injury.md)."""
        rows = []
        for e in self._entries.values():
            serving = e.serving
            f = serving.function if serving is not None else None
            rows.append({
                "slot": e.slot.key,
                "filled": f is not None,
                "function": "" if serving is None else serving.id,
                "label": "" if serving is None else serving.label,
                "order": " > ".join(e.ids),
                "citation": "" if f is None else f"{f.citation.authors} ({f.citation.year})",
                "stimulus": "" if f is None else f.stimulus,
                "source_unit": "" if f is None else f.source_unit,
                "confidence": "" if f is None else f.confidence,
                "reason_empty": e.reason,
                "candidates": "" if f is not None else "; ".join(
                    f"{c.citation.authors.split(',')[0]} ({c.citation.year or 'n.d.'})" for c in e.candidates),
            })
        return pd.DataFrame(rows)


def verify_printed_values(function: RiskFunction) -> list[str]:
    """The printed values a function fails to reproduce (an empty list when it reproduces all)."""
    failures = []
    for value in function.printed:
        what = "computed" if value.computed else "printed"
        got = float(function(value.x_kmh))
        if abs(got - value.risk) > value.tolerance:
            failures.append(f"risk {got:.4f} at {value.x} {value.unit} ({function.stimulus}), {what} {value.risk} ({value.where})")
        if value.x_tolerance is not None:
            at = function.stimulus_at(value.risk) / KMH_PER_UNIT[value.unit]
            if not abs(at - value.x) <= value.x_tolerance:
                failures.append(f"risk {value.risk} reached at {at:.4f} {value.unit}, {what} at {value.x} ({value.where})")
    return failures


