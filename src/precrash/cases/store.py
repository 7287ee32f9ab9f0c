"""The case store: many cases in one compressed NumPy archive (``.npz``).

Layout of the archive:

- ``meta`` : UTF-8 JSON (as a uint8 array) with the format tag, the encoding and one record
  per case (id, source, weight, mu, participant kinds and sizes, obstructions, scenery,
  attributes, sample counts);
- ``ego``, ``opp`` : the trajectory samples of all cases concatenated, columns t, x, y, psi,
  v, a; ``mu_series`` the friction series concatenated (cases without one have none).

Two encodings: ``float64`` (lossless) and ``compact`` (the default for shipped data): every
column rounded to a fixed resolution (:data:`COMPACT_RESOLUTION`), delta-encoded per case as
integers, which deflates to a small fraction of the float size.
"""

from __future__ import annotations

import io
import json
import zipfile
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..files import write_atomic
from .model import TRAJECTORY_COLUMNS, Case, Participant, Rejection, Trajectory

FORMAT_TAG = "precrash-cases/1"
#: Resolution of each trajectory column in the compact encoding (t, x, y, psi, v, a), SI units.
COMPACT_RESOLUTION = np.array([1e-6, 1e-3, 1e-3, 1e-6, 1e-3, 1e-3])
MU_RESOLUTION = 1e-4


def _participant_meta(p: Participant) -> dict:
    return {"kind": p.kind, "length_m": p.length_m, "width_m": p.width_m, "wheelbase_m": p.wheelbase_m, "n": len(p.trajectory)}


def _polylines(lines) -> list:
    return [np.asarray(line, dtype=float).tolist() for line in lines]


def _stack(trajectory: Trajectory) -> np.ndarray:
    return np.column_stack([getattr(trajectory, name) for name in TRAJECTORY_COLUMNS])


def _units(block: np.ndarray) -> np.ndarray:
    """Trajectory columns (t, x, y, psi, v, a) as integer multiples of :data:`COMPACT_RESOLUTION`."""
    return np.rint(block / COMPACT_RESOLUTION).astype(np.int64)


def round_to_store_resolution(trajectory: Trajectory) -> Trajectory:
    """The trajectory exactly as the compact store gives it back (rounded to its resolution).

    Cases built from rounded trajectories survive a save and load bit for bit, so whatever is
    checked on them before saving holds for the stored cases.
    """
    rounded = _units(_stack(trajectory)) * COMPACT_RESOLUTION
    return Trajectory(*(rounded[:, j] for j in range(len(TRAJECTORY_COLUMNS))))


def _encode(block: np.ndarray, offsets: np.ndarray, compact: bool) -> np.ndarray:
    if not compact:
        return block
    ints = _units(block)
    deltas = ints.copy()
    for start, stop in zip(offsets[:-1], offsets[1:]):
        deltas[start + 1 : stop] = np.diff(ints[start:stop], axis=0)
    return deltas


def _decode(block: np.ndarray, offsets: np.ndarray, compact: bool) -> np.ndarray:
    if not compact:
        return block.astype(np.float64)
    running = np.cumsum(block.astype(np.int64), axis=0)
    # each case's deltas restart from its first (absolute) row: remove what came before it
    before = np.zeros((offsets.shape[0] - 1, block.shape[1]), dtype=np.int64)
    before[1:] = running[offsets[1:-1] - 1]
    running -= np.repeat(before, np.diff(offsets), axis=0)
    return running * COMPACT_RESOLUTION


