"""The estimators wired right: a setting that cannot matter gets index 0, one that alone decides a
share gets a first-order index near 1, Sobol' and one-at-a-time agree on what matters most, and
a sensitivity run resumes to the files of an uninterrupted one."""

from __future__ import annotations

import pandas as pd
import pytest

from precrash import run_sensitivity
from precrash.cases.builders import crossing_case
from precrash.cases.sources import default_cases
from precrash.cases.store import save_cases
from precrash.study.model import study_from_dict

#: The three factors of the estimator checks: the AEB's TTC threshold over a range in which it
#: decides every case of :func:`binding_store`, a cause threshold that moves no outcome, and the
#: V2X range, which the AEB alone does not use.
FACTORS = [
    {"settings": "aeb.ttc_threshold_s", "low": 0.3, "high": 1.2},
    {"settings": "causes.opp_accel_threshold_mps2", "low": 0.5, "high": 2.0},
    {"settings": "v2x.range_m", "low": 30.0, "high": 100.0},
]


@pytest.fixture(scope="module")
def binding_store(tmp_path_factory) -> str:
    """Perpendicular crossings at 20 to 70 km/h against 30 km/h: with the AEB's TTE condition
    off, each is avoided exactly when the TTC threshold is above a speed-dependent value
    between 0.3 and 1.2 s (0 % avoided at 0.3 s, 100 % at 1.2 s)."""
    path = tmp_path_factory.mktemp("binding") / "crossings.npz"
    save_cases([crossing_case(f"X{i:02d}", v, 30.0) for i, v in enumerate(range(20, 75, 5))], path)
    return str(path)


def binding_study(source: str, method: str, **options) -> dict:
    return {
        "name": f"binding-{method}",
        "cases": {"source": source},
        "sweep": [{"label": "aeb", "systems": ["aeb"], "sensor_sets": ["1R1V"], "parameters": {"aeb.use_tte": False}}],
        "sensitivity": {"method": method, "seed": 3, "factor": FACTORS, **options},
    }


def _rows(results, output="avoided", weighted=False):
    frame = results.ranked(output=output, weighted=weighted)
    return {row.factor: row for row in frame.itertuples()}


def test_sobol_a_setting_that_cannot_matter_has_total_index_0_and_one_that_decides_has_s1_near_1(binding_store):
    results = run_sensitivity(study_from_dict(binding_study(binding_store, "sobol", samples=64)), workers=1, progress=False)
    for weighted in (False, True):
        rows = _rows(results, weighted=weighted)
        ttc, cause, v2x = rows["aeb.ttc_threshold_s"], rows["causes.opp_accel_threshold_mps2"], rows["v2x.range_m"]
        assert ttc.S1 == pytest.approx(1.0, abs=0.1) and ttc.ST == pytest.approx(1.0, abs=0.1)
        assert ttc.S1 - ttc.S1_conf <= 1.0 <= ttc.S1 + ttc.S1_conf + 0.05
        for inert in (cause, v2x):  # nothing moves with them: 0 exactly, within an interval that holds 0
            assert inert.ST == 0.0 and inert.ST - inert.ST_conf <= 0.0 <= inert.ST + inert.ST_conf
        assert not v2x.applies and cause.applies
        assert ttc.rank == 1
    # the design is seeded: a second run gives the same indices
    again = run_sensitivity(study_from_dict(binding_study(binding_store, "sobol", samples=64)), workers=1, progress=False)
    assert again.indices.equals(results.indices)


def test_morris_ranks_the_deciding_setting_first_and_the_inert_ones_at_0(binding_store):
    results = run_sensitivity(study_from_dict(binding_study(binding_store, "morris", samples=12, levels=6)), workers=1, progress=False)
    rows = _rows(results)
    assert rows["aeb.ttc_threshold_s"].mu_star > 50  # percentage points over 0.3 to 1.2 s (0 % to 100 % avoided)
    assert rows["causes.opp_accel_threshold_mps2"].mu_star == 0.0 and rows["v2x.range_m"].mu_star == 0.0
    assert rows["aeb.ttc_threshold_s"].rank == 1
    assert len(results.plan.bases[0].configs) == 12 * (3 + 1)


