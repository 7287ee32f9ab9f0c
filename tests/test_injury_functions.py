"""The published functions of shared/reference/injury-functions.md, as registered: coefficients,
the file's computed values, the abstract's ratios, units, labels, the registry's order and a
study's choice."""

from __future__ import annotations

import numpy as np
import pytest

from precrash.errors import InputError
from precrash.injury import FUNCTIONS, JOKSCH_1993, ROSEN_SANDER_2009, WANG, default_registry, registry_for
from precrash.injury.published import CYCLIST_STAND_IN, WANG_COEFFICIENTS
from precrash.injury.risk import POPULATIONS, SEVERITIES, RiskSlot, verify_printed_values
from precrash.study.model import study_from_dict

MPH = 1.609344  # km/h

#: Section 1 of the reference file, table as printed there: mode -> severity -> (a, b), delta-v in mph.
FILE_TABLE = {
    "all": {"MAIS2+": (-5.1331, 0.1479), "MAIS3+": (-6.9540, 0.1637), "fatal": (-8.9819, 0.1603)},
    "frontal": {"MAIS2+": (-4.9429, 0.1425), "MAIS3+": (-6.9774, 0.1620), "fatal": (-9.0422, 0.1571)},
    "rear": {"MAIS2+": (-6.1818, 0.1482), "MAIS3+": (-8.0329, 0.1793), "fatal": (-12.1982, 0.2255)},
}


def test_wang_holds_the_coefficients_of_the_file_in_mph():
    assert set(WANG) == {(mode, s) for mode in FILE_TABLE for s in SEVERITIES}
    for mode, row in FILE_TABLE.items():
        for severity, (a, b) in row.items():
            f = WANG[(mode, severity)]
            assert (f.b0, f.b1) == (a, b) == WANG_COEFFICIENTS[(mode, severity)]
            assert f.source_unit == "mph" and f.stimulus == "delta_v_kmh"
            # the function takes km/h and converts: the logistic in mph at x mph
            for x_mph in (0.0, 10.0, 30.0, 55.0):
                assert float(f(x_mph * MPH)) == pytest.approx(1 / (1 + np.exp(-(a + b * x_mph))), rel=1e-12)
            assert f.citation.authors.startswith("Wang") and f.citation.year == 2022 and "813 219" in f.citation.venue
            assert "public implementations" in f.provenance and f.confidence == "medium-high"
            assert "NASS-CDS 2010-2015" in f.domain and "mph" in f.domain


def test_wang_reproduces_the_values_computed_in_the_file():
    assert float(WANG[("frontal", "MAIS3+")](30 * MPH)) == pytest.approx(0.1074, abs=5e-5)
    assert float(WANG[("frontal", "fatal")](30 * MPH)) == pytest.approx(0.0130, abs=5e-5)
    assert float(WANG[("rear", "fatal")](55 * MPH)) == pytest.approx(0.551, abs=5e-4)
    # "by delta-v = 55 mph most occupants are killed" (a summary of the report)
    assert float(WANG[("rear", "fatal")](55 * MPH)) > 0.5
    for f in WANG.values():
        assert verify_printed_values(f) == []
        assert all(v.computed and v.unit == "mph" for v in f.printed)


def test_a_unit_slip_would_be_caught():
    # the same coefficients read as km/h miss the file's value at 30 mph
    f = WANG[("frontal", "MAIS3+")]
    from dataclasses import replace

    wrong = replace(f, source_unit="km/h")
    assert verify_printed_values(wrong) and "0.1074" in verify_printed_values(wrong)[0]


def test_rosen_and_sander_reproduce_the_file_and_the_abstracts_ratios():
    f = ROSEN_SANDER_2009
    assert (f.b0, f.b1, f.stimulus, f.source_unit) == (-6.9, 0.090, "car_impact_speed_kmh", "km/h")
    r30, r40, r50 = (float(f(v)) for v in (30.0, 40.0, 50.0))
    assert (r30, r40, r50) == (pytest.approx(0.0148, abs=5e-5), pytest.approx(0.0356, abs=5e-5), pytest.approx(0.0832, abs=5e-5))
    # the abstract: "more than twice as high" at 50 as at 40 km/h, "more than five times" as at 30 km/h
    assert r50 / r40 == pytest.approx(2.34, abs=0.005) and r50 / r40 > 2
    assert r50 / r30 == pytest.approx(5.63, abs=0.005) and r50 / r30 > 5
    assert verify_printed_values(f) == []
    assert f.citation.year == 2009 and "41(3):536-542" in f.citation.venue and f.confidence.startswith("high")
    assert "pedestrian" in f.domain and "stand-in" in f.domain


