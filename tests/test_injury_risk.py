"""The risk registry: slots, the project's entries, registration checks, monotonicity (the
published functions themselves: tests/test_injury_functions.py)."""

from __future__ import annotations

import numpy as np
import pytest

from precrash.injury.published import JOKSCH_1993, default_registry
from precrash.injury.risk import (
    POPULATIONS,
    SEVERITIES,
    Citation,
    LogisticRisk,
    PowerRisk,
    PrintedValue,
    RiskSlot,
    verify_printed_values,
)

# A made-up citation for *test* functions only: they exercise the machinery, they are not
# published functions and never enter the project's registry.
TEST_ONLY = Citation("test fixture", 0, "not a publication", "tests/test_injury_risk.py")


def synthetic_risk(b0=-6.0, b1=0.1, printed=None, id="") -> LogisticRisk:
    x50 = -b0 / b1
    return LogisticRisk(b0, b1, "delta_v_kmh", TEST_ONLY, "test only", "here",
                        printed or (PrintedValue(x50, 0.5, "its own 50 % point"),), id=id)




def test_every_slot_is_listed_and_every_empty_one_says_why():
    registry = default_registry()
    expected = {RiskSlot(p, i, s).key for p, impacts in POPULATIONS.items() for i in impacts for s in SEVERITIES}
    assert {slot.key for slot in registry.slots()} == expected
    for slot in registry.empty():
        assert registry.entry(slot).reason
    table = registry.table()
    assert len(table) == len(expected)
    assert table["filled"].sum() == len(registry.filled())


def test_filled_slots_reproduce_their_printed_values_and_are_monotone():
    registry = default_registry()
    for slot in registry.filled():
        function = registry.function(slot)
        assert verify_printed_values(function) == [], slot.key
        x = np.linspace(0.0, 150.0, 301)
        r = function(x)
        assert np.all(np.diff(r) >= 0) and np.all((r >= 0) & (r <= 1)), slot.key
        below = r[1:] < 1.0  # strictly rising wherever it has not saturated
        assert below.sum() > 100 and np.all(np.diff(r)[below] > 0), slot.key
        assert function.citation.authors and function.citation.title and function.citation.venue
        assert function.domain and function.where_read


def test_occupant_and_cyclist_slots_name_the_publications_that_were_found():
    registry = default_registry()
    for key in ("car_occupant/near_side/MAIS3+", "car_occupant/far_side/MAIS3+", "cyclist/any/MAIS3+"):
        entry = registry.entry(key)
        assert entry.function is None or verify_printed_values(entry.function) == []
        if entry.function is None:
            assert entry.candidates, key
            assert all(c.why_not for c in entry.candidates)


def test_logistic_risk_is_monotone_and_inverts():
    f = synthetic_risk(-5.2, 0.083)
    x = np.linspace(0.0, 200.0, 2001)
    r = f(x)
    assert np.all(np.diff(r) > 0) and r[0] > 0 and r[-1] < 1
    for p in (0.1, 0.5, 0.9):
        assert f(f.stimulus_at(p)) == pytest.approx(p)


def test_register_checks_the_printed_values():
    registry = default_registry()
    slot = RiskSlot("cyclist", "any", "MAIS3+")
    good = synthetic_risk()
    filled = registry.register(slot, good)
    assert filled.function(slot) is good and filled.label(slot) == "test fixture (0)"
    assert registry.function(slot) is None  # the original is unchanged
    # in a filled slot a new function comes last, and serves only where chosen
    fatal = RiskSlot("cyclist", "any", "fatal")
    added = registry.register(fatal, synthetic_risk(), label="a user's own")
    assert added.entry(fatal).ids == ("rosen-sander2009", "") and added.function(fatal) is registry.function(fatal)
    with pytest.raises(ValueError, match="needs an id"):
        registry.register(fatal, good, choose=True)
    mine = synthetic_risk(id="mine")
    chosen = registry.register(fatal, mine, choose=True)
    assert chosen.function(fatal) is mine and chosen.label(fatal) == "test fixture (0)"
    with pytest.raises(ValueError, match="already"):
        added.register(fatal, good)
    wrong = synthetic_risk(printed=(PrintedValue(10.0, 0.5, "a value it does not reproduce"),))
    with pytest.raises(ValueError, match="does not reproduce"):
        registry.register(slot, wrong)


