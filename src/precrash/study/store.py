"""The results folder of a study: a small database with a lock, a ledger and a commit protocol.

Layout of ``DIR``::

    .lock                 held by the one run that writes the folder (``filelock``: flock on
                          POSIX, msvcrt's lock on Windows)
    .lock-holder          which process holds it and since when (for the message of a refused run)
    manifest.json         identity (version, study hash, case fingerprint, chunk size), provenance,
                          timings, case counts, rejected cases, status, and the ledger ("stages")
    study.toml            the resolved study (every default and range written out)   stage "plan"
    configurations.csv    one row per configuration                                   stage "plan"
    outcomes/part-NNNNN.parquet   one part per chunk                                  stage "parts"
    summary.csv, tables/, figures/, cases/, report.html   the deliverables (report.writer)
    .staging/             a deliverable while it is being made (removed when it is committed)

The commit protocol: every file is written atomically (:func:`precrash.files.write_atomic`);
a stage is recorded in the manifest's ledger, with the SHA-256 of each of its files, only once
all its files are in place, and its record is removed before any of its files is replaced. So
whatever moment a run dies at (a kill, a full disk), the ledger never vouches for a file that is
not what it says; the next run verifies the hashes and redoes only what is missing or damaged.
``manifest.json`` is written before anything else, so a folder without one holds nothing of
value. A second run on a folder whose lock is held is refused in one line; ``restart`` takes the
lock first, so it never removes files from under a live run. A run that finds ``manifest.json``
damaged rebuilds it from what it still says (its identity and the hash of each outcome part):
the parts whose files have their hash are kept, the rest is made again; only a manifest whose
identity cannot be read back needs ``restart``.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import re
import shutil
import time
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from io import BytesIO
from pathlib import Path
from typing import Any

import pandas as pd

from ..errors import InputError, PrecrashError
from ..files import fsync_path, sha256_file, write_atomic
from ..schema import write_parquet
from .executors import Chunk

log = logging.getLogger(__name__)

OUTCOMES_FOLDER = "outcomes"
MANIFEST = "manifest.json"
STUDY_FILE = "study.toml"
CONFIGURATIONS = "configurations.csv"
CONFIGURATIONS_TABLE = "configurations.parquet"
LOCK = ".lock"
LOCK_HOLDER = ".lock-holder"
STAGING = ".staging"
#: Stages in the order a run makes them; each is recorded in the ledger when done.
STAGES = ("plan", "parts", "summary", "tables", "figures", "pictures", "report")
#: What each deliverable stage writes (a file or a folder, relative to the results folder).
DELIVERABLES = {"summary": "summary.csv", "tables": "tables", "figures": "figures", "pictures": "cases", "report": "report.html"}
#: Manifest keys that must agree for a run to be resumed in a folder.
IDENTITY_KEYS = ("study_hash", "cases_fingerprint", "chunk_size", "n_chunks", "precrash_version")
#: Every name precrash writes in a results folder (``restart`` removes these and nothing else).
OWN_NAMES = frozenset({LOCK, LOCK_HOLDER, STAGING, MANIFEST, STUDY_FILE, CONFIGURATIONS, CONFIGURATIONS_TABLE, OUTCOMES_FOLDER, *DELIVERABLES.values()})


def _checksum(manifest: dict[str, Any]) -> str:
    """SHA-256 of a manifest's content (canonical JSON, without its own checksum)."""
    return hashlib.sha256(json.dumps(manifest, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def part_name(index: int) -> str:
    return f"part-{index:05d}.parquet"


def _is_own(name: str) -> bool:
    return name in OWN_NAMES or (name.startswith(".") and ".tmp-" in name)


def _rel(path: Path, root: Path) -> str:
    return path.relative_to(root).as_posix()


class FolderLock:
    """An exclusive lock on a results folder, on every platform (:mod:`filelock` on ``DIR/.lock``);
    the holder writes its pid and start time into ``DIR/.lock-holder`` for the message that
    refuses a second run. The lock ends with the holding process, however it ends."""

    def __init__(self, directory: Path):
        from filelock import FileLock

        self.path = directory / LOCK
        self.holder = directory / LOCK_HOLDER
        self._lock = FileLock(str(self.path))

    def acquire(self) -> None:
        from filelock import Timeout

        try:
            self._lock.acquire(timeout=0)
        except Timeout:
            try:
                holder = self.holder.read_text(encoding="utf-8", errors="replace").strip()[:200]
            except OSError:
                holder = ""
            raise PrecrashError(
                f"{self.path.parent} is being written by another precrash run ({holder or 'another process'}); "
                "wait for it to end, or choose another --out"
            ) from None
        try:
            self.holder.write_text(f"pid {os.getpid()} since {time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())}\n", encoding="utf-8")
        except BaseException:
            self._lock.release()
            raise

    def release(self) -> None:
        if self._lock.is_locked:
            self._lock.release()


class ResultsStore:
    """Reads and writes one results folder (see the module docstring).

    ``shown`` is the folder as the user typed it (used in messages).
    """

    def __init__(self, directory: str | Path):
        self.shown = str(directory)
        self.directory = Path(directory)
        self.manifest: dict[str, Any] = {}
        #: What this session found missing or damaged and made again, as ``path missing`` or
        #: ``path damaged`` (relative to the folder), one entry per stage or outcome part.
        self.repaired: list[str] = []
        self._lock = FolderLock(self.directory)

    @property
    def outcomes_folder(self) -> Path:
        return self.directory / OUTCOMES_FOLDER

    # -- opening: lock, restart, leftovers --------------------------------------------------------
    @contextmanager
    def opened(self, *, restart: bool = False) -> Iterator[ResultsStore]:
        """Hold the folder's lock for a run; ``restart`` removes earlier results under the lock."""
        self.check_usable()
        self.directory.mkdir(parents=True, exist_ok=True)
        self._lock.acquire()
        try:
            self.check_usable()  # again, now that no one else writes it
            if restart:
                self._remove_results()
            self._remove_leftovers()
            yield self
        finally:
            shutil.rmtree(self.directory / STAGING, ignore_errors=True)
            self._lock.release()

    def check_usable(self) -> None:
        """Refuse a folder that holds anything precrash did not write (checked before any work)."""
        if not self.directory.exists():
            return
        if not self.directory.is_dir():
            raise PrecrashError(f"{self.shown} is a file, not a folder; choose another --out")
        if (self.directory / MANIFEST).is_file():
            return
        foreign = sorted(p.name for p in self.directory.iterdir() if not _is_own(p.name))
        if foreign:
            raise PrecrashError(
                f"{self.shown} holds files that are not a precrash run ({', '.join(foreign[:3])}); "
                "refusing to write into it: choose another --out"
            )

    def _remove_results(self) -> None:
        for entry in self.directory.iterdir():
            if entry.name in (LOCK, LOCK_HOLDER) or not _is_own(entry.name):
                continue
            if entry.is_dir() and not entry.is_symlink():
                shutil.rmtree(entry)
            else:
                entry.unlink()
        fsync_path(self.directory)

    def _remove_leftovers(self) -> None:
        """Temporary files and staging folders of a run that died."""
        shutil.rmtree(self.directory / STAGING, ignore_errors=True)
        for folder in (self.directory, self.outcomes_folder):
            if folder.is_dir():
                for leftover in folder.glob(".*.tmp-*"):
                    leftover.unlink(missing_ok=True)

    # -- manifest ---------------------------------------------------------------------------------
    def read_manifest(self, *, rebuild: bool = False) -> dict[str, Any] | None:
        """The manifest, None where there is none; a damaged one is an error naming the file.

        With ``rebuild`` (a run, which verifies every file it keeps) a damaged manifest whose
        identity can still be read is rebuilt instead (:meth:`_salvage`).
        """
        path = self.directory / MANIFEST
        if not path.is_file():
            return None
        data = path.read_bytes()
        try:
            manifest = json.loads(data.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as error:
            return self._damaged(path, data, f"the manifest is damaged ({type(error).__name__})", rebuild)
        if not isinstance(manifest, dict) or not isinstance(manifest.get("stages", {}), dict):
            return self._damaged(path, data, "the manifest is damaged (not a precrash manifest)", rebuild)
        checksum = manifest.pop("checksum", None)
        if checksum != _checksum(manifest):
            return self._damaged(path, data, "the manifest is damaged (its checksum differs) or was written by an older precrash", rebuild)
        return manifest

    def _damaged(self, path: Path, data: bytes, problem: str, rebuild: bool) -> dict[str, Any]:
        salvaged = self._salvage(data) if rebuild else None
        if salvaged is None:
            hint = "run the study again to rebuild it from the files that verify, or pass --restart" if not rebuild else \
                "its identity (study, cases, chunks, version) cannot be read back; pass --restart to start the run afresh"
            raise InputError(f"{problem}; {hint}", file=str(path))
        if not getattr(self, "_said_rebuilt", False):  # a run reads the manifest more than once
            self._said_rebuilt = True
            log.warning("%s: %s; rebuilt from the files that verify (%d outcome parts listed, each kept if its file has the listed hash; "
                        "tables, figures and report made again)", path, problem, len(salvaged["stages"]["parts"]["files"]))
        return salvaged

    @staticmethod
    def _salvage(data: bytes) -> dict[str, Any] | None:
        """What a damaged manifest still says: its identity (every key of IDENTITY_KEYS, each as
        it was written) and the SHA-256 recorded for each outcome part. None when any identity
        key cannot be read. A part is kept only if its file has the recorded hash (checked by
        :meth:`finished`), so a damaged hash costs that part, not the run; the plan and the
        deliverables are made again (minutes at most, never the simulation)."""
        text = data.decode("utf-8", errors="replace")
        identity: dict[str, Any] = {}
        for key in IDENTITY_KEYS:
            found = re.findall(rf'"{key}":\s*("(?:[^"\\\n]|\\.)*"|-?\d+)\s*[,\n}}]', text)
            if len(found) != 1:
                return None
            try:
                identity[key] = json.loads(found[0])
            except json.JSONDecodeError:
                return None
        parts = dict(re.findall(rf'"({OUTCOMES_FOLDER}/part-\d{{5}}\.parquet)":\s*"([0-9a-f]{{64}})"', text))
        return {**identity, "stages": {"parts": {"files": parts, "complete": False}}, "status": "running", "sessions": [], "timings": {}}

    def write_manifest(self, manifest: dict[str, Any] | None = None) -> None:
        if manifest is not None:
            self.manifest = manifest
        plain = json.loads(json.dumps(self.manifest, default=str))  # as it reads back
        text = json.dumps({"checksum": _checksum(plain), **plain}, indent=2) + "\n"
        write_atomic(self.directory / MANIFEST, text.encode("utf-8"))

    def begin(self, identity: dict[str, Any], manifest: dict[str, Any]) -> dict[str, Any] | None:
        """Start or resume a run with ``identity``; returns the earlier manifest, if any.

        The earlier ledger is kept (and verified stage by stage later); a folder holding a run
        of another identity is refused.
        """
        previous = self.read_manifest(rebuild=True)
        if previous is not None:
            differing = [key for key in IDENTITY_KEYS if previous.get(key) != identity.get(key)]
            if differing:
                raise PrecrashError(
                    f"{self.shown} holds a run with another {', '.join(differing)}; "
                    "choose another --out, or pass --restart to replace it"
                )
            manifest["sessions"] = list(previous.get("sessions", []))
            manifest["stages"] = dict(previous.get("stages", {}))
            manifest["timings"] = previous.get("timings", {})
            manifest["status"] = previous.get("status", "running")
        else:
            manifest.setdefault("stages", {})
        self.manifest = manifest
        if previous is None:
            self.write_manifest()  # first, before any other file
        return previous

    # -- the ledger ---------------------------------------------------------------------------------
    def recorded(self, stage: str) -> dict[str, Any] | None:
        return self.manifest.get("stages", {}).get(stage)

    def problem(self, stage: str) -> str | None:
        """What is wrong with a stage's files, as ``path: what`` (None when every file verifies)."""
        record = self.recorded(stage)
        if record is None:
            return f"{stage}: not done"
        damage = self._damage(record)
        if damage is None:
            return None
        rel, what = damage
        return f"{self.directory / rel}: " + ("missing" if what == "missing" else "damaged (its content hash differs from the one recorded)")

    def _damage(self, record: dict[str, Any]) -> tuple[str, str] | None:
        """The first recorded file of a stage that is ``missing`` or ``damaged``, as (relative path, what)."""
        for rel, expected in record.get("files", {}).items():
            path = self.directory / rel
            if not path.is_file():
                return rel, "missing"
            if sha256_file(path) != expected:
                return rel, "damaged"
        return None

    def invalidate(self, stage: str) -> None:
        """Remove a stage's record (written at once) before any of its files is replaced; a
        recorded stage with a missing or damaged file is noted in :attr:`repaired`."""
        record = self.recorded(stage)
        damage = self._damage(record) if record is not None else None
        if damage is not None:
            self.repaired.append(" ".join(damage))
        if self.manifest.get("stages", {}).pop(stage, None) is not None:
            self.manifest["status"] = "running"
            self.write_manifest()

    def commit(self, stage: str, files: dict[str, str], **extra: Any) -> None:
        """Record a stage as done with the hash of each of its files (relative paths)."""
        self.manifest.setdefault("stages", {})[stage] = {"files": dict(sorted(files.items())), **extra}
        self.write_manifest()

    # -- plan ---------------------------------------------------------------------------------------
    def ensure_plan(self, study_toml: str, configurations: pd.DataFrame) -> bool:
        """Write ``study.toml`` and the configurations table (``.parquet``, and ``.csv`` to read)
        unless they verify; True when written."""
        if self.problem("plan") is None:
            return False
        self.invalidate("plan")
        files = {
            STUDY_FILE: write_atomic(self.directory / STUDY_FILE, study_toml.encode("utf-8")),
            CONFIGURATIONS: write_atomic(self.directory / CONFIGURATIONS, configurations.to_csv(index=False).encode("utf-8")),
            CONFIGURATIONS_TABLE: write_atomic(self.directory / CONFIGURATIONS_TABLE, _parquet_bytes(configurations)),
        }
        self.commit("plan", files)
        return True

    # -- parts --------------------------------------------------------------------------------------
    def _parts_record(self) -> dict[str, Any]:
        stages = self.manifest.setdefault("stages", {})
        return stages.setdefault("parts", {"files": {}, "complete": False})

    def finished(self, chunks: Iterable[Chunk]) -> set[int]:
        """Indices of the chunks whose part is recorded and verifies; every other file in
        ``outcomes/`` (damaged, unrecorded, extra or duplicated) is removed, so it is computed again."""
        record = self._parts_record()
        recorded = record["files"]
        expected = {f"{OUTCOMES_FOLDER}/{part_name(c.index)}": c.index for c in chunks}
        done: set[int] = set()
        if not self.outcomes_folder.is_dir():
            self.outcomes_folder.mkdir()
            fsync_path(self.directory)
        for path in sorted(self.outcomes_folder.iterdir()):
            rel = _rel(path, self.directory)
            if rel in expected and rel in recorded and path.is_file() and sha256_file(path) == recorded[rel]:
                done.add(expected[rel])
                continue
            if rel in recorded:  # an unrecorded part is one a killed run wrote and did not record: no damage
                self.repaired.append(f"{rel} damaged")
            if path.is_dir() and not path.is_symlink():
                shutil.rmtree(path)
            else:
                path.unlink()
        stale = [rel for rel in recorded if rel not in expected or expected[rel] not in done]
        self.repaired += [f"{rel} missing" for rel in stale if rel in expected and f"{rel} damaged" not in self.repaired]
        if stale or (record.get("complete") and len(done) < len(expected)):
            for rel in stale:
                recorded.pop(rel)
            record["complete"] = False
            self.manifest["status"] = "running"
            self.write_manifest()
        return done

    def write_part(self, index: int, frame: pd.DataFrame) -> None:
        """Write one chunk's rows atomically and record its hash."""
        rel = f"{OUTCOMES_FOLDER}/{part_name(index)}"
        digest = write_atomic(self.directory / rel, _parquet_bytes(frame))
        self._parts_record()["files"][rel] = digest
        self.write_manifest()

    def complete_parts(self, n_chunks: int) -> None:
        record = self._parts_record()
        if not record.get("complete") and len(record["files"]) == n_chunks:
            record["complete"] = True
            self.write_manifest()

    # -- reading back -------------------------------------------------------------------------------
    def read_configurations(self) -> pd.DataFrame:
        """The configurations table (one row per configuration, joined on ``config``)."""
        path = self.directory / CONFIGURATIONS_TABLE
        if not path.is_file():
            raise InputError(f"holds no {CONFIGURATIONS_TABLE} (a run of an older precrash?)", file=self.shown)
        return pd.read_parquet(path)

    def verify(self, stages: Iterable[str] = STAGES) -> None:
        """Raise :class:`InputError` naming the first file of a recorded stage that is missing,
        damaged or (in ``outcomes/``) not part of the run."""
        for stage in stages:
            if self.recorded(stage) is None:
                continue
            problem = self.problem(stage)
            if problem is not None:
                raise InputError(problem.split(": ", 1)[1], file=problem.split(": ", 1)[0])
        recorded = set(self._parts_record()["files"]) if "parts" in self.manifest.get("stages", {}) else set()
        if self.outcomes_folder.is_dir():
            for path in sorted(self.outcomes_folder.iterdir()):
                if _rel(path, self.directory) not in recorded:
                    raise InputError("not part of this run (an extra or duplicated part); run the study again to repair the folder", file=str(path))

    def read_outcomes(self, *, verify: bool = True) -> pd.DataFrame:
        """Every recorded part, concatenated in (configuration, case) order."""
        if verify:
            self.verify(("plan", "parts"))
        parts = sorted(self._parts_record()["files"])
        if not parts:
            raise InputError("holds no outcome parts", file=self.shown)
        frames = []
        for rel in parts:
            try:
                frames.append(pd.read_parquet(self.directory / rel))
            except Exception as error:  # verified bytes that do not parse: written by another version
                raise InputError(f"not a readable outcome part ({type(error).__name__})", file=str(self.directory / rel)) from None
        return sort_outcomes(pd.concat(frames, ignore_index=True))


def _parquet_bytes(frame: pd.DataFrame) -> bytes:
    """A table as Parquet, with the Arrow types of its pandas dtypes (:func:`precrash.schema.write_parquet`)."""
    buffer = BytesIO()
    write_parquet(frame, buffer)
    return buffer.getvalue()


def sort_outcomes(frame: pd.DataFrame) -> pd.DataFrame:
    """Rows in (configuration, case) order with a fresh index."""
    return frame.sort_values(["config", "case_index"], kind="stable").reset_index(drop=True)