def save_cases(cases: Iterable[Case], path: str | Path, *, compact: bool = True) -> Path:
    """Write cases to a store; returns the path. ``compact`` rounds to :data:`COMPACT_RESOLUTION`."""
    path = Path(path)
    cases = list(cases)
    records = []
    blocks: dict[str, list[np.ndarray]] = {"ego": [], "opp": []}
    mu_blocks = []
    for case in cases:
        records.append(
            {
                "case_id": case.case_id,
                "source": case.source,
                "weight": case.weight,
                "mu": case.mu,
                "ego": _participant_meta(case.ego),
                "opponent": _participant_meta(case.opponent),
                "obstructions": _polylines(case.obstructions),
                "scenery": {name: _polylines(lines) for name, lines in case.scenery.items()},
                "attributes": case.attributes,
                "mu_series": case.mu_series is not None,
            }
        )
        for part, participant in (("ego", case.ego), ("opp", case.opponent)):
            block = _stack(participant.trajectory)
            if compact and not np.isfinite(block).all():
                row, column = np.argwhere(~np.isfinite(block))[0]
                raise InputError(
                    "the compact encoding holds finite numbers only (store it with compact=False)",
                    case=case.case_id, table=f"{part} trajectory", column=TRAJECTORY_COLUMNS[column], row=int(row) + 1,
                )
            blocks[part].append(block)
        if case.mu_series is not None:
            mu_blocks.append(case.mu_series)
    arrays: dict[str, Any] = {}
    for part in ("ego", "opp"):
        sizes = [b.shape[0] for b in blocks[part]]
        offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        block = np.concatenate(blocks[part]) if blocks[part] else np.zeros((0, 6))
        arrays[part] = _encode(block, offsets, compact)
    mu = np.concatenate(mu_blocks) if mu_blocks else np.zeros(0)
    arrays["mu_series"] = np.rint(mu / MU_RESOLUTION).astype(np.int64) if compact else mu
    meta = {"format": FORMAT_TAG, "encoding": "compact" if compact else "float64", "cases": records}
    arrays["meta"] = np.frombuffer(json.dumps(meta, allow_nan=True).encode("utf-8"), dtype=np.uint8)
    if compact:  # smallest integer type that holds every value
        for name in ("ego", "opp", "mu_series"):
            for dtype in (np.int16, np.int32):
                if arrays[name].size == 0 or np.abs(arrays[name]).max() < np.iinfo(dtype).max:
                    arrays[name] = arrays[name].astype(dtype)
                    break
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(path, buffer.getvalue())
    return path


#: Limits of a store that is read (checked on the arrays' headers, before anything is allocated).
MAX_STORE_VALUES = 200_000_000  # values per array (1.6 GB as float64)
MAX_META_BYTES = 256 * 1024 * 1024
#: Bytes of all arrays together, decoded (a deflated member of zeros is 1/1000 of its size: a
#: small file could claim gigabytes); the 1000 default cases take 5.6 MB.
MAX_STORE_BYTES = 512 * 1024**2
MAX_CASES = 10_000_000
#: The arrays of a store: name -> (allowed numbers of dimensions, allowed dtype kinds).
_ARRAYS = {"meta": ((1,), "u"), "ego": ((2,), "iuf"), "opp": ((2,), "iuf"), "mu_series": ((1,), "iuf")}


def _short(error: BaseException) -> str:
    text = str(error).strip().splitlines()[0] if str(error).strip() else ""
    return f"{type(error).__name__}: {text[:160]}" if text else type(error).__name__


