"""Where cases come from: one entry point that recognises every source a user may name.

``read_source(source)`` returns the raw cases and the rejections of the adapter;
``load_cases(source)`` validates, filters and packs them into a :class:`CaseSet`.

Recognised sources:

- ``"default"``: the embedded default case set;
- ``"ncap:2023"``, ``"ncap:2026/CCCscp"``, ...: the built-in Euro NCAP scenarios;
- a case store (``.npz``);
- a PCM database: Access ``.mdb``/``.accdb``, SQLite ``.sqlite``/``.db``, or a folder of CSV
  tables as ``mdb-export`` writes them;
- an openPASS PCM case: its ``sceneryConfiguration.xml`` or the folder holding it;
- a trajectory-based OpenSCENARIO file (``.xosc``), or a folder of them (one case each; a
  file that cannot be read is listed as a rejection with its error);
- generic trajectory tables (CSV or Parquet): their folder or its ``mapping.toml``
  (:mod:`~precrash.cases.trajectory_tables`);
- an esmini ``--csv_logger`` file (``.csv``, :mod:`~precrash.cases.esmini`); with
  ``via="esmini"``, an ``.xosc`` file or folder is played in esmini first and its log read;
- Python objects: a :class:`CaseSet`, a :class:`Case` or a list of cases.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Iterable
from importlib import resources
from pathlib import Path

from ..errors import InputError
from ..files import check_input, shown_path
from ..limits import check_count
from .caseset import DEFAULT_DT_S, CaseSet
from .model import Case, Rejection

Loaded = tuple[list[Case], list[Rejection]]
log = logging.getLogger(__name__)

#: File name of the embedded default case store inside the package's data folder.
DEFAULT_STORE = "default_cases.npz"


def default_cases() -> list[Case]:
    """The embedded default case set (the shipped store, or the constructed crossings)."""
    store = resources.files("precrash") / "data" / DEFAULT_STORE
    if store.is_file():
        from .store import load_store

        with resources.as_file(store) as path:
            return load_store(path)
    from .builders import example_crossings

    return example_crossings()


def _pcm(path: Path, ego_participant: int | None = None) -> Loaded:
    from .pcm import read_pcm

    return read_pcm(path) if ego_participant is None else read_pcm(path, ego_participant=ego_participant)


def _openpass(path: Path, ego_participant: int | None = None) -> Loaded:
    from .openpass import read_openpass

    return read_openpass(path) if ego_participant is None else read_openpass(path, ego_participant=ego_participant)


def _openscenario(path: Path, ego_participant: int | None = None) -> Loaded:
    from .openscenario import read_openscenario

    return read_openscenario(path, ego=ego_participant)


def _openscenario_folder(path: Path, ego_participant: int | None = None) -> Loaded:
    """Every ``.xosc`` file of a folder, one case each; a file that cannot be read is a rejection."""
    return _each_file(sorted(path.glob("*.xosc")), lambda file: _openscenario(file, ego_participant))


def _each_file(files: list[Path], read: Callable[[Path], Loaded]) -> Loaded:
    """The cases of every file; a file whose reading fails is one rejection (named by its stem)."""
    cases, rejected = [], []
    for file in files:
        try:
            found, dropped = read(file)
        except InputError as error:
            rejected.append(Rejection(file.stem, str(file), str(error)))
            continue
        cases.extend(found)
        rejected.extend(dropped)
    return cases, rejected


def _esmini_log(path: Path, ego_participant: int | None = None) -> Loaded:
    from .esmini import esmini_cases, is_esmini_log

    if not is_esmini_log(path):
        raise InputError(
            "a .csv file that is not an esmini --csv_logger log: trajectory tables are read as their folder (or its mapping.toml), "
            "PCM CSV tables as their folder",
            file=str(path),
        )
    return esmini_cases(path, ego=ego_participant)


def _via_esmini(path: Path, ego_participant: int | None, esmini: str | None) -> Loaded:
    """An .xosc file, or each one of a folder, played in esmini (a file that fails is a rejection)."""
    from .esmini import esmini_binary, play

    esmini_binary(esmini)  # no esmini: one error, not one per file
    if path.is_file():
        if path.suffix.lower() != ".xosc":
            raise InputError("--via esmini plays OpenSCENARIO files (.xosc) or a folder of them", file=str(path))
        return play(path, esmini=esmini, ego=ego_participant)
    files = sorted(path.glob("*.xosc"))
    if not files:
        raise InputError("--via esmini: the folder holds no .xosc file", file=str(path))
    return _each_file(files, lambda file: play(file, esmini=esmini, ego=ego_participant))


#: How a source may be read (``via``): precrash's own readers (None), or esmini playing .xosc files.
VIAS = ("esmini",)


def _tables(path: Path, ego_participant: int | None = None) -> Loaded:
    from .trajectory_tables import read_trajectory_tables

    if ego_participant is not None:
        raise InputError("trajectory tables name their ego in the cases table (column ego); ego_participant does not apply", file=str(path))
    return read_trajectory_tables(path)


def _store(path: Path, ego_participant: int | None = None) -> Loaded:
    from .store import read_store

    if ego_participant is not None:
        raise InputError("a case store has its egos chosen already; ego_participant applies to PCM, openPASS and .xosc sources", file=str(path))
    return read_store(path)


_BY_SUFFIX: dict[str, Callable[..., Loaded]] = {
    ".npz": _store,
    ".mdb": _pcm,
    ".accdb": _pcm,
    ".sqlite": _pcm,
    ".sqlite3": _pcm,
    ".db": _pcm,
    ".xosc": _openscenario,
    ".xml": _openpass,
    ".toml": _tables,
    ".csv": _esmini_log,
}


def read_source(source, *, ego_participant: int | None = None, via: str | None = None, esmini: str | None = None) -> Loaded:
    """Raw cases and rejections of any recognised source (see the module docstring).

    ``ego_participant`` picks the ego of PCM, openPASS and OpenSCENARIO sources by its
    participant (entity) number, counted from 1; by default participant 1 is the ego.
    ``via="esmini"`` plays .xosc sources in esmini (``esmini``: its binary, default
    ``$PRECRASH_ESMINI``).
    """
    fixed = isinstance(source, (CaseSet, Case, list, tuple)) or str(source) == "default" or str(source).startswith("ncap:")
    if via is not None and via not in VIAS:
        raise InputError(f"unknown way to read a source: via {via!r} (known: {', '.join(VIAS)}, or none for precrash's readers)")
    if via is not None and fixed:
        raise InputError(f"via {via} plays .xosc files, not {str(source)[:40]!r}")
    if fixed and ego_participant is not None:
        raise InputError(f"ego_participant applies to PCM, openPASS and .xosc sources, not to {str(source)[:40]!r}")
    if isinstance(source, CaseSet):
        return list(source.cases), list(source.rejected)
    if isinstance(source, Case):
        return [source], []
    if isinstance(source, (list, tuple)) and all(isinstance(c, Case) for c in source):
        return list(source), []
    if not isinstance(source, (str, Path)):
        raise InputError(f"cannot read cases from a {type(source).__name__}")
    text = str(source)
    if text == "default":
        return default_cases(), []
    if text.startswith("ncap:"):
        from .ncap import ncap_cases

        return ncap_cases(text[len("ncap:") :]), []
    path = Path(text)
    shown = shown_path(text)
    try:
        exists = path.exists()
    except (OSError, ValueError) as error:  # a name too long for the system, a NUL in it
        raise InputError(f"not a usable path ({error.strerror if isinstance(error, OSError) else error})", file=shown) from None
    if not exists:
        raise InputError("no such file or folder (a source is 'default', 'ncap:...', a case store, a PCM database, an openPASS case, an .xosc file, an esmini log or a folder of trajectory tables)", file=shown)
    check_input(path)  # a FIFO, socket or device (or a folder holding one) is refused before it is opened
    if via == "esmini":
        return _via_esmini(path, ego_participant, esmini)
    if path.is_dir():
        formats = folder_formats(path)
        if len(formats) > 1:
            raise InputError(f"the folder mixes {' and '.join(formats)}; put each source in a folder of its own", file=shown)
        reader = {"trajectory tables": _tables, "an openPASS case": _openpass, "PCM CSV tables": _pcm,
                  ".xosc files": _openscenario_folder}.get(formats[0] if formats else "")
        if reader is None:
            raise InputError(
                "folder holds neither trajectory tables (samples.csv/.parquet or mapping.toml), PCM CSV tables nor an openPASS "
                "sceneryConfiguration.xml",
                file=shown,
            )
        return reader(path, ego_participant)
    reader = _BY_SUFFIX.get(path.suffix.lower())
    if reader is None:
        raise InputError(f"unknown kind of case source {path.suffix!r} (known: {', '.join(sorted(_BY_SUFFIX))})", file=text)
    return reader(path, ego_participant)


def folder_formats(path: Path) -> list[str]:
    """The case formats a folder holds, by their files: trajectory tables (``samples.*`` or
    ``mapping.toml``), an openPASS case (``sceneryConfiguration.xml``), PCM CSV tables
    (``participant_data.csv`` or ``dynamics.csv``; or any ``.csv`` file where nothing else is) and ``.xosc`` files (an openPASS case's own ``.xosc`` files belong to it)."""
    from .trajectory_tables import MAPPING_FILE, SUFFIXES, TABLES

    names = {entry.name for entry in path.iterdir()}
    tables = (MAPPING_FILE in names) or any(f"samples{s}" in names for s in SUFFIXES)
    openpass = "sceneryConfiguration.xml" in names
    table_files = {f"{t}{s}" for t in TABLES for s in SUFFIXES} if tables else set()
    lowered = {n.lower() for n in names}
    other_csv = any(n.endswith(".csv") and n not in table_files for n in lowered)
    csv = bool(lowered & {"participant_data.csv", "dynamics.csv"}) or (other_csv and not tables and not openpass)
    xosc = any(n.lower().endswith(".xosc") for n in names) and not openpass
    found = [("trajectory tables", tables), ("an openPASS case", openpass), ("PCM CSV tables", csv), (".xosc files", xosc)]
    return [name for name, present in found if present]


def unknown_case_message(missing: list[str], ids: list[str], source) -> str:
    """'no case X in SOURCE' with how the ids of that source look (a few of them, and the count)."""
    shown = ", ".join(missing[:5]) + (f" and {len(missing) - 5} more" if len(missing) > 5 else "")
    if not ids:
        return f"no case {shown} in {source}: it has no usable case"
    examples = ", ".join(ids[:3]) + (f", ... {ids[-1]}" if len(ids) > 3 else "")
    return f"no case {shown} in {source}; its {len(ids)} case ids look like {examples} (list them: precrash cases list {source})"


def load_cases(
    source="default",
    *,
    paper_filter: bool = False,
    dt: float = DEFAULT_DT_S,
    strict: bool = False,
    case_ids: Iterable[str] | None = None,
    ego_participant: int | None = None,
    via: str | None = None,
    esmini: str | None = None,
) -> CaseSet:
    """Load, validate and pack cases from any source into a :class:`CaseSet`.

    Args:
        source: see the module docstring.
        paper_filter: keep only the paper's field of effect (ego a passenger car, opponent a
            car or bicycle, first contact ego front to opponent side); the others are listed
            in ``rejected`` with the reason.
        dt: simulation grid [s].
        strict: raise the first validation error instead of rejecting the case.
        case_ids: keep only these cases (in the source's order).
        ego_participant: PCM participant (openPASS/OpenSCENARIO entity) number of the ego,
            from 1 (default 1).
        via: ``"esmini"``: play .xosc sources in esmini and read its log (default: precrash's
            own reader).
        esmini: the esmini binary for ``via="esmini"`` (default: ``$PRECRASH_ESMINI``, else
            ``esmini`` on the PATH).
    """
    started = time.perf_counter()
    cases, rejected = read_source(source, ego_participant=ego_participant, via=via, esmini=esmini)
    check_count("cases", len(cases) + len(rejected), "the source", file=shown_path(str(source)) if isinstance(source, (str, Path)) else None)
    log.info("read %d cases from %s in %.2f s (%d rejected by the reader)", len(cases), str(source)[:200], time.perf_counter() - started, len(rejected))
    if case_ids is not None:
        wanted = {str(c) for c in case_ids}
        missing = wanted - {c.case_id for c in cases}
        if missing:
            raise InputError(unknown_case_message(sorted(missing), [c.case_id for c in cases], source))
        cases = [c for c in cases if c.case_id in wanted]
    samples = None
    if paper_filter:
        from .filters import screen

        cases, dropped, on_grid = screen(cases)  # validates every case it keeps, resampled to 10 ms
        rejected = list(rejected) + dropped
        samples = on_grid if dt == DEFAULT_DT_S else None
    packed = CaseSet.from_cases(cases, dt=dt, rejected=rejected, strict=strict, validated=paper_filter, samples=samples)
    log.debug("case set: %d cases on a %g s grid, %d rejected", len(packed), dt, len(packed.rejected))
    return packed
