"""Generic trajectory tables (CSV or Parquet) with a mapping of units and reference point."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import precrash
from precrash.cases.trajectory_tables import case_tables, read_trajectory_tables, write_trajectory_tables
from precrash.errors import InputError

EXAMPLE = Path(__file__).parent / "data" / "trajectory-tables"


@pytest.fixture
def folder(tmp_path):
    copy = tmp_path / "tables"
    shutil.copytree(EXAMPLE, copy)
    return copy


def test_the_example_reads_in_si_units_at_the_centre():
    cases = precrash.load_cases(str(EXAMPLE), paper_filter=True)
    assert list(cases.case_ids) == ["A1", "B2"] and not cases.rejected  # front-to-side crossings
    a1 = cases.cases[0]
    assert (a1.ego.kind, a1.opponent.kind, a1.mu, a1.weight) == ("car", "bicycle", 0.8, 1.5)
    # rear axle 3.6 m behind the front of a 4.5 m car: the centre is 1.35 m ahead of it
    assert a1.ego.trajectory.x[0] == pytest.approx(-30.9 + 1.35)
    assert a1.opponent.trajectory.psi[0] == pytest.approx(math.pi / 2)  # 90 deg
    np.testing.assert_allclose(a1.ego.trajectory.v, 10.0)  # 36 km/h
    assert a1.attributes["crash_type"] == "crossing" and a1.attributes["ego_mass_kg"] == 1450.0
    assert a1.obstructions[0].shape == (4, 2)
    # B2 has no speeds: estimated from the positions (exact for constant speed)
    b2 = cases.cases[1]
    np.testing.assert_allclose(b2.opponent.trajectory.v, 5.0, atol=1e-9)
    np.testing.assert_allclose(b2.ego.trajectory.a, 0.0, atol=1e-9)


def test_the_mapping_file_is_a_source_too():
    assert list(precrash.load_cases(str(EXAMPLE / "mapping.toml")).case_ids) == ["A1", "B2"]


def test_parquet_tables_read_as_the_csv_ones(folder):
    for name in ("cases", "participants", "samples", "obstructions"):
        frame = pd.read_csv(folder / f"{name}.csv", dtype={"case_id": str})
        frame.to_parquet(folder / f"{name}.parquet", index=False)
        (folder / f"{name}.csv").unlink()
    ours, _ = read_trajectory_tables(folder)
    theirs, _ = read_trajectory_tables(EXAMPLE)
    for a, b in zip(ours, theirs):
        np.testing.assert_array_equal(a.opponent.trajectory.x, b.opponent.trajectory.x)
        np.testing.assert_array_equal(a.ego.trajectory.v, b.ego.trajectory.v)


def test_the_mapping_changes_units_and_column_names(folder):
    samples = pd.read_csv(folder / "samples.csv", dtype=str)
    samples["heading"] = [str(math.radians(float(h))) for h in samples["heading"]]
    samples.rename(columns={"x": "pos_x"}).to_csv(folder / "samples.csv", index=False)
    mapping = (folder / "mapping.toml").read_text().replace('angle = "deg"', 'angle = "rad"')
    (folder / "mapping.toml").write_text(mapping + '\n[columns.samples]\nx = "pos_x"\n')
    ours, _ = read_trajectory_tables(folder)
    theirs, _ = read_trajectory_tables(EXAMPLE)
    np.testing.assert_allclose(ours[0].opponent.trajectory.y, theirs[0].opponent.trajectory.y, atol=1e-12)
    np.testing.assert_allclose(ours[0].ego.trajectory.x, theirs[0].ego.trajectory.x, atol=1e-12)


def _edit(file: Path, old: str, new: str) -> None:
    text = file.read_text()
    assert old in text
    file.write_text(text.replace(old, new, 1))


def test_a_bad_value_rejects_its_case_naming_file_table_case_column_row(folder):
    _edit(folder / "samples.csv", "A1,car,0.2,-28.9000", "A1,car,0.2,x?")
    cases, rejected = read_trajectory_tables(folder)
    assert [c.case_id for c in cases] == ["B2"]
    [rejection] = rejected
    assert rejection.reason == f"file {folder / 'samples.csv'}, table samples, case A1, column x, row 3 (line 4): 'x?' is not a finite number"


def test_a_gap_rejects_the_case_with_its_row(folder):
    samples = pd.read_csv(folder / "samples.csv", dtype=str)
    keep = ~((samples.case_id == "B2") & (samples.participant == "bike") & samples.t.astype(float).between(1.0, 1.9))
    samples[keep].to_csv(folder / "samples.csv", index=False)
    cases, [rejection] = read_trajectory_tables(folder)
    assert [c.case_id for c in cases] == ["A1"]
    assert "case B2, column t" in rejection.reason and "a gap of 1.05 s" in rejection.reason and "max_gap_s = 0.5 s" in rejection.reason


def test_uneven_sampling_is_resampled_to_the_grid():
    cases = precrash.load_cases(str(EXAMPLE))
    assert np.diff(cases.cases[0].ego.trajectory.t).max() == pytest.approx(0.15)
    assert cases.dt == 0.01 and cases.n_samples[0] == round(3.15 / 0.01) + 1


@pytest.mark.parametrize(
    "table, old, new, message",
    [
        ("samples.csv", "case_id,participant,t,x,y", "case_id,participant,t,x,x", "column name 'x' appears twice"),
        ("samples.csv", "case_id,participant,t,x,y,heading", "case_id,participant,t,x,y,psi", "missing column(s) heading"),
        ("mapping.toml", 'speed = "km/h"', 'speed = "knots"', "[units] speed = 'knots' is not one of"),
        ("mapping.toml", 'point = "rear_axle"', 'point = "roof"', "[reference] point = 'roof'"),
        ("mapping.toml", "[units]", "[units", "not a readable TOML mapping"),
    ],
)
def test_a_bad_table_or_mapping_is_one_error_naming_the_file(folder, table, old, new, message):
    _edit(folder / table, old, new)
    with pytest.raises(InputError) as error:
        read_trajectory_tables(folder)
    assert message in str(error.value) and str(error.value).startswith(f"file {folder / table}")


@pytest.mark.parametrize(
    "table, old, new, message",
    [
        ("participants.csv", "A1,bike,bicycle", "A1,bike,unicycle", "table participants, case A1, column kind, row 2 (line 3): unknown kind 'unicycle'"),
        ("cases.csv", "A1,0.8", "A1,7", "table cases, case A1, column mu, row 1 (line 2): road friction 7 is out of (0, 2]"),
        ("cases.csv", "car,bike,crossing\n", "car,tram,crossing\n", "column opponent, row 1 (line 2): opponent 'tram' is not a participant"),
        ("samples.csv", "A1,car,0.1,-29.9000", "A1,car,0.0,-29.9000", "column t, row 2 (line 3): time is not increasing"),
        ("samples.csv", "A1,car,0.1,-29.9000", "A1,car,1e-12,-29.9000", "column t, row 2 (line 3): time steps by less than 1e-06 s"),
        ("samples.csv", "A1,car,0.1,-29.9000,0.0000,0,36", "A1,car,0.1,-29.9000,0.0000,0,1e9", "column speed, row 2 (line 3): speed 2.77778e+08 m/s is beyond 1000 m/s"),
        ("obstructions.csv", "A1,parked van,-1.5,-4\nA1,parked van,-1.5,-2.2", "A1,parked van,-1.5,-2.2\nA1,parked van,-1.5,-4",
         "column x, row 1 (line 2): obstruction 'parked van': obstruction 1 is not a simple polygon"),
        ("obstructions.csv", "A1,parked van,-1.5,-4", "A1,parked van,-1.5,inf", "column y, row 2 (line 3): 'inf' is not a finite number"),
    ],
)
def test_bad_values_reject_only_their_case(folder, table, old, new, message):
    _edit(folder / table, old, new)
    cases, [rejection] = read_trajectory_tables(folder)
    assert [c.case_id for c in cases] == ["B2"] and rejection.case_id == "A1"
    assert message in rejection.reason and f"file {folder / table}" in rejection.reason


def test_written_tables_read_back_to_the_same_cases(tmp_path):
    original, _ = read_trajectory_tables(EXAMPLE)
    write_trajectory_tables(case_tables(original), tmp_path / "out")
    for fmt in ("csv", "parquet"):
        again, rejected = read_trajectory_tables(tmp_path / "out" / fmt)
        assert not rejected
        for a, b in zip(original, again):
            assert (a.case_id, a.mu, a.weight, a.ego.length_m, a.opponent.kind) == (b.case_id, b.mu, b.weight, b.ego.length_m, b.opponent.kind)
            for name in ("t", "x", "y", "psi", "v", "a"):
                np.testing.assert_array_equal(getattr(a.ego.trajectory, name), getattr(b.ego.trajectory, name))
            np.testing.assert_array_equal(a.obstructions[0], b.obstructions[0]) if a.obstructions else None