def _read_arrays(path: Path) -> dict[str, np.ndarray]:
    """The four arrays of a store, every header checked (name, dimensions, dtype, size, and the
    decoded size of all together) before any array is read."""
    shown = str(path)
    if path.is_dir():
        raise InputError("is a folder, not a case store (.npz)", file=shown)
    try:
        size = path.stat().st_size
    except FileNotFoundError:
        raise InputError("no such case store", file=shown) from None
    if size == 0:
        raise InputError("the file is empty, not a case store", file=shown)
    arrays = {}
    total_bytes = 0
    try:
        with zipfile.ZipFile(path) as archive:
            names = set(archive.namelist())
            for name, (dims, kinds) in _ARRAYS.items():
                member = f"{name}.npy"
                if member not in names:
                    raise InputError(f"not a precrash case store: it has no array {name!r}", file=shown)
                with archive.open(member) as stream:
                    version = np.lib.format.read_magic(stream)
                    if version == (1, 0):
                        shape, fortran, dtype = np.lib.format.read_array_header_1_0(stream)
                    else:
                        shape, fortran, dtype = np.lib.format.read_array_header_2_0(stream)
                    if len(shape) not in dims or dtype.kind not in kinds or dtype.hasobject:
                        raise InputError(f"array {name!r} has shape {shape} and dtype {dtype}, not a case store's", file=shown)
                    if name in ("ego", "opp") and shape[1] != len(TRAJECTORY_COLUMNS):
                        raise InputError(f"array {name!r} has {shape[1]} columns, a store has {len(TRAJECTORY_COLUMNS)}", file=shown)
                    count = int(np.prod(shape, dtype=np.int64))
                    if count > (MAX_META_BYTES if name == "meta" else MAX_STORE_VALUES):
                        raise InputError(f"array {name!r} holds {count} values, more than a case store may", file=shown)
                    total_bytes += count * dtype.itemsize
            if total_bytes > MAX_STORE_BYTES:
                raise InputError(f"the arrays hold more than {MAX_STORE_BYTES // 1024**2} MiB decoded (about 90,000 cases), "
                                 "more than a case store may", file=shown)
            for name in _ARRAYS:  # every header checked: now the data
                with archive.open(f"{name}.npy") as stream:
                    arrays[name] = np.lib.format.read_array(stream, allow_pickle=False)
    except InputError:
        raise
    except MemoryError:
        raise InputError("the store does not fit in memory", file=shown) from None
    except Exception as error:  # zip, npy header or data errors of a damaged file, whatever their type
        raise InputError(f"not a readable precrash case store ({_short(error)})", file=shown) from None
    return arrays


def _meta(path: Path, raw: np.ndarray) -> dict:
    shown = str(path)
    try:
        meta = json.loads(raw.tobytes().decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError) as error:
        raise InputError(f"the store's index (meta) is not valid JSON ({_short(error)})", file=shown) from None
    if not isinstance(meta, dict):
        raise InputError("the store's index (meta) is not a JSON object", file=shown)
    if meta.get("format") != FORMAT_TAG:
        raise InputError(f"unknown case store format {str(meta.get('format'))[:80]!r} (expected {FORMAT_TAG})", file=shown)
    if meta.get("encoding") not in ("compact", "float64"):
        raise InputError(f"unknown encoding {str(meta.get('encoding'))[:80]!r} (compact or float64)", file=shown)
    if not isinstance(meta.get("cases"), list) or len(meta["cases"]) > MAX_CASES:
        raise InputError("the store's index has no list of cases", file=shown)
    return meta


def _sample_count(record: Any, key: str) -> int | None:
    try:
        n = record[key]["n"]
    except (TypeError, KeyError, IndexError):
        return None
    return n if isinstance(n, int) and not isinstance(n, bool) and n >= 0 else None