def test_a_function_needs_a_printed_value_or_a_provenance_and_a_known_stimulus_and_unit():
    with pytest.raises(ValueError, match="printed"):
        LogisticRisk(-1.0, 0.1, "delta_v_kmh", TEST_ONLY, "d", "w", ())
    LogisticRisk(-1.0, 0.1, "delta_v_kmh", TEST_ONLY, "d", "w", (), provenance="cross-checked in five sources")
    with pytest.raises(ValueError, match="unit"):
        LogisticRisk(-1.0, 0.1, "delta_v_kmh", TEST_ONLY, "d", "w", (PrintedValue(10.0, 0.5, "x"),), source_unit="ft/s")
    with pytest.raises(ValueError, match="stimulus"):
        LogisticRisk(-1.0, 0.1, "speed_mph", TEST_ONLY, "d", "w", (PrintedValue(10.0, 0.5, "x"),))


def test_unknown_slots_are_rejected():
    with pytest.raises(ValueError):
        RiskSlot("pedestrian", "any", "MAIS3+")
    with pytest.raises(ValueError):
        RiskSlot("cyclist", "near_side", "MAIS3+")
    with pytest.raises(ValueError):
        RiskSlot("cyclist", "any", "MAIS4+")


def test_joksch_is_the_second_function_of_the_four_car_occupant_fatal_slots_and_nowhere_else():
    registry = default_registry()
    holding = {slot.key for slot in registry.slots() if "joksch1993" in registry.entry(slot).ids}
    assert holding == {f"car_occupant/{i}/fatal" for i in ("frontal", "near_side", "far_side", "rear")}
    assert all(registry.entry(key).ids.index("joksch1993") == 1 for key in holding)
    assert "Joksch" in JOKSCH_1993.citation.authors and JOKSCH_1993.citation.year == 1993
    assert "31.74 m/s" in JOKSCH_1993.where_read and "exponent 4" in JOKSCH_1993.where_read


def test_joksch_reproduces_its_printed_formula():
    # Printed: P ~ (delta-v / 31.74 m/s)^4 (criticality-metrics), exponent 4 (the paper's abstract).
    f = JOKSCH_1993
    assert verify_printed_values(f) == []
    x_ref_kmh = 31.74 * 3.6
    assert float(f(x_ref_kmh)) == pytest.approx(1.0)
    assert f.stimulus_at(1.0) == pytest.approx(x_ref_kmh)
    for fraction in (0.25, 0.5, 0.9, 0.999):  # the power law below saturation
        assert float(f(fraction * x_ref_kmh)) == pytest.approx(fraction**4, rel=1e-12)
    # 71 mph, the constant as the paper states it, is the same reference within rounding
    assert float(f(71 * 1.609344)) == pytest.approx(1.0, abs=1e-4)
    assert float(f(200.0)) == 1.0 and float(f(0.0)) == 0.0


def test_a_saturating_function_is_checked_where_it_reaches_its_printed_value():
    # With the cap alone, any reference below 114 km/h would give risk 1 at 114 km/h: the check
    # of where the risk reaches 1 catches it.
    printed = JOKSCH_1993.printed
    wrong = PowerRisk(100.0, 4.0, "delta_v_kmh", TEST_ONLY, "test only", "here", printed)
    assert float(wrong(printed[0].x)) == 1.0
    assert verify_printed_values(wrong) and "reached at 100" in verify_printed_values(wrong)[0]
    with pytest.raises(ValueError, match="does not reproduce"):
        default_registry().register(RiskSlot("cyclist", "any", "fatal"), wrong)
    with pytest.raises(ValueError, match="positive"):
        PowerRisk(0.0, 4.0, "delta_v_kmh", TEST_ONLY, "d", "w", printed)
