"""Writing files that are either whole or absent, content hashes, and output-path checks.

Every file precrash records in a results folder is written with :func:`write_atomic`: to a
temporary name next to it, flushed to the disk (``fsync``), then renamed over the target, so
that a kill or a full disk leaves the old file or the new one, never half of one, and no
temporary file behind.

:func:`check_output_file` and :func:`check_output_folder` are what the command line runs
before any work: a path that cannot be written is one line (exit code 2), not a traceback after
the simulation. They also probe the file system (a file created and removed where the output
goes), so a read-only or virtual file system (``/proc``) and a name longer than the file system
allows are found then too; an output that is a link or not a regular file is refused.

:func:`check_input` and :func:`read_bounded` are the input side: what is not a regular file or a
folder (a FIFO, a socket, a device) is refused before it is opened, and a file is read through a
counted stream, so a size limit holds for what is actually read, whatever its name or its stated size.
"""

from __future__ import annotations

import errno
import hashlib
import os
import stat
import sys
from pathlib import Path

from .errors import InputError, PrecrashError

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


# -- input paths -------------------------------------------------------------------------------
_KINDS = ((stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISSOCK, "a socket"), (stat.S_ISCHR, "a character device"),
          (stat.S_ISBLK, "a block device"))


def special_kind(mode: int) -> str | None:
    """'a FIFO (named pipe)', 'a socket', ... for a mode that is neither a regular file nor a folder."""
    if stat.S_ISREG(mode) or stat.S_ISDIR(mode):
        return None
    return next((name for test, name in _KINDS if test(mode)), "not a regular file")


def shown_path(path: str | Path, limit: int = 200) -> str:
    """A path as an error line shows it: at most ``limit`` characters."""
    text = str(path)
    return text if len(text) <= limit else f"{text[:limit]}... ({len(text)} characters)"


