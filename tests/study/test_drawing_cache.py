"""The drawing cache: a second run takes every drawing from it, byte for byte; a broken, full or
unusable cache never fails a run; equal arguments give equal keys in any process."""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from pathlib import Path

import matplotlib
import pytest
from matplotlib.figure import Figure

from precrash import run_study
from precrash.report import drawing_cache
from precrash.report.drawing import Drawer
from precrash.study.model import study_from_dict

from .conftest import CASE_IDS, small_study


def _files(folder: Path) -> dict[str, str]:
    """SHA-256 of every file of a results folder but the manifest (timings) and the lock."""
    return {p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file() and p.name not in ("manifest.json", ".lock", ".lock-holder")}


def _entries(cache: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(cache.glob("*.pickle"))}


def tripled(value):
    """A drawing job of the tests: cheap, and module-level as the drawer's jobs are."""
    return value * 3


@pytest.fixture
def cache(tmp_path, monkeypatch) -> Path:
    folder = tmp_path / "drawings"
    monkeypatch.setenv(drawing_cache.ENV, str(folder))
    return folder


def test_a_second_run_takes_every_drawing_from_the_cache_byte_for_byte(tmp_path, cache, case_store, monkeypatch):
    study = study_from_dict(small_study(case_store, cases={"source": case_store, "case_ids": CASE_IDS[:6]},
                                        sweep=[{"label": "aeb", "systems": ["aeb", "two-stage"], "sensor_sets": ["1R1V"], "v2x_ttc_s": [2.0]}]))
    run_study(study, out=tmp_path / "first", workers=1, progress=False)
    kept = _entries(cache)
    assert len(kept) >= 5  # the figures and case pictures of the report

    def no_drawing(*args, **kwargs):
        raise AssertionError("drawn although the cache holds it")

    with monkeypatch.context() as patched:
        patched.setattr(Figure, "savefig", no_drawing)
        run_study(study, out=tmp_path / "second", workers=1, progress=False)
    assert _files(tmp_path / "second") == _files(tmp_path / "first")
    assert _entries(cache) == kept


def test_a_job_is_run_once_and_then_read_back(cache):
    with Drawer(1) as drawer:
        assert drawer.submit(tripled, "ab").result() == "ababab"
    (entry,) = cache.glob("*.pickle")
    assert drawing_cache.load(entry.stem) == (True, "ababab")
    entry.write_bytes(entry.read_bytes()[:5])  # broken: run again, and kept again
    with Drawer(1) as drawer:
        assert drawer.submit(tripled, "ab").result() == "ababab"
    assert drawing_cache.load(entry.stem) == (True, "ababab")
    entry.write_bytes(drawing_cache.pickle.dumps("from the cache"))
    with Drawer(1) as drawer:
        assert drawer.submit(tripled, "ab").result() == "from the cache"
        assert drawer.submit(tripled, "cd").result() == "cdcdcd"  # other arguments: another entry
    assert len(list(cache.glob("*.pickle"))) == 2


def test_an_unusable_cache_folder_draws_and_keeps_nothing(tmp_path, monkeypatch):
    in_the_way = tmp_path / "a-file"
    in_the_way.write_text("not a folder")
    monkeypatch.setenv(drawing_cache.ENV, str(in_the_way / "drawings"))
    with Drawer(1) as drawer:
        assert drawer.submit(tripled, 2).result() == 6
    monkeypatch.setenv(drawing_cache.ENV, "off")
    assert drawing_cache.cache_folder() is None
    with Drawer(1) as drawer:
        assert drawer.submit(tripled, 2).result() == 6


def test_the_folder_is_kept_under_its_size_least_recently_used_first(cache, monkeypatch):
    monkeypatch.setattr(drawing_cache, "MAX_BYTES", 3500)  # three entries of about 1 kB
    for i, name in enumerate(("old", "used", "new")):
        drawing_cache.store(name, b"x" * 1000)
        os.utime(cache / f"{name}.pickle", (1000 + i, 1000 + i))
    assert drawing_cache.load("old")[0]  # read: now the most recently used
    drawing_cache.store("newest", b"x" * 1000)
    assert sorted(p.stem for p in cache.glob("*.pickle")) == ["new", "newest", "old"]
    assert not list(cache.glob(".*.tmp"))