#: Four settings of the assumptions preset whose effects on the AEB 1R/1V differ clearly on the
#: first cases of the default set, and one that cannot move its avoided share.
AGREEMENT_FACTORS = [
    {"settings": "evasion.lat_accel_mps2", "low": 2.0, "high": 6.0},
    {"settings": "aeb.ttc_threshold_s", "low": 0.9, "high": 1.6},
    {"settings": "onboard.delay_s", "low": 0.1, "high": 0.4},
    {"settings": "aeb.jerk_mps3", "low": 30.0, "high": 60.0},
    {"settings": "causes.steering_threshold_deg", "low": 5.0, "high": 20.0},
]


@pytest.fixture(scope="module")
def default_store(tmp_path_factory) -> str:
    path = tmp_path_factory.mktemp("default") / "first-120.npz"
    save_cases(default_cases()[:120], path)
    return str(path)


def test_sobol_and_one_at_a_time_agree_on_the_top_three(default_store):
    """On the first 120 cases of the default set (the full set and every factor of the
    assumptions preset: docs/sensitivity.md)."""
    def study(method, **options):
        return {"name": method, "cases": {"source": default_store},
                "sweep": [{"label": "aeb", "systems": ["aeb"], "sensor_sets": ["1R1V"]}],
                "sensitivity": {"method": method, "seed": 5, "factor": AGREEMENT_FACTORS, **options}}

    sobol = run_sensitivity(study_from_dict(study("sobol", samples=32)), workers=1, progress=False).ranked()
    oat = run_sensitivity(study_from_dict(study("oat")), workers=1, progress=False).ranked()
    top_sobol, top_oat = list(sobol["factor"][:3]), list(oat["factor"][:3])
    assert top_sobol == top_oat == ["evasion.lat_accel_mps2", "aeb.ttc_threshold_s", "aeb.jerk_mps3"], (
        sobol[["factor", "ST", "ST_conf"]], oat[["factor", "swing"]])
    inert = sobol["factor"] == "causes.steering_threshold_deg"  # the cause thresholds move no avoided share
    assert (sobol.loc[inert, "ST"] == 0.0).all() and (oat.loc[oat["factor"] == "causes.steering_threshold_deg", "swing"] == 0.0).all()


def test_an_interrupted_run_resumes_to_the_files_of_a_clean_run(tmp_path, binding_store):
    study = study_from_dict(binding_study(binding_store, "morris", samples=4))
    clean, interrupted = tmp_path / "clean", tmp_path / "interrupted"
    run_sensitivity(study, out=clean, workers=1, progress=False, chunk_size=4)
    stored = []

    def stop_after_three(chunk):
        stored.append(chunk.index)
        if len(stored) == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sensitivity(study, out=interrupted, workers=1, progress=False, chunk_size=4, on_chunk=stop_after_three)
    assert not (interrupted / "report.html").exists()
    resumed = run_sensitivity(study, out=interrupted, workers=1, progress=False)
    assert resumed.run.chunks_run == resumed.run.manifest["n_chunks"] - 3
    figures = sorted(p.name for p in (clean / "figures").iterdir())
    assert len(figures) == 2 and figures == sorted(p.name for p in (interrupted / "figures").iterdir())
    for name in ("tables/sensitivity.csv", "tables/sensitivity.md", "tables/sensitivity_points.csv", "report.html",
                 *(f"figures/{f}" for f in figures)):
        assert (interrupted / name).read_bytes() == (clean / name).read_bytes(), name
    parts = sorted(p.name for p in (clean / "outcomes").iterdir())
    assert parts == sorted(p.name for p in (interrupted / "outcomes").iterdir())
    for part in parts:
        assert (interrupted / "outcomes" / part).read_bytes() == (clean / "outcomes" / part).read_bytes()


def test_dask_gives_the_indices_of_a_serial_run(binding_store):
    """The design's points run as chunks of the study machinery on any executor (here a local
    Dask cluster of threads): the same rows, so the same indices."""
    pytest.importorskip("distributed")
    from precrash.study.executors import DaskExecutor

    study = study_from_dict(binding_study(binding_store, "morris", samples=4))
    serial = run_sensitivity(study, workers=1, progress=False)
    dask = run_sensitivity(study, executor=DaskExecutor(workers=2, processes=False), chunk_size=5, progress=False)
    assert dask.run.manifest["executor"]["kind"] == "dask"
    pd.testing.assert_frame_equal(dask.run.runs, serial.run.runs, check_exact=True)
    pd.testing.assert_frame_equal(dask.indices, serial.indices, check_exact=True)
