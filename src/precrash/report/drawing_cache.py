"""A cache of drawn files: a drawing job that ran before, on the same inputs, is not drawn again.

A drawing job (:mod:`.drawing`) is a module-level function and its arguments; what it returns
(the bytes of PNG, SVG and HTML files) depends on those, precrash's own code, matplotlib's
settings and the versions of the libraries that draw. Its key is the SHA-256 of all of them:
the function's name, its pickled arguments (the outcome rows, the recorded story of a case), a
fingerprint of every source file of the installed precrash package, matplotlib's rcParams and
the versions of matplotlib, NumPy and pandas. (Not in the key: the fonts installed on the
machine; a new font that matplotlib would pick instead of its own DejaVu Sans needs the folder
deleted.) A second ``precrash run`` of the same study (into another output folder) takes its
figures and case pictures from here, byte for byte what drawing them gives.

Where: ``$PRECRASH_DRAWING_CACHE`` (a folder; ``off`` switches the cache off), else
``$XDG_CACHE_HOME/precrash/drawings`` or ``~/.cache/precrash/drawings``. Entries are written
atomically (concurrent runs may share the folder); a broken or unreadable entry counts as
missing and is drawn again. The folder is kept under :data:`MAX_BYTES`, the entries least
recently used removed first. Deleting the folder is always safe.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import io
import os
import pickle
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

#: Environment variable naming the cache folder (or ``off``).
ENV = "PRECRASH_DRAWING_CACHE"
#: Size the folder is kept under [bytes] (a paper study's figures and pictures take about 15 MB).
MAX_BYTES = 256 * 2**20
_SUFFIX = ".pickle"


def cache_folder() -> Path | None:
    """The cache folder, or None when the cache is off."""
    setting = os.environ.get(ENV, "").strip()
    if setting.lower() in ("off", "0", "no", "false"):
        return None
    if setting:
        return Path(setting).expanduser()
    base = os.environ.get("XDG_CACHE_HOME", "").strip() or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "precrash" / "drawings"


@functools.lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """SHA-256 over every ``.py`` file of the precrash package (path and content) and the
    versions of the drawing libraries: any change to the code that draws gives new keys."""
    import matplotlib
    import numpy
    import pandas

    package = Path(__file__).resolve().parents[1]
    digest = hashlib.sha256(f"{matplotlib.__version__} {numpy.__version__} {pandas.__version__}".encode())
    for path in sorted(package.rglob("*.py")):
        digest.update(path.relative_to(package).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


class _KeyPickler(pickle.Pickler):
    """The C pickler, with the objects whose own pickle is not a function of their value
    replaced by one that is (:meth:`persistent_id` sees every object before it is saved): sets
    with their items sorted (a set's order follows the string hashes, which differ from one
    process to the next), DataFrames and Series by the digest of their values (pandas' own pickle
    holds how its blocks happen to be laid out: equal frames, other bytes)."""

    def persistent_id(self, obj: Any) -> Any:
        if isinstance(obj, (set, frozenset)):
            try:
                items = sorted(obj)
            except TypeError:
                items = sorted(obj, key=repr)
            return (type(obj).__name__, items)
        pd = sys.modules.get("pandas")  # a frame can only be here where pandas is imported
        if pd is not None and isinstance(obj, pd.DataFrame):
            return ("DataFrame", frame_digest(obj), dict(obj.attrs))
        if pd is not None and isinstance(obj, pd.Series):
            return ("Series", series_digest(obj))
        return None


def frame_digest(frame: Any) -> bytes:
    """SHA-256 of a DataFrame's index, column names and each column's dtype and values."""
    digest = hashlib.sha256(_column_bytes(frame.index))
    digest.update(_column_bytes(frame.columns))
    for _, column in frame.items():
        digest.update(_column_bytes(column))
    return digest.digest()


def series_digest(series: Any) -> bytes:
    """SHA-256 of a Series' name, index, dtype and values."""
    digest = hashlib.sha256(str(series.name).encode())
    digest.update(_column_bytes(series.index))
    digest.update(_column_bytes(series))
    return digest.digest()


def _column_bytes(column: Any) -> bytes:
    """A column's (or an index's) dtype, length and values as bytes, each part of a fixed length
    or self-delimiting, so that other values give other bytes."""
    values, kind = _values_bytes(column)
    header = pickle.dumps((str(column.dtype), kind, len(column)), protocol=5)
    return header + len(values).to_bytes(8, "little") + values


