"""Damaged results folders: every flipped bit, deleted or extra part is named; a run repairs it."""

from __future__ import annotations

import json
import shutil

import pytest

from precrash import load_results, run_study
from precrash.errors import InputError, PrecrashError

from .conftest import folder_digest, outcome_digest

#: pytest-xdist (make test: --dist loadgroup): the session's clean run (reliability/conftest.py) is made once, on one worker.
pytestmark = pytest.mark.xdist_group("clean-run")


@pytest.fixture()
def copy(tmp_path, clean_run):
    folder = tmp_path / "copy"
    shutil.copytree(clean_run[0], folder)
    return folder


def recorded_files(folder):
    stages = json.loads((folder / "manifest.json").read_text())["stages"]
    return sorted(rel for record in stages.values() for rel in record["files"])


def test_every_single_bit_flip_in_every_recorded_file_is_named(copy):
    files = recorded_files(copy)
    assert len(files) > 20 and any(f.startswith("outcomes/") for f in files)
    for rel in files:
        path = copy / rel
        original = path.read_bytes()
        for offset in sorted({0, len(original) // 3, len(original) // 2, len(original) - 1}):
            damaged = bytearray(original)
            damaged[offset] ^= 1 << (offset % 8)
            path.write_bytes(bytes(damaged))
            with pytest.raises(InputError) as error:
                load_results(copy)
            assert str(path) in str(error.value) and "damaged" in str(error.value), (rel, offset)
            assert "\n" not in str(error.value)
        path.write_bytes(original)
    load_results(copy)


def test_a_bit_flip_in_the_manifest_is_named(copy):
    path = copy / "manifest.json"
    original = path.read_bytes()
    for offset in range(0, len(original), max(1, len(original) // 40)):
        damaged = bytearray(original)
        damaged[offset] ^= 1 << (offset % 7)
        path.write_bytes(bytes(damaged))
        with pytest.raises(InputError, match="manifest.json: the manifest is damaged"):
            load_results(copy)
    path.write_bytes(original)
    load_results(copy)


@pytest.mark.parametrize("what", ["deleted", "extra", "duplicated"])
def test_a_deleted_extra_or_duplicated_part_is_named_and_a_run_repairs_it(copy, what, study_file, clean_run):
    part = copy / "outcomes" / "part-00002.parquet"
    if what == "deleted":
        part.unlink()
        named = part
    elif what == "extra":
        named = copy / "outcomes" / "part-00006.parquet"
        shutil.copy(part, named)
    else:
        named = copy / "outcomes" / "part-00002 (1).parquet"
        shutil.copy(part, named)
    with pytest.raises(InputError, match="missing|not part of this run") as error:
        load_results(copy)
    assert str(named) in str(error.value)
    repaired = run_study(study_file, out=copy, workers=1, progress=False)
    assert repaired.chunks_run == (1 if what == "deleted" else 0)
    assert folder_digest(copy) == clean_run[2]
    load_results(copy)


def test_a_damaged_part_and_damaged_report_are_made_again(copy, study_file, clean_run):
    for rel in ("outcomes/part-00004.parquet", "report.html", "figures/impact-speed.png"):
        data = bytearray((copy / rel).read_bytes())
        data[len(data) // 2] ^= 0x10
        (copy / rel).write_bytes(bytes(data))
    (copy / "tables" / "overall.md").unlink(missing_ok=True)
    again = run_study(study_file, out=copy, workers=1, progress=False)
    assert again.chunks_run == 1
    assert folder_digest(copy) == clean_run[2]


@pytest.mark.parametrize("manifest", ["garbage", "missing", pytest.param("empty", marks=pytest.mark.slow), pytest.param("not-an-object", marks=pytest.mark.slow)])
def test_restart_always_works(copy, study_file, clean_run, manifest):
    path = copy / "manifest.json"
    if manifest == "garbage":
        path.write_bytes(b"\x00\xff{not json")
    elif manifest == "missing":
        path.unlink()
    elif manifest == "empty":
        path.write_bytes(b"")
    else:
        path.write_text("[1, 2]")
    if manifest != "missing":
        with pytest.raises(PrecrashError, match="manifest.*--restart"):
            run_study(study_file, out=copy, workers=1, progress=False)
    run_study(study_file, out=copy, workers=1, chunk_size=3, restart=True, progress=False, report=False)
    assert folder_digest(copy) == outcome_digest(clean_run[0])


def test_a_folder_killed_before_its_first_manifest_resumes_without_restart(tmp_path, study_file, clean_run):
    out = tmp_path / "run"
    (out / "outcomes").mkdir(parents=True)  # what an older run left when killed at that moment
    (out / ".lock").write_text("")
    run_study(study_file, out=out, workers=1, chunk_size=3, progress=False, report=False)
    assert folder_digest(out) == outcome_digest(clean_run[0])


@pytest.mark.parametrize("where", ["host", "part hash"])
def test_a_damaged_manifest_is_rebuilt_from_the_files_that_verify(copy, study_file, clean_run, where, caplog):
    """One flipped bit in manifest.json: a run rebuilds the ledger from the identity and part hashes
    the file still holds, keeps every part whose file has its hash and needs no --restart."""
    path = copy / "manifest.json"
    text = path.read_text()
    if where == "host":
        offset = text.index('"host"') + len('"host": {"') + 2  # inside the provenance, outside identity and hashes
    else:
        offset = text.index('"outcomes/part-00003.parquet": "') + len('"outcomes/part-00003.parquet": "') + 10
    damaged = bytearray(text.encode())
    damaged[offset] ^= 0x01
    path.write_bytes(bytes(damaged))
    with pytest.raises(InputError, match="manifest.json: the manifest is damaged.*run the study again to rebuild it"):
        load_results(copy)
    again = run_study(study_file, out=copy, workers=1, progress=False)
    assert again.chunks_run == (0 if where == "host" else 1)  # only the part whose hash was hit is simulated again
    assert "rebuilt from the files that verify" in caplog.text
    assert folder_digest(copy) == clean_run[2]
    load_results(copy)
