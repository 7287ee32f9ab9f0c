"""Fixtures of the reliability suite: a small study (a few cases, the report on) and its files."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest
import tomli_w

from precrash.cases.sources import default_cases
from precrash.cases.store import save_cases

#: Cases of the embedded default set in the reliability studies (few, so each run takes seconds).
CASE_IDS = [f"SYN{i:04d}" for i in range(1, 7)]


def reliability_study(source: str, **changes) -> dict:
    """6 cases x 3 configurations (AEB, V2X 2 s, 2-stage 2 s: the report's three picture configurations)."""
    study = {
        "name": "reliability",
        "description": "a small study with the report on",
        "seed": 1,
        "cases": {"source": source, "case_ids": CASE_IDS},
        "sweep": [
            {"label": "aeb", "systems": ["aeb"], "sensor_sets": ["1R1V"]},
            {"label": "pb", "systems": ["v2x", "two-stage"], "sensor_sets": ["1R1V"], "v2x_ttc_s": [2.0]},
        ],
    }
    study.update(changes)
    return study


@pytest.fixture(scope="session")
def small_store(tmp_path_factory) -> str:
    path = tmp_path_factory.mktemp("reliability-cases") / "cases.npz"
    save_cases(default_cases()[:8], path)
    return str(path)


@pytest.fixture(scope="session")
def study_file(tmp_path_factory, small_store) -> Path:
    path = tmp_path_factory.mktemp("reliability-study") / "reliability.toml"
    path.write_text(tomli_w.dumps(reliability_study(small_store)))
    return path


def folder_digest(folder: Path) -> dict[str, str]:
    """SHA-256 of every file of a results folder but the manifest (timings, sessions) and the lock."""
    return {
        p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and p.name not in ("manifest.json", ".lock", ".lock-holder")
    }


@pytest.fixture(scope="session")
def clean_run(tmp_path_factory, study_file):
    """An uninterrupted run of the study, report on, and the digest of its files."""
    from precrash import run_study

    folder = tmp_path_factory.mktemp("clean") / "run"
    results = run_study(study_file, out=folder, workers=1, chunk_size=3, progress=False)
    return folder, results, folder_digest(folder)


def outcome_digest(folder: Path) -> dict[str, str]:
    """The part of :func:`folder_digest` a run without the report makes (plan and parts)."""
    return {k: v for k, v in folder_digest(folder).items() if k.startswith("outcomes/") or k in ("study.toml", "configurations.csv", "configurations.parquet")}