def test_every_function_is_monotone_in_its_stimulus_and_a_probability():
    x = np.linspace(0.0, 250.0, 2501)
    for name, f in FUNCTIONS.items():
        r = f(x)
        assert np.all((r >= 0) & (r <= 1)), name
        assert np.all(np.diff(r) >= 0), name
        assert np.all(np.diff(r)[r[1:] < 1.0] > 0), name  # strictly, below a saturation at 1
        assert f.id == name


def test_the_slots_and_their_labels():
    registry = default_registry()
    for severity in SEVERITIES:
        frontal = registry.entry(RiskSlot("car_occupant", "frontal", severity))
        assert frontal.functions[0].function is WANG[("frontal", severity)]
        assert registry.function(f"car_occupant/rear/{severity}") is WANG[("rear", severity)]
        for side in ("near_side", "far_side"):
            slot = RiskSlot("car_occupant", side, severity)
            assert registry.function(slot) is WANG[("all", severity)]
            assert "all crash modes (no side curve registered)" in registry.label(slot)
    # no label says "side" but as "no side curve registered"
    for slot in registry.filled():
        label = registry.label(slot)
        assert "side" not in label.replace("no side curve registered", ""), label
    assert registry.function("cyclist/any/fatal") is ROSEN_SANDER_2009
    assert registry.label("cyclist/any/fatal") == CYCLIST_STAND_IN
    empty = {slot.key for slot in registry.empty()}
    assert empty == {"cyclist/any/MAIS2+", "cyclist/any/MAIS3+", *(f"car_occupant_vs_cyclist/any/{s}" for s in SEVERITIES)}
    assert all(registry.entry(key).reason for key in empty)


def test_the_registry_states_its_order_and_a_study_chooses():
    registry = default_registry()
    for impact in POPULATIONS["car_occupant"]:
        key = f"car_occupant/{impact}/fatal"
        assert registry.entry(key).ids[1] == "joksch1993"  # Wang first, Joksch second
        assert registry.table().set_index("slot").loc[key, "order"].endswith(" > joksch1993")
    chosen = registry.choose({"car_occupant/frontal/fatal": "joksch1993", "car_occupant/rear/killed": "joksch1993"})
    assert chosen.function("car_occupant/frontal/fatal") is JOKSCH_1993
    assert chosen.function("car_occupant/rear/fatal") is JOKSCH_1993
    assert chosen.function("car_occupant/near_side/fatal") is WANG[("all", "fatal")]
    assert registry.function("car_occupant/frontal/fatal") is WANG[("frontal", "fatal")]  # unchanged
    with pytest.raises(ValueError, match="holds no function 'joksch1993'; it holds wang2022-frontal-mais3"):
        registry.choose({"car_occupant/frontal/MAIS3+": "joksch1993"})
    with pytest.raises(ValueError, match="unknown population"):
        registry.choose({"truck/frontal/fatal": "joksch1993"})


def _study(injury):
    return study_from_dict({"name": "s", "injury": injury, "sweep": [{"label": "a", "systems": ["aeb"]}]}, file="s.toml")


def test_a_study_file_chooses_a_function_per_slot():
    flat = _study({"car_occupant/frontal/fatal": "joksch1993"})
    nested = _study({"car_occupant": {"frontal": {"fatal": "joksch1993"}}})
    assert flat.injury == nested.injury == {"car_occupant/frontal/fatal": "joksch1993"}
    assert flat.resolved()["injury"] == flat.injury and flat.study_hash() == nested.study_hash()
    plain = study_from_dict({"name": "s", "sweep": [{"label": "a", "systems": ["aeb"]}]})
    assert "injury" not in plain.resolved() and plain.study_hash() != flat.study_hash()
    assert registry_for(flat.injury).function("car_occupant/frontal/fatal") is JOKSCH_1993
    assert _study({"car_occupant/rear/mais3": "wang2022-rear-mais3"}).injury == {"car_occupant/rear/MAIS3+": "wang2022-rear-mais3"}
    with pytest.raises(InputError, match="s.toml.*car_occupant/frontal/MAIS3\\+ holds no function 'joksch1993'"):
        _study({"car_occupant/frontal/MAIS3+": "joksch1993"})
    with pytest.raises(InputError, match="injury.cyclist/any: a slot is population/impact/severity"):
        _study({"cyclist": {"any": "rosen-sander2009"}})