def _values_bytes(column: Any) -> tuple[bytes, str]:
    """A column's values as bytes, and how they were made (part of the header): a NumPy column's
    raw values; a categorical's codes and labels; a nullable column's values with 0 for a missing
    one, then its mask; a string column's codes (-1: missing) and distinct strings
    (:func:`pandas.factorize`: far quicker than making a Python string of each value); any other
    column's values pickled (:func:`_key_pickle`: sets sorted)."""
    import pandas as pd

    dtype, array = column.dtype, column.array  # of a Series or an index alike
    if isinstance(dtype, pd.CategoricalDtype):
        codes = np.asarray(array.codes)
        return codes.tobytes() + _key_pickle(array.categories.tolist()), f"categorical {codes.dtype} {dtype.ordered}"
    if isinstance(dtype, np.dtype) and dtype.kind != "O":
        return np.ascontiguousarray(column.to_numpy()).tobytes(), "numpy"
    if isinstance(array, (pd.arrays.BooleanArray, pd.arrays.IntegerArray, pd.arrays.FloatingArray)):
        values = array.to_numpy(dtype=dtype.numpy_dtype, na_value=0)
        return values.tobytes() + np.asarray(array.isna()).tobytes(), "masked"
    if isinstance(dtype, pd.StringDtype):
        codes, uniques = pd.factorize(array)
        return codes.astype(np.int64).tobytes() + _key_pickle(uniques.tolist()), "factorized"
    return _key_pickle(column.to_numpy(dtype=object).tolist()), "pickled"


def _key_pickle(value: Any) -> bytes:
    """``value`` pickled by :class:`_KeyPickler` (equal values, equal bytes, in every process)."""
    if type(value) is list and all(type(item) is str for item in value):
        # a categorical's labels, a frame's column names: nothing for persistent_id to replace,
        # and pickle's own bytes are the same without its call for each item
        return pickle.dumps(value, protocol=5)
    buffer = io.BytesIO()
    _KeyPickler(buffer, protocol=5).dump(value)
    return buffer.getvalue()


def _rc_settings() -> str:
    """matplotlib's settings (a matplotlibrc of the user's, or settings made here) as text.

    Read from the dict under ``rcParams``: the mapping's own iteration and look-up run Python
    code for each of its ~300 entries (4 ms a job), and looking up ``backend`` resolves it
    (imports pyplot, about 0.4 s in a process that draws nothing). The backend is left out:
    drawings are made on each figure's own canvas, whichever backend pyplot would pick."""
    import matplotlib

    return repr(sorted((name, value) for name, value in dict.items(matplotlib.rcParams) if name != "backend"))


def job_key(function: Callable[..., Any], args: tuple) -> str | None:
    """The key of ``function(*args)``, or None when its arguments cannot be pickled."""
    digest = hashlib.sha256(code_fingerprint().encode())
    digest.update(_rc_settings().encode())
    digest.update(f"{function.__module__}.{function.__qualname__}".encode())
    try:
        digest.update(_key_pickle(args))
    except Exception:  # noqa: BLE001  (anything unpicklable is drawn, not cached)
        return None
    return digest.hexdigest()


def load(key: str) -> tuple[bool, Any]:
    """(True, value) for an entry that is there and readable, else (False, None)."""
    folder = cache_folder()
    if folder is None:
        return False, None
    path = folder / f"{key}{_SUFFIX}"
    try:
        value = pickle.loads(path.read_bytes())
        os.utime(path)  # used now: kept longest when the folder is pruned
    except FileNotFoundError:
        return False, None
    except Exception:  # noqa: BLE001  (a broken entry is a missing one)
        with contextlib.suppress(OSError):
            path.unlink()
        return False, None
    return True, value


def store(key: str, value: Any) -> None:
    """Keep ``value`` under ``key`` (written atomically); a cache that cannot be written is skipped."""
    folder = cache_folder()
    if folder is None:
        return
    temporary: str | None = None
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".", suffix=".tmp", delete=False) as handle:
            temporary = handle.name
            handle.write(pickle.dumps(value, protocol=5))
        os.replace(temporary, folder / f"{key}{_SUFFIX}")
        temporary = None
        _prune(folder)
    except OSError:
        pass  # a full or read-only disk: the run goes on without keeping this drawing
    finally:
        if temporary is not None:
            with contextlib.suppress(OSError):
                os.unlink(temporary)


def _prune(folder: Path) -> None:
    """Remove the least recently used entries while the folder holds more than :data:`MAX_BYTES`."""
    entries = []
    for path in folder.glob(f"*{_SUFFIX}"):
        with contextlib.suppress(OSError):
            status = path.stat()
            entries.append((status.st_mtime, status.st_size, path))
    total = sum(size for _, size, _ in entries)
    for _, size, path in sorted(entries):
        if total <= MAX_BYTES:
            break
        with contextlib.suppress(OSError):
            path.unlink()
        total -= size