def check_input(path: str | Path) -> None:
    """Refuse an input that is not a regular file or folder (it could block for ever or never
    end), and a folder that holds one; links are followed. Missing paths are left to the caller."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        return
    except (OSError, ValueError) as error:  # a name too long, a loop of links, a NUL
        raise InputError(f"not a usable path ({error.strerror if isinstance(error, OSError) else error})", file=shown_path(path)) from None
    kind = special_kind(mode)
    if kind is not None:
        raise InputError(f"is {kind}, not a file or folder; precrash reads regular files only", file=shown_path(path))
    if stat.S_ISDIR(mode):
        try:
            entries = list(os.scandir(path))
        except OSError as error:
            raise InputError(f"cannot list the folder ({error.strerror})", file=shown_path(path)) from None
        for entry in entries:
            try:
                inner = entry.stat().st_mode  # follows links
            except OSError:
                continue  # a broken link: the reader that wants it says so
            kind = special_kind(inner)
            if kind is not None:
                raise InputError(f"the folder holds {entry.name!r}, which is {kind}; precrash reads regular files only", file=shown_path(path))


def read_bounded(path: str | Path, limit: int, what: str = "file") -> bytes:
    """The bytes of a regular file, refused beyond ``limit`` bytes as they are read (the stated
    size of a file in ``/proc`` or one that grows is not trusted). Opened without blocking."""
    shown = shown_path(path)
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    try:
        kind = special_kind(os.fstat(fd).st_mode)
        if kind is not None or stat.S_ISDIR(os.fstat(fd).st_mode):
            raise InputError(f"is {kind or 'a folder'}; the {what} must be a regular file", file=shown)
        with os.fdopen(fd, "rb", closefd=False) as stream:
            data = stream.read(limit + 1)
    finally:
        os.close(fd)
    if len(data) > limit:
        raise InputError(f"the {what} has more than {_size(limit)}; at most {_size(limit)} are read", file=shown)
    return data


def load_toml(path: str | Path, limit: int, what: str) -> dict:
    """A TOML file of at most ``limit`` bytes as a dict; anything wrong with it (bad TOML, an
    integer of thousands of digits, nesting too deep, not UTF-8) is one :class:`InputError`."""
    import tomllib

    shown = shown_path(path)
    try:
        text = read_bounded(path, limit, what).decode("utf-8")
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise InputError(f"not a readable TOML {what.removesuffix(' file')}: {error}", file=shown) from None
    except UnicodeDecodeError:
        raise InputError(f"the {what} is not a UTF-8 text file", file=shown) from None
    except RecursionError:
        raise InputError(f"values nested too deeply (TOML arrays or tables inside each other); a {what} needs a few levels", file=shown) from None
    except ValueError as error:  # an integer beyond Python's 4300-digit conversion limit
        if "digits" in str(error):
            raise InputError(f"a number with more than {sys.get_int_max_str_digits()} digits", file=shown) from None
        raise InputError(f"not a readable TOML {what.removesuffix(' file')}: {error}", file=shown) from None
    except FileNotFoundError:
        raise InputError(f"no such {what}", file=shown) from None
    except OSError as error:
        raise InputError(f"cannot read the {what} ({error.strerror})", file=shown) from None


def _size(n: int) -> str:
    return f"{n / 1024**2:g} MiB" if n >= 1024**2 else f"{n:,} bytes"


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


def _one_line(check):
    """An OSError while checking a path (a name too long, a loop of links) as one line naming it."""
    def checked(path, *args, **kwargs):
        try:
            return check(path, *args, **kwargs)
        except OSError as error:
            raise PrecrashError(f"{shown_path(path)}: not a usable output path ({error.strerror})") from None
    checked.__doc__, checked.__name__ = check.__doc__, check.__name__
    return checked


@_one_line
def check_output_file(path: str | Path, suffixes: tuple[str, ...], what: str = "output file") -> Path:
    """Check, before any work, that ``path`` can be written as a file with one of ``suffixes``.

    Raises :class:`PrecrashError` (one line naming the path as given) for a wrong suffix, a path
    that is a folder, a parent that is a file or not writable, or an existing file that cannot be
    replaced.
    """
    path = Path(path)
    shown = str(path)
    _check_name_lengths(path, shown)
    endings = " or ".join(suffixes) if len(suffixes) < 3 else ", ".join(suffixes[:-1]) + f" or {suffixes[-1]}"
    if path.suffix.lower() not in suffixes:
        raise PrecrashError(f"{what} must end in {endings}, not {path.name!r}")
    if path.is_symlink():
        raise PrecrashError(f"{shown}: is a symbolic link; precrash does not write through links (name the file itself)")
    if path.is_dir():
        raise PrecrashError(f"{shown}: is a folder; name a file ending in {endings}")
    if path.exists():
        kind = special_kind(path.stat().st_mode)
        if kind is not None:
            raise PrecrashError(f"{shown}: is {kind}, not a regular file; name a file ending in {endings}")
        if not os.access(path, os.W_OK):
            raise PrecrashError(f"{shown}: the file exists and is not writable")
    parent = path.parent if str(path.parent) else Path(".")
    _writable_folder(parent, shown)
    probe_output(path, shown)
    return path


def _check_name_lengths(path: Path, shown: str) -> None:
    """Every component of ``path`` must fit the file system (``NAME_MAX`` of the nearest folder
    that exists, 255 bytes where it cannot be asked)."""
    longest = 255
    try:
        ancestor = next((p for p in (path.parent, *path.parents) if all(len(os.fsencode(part)) <= 255 for part in p.parts) and p.is_dir()), None)
        if ancestor is not None:
            longest = os.pathconf(ancestor, "PC_NAME_MAX")
    except (OSError, ValueError):
        pass
    for part in path.parts:
        if len(os.fsencode(part)) > longest:
            raise PrecrashError(f"{shown_path(shown)}: the name {shown_path(part, 40)!r} is longer than the file system allows ({longest} bytes)")


def probe_output(path: Path, shown: str) -> None:
    """Create and remove a file of ``path``'s name where it goes (in the nearest existing folder
    when its folder is still to be made), so that a read-only or virtual file system and a name
    too long are one line now rather than an error after the work."""
    folder, names = path.parent if str(path.parent) else Path("."), [path.name]
    while not folder.exists():
        names.append(folder.name)
        folder = folder.parent
    if path.exists():
        return  # a regular, writable file (checked above); replaced atomically or rewritten
    target = folder / (path.name if len(names) == 1 else f".precrash-probe-{os.getpid()}")
    try:
        fd = os.open(target, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NONBLOCK", 0), 0o644)
    except FileExistsError:
        return
    except OSError as error:
        raise PrecrashError(f"{shown_path(shown)}: cannot be written ({error.strerror})") from None
    os.close(fd)
    try:
        os.unlink(target)
    except OSError:
        pass


@_one_line
def check_output_folder(path: str | Path) -> Path:
    """Check, before any work, that ``path`` is (or can be made) a writable folder."""
    path = Path(path)
    shown = str(path)
    _check_name_lengths(path, shown)
    if path.exists() and not path.is_dir():
        raise PrecrashError(f"{shown}: is a file, not a folder; choose another --out")
    _writable_folder(path, shown)
    probe_output(path / f".precrash-probe-{os.getpid()}", shown)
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
