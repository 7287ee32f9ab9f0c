"""Writing files that are either whole or absent, content hashes, and output-path checks.

Every file precrash records in a results folder is written with :func:`write_atomic`: to a
temporary name next to it, flushed to the disk (``fsync``), then renamed over the target, so
that a kill or a full disk leaves the old file or the new one, never half of one, and no
temporary file behind.

:func:`check_output_file` and :func:`check_output_folder` are what the command line runs
before any work: a path that cannot be written is one line (exit code 2), not a traceback after
the simulation.
"""

from __future__ import annotations

import errno
import hashlib
import os
from pathlib import Path

from .errors import PrecrashError

#: errno values that mean "the disk (or a size limit) is full".
DISK_FULL = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EFBIG})


def temporary_name(path: Path) -> Path:
    """The temporary file :func:`write_atomic` uses for ``path`` (hidden, with this process id)."""
    return path.with_name(f".{path.name}.tmp-{os.getpid()}")


def fsync_path(path: str | Path) -> None:
    """Flush a file (or a folder's entries) to the disk; folders where the system allows it."""
    flags = os.O_RDONLY | (getattr(os, "O_DIRECTORY", 0) if Path(path).is_dir() else 0)
    try:
        fd = os.open(path, flags)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:  # some file systems refuse fsync on folders
        pass
    finally:
        os.close(fd)


def write_atomic(path: str | Path, data: bytes) -> str:
    """Write ``data`` to ``path`` atomically and durably; returns its SHA-256 (hex).

    On any error (a full disk included) the temporary file is removed and the old ``path``, if
    any, is left as it was.
    """
    path = Path(path)
    temporary = temporary_name(path)
    try:
        fd = os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        try:
            view = memoryview(data)
            while view:
                view = view[os.write(fd, view):]
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(temporary, path)
    except BaseException:
        try:
            temporary.unlink()
        except OSError:
            pass
        raise
    fsync_path(path.parent)
    return hashlib.sha256(data).hexdigest()


def sha256_file(path: str | Path) -> str:
    """SHA-256 (hex) of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def disk_full_message(error: OSError, what: str) -> str:
    assert error.errno is not None  # callers pass only errors whose errno is in DISK_FULL
    where = f" writing {error.filename}" if error.filename else ""
    return f"{what}: the disk is full ({os.strerror(error.errno)}{where}); free some space and run the same command again to resume"


# -- output paths ------------------------------------------------------------------------------
def _writable_folder(folder: Path, shown: str) -> None:
    """Raise unless ``folder`` exists as a writable folder or can be created (nearest existing
    ancestor is a writable folder)."""
    probe = folder
    while not probe.exists():
        if probe.is_symlink():
            raise PrecrashError(f"{shown}: {probe} is a broken link")
        if probe.parent == probe:
            break
        probe = probe.parent
    if not probe.is_dir():
        raise PrecrashError(f"{shown}: {probe} is a file, not a folder")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise PrecrashError(f"{shown}: the folder {probe} is not writable")


def check_output_file(path: str | Path, suffixes: tuple[str, ...], what: str = "output file") -> Path:
    """Check, before any work, that ``path`` can be written as a file with one of ``suffixes``.

    Raises :class:`PrecrashError` (one line naming the path as given) for a wrong suffix, a path
    that is a folder, a parent that is a file or not writable, or an existing file that cannot be
    replaced.
    """
    path = Path(path)
    shown = str(path)
    endings = " or ".join(suffixes) if len(suffixes) < 3 else ", ".join(suffixes[:-1]) + f" or {suffixes[-1]}"
    if path.suffix.lower() not in suffixes:
        raise PrecrashError(f"{what} must end in {endings}, not {path.name!r}")
    if path.is_dir():
        raise PrecrashError(f"{shown}: is a folder; name a file ending in {endings}")
    if path.exists() and not os.access(path, os.W_OK):
        raise PrecrashError(f"{shown}: the file exists and is not writable")
    _writable_folder(path.parent if str(path.parent) else Path("."), shown)
    return path


def check_output_folder(path: str | Path) -> Path:
    """Check, before any work, that ``path`` is (or can be made) a writable folder."""
    path = Path(path)
    shown = str(path)
    if path.exists() and not path.is_dir():
        raise PrecrashError(f"{shown}: is a file, not a folder; choose another --out")
    _writable_folder(path, shown)
    return path


def csv_line(path: str | Path | None, row: int) -> int | None:
    """The line of the CSV file ``path`` on which its data row ``row`` starts (rows count from 1
    after the header line; blank lines are skipped, as the readers skip them; a quoted field may
    span lines). None where ``path`` is not a readable ``.csv`` file or has fewer rows. For
    messages only: it reads the file again."""
    import csv

    if path is None or not str(path).lower().endswith(".csv"):
        return None
    try:
        with open(path, encoding="utf-8-sig", errors="replace", newline="") as handle:
            reader = csv.reader(handle)
            previous, seen = 0, -1  # the header is row 0
            for record in reader:
                start, previous = previous + 1, reader.line_num
                if not record:
                    continue
                seen += 1
                if seen == row:
                    return start
    except (OSError, csv.Error):
        return None
    return None