def _number(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{what} is not a number ({type(value).__name__})")
    return float(value)


def _polyline_list(value: Any, what: str) -> list[np.ndarray]:
    if not isinstance(value, list):
        raise InputError(f"{what} is not a list of polylines")
    lines = []
    for line in value:
        array = np.array(line, dtype=float) if isinstance(line, list) else None
        if array is None or array.ndim != 2 or array.shape[1] != 2:
            raise InputError(f"{what}: a polyline is not a list of (x, y) points")
        lines.append(array)
    return lines


def _participant(info: Any, rows: np.ndarray, key: str) -> Participant:
    if not isinstance(info, dict):
        raise InputError(f"{key} is not a record")
    kind = info.get("kind")
    if not isinstance(kind, str):
        raise InputError(f"{key}.kind is not a text")
    wheelbase = info.get("wheelbase_m")
    return Participant(
        kind=kind,
        length_m=_number(info.get("length_m"), f"{key}.length_m"),
        width_m=_number(info.get("width_m"), f"{key}.width_m"),
        wheelbase_m=float("nan") if wheelbase is None else _number(wheelbase, f"{key}.wheelbase_m"),
        trajectory=Trajectory(*rows.T),  # the columns (the store has as many as TRAJECTORY_COLUMNS)
    )


def _case(record: dict, ego: np.ndarray, opp: np.ndarray, mu_series: np.ndarray | None) -> Case:
    case_id = record.get("case_id")
    if not isinstance(case_id, str):
        raise InputError("case_id is not a text")
    scenery = record.get("scenery", {})
    if not isinstance(scenery, dict):
        raise InputError("scenery is not a record")
    attributes = record.get("attributes", {})
    if not isinstance(attributes, dict):
        raise InputError("attributes is not a record")
    source = record.get("source", "")
    return Case(
        case_id=case_id,
        ego=_participant(record.get("ego"), ego, "ego"),
        opponent=_participant(record.get("opponent"), opp, "opponent"),
        mu=_number(record.get("mu"), "mu"),
        obstructions=tuple(_polyline_list(record.get("obstructions", []), "obstructions")),
        weight=_number(record.get("weight"), "weight"),
        source=source if isinstance(source, str) else "",
        mu_series=mu_series,
        scenery={str(name): _polyline_list(lines, f"scenery {name!r}") for name, lines in scenery.items()},
        attributes=attributes,
    )


def read_store(path: str | Path) -> tuple[list[Case], list[Rejection]]:
    """Read the cases of a store, and the records that are not readable cases with the reason.

    A damaged file, a broken index or arrays that disagree with it are an :class:`InputError`
    naming the file (one line); a record that cannot be read rejects its case only. Bounded in
    time and memory: the arrays' sizes are checked on their headers before they are read.
    Cases are not validated here (:class:`~precrash.cases.caseset.CaseSet` does that).
    """
    path = Path(path)
    shown = str(path)
    raw = _read_arrays(path)
    meta = _meta(path, raw["meta"])
    compact = meta["encoding"] == "compact"
    records = meta["cases"]
    data = {}
    sample_counts: dict[str, list[int]] = {}
    for part, key in (("ego", "ego"), ("opp", "opponent")):
        sizes = [_sample_count(r, key) for r in records]
        broken = next((i for i, n in enumerate(sizes) if n is None), None)
        if broken is not None:
            raise InputError(f"record {broken} of the index has no {key} sample count: the index is broken", file=shown)
        counts = sample_counts[key] = [n for n in sizes if n is not None]  # all of them, checked above
        offsets = np.concatenate([[0], np.cumsum(counts, dtype=np.int64)]).astype(np.int64)
        if offsets[-1] != raw[part].shape[0]:
            raise InputError(f"store is inconsistent: {raw[part].shape[0]} {part} samples, index says {offsets[-1]}", file=shown)
        data[part] = (_decode(raw[part], offsets, compact), offsets)
    flags = [r.get("mu_series") if isinstance(r, dict) else None for r in records]
    if any(not isinstance(f, bool) for f in flags):
        raise InputError("a record of the index has no mu_series flag: the index is broken", file=shown)
    expected_mu = sum(n for n, flag in zip(sample_counts["ego"], flags) if flag)
    if expected_mu != raw["mu_series"].shape[0]:
        raise InputError(f"store is inconsistent: {raw['mu_series'].shape[0]} friction values, index says {expected_mu}", file=shown)
    mu_all = raw["mu_series"] * MU_RESOLUTION if compact else raw["mu_series"].astype(np.float64)
    mu_cursor = 0
    cases, rejected = [], []
    for i, record in enumerate(records):
        (ego, ego_offsets), (opp, opp_offsets) = data["ego"], data["opp"]
        mu_series = None
        if record["mu_series"]:
            n = record["ego"]["n"]
            mu_series = mu_all[mu_cursor : mu_cursor + n]
            mu_cursor += n
        try:
            cases.append(_case(record, ego[ego_offsets[i] : ego_offsets[i + 1]], opp[opp_offsets[i] : opp_offsets[i + 1]], mu_series))
        except (InputError, TypeError, ValueError, OverflowError) as error:
            case_id = record.get("case_id")
            name = case_id if isinstance(case_id, str) else f"record {i}"
            reason = error.message if isinstance(error, InputError) else _short(error)
            rejected.append(Rejection(name, shown, f"unreadable record in the case store: {reason}"))
    return cases, rejected


def load_store(path: str | Path) -> list[Case]:
    """Read all cases of a store (not validated); a record that is not a readable case is an error."""
    cases, rejected = read_store(path)
    if rejected:
        raise InputError(f"{rejected[0].reason} ({len(rejected)} such records)", file=str(path), case=rejected[0].case_id)
    return cases