def test_equal_arguments_give_equal_keys_in_every_process():
    """Sets (a cause's flags, a configuration's sensors) are pickled in sorted order: the key
    does not follow the string hashes of one process."""
    code = ("from precrash.report.drawing_cache import job_key; import os; "
            "print(job_key(os.path.join, ({'fri', 'ste', 'opp_a', 'ttc'}, frozenset({'det', 'ego_a'}))))")
    keys = {subprocess.run([sys.executable, "-c", code], env={**os.environ, "PYTHONHASHSEED": seed},
                           capture_output=True, text=True, check=True).stdout.strip() for seed in ("1", "2")}
    assert len(keys) == 1
    assert drawing_cache.job_key(os.path.join, ({"fri"},)) != drawing_cache.job_key(os.path.join, ({"ste"},))
    assert drawing_cache.job_key(os.path.join, (1,)) != drawing_cache.job_key(os.path.relpath, (1,))


def test_matplotlib_settings_are_part_of_the_key():
    before = drawing_cache.job_key(tripled, (1,))
    with matplotlib.rc_context({"font.size": 17}):
        assert drawing_cache.job_key(tripled, (1,)) != before
    assert drawing_cache.job_key(tripled, (1,)) == before


def _frame():
    import pandas as pd

    return pd.DataFrame({
        "x": [1.0, 2.0, float("nan")], "n": [1, 2, 3], "ok": [True, False, True],
        "name": pd.array(["a", None, "c"], dtype="string"), "share": pd.array([0.5, None, 1.0], dtype="Float64"),
        "hit": pd.array([True, None, False], dtype="boolean"), "cause": pd.Categorical(["fri", None, "ste"]),
        "other": [("a", 1), None, {"k"}],
    })


def test_a_frame_is_keyed_by_its_values_not_by_how_pandas_lays_it_out():
    import pandas as pd

    frame = _frame()
    relaid = pd.concat([frame[["x"]], frame.drop(columns="x")], axis=1)  # other blocks, equal frame
    assert drawing_cache.job_key(tripled, (frame,)) == drawing_cache.job_key(tripled, (relaid,))
    assert drawing_cache.job_key(tripled, (frame["name"],)) == drawing_cache.job_key(tripled, (relaid["name"],))


@pytest.mark.parametrize("change", [
    lambda f: f.assign(x=[1.0, 2.0, 3.0]), lambda f: f.assign(n=[1, 2, 4]), lambda f: f.assign(ok=[True, True, True]),
    lambda f: f.assign(name=pd_array(["a", "", "c"], "string")), lambda f: f.assign(name=pd_array(["a", None, "d"], "string")),
    lambda f: f.assign(share=pd_array([0.5, 0.0, 1.0], "Float64")), lambda f: f.assign(hit=pd_array([True, False, False], "boolean")),
    lambda f: f.assign(cause=f["cause"].cat.as_ordered()), lambda f: f.assign(cause=f["cause"].cat.add_categories("ttc")),
    lambda f: f.assign(other=[("a", 2), None, {"k"}]), lambda f: f.rename(columns={"x": "y"}), lambda f: f.set_axis([0, 1, 5]),
    lambda f: f.iloc[:2],
])
def test_a_frame_with_other_values_has_another_key(change):
    frame = _frame()
    assert drawing_cache.job_key(tripled, (change(frame),)) != drawing_cache.job_key(tripled, (frame,))


def pd_array(values, dtype):
    import pandas as pd

    return pd.array(values, dtype=dtype)


def test_a_frame_of_strings_and_sets_has_one_key_in_every_process():
    code = ("import pandas as pd; from precrash.report.drawing_cache import job_key; import os; "
            "f = pd.DataFrame({'s': pd.array(['b', 'a', None, 'b'], dtype='string'), 'c': pd.Categorical(list('xyxz')), "
            "'o': [{'fri', 'ste', 'ttc', 'det', 'ego_a', 'opp_a'}, None, 1, 'x']}); print(job_key(os.path.join, (f, f['s'], {'ttc', 'det'})))")
    keys = {subprocess.run([sys.executable, "-c", code], env={**os.environ, "PYTHONHASHSEED": seed},
                           capture_output=True, text=True, check=True).stdout.strip() for seed in ("1", "2")}
    assert len(keys) == 1 and "None" not in keys
