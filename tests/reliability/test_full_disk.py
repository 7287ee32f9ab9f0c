"""A full disk at any stage: one line, no stray file, nothing recorded that is not whole; the next run resumes.

Where the tests run as root (CI does) the disk is a small tmpfs, filled at four stages; the
file-size-limit variant (RLIMIT_FSIZE) runs everywhere, so these tests never skip.
"""

from __future__ import annotations

import json
import os
import resource
import signal
import subprocess
import sys

import pytest

from precrash import load_results, run_study
from precrash.errors import InputError, PrecrashError

from .conftest import folder_digest

#: pytest-xdist (make test: --dist loadgroup): the session's clean run (reliability/conftest.py) is made once, on one worker.
pytestmark = pytest.mark.xdist_group("clean-run")


def _no_stray_files(folder):
    stray = [p for p in folder.rglob("*") if ".tmp-" in p.name or p.name == ".staging"]
    assert not stray, stray


def _mount_tmpfs(folder, size: str) -> bool:
    if os.geteuid() != 0:
        return False
    folder.mkdir(parents=True, exist_ok=True)
    return subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(folder)], capture_output=True).returncode == 0


def _can_mount(tmp_path) -> bool:
    probe = tmp_path / "probe"
    if _mount_tmpfs(probe, "64k"):
        subprocess.run(["umount", str(probe)], check=True)
        return True
    return False


@pytest.mark.parametrize("size", [pytest.param("64k", marks=pytest.mark.slow), pytest.param("600k", marks=pytest.mark.slow), "1500k",
                                  pytest.param("3m", marks=pytest.mark.slow)])
def test_a_full_tmpfs_at_each_stage_is_one_line_and_resumes(tmp_path, study_file, clean_run, size):
    if not _can_mount(tmp_path):
        pytest.skip("needs root to mount a tmpfs; test_a_file_size_limit_... covers the full disk here")
    disk = tmp_path / "disk"
    assert _mount_tmpfs(disk, size)
    try:
        out = disk / "run"
        with pytest.raises(PrecrashError, match="the disk is full") as error:
            run_study(study_file, out=out, workers=1, chunk_size=3, progress=False)
        assert "\n" not in str(error.value)
        _no_stray_files(out)
        if (out / "manifest.json").is_file():
            with pytest.raises(InputError):
                load_results(out)
        subprocess.run(["mount", "-o", "remount,size=64m", str(disk)], check=True)
        run_study(study_file, out=out, workers=1, chunk_size=3, progress=False)
        assert folder_digest(out) == clean_run[2]
    finally:
        subprocess.run(["umount", "-l", str(disk)], check=False)


def _limit_file_size(limit: int):
    def apply():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write over the limit fails with EFBIG instead
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    return apply


def test_a_file_size_limit_in_the_report_stage_is_one_line_and_resumes(tmp_path, study_file, clean_run):
    out = tmp_path / "run"
    command = [sys.executable, "-m", "precrash.cli", "run", str(study_file), "--out", str(out), "--workers", "1", "--chunk-size", "3"]
    done = subprocess.run(command, capture_output=True, text=True, preexec_fn=_limit_file_size(600_000), timeout=300)
    assert done.returncode == 2, done.stderr[-3000:]
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and "the disk is full" in lines[0], done.stderr[-3000:]
    _no_stray_files(out)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] != "complete" and "parts" in manifest["stages"]
    run_study(study_file, out=out, workers=1, chunk_size=3, progress=False)
    assert folder_digest(out) == clean_run[2]
