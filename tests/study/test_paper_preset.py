"""The paper preset end to end on the embedded default set (in memory, one process)."""

from __future__ import annotations

import pytest

import precrash

#: pytest-xdist (make test: --dist loadgroup): the paper preset's run (tests/conftest.py) is shared with test_one_default.py.
pytestmark = pytest.mark.xdist_group("paper-preset")


def test_the_paper_preset_runs_on_the_default_set(paper_preset):
    results = paper_preset
    manifest = results.manifest
    assert manifest["n_configurations"] == 23
    assert manifest["cases"]["n_cases"] + manifest["cases"]["n_rejected"] == len(precrash.load_cases("default"))
    assert all(r["reason"].startswith("paper filter") for r in manifest["rejected"])
    assert len(results.outcomes) == 23 * manifest["cases"]["n_cases"]
    tables = results.tables()
    overall = tables["overall"]
    assert overall.rows == ["1V", "1R/1V", "5R/1V"] and len(overall.columns) == 7
    assert set(tables) == {"overall", "causes_v2x", "causes_two_stage", "aeb_friction", "other_configurations"}
    summary = results.summary().set_index("label")
    # The V2X partial brake does not use the onboard sensors: equal shares for every sensor set.
    v2x = summary[summary["system"] == "v2x"].groupby("pb.ttc_threshold_s")["n_avoided"].nunique()
    assert (v2x == 1).all()
