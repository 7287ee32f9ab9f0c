"""The PCM reader: both layouts from every container give the same cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

import precrash
from pcm_helpers import (
    CASE_IDS,
    CONTACT_TIME_S,
    LEGACY_CSV,
    LEGACY_MDB,
    OPENPASS,
    V5_CSV,
    V5_MDB,
    V5_SQLITE,
    case_is,
    copy_folder,
    edit_rows,
    read_csv,
    write_csv,
)
from precrash.cases.caseset import CaseSet
from precrash.cases.openpass import read_openpass
from precrash.cases.pcm import LEGACY, PCM5, read_pcm
from precrash.cases.pcm_tables import mdbtools_available, read_tables

needs_mdbtools = pytest.mark.skipif(not mdbtools_available(), reason="mdbtools (optional Access back end) is not installed")

SOURCES = {
    "legacy.mdb access-parser": (LEGACY_MDB, "access-parser"),
    "v5.mdb access-parser": (V5_MDB, "access-parser"),
    "v5.sqlite": (V5_SQLITE, "auto"),
    "legacy csv": (LEGACY_CSV, "auto"),
    "v5 csv": (V5_CSV, "auto"),
}


@pytest.fixture(scope="module")
def reference():
    cases, rejected = read_pcm(LEGACY_MDB, backend="access-parser")
    assert rejected == []
    return {c.case_id: c for c in cases}


def _assert_same_case(a, b, position_tol=1e-9, speed_tol=0.0, accel_tol=0.0):
    for role in ("ego", "opponent"):
        pa, pb = getattr(a, role), getattr(b, role)
        assert (pa.kind, pa.length_m, pa.width_m) == (pb.kind, pb.length_m, pb.width_m)
        ta, tb = pa.trajectory, pb.trajectory
        assert len(ta) == len(tb)
        np.testing.assert_array_equal(ta.t, tb.t)
        np.testing.assert_allclose(ta.x, tb.x, rtol=0, atol=position_tol)
        np.testing.assert_allclose(ta.y, tb.y, rtol=0, atol=position_tol)
        np.testing.assert_allclose(ta.psi, tb.psi, rtol=0, atol=1e-12)
        np.testing.assert_allclose(ta.v, tb.v, rtol=0, atol=speed_tol)
        np.testing.assert_allclose(ta.a, tb.a, rtol=0, atol=accel_tol)
    assert a.mu == pytest.approx(b.mu, abs=1e-12)
    assert len(a.obstructions) == len(b.obstructions)
    for pa, pb in zip(a.obstructions, b.obstructions):
        np.testing.assert_array_equal(pa, pb)


@pytest.mark.parametrize("name", list(SOURCES))
def test_every_container_and_layout_gives_the_same_cases(name, reference):
    path, backend = SOURCES[name]
    cases, rejected = read_pcm(path, backend=backend)
    assert rejected == []
    assert [c.case_id for c in cases] == CASE_IDS
    for case in cases:
        # the layouts store the same doubles; the two centre shifts agree to rounding
        _assert_same_case(reference[case.case_id], case, position_tol=1e-12)


@needs_mdbtools
@pytest.mark.parametrize("path", [LEGACY_MDB, V5_MDB], ids=["legacy", "v5"])
def test_mdbtools_reads_the_same_values_as_access_parser(path):
    by_parser = read_tables(path, backend="access-parser")
    by_tools = read_tables(path, backend="mdbtools")
    assert set(by_parser) == set(by_tools)
    for name, table in by_parser.items():
        assert by_tools[name].columns == table.columns  # stored order, although access-parser parses text last
        for column in table.columns:
            parsed = [_plain(v) for v in table.values[column]]
            exported = [_plain(v) for v in by_tools[name].values[column]]
            assert parsed == exported, (name, column)


def _plain(value):
    """Numbers as floats (mdb-export prints %.16g, which gives back the stored double), text as text."""
    if value is None:
        return None
    try:
        return float(value)
    except ValueError:
        return str(value)


def test_layouts_are_detected_from_the_column_names():
    legacy, _ = read_pcm(LEGACY_CSV)
    v5, _ = read_pcm(V5_CSV)
    assert {c.attributes["pcm_layout"] for c in legacy} == {LEGACY.name}
    assert {c.attributes["pcm_layout"] for c in v5} == {PCM5.name}
    assert all(c.attributes["pcm_variation"] == 0 for c in v5)


def test_openpass_case_gives_the_same_trajectories_as_its_pcm_tables(reference):
    [case], rejected = read_openpass(OPENPASS)
    assert rejected == [] and case.case_id == "1000232"
    pcm = reference["1000232"]
    # positions: the xosc prints 8 decimals; speeds: PCM VX are +-0.1 s finite differences of
    # 0.01 m positions, the openPASS reader fits 0.5 s; AX was made with the same 0.5 s fit (rounded to 0.001)
    _assert_same_case(pcm, case, position_tol=2e-8, speed_tol=0.3, accel_tol=0.0011)
    for role in ("ego", "opponent"):
        dv = np.abs(getattr(pcm, role).trajectory.v - getattr(case, role).trajectory.v)
        assert np.median(dv) < 0.05
    for name in ("marks_continuous", "marks_interrupted_short", "roadside"):
        assert len(case.scenery[name]) == len(pcm.scenery[name])
        for a, b in zip(case.scenery[name], pcm.scenery[name]):
            np.testing.assert_array_equal(a, b)


def test_participants_dynamics_and_scenery_of_the_fixture_cases(reference):
    crossing, bicycle, openpass = reference["9000001"], reference["9000002"], reference["1000232"]
    assert (crossing.ego.kind, crossing.opponent.kind, bicycle.opponent.kind) == ("car", "car", "bicycle")
    assert (bicycle.ego.length_m, bicycle.ego.width_m, bicycle.ego.wheelbase_m) == (4.5, 1.8, 2.7)
    # centre = COG + (CGFRONT - LENGTH/2) along the heading: ego 2.10 - 2.25 = -0.15 m, heading 0
    assert crossing.ego.trajectory.x[0] == pytest.approx(-36.2528 - 0.15, abs=1e-12)
    # opponent car heading pi/2: 2.00 - 2.15 = -0.15 m along +y
    assert crossing.opponent.trajectory.y[0] == pytest.approx(-24.4583 - 0.15, abs=1e-9)
    assert crossing.ego.trajectory.v[0] == pytest.approx(11.1111)
    assert bicycle.ego.trajectory.a[-1] == pytest.approx(1.5)
    assert (crossing.mu, bicycle.mu, openpass.mu) == (0.8, 0.45, 0.76)
    # view obstructions: 1000232 closed explicitly (5 points -> 4), 9000001 implicitly (4)
    assert [len(p) for p in openpass.obstructions] == [4]
    np.testing.assert_array_equal(crossing.obstructions[0], [[-7.75, -4.25], [-7.75, -30], [-30, -30], [-30, -4.25]])
    assert bicycle.obstructions == ()
    assert {k: len(v) for k, v in openpass.scenery.items()} == {"marks_continuous": 16, "marks_interrupted_short": 20, "roadside": 8}
    assert sum(len(line) for line in openpass.scenery["marks_continuous"]) == 113
    np.testing.assert_array_equal(crossing.scenery["intended_course_opponent"][0], [[0, -40], [0, 0], [0, 40]])
    assert len(crossing.scenery["roadside"]) == 4


def test_pcm5_friction_is_the_value_at_the_crash_and_the_series_is_kept(tmp_path):
    folder = copy_folder(V5_CSV, tmp_path)
    header, rows = read_csv(folder / "dynamics.csv")
    last_ego = max(i for i, r in enumerate(rows) if r[0] == "9000002" and r[1] == "1")
    rows[last_ego][header.index("MUE")] = "0.3"
    write_csv(folder / "dynamics.csv", header, rows)
    cases, _ = read_pcm(folder)
    case = {c.case_id: c for c in cases}["9000002"]
    assert case.mu == 0.3
    assert case.mu_series.shape == (251,) and case.mu_series[0] == 0.45 and case.mu_series[-1] == 0.3


@pytest.mark.parametrize("path", [LEGACY_MDB, V5_SQLITE], ids=["legacy", "v5"])
def test_recorded_contact_times_and_replay_without_a_system(path):
    cases = precrash.load_cases(str(path))
    assert dict(zip(cases.case_ids, cases.t_contact.round(6))) == CONTACT_TIME_S
    outcomes = precrash.simulate(cases, system="none")
    assert not outcomes["avoided"].any()
    np.testing.assert_allclose(outcomes["t_impact_s"], [CONTACT_TIME_S[c] for c in outcomes["case_id"]], atol=1e-9)


def test_ego_participant_option_swaps_the_roles(tmp_path):
    cases, _ = read_pcm(LEGACY_CSV, ego_participant=2)
    swapped = {c.case_id: c for c in cases}
    normal = {c.case_id: c for c in read_pcm(LEGACY_CSV)[0]}
    assert swapped["9000002"].ego.kind == "bicycle" and swapped["9000002"].opponent.kind == "car"
    np.testing.assert_array_equal(swapped["9000001"].ego.trajectory.x, normal["9000001"].opponent.trajectory.x)
    assert swapped["9000001"].attributes["ego_participant"] == 2
    # the bicycle ego is not a passenger car: validation rejects it with the reason
    loaded = precrash.load_cases(str(LEGACY_CSV), ego_participant=2)
    assert "9000002" not in set(loaded.case_ids)
    assert any(r.case_id == "9000002" and "passenger car" in r.reason for r in loaded.rejected)


def test_a_third_participant_the_ego_never_touches_is_not_the_opponent(tmp_path):
    folder = copy_folder(LEGACY_CSV, tmp_path)
    # participant 3 of case 9000001: a copy of the opponent car 60 m away
    header, rows = read_csv(folder / "participant_data.csv")
    extra = [r[:] for r in rows if r[0] == "9000001" and r[1] == "2"][0]
    extra[1] = "3"
    rows.insert(0, extra)  # listed first, numbered 3
    write_csv(folder / "participant_data.csv", header, rows)
    header, rows = read_csv(folder / "dynamics.csv")
    copies = []
    for r in rows:
        if r[0] == "9000001" and r[1] == "2":
            c = r[:]
            c[1], c[header.index("XPOS")] = "3", str(float(r[header.index("XPOS")]) + 60.0)
            copies.append(c)
    write_csv(folder / "dynamics.csv", header, copies + rows)
    cases, rejected = read_pcm(folder)
    case = {c.case_id: c for c in cases}["9000001"]
    assert rejected == []
    assert case.attributes["opponent_participant"] == 2 and case.attributes["participants"] == 3
    chosen, _ = read_pcm(folder, opponent_participant=3)
    assert {c.case_id: c for c in chosen}["9000001"].attributes["opponent_participant"] == 3


def test_pcm5_variations_become_cases(tmp_path):
    folder = copy_folder(V5_CSV, tmp_path)
    header, rows = read_csv(folder / "dynamics.csv")
    variation = header.index("VARIATIONID")
    extra = []
    for r in rows:
        if r[0] == "9000002":
            c = r[:]
            c[variation] = "1"
            extra.append(c)
    write_csv(folder / "dynamics.csv", header, rows + extra)
    cases, rejected = read_pcm(folder)
    assert rejected == []
    assert [c.case_id for c in cases] == [*CASE_IDS, "9000002-v1"]
    only, _ = read_pcm(folder, variation=1)
    assert [c.case_id for c in only] == ["9000002-v1"]


def test_optional_tables_may_be_absent(tmp_path):
    folder = copy_folder(LEGACY_CSV, tmp_path)
    for name in ("view_object", "intended_course", "roadside", "marks_continuous", "global_data", "objects"):
        (folder / f"{name}.csv").unlink()
    cases, rejected = read_pcm(folder)
    assert rejected == [] and [c.case_id for c in cases] == CASE_IDS
    assert all(c.obstructions == () for c in cases)
    assert "roadside" not in cases[0].scenery and "pcm_global_data" not in cases[0].attributes


def test_rows_in_another_order_of_cases_and_participants(tmp_path):
    folder = copy_folder(LEGACY_CSV, tmp_path)
    header, rows = read_csv(folder / "dynamics.csv")
    # cases interleaved, participant 2 before 1; each participant's rows stay in time order
    rows.sort(key=lambda r: (-int(r[1]), r[0]))
    write_csv(folder / "dynamics.csv", header, rows)
    cases, rejected = read_pcm(folder)
    assert rejected == []
    reference = {c.case_id: c for c in read_pcm(LEGACY_CSV)[0]}
    for case in cases:
        _assert_same_case(reference[case.case_id], case)


def test_store_round_trip_keeps_the_trajectories(tmp_path):
    from precrash.cases.store import load_store, save_cases

    cases, _ = read_pcm(V5_SQLITE)
    store = save_cases(cases, tmp_path / "pcm.npz", compact=False)
    back = {c.case_id: c for c in load_store(store)}
    for case in cases:
        _assert_same_case(case, back[case.case_id])
        assert back[case.case_id].attributes == case.attributes
        np.testing.assert_array_equal(back[case.case_id].mu_series, case.mu_series)
    CaseSet.from_cases(back.values(), strict=True)


def test_case_ids_are_text_in_both_layouts():
    legacy = [c.case_id for c in read_pcm(LEGACY_MDB, backend="access-parser")[0]]
    v5 = [c.case_id for c in read_pcm(V5_MDB, backend="access-parser")[0]]
    assert legacy == v5 == CASE_IDS
    assert all(not math.isnan(float(c)) for c in legacy)


def test_global_data_is_kept_with_the_same_values_from_every_container():
    by_source = [
        {c.case_id: c.attributes["pcm_global_data"] for c in read_pcm(path, backend="access-parser")[0]}
        for path in (V5_MDB, V5_SQLITE, V5_CSV)
    ]
    assert by_source[0] == by_source[1] == by_source[2]
    assert by_source[0]["9000001"]["DATETIME"] == "2025-01-01 12:00:00"
    assert by_source[0]["1000232"]["GPSLAT"] is None


def test_edit_helper_reports_rows(tmp_path):
    folder = copy_folder(LEGACY_CSV, tmp_path)
    assert edit_rows(folder / "view_object.csv", case_is("9000001"), lambda r: r) == [6]


def test_a_bad_variation_rejects_only_itself(tmp_path):
    folder = copy_folder(V5_CSV, tmp_path)
    header, rows = read_csv(folder / "dynamics.csv")
    variation, x = header.index("VARIATIONID"), header.index("POSX")
    extra = []
    for r in rows:
        if r[0] == "9000001":
            c = r[:]
            c[variation] = "2"
            extra.append(c)
    extra[10][x] = "?"
    write_csv(folder / "dynamics.csv", header, rows + extra)
    cases, rejected = read_pcm(folder)
    assert [c.case_id for c in cases] == CASE_IDS
    assert [r.case_id for r in rejected] == ["9000001-v2"]
    assert f"column POSX, row {len(rows) + 11} (line {len(rows) + 12}): '?' is not a finite number" in rejected[0].reason
