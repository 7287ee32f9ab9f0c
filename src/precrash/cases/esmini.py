"""Any OpenSCENARIO through esmini: its ``--csv_logger`` output as a trajectory source.

precrash reads trajectory OpenSCENARIO itself (:mod:`~precrash.cases.openscenario`); scenarios
that move entities on a road network, along routes or by lane changes need a player. esmini
(github.com/esmini/esmini, 3.x) plays them and logs every entity at every step:

- :func:`run_esmini` plays a scenario headless with a fixed 10 ms step, ``--collision`` and a
  fixed seed, and returns the path of its log (an esmini the user names: ``esmini=PATH``, else the
  environment variable ``PRECRASH_ESMINI``, else ``esmini`` on the ``PATH``);
- :func:`read_esmini_log` reads such a log (one row per step: time, then per entity its name,
  id, bounding box ``bb_x bb_y bb_length bb_width`` relative to the reference point, world
  position and heading of the reference point, and the ids it collides with);
- :func:`esmini_cases` turns a log into a case: per entity the centre of its logged bounding
  box (reference point plus the box centre rotated by the heading), speed and longitudinal
  acceleration estimated from the positions (:mod:`~precrash.cases.kinematics`, as for
  foreign .xosc files); entities that never move are view obstructions (their box). Kinds,
  wheelbases, masses and the friction come from the scenario (the file named in the log's
  header, or ``scenario=``; without it the ego is taken as a car, the others as ``other``,
  on a dry road). The steps after the last one at which a road user moves are left out. The ego is
  the entity named ``Ego`` (else the first moving one), the opponent the only other moving
  one (else the one whose footprint touches the ego's first). esmini's first contact of the
  two is kept as the attribute ``esmini_contact_s``.

Sources (:func:`~precrash.cases.sources.load_cases`): a log file (``.csv``) is read as it is;
``via="esmini"`` plays a ``.xosc`` file (or each file of a folder) first.
"""

from __future__ import annotations

import csv
import math
import os
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..geometry import body_to_world, rectangle_corners
from .kinematics import DEFAULT_WINDOW_S, speed_and_acceleration
from .model import Case, Participant, Rejection, Trajectory
from .pcm import MAX_RECORDING_S
from .selection import opponent_index

#: The environment variable naming the esmini binary.
ESMINI_ENV = "PRECRASH_ESMINI"
#: esmini's fixed step when precrash runs it [s] (the simulation grid).
STEP_S = 0.01
#: Longest wall-clock time one esmini run may take [s].
RUN_TIMEOUT_S = 120.0
#: How precrash has esmini follow trajectories: each vertex's heading held along its segment
#: (esmini's default ``corner`` blends headings near vertices: 3 to 9 cm off at the box centre
#: on the default set), and no merging of vertices closer than 0.1 m (esmini's default
#: ``--traj_filter 0.1`` moves slow participants by up to 10 cm).
PLAY_OPTIONS = ("--pline_interpolation", "segment", "--traj_filter", "0")
#: esmini's random seed: the same scenario gives the same log in every process (a study's
#: workers each load the cases again; their fingerprints must agree).
SEED = 0
#: Logged displacement below which an entity stands still [m].
STANDSTILL_M = 1e-3
_HEADER_START = "Index [-]"
#: Per-entity log columns read (esmini 3.x names, without the ``#k`` prefix and unit).
_COLUMNS = {"Entity_Name": "name", "Entity_ID": "id", "bb_x": "bb_x", "bb_y": "bb_y", "bb_length": "length",
            "bb_width": "width", "World_Position_X": "x", "World_Position_Y": "y", "World_Heading_Angle": "h",
            "collision_ids": "collisions"}


@dataclass
class LoggedEntity:
    """One entity of an esmini log: per step the reference point [m], heading [rad] and box."""

    name: str
    id: int
    x: np.ndarray
    y: np.ndarray
    h: np.ndarray
    bb_x: np.ndarray  # box centre ahead of the reference point [m]
    bb_y: np.ndarray  # box centre left of the reference point [m]
    length: float
    width: float
    collisions: list[set[int]]  # per step, the ids of the entities it overlaps

    def centres(self) -> tuple[np.ndarray, np.ndarray]:
        """The centre of the bounding box per step [m] (world frame)."""
        return body_to_world(self.x, self.y, self.h, self.bb_x, self.bb_y)

    def moves(self) -> bool:
        return bool(np.ptp(self.x) > STANDSTILL_M or np.ptp(self.y) > STANDSTILL_M)


@dataclass
class EsminiLog:
    """An esmini ``--csv_logger`` file: the time of each step [s] and the entities by name."""

    file: str
    scenario: str  # the scenario file named in the header ("" when absent)
    t: np.ndarray
    entities: dict[str, LoggedEntity]

    def first_contact_s(self, a: str, b: str) -> float:
        """First logged time [s] at which entity ``a`` overlaps ``b`` (NaN: never)."""
        other = self.entities[b].id
        hits = [k for k, ids in enumerate(self.entities[a].collisions) if other in ids]
        return float(self.t[hits[0]]) if hits else math.nan


def is_esmini_log(path: Path) -> bool:
    """Whether ``path`` starts like an esmini ``--csv_logger`` file."""
    try:
        with path.open(encoding="utf-8", errors="replace") as handle:
            head = [handle.readline() for _ in range(12)]
    except OSError:
        return False
    return any(line.startswith(_HEADER_START) for line in head) and any(line.startswith("esmini ") for line in head)


def read_esmini_log(path: str | Path) -> EsminiLog:
    """Read an esmini ``--csv_logger`` file (see the module docstring)."""
    path = Path(path)
    file = str(path)
    scenario = ""
    with path.open(encoding="utf-8", errors="replace", newline="") as handle:
        for number, line in enumerate(handle, start=1):
            if line.startswith("Scenario File Name:"):
                scenario = line.split(":", 1)[1].strip()
            if line.startswith(_HEADER_START):
                header = [field.strip() for field in next(csv.reader([line]))]
                rows = [[field.strip() for field in row] for row in csv.reader(handle)]
                break
            if number > 50:
                raise InputError("not an esmini --csv_logger file (no 'Index [-], TimeStamp [s], ...' header line)", file=file)
        else:
            raise InputError("not an esmini --csv_logger file (no 'Index [-], TimeStamp [s], ...' header line)", file=file)
    header_row = number
    rows = [row[:-1] if row and row[-1] == "" and len(row) == len(header) + 1 else row for row in rows if any(row)]
    if len(rows) < 2:
        raise InputError(f"the log has {len(rows)} step; at least 2 are needed", file=file)
    for k, row in enumerate(rows):
        if len(row) != len(header):
            raise InputError(f"{len(row)} fields, the header has {len(header)}", file=file, row=header_row + k + 1)
    columns: dict[int, dict[str, int]] = {}
    for index, name in enumerate(header):
        if not name.startswith("#"):
            continue
        number_text, _, rest = name[1:].partition(" ")
        key = _COLUMNS.get(rest.split(" [")[0].strip())
        if key is not None and number_text.isdigit():
            columns.setdefault(int(number_text), {})[key] = index
    time_column = next((i for i, name in enumerate(header) if name.startswith("TimeStamp")), None)
    if time_column is None or not columns:
        raise InputError("the header has no TimeStamp or no entity columns", file=file, row=header_row)

    def numbers(index: int, what: str) -> np.ndarray:
        try:
            values = np.array([float(row[index]) for row in rows], dtype=np.float64)
        except ValueError:
            bad = next(k for k, row in enumerate(rows) if not _is_number(row[index]))
            raise InputError(f"{rows[bad][index]!r} is not a number", file=file, column=what, row=header_row + bad + 1) from None
        if not np.isfinite(values).all():
            bad = int(np.flatnonzero(~np.isfinite(values))[0])
            raise InputError(f"{rows[bad][index]!r} is not a finite number", file=file, column=what, row=header_row + bad + 1)
        return values

    t = numbers(time_column, "TimeStamp")
    if (back := np.flatnonzero(np.diff(t) <= 0.0)).size:
        step = int(back[0]) + 1
        raise InputError(f"time {t[step]:g} s follows {t[step - 1]:g} s (not increasing)", file=file, column="TimeStamp", row=header_row + step + 1)
    entities = {}
    for number, found in sorted(columns.items()):
        missing = sorted(set(_COLUMNS.values()) - set(found))
        if missing:
            raise InputError(f"entity #{number} has no column {', '.join(missing)} (esmini 3.x logs them)", file=file, row=header_row)
        name = rows[0][found["name"]]
        what = f"#{number} "
        entities[name] = LoggedEntity(
            name=name,
            id=int(numbers(found["id"], what + "Entity_ID")[0]),
            x=numbers(found["x"], what + "World_Position_X"),
            y=numbers(found["y"], what + "World_Position_Y"),
            h=numbers(found["h"], what + "World_Heading_Angle"),
            bb_x=numbers(found["bb_x"], what + "bb_x"),
            bb_y=numbers(found["bb_y"], what + "bb_y"),
            length=float(numbers(found["length"], what + "bb_length")[0]),
            width=float(numbers(found["width"], what + "bb_width")[0]),
            collisions=[{int(float(i)) for i in row[found["collisions"]].split() if _is_number(i)} for row in rows],
        )
    return EsminiLog(file=file, scenario=scenario, t=t, entities=entities)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def esmini_binary(esmini: str | Path | None = None) -> Path:
    """The esmini to run: ``esmini``, else ``$PRECRASH_ESMINI``, else ``esmini`` on the PATH."""
    named = str(esmini) if esmini is not None else os.environ.get(ESMINI_ENV, "")
    if not named:
        found = shutil.which("esmini")
        if found is None:
            raise InputError(f"no esmini to run: name its binary with --esmini PATH or the environment variable {ESMINI_ENV} (esmini 3.x, github.com/esmini/esmini)")
        return Path(found)
    path = Path(named).expanduser()
    if path.is_dir():
        path = path / "esmini"
    if not path.is_file() or not os.access(path, os.X_OK):
        how = "--esmini" if esmini is not None else ESMINI_ENV
        raise InputError(f"esmini not found or not executable ({how} names it)", file=str(path))
    return path


def run_esmini(scenario: str | Path, log: str | Path, *, esmini: str | Path | None = None, extra: tuple[str, ...] = PLAY_OPTIONS) -> Path:
    """Play ``scenario`` headless in esmini at a fixed :data:`STEP_S` step with ``--collision``
    and the options ``extra`` (:data:`PLAY_OPTIONS`) and write its csv log to ``log``; the log's path. A run still going at
    :data:`~precrash.cases.pcm.MAX_RECORDING_S` of scenario time or after
    :data:`RUN_TIMEOUT_S` of wall time is stopped (the log so far is kept)."""
    binary = esmini_binary(esmini)
    scenario, log = Path(scenario), Path(log)
    if not scenario.is_file():
        raise InputError("no such scenario file", file=str(scenario))
    command = [str(binary), "--headless", "--osc", str(scenario.resolve()), "--fixed_timestep", repr(STEP_S), "--csv_logger", str(log.resolve()),
               "--collision", "--seed", str(SEED), "--disable_stdout", "--logfile_path", str(log.resolve().with_suffix(".txt")), *extra]
    started = time.monotonic()
    with tempfile.TemporaryFile() as errors:  # a file, not a pipe: a full pipe would stall esmini
        try:
            process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=errors, cwd=scenario.resolve().parent)
        except OSError as error:
            raise InputError(f"cannot run esmini: {error.strerror or error}", file=str(binary)) from None
        while process.poll() is None:
            time.sleep(0.02)
            if time.monotonic() - started > RUN_TIMEOUT_S or _logged_time(log) > MAX_RECORDING_S:
                process.kill()
                process.wait()
                break
        errors.seek(0)
        stderr = errors.read(65536).decode(errors="replace")
    if process.returncode not in (0, -9) or not log.is_file():
        reason = _esmini_error(log.with_suffix(".txt"), stderr) or f"exit status {process.returncode}"
        raise InputError(f"esmini failed on the scenario: {reason}", file=str(scenario))
    return log


def _logged_time(log: Path) -> float:
    """Scenario time of the last complete row of a growing esmini log [s] (0 before any)."""
    try:
        with log.open("rb") as handle:
            handle.seek(0, os.SEEK_END)
            handle.seek(max(handle.tell() - 4096, 0))
            lines = handle.read().decode(errors="replace").splitlines()
    except OSError:
        return 0.0
    for line in reversed(lines[:-1]):
        fields = line.split(",")
        if len(fields) > 1 and _is_number(fields[1]):
            return float(fields[1])
    return 0.0


def _esmini_error(text_log: Path, stderr: str) -> str:
    """The first error line of esmini's text log (or of its stderr)."""
    lines = text_log.read_text(errors="replace").splitlines() if text_log.is_file() else []
    for line in lines + stderr.splitlines():
        if "[error]" in line or "error:" in line.lower():
            return line.split("]", 2)[-1].strip() if "[error]" in line else line.strip()
    return ""


def esmini_cases(
    path: str | Path,
    *,
    scenario: str | Path | None = None,
    ego: int | str | None = None,
    case_id: str | None = None,
    mu: float | None = None,
    window_s: float = DEFAULT_WINDOW_S,
) -> tuple[list[Case], list[Rejection]]:
    """The case of an esmini log (see the module docstring); ``([case], [])``, or an
    :class:`InputError` when it yields none."""
    from .openscenario import mass_attributes, road_friction, scenario_bodies

    log = read_esmini_log(path)
    file = log.file
    scenario_path = Path(scenario) if scenario is not None else _header_scenario(log)
    bodies, friction = scenario_bodies(scenario_path) if scenario_path is not None else ({}, None)
    names = list(log.entities)
    moving = [n for n in names if log.entities[n].moves() and _kind(bodies.get(n)) is not None]
    if len(moving) < 2:
        shown = ", ".join(moving) or "none"
        raise InputError(f"the scenario moves {len(moving)} road user ({shown}) of {len(names)} entities; a crash needs two", file=file)
    ego_name = _choose_ego(ego, names, moving, file)
    last = _last_motion(log, moving)
    participants = {n: _participant(log.t[:last], log.entities[n], bodies.get(n), window_s, ego=n == ego_name) for n in moving}
    others = [n for n in moving if n != ego_name]
    opponent_name = others[opponent_index(participants[ego_name], [participants[n] for n in others])]
    obstructions = []
    for name in names:
        entity = log.entities[name]
        if name not in moving and not entity.moves():
            cx, cy = entity.centres()
            obstructions.append(rectangle_corners(float(cx[0]), float(cy[0]), float(entity.h[0]), entity.length, entity.width))
    ego_body = bodies.get(ego_name)
    if ego_body is not None:
        mu_value, mu_source = road_friction(mu, ego_body, friction, str(scenario_path))
    else:
        mu_value, mu_source = (float(mu), "argument") if mu is not None else (1.0, "assumed dry road")
    attributes = {
        "source_format": "esmini",
        "scenario": str(scenario_path) if scenario_path is not None else log.scenario,
        "ego_entity": ego_name,
        "opponent_entity": opponent_name,
        "mu_source": mu_source,
        "esmini_contact_s": log.first_contact_s(ego_name, opponent_name),
        "kind_source": "scenario" if bodies else "no scenario: the ego a car, the opponent other",
    }
    for role, name in (("ego", ego_name), ("opponent", opponent_name)):
        if name in bodies:
            attributes.update(mass_attributes(role, bodies[name]))
    case = Case(
        case_id=case_id if case_id is not None else (Path(log.scenario).stem if log.scenario else Path(file).stem),
        ego=participants[ego_name],
        opponent=participants[opponent_name],
        mu=mu_value,
        obstructions=tuple(obstructions),
        source=file,
        attributes=attributes,
    )
    return [case], []


def _header_scenario(log: EsminiLog) -> Path | None:
    """The scenario file the log's header names, where it is found (absolute, or beside the log)."""
    if not log.scenario:
        return None
    named = Path(log.scenario)
    for candidate in (named, Path(log.file).parent / named, Path(log.file).parent / named.name):
        if candidate.is_file():
            return candidate
    return None


def _kind(body) -> str | None:
    """The participant kind of a scenario entity (``other`` without one; None: a MiscObject)."""
    if body is None:
        return "other"
    return None if body.category == "MiscObject" else body.kind


def _choose_ego(ego: int | str | None, names: list[str], moving: list[str], file: str) -> str:
    if ego is None:
        return next((n for n in moving if n.lower() == "ego"), moving[0])
    if isinstance(ego, (int, np.integer)) and not isinstance(ego, bool):
        if not 1 <= ego <= len(names):
            raise InputError(f"there is no entity number {ego} for the ego ({len(names)} entities)", file=file)
        name = names[ego - 1]
    else:
        name = str(ego)
    if name not in moving:
        raise InputError(f"the ego {name} is not a moving road user of the log (those: {', '.join(moving)})", file=file)
    return name


def _last_motion(log: EsminiLog, moving: list[str]) -> int:
    """Steps up to the last one at which a road user still moves: the steps after it, all
    standing still (esmini holds each entity at the end of its trajectory until the scenario
    stops), would read as a stop; at least 2, at most :data:`MAX_RECORDING_S` of them."""
    moved = np.zeros(log.t.shape[0], dtype=bool)
    for name in moving:
        entity = log.entities[name]
        moved[1:] |= (np.diff(entity.x) != 0.0) | (np.diff(entity.y) != 0.0) | (np.diff(entity.h) != 0.0)
    last = int(np.flatnonzero(moved)[-1]) + 1 if moved.any() else log.t.shape[0]
    longest = int(np.searchsorted(log.t, log.t[0] + MAX_RECORDING_S, side="right"))
    return max(min(last, longest), 2)


def _participant(t: np.ndarray, entity: LoggedEntity, body, window_s: float, *, ego: bool) -> Participant:
    """A moving entity over the steps ``t``: the centre of its box, heading, estimated speed and
    acceleration; its kind from the scenario (without one: the ego a car, others ``other``)."""
    n = t.shape[0]
    x, y = (c[:n] for c in entity.centres())
    h = np.unwrap(entity.h[:n])
    v, a = speed_and_acceleration(t, x, y, h, window_s)
    wheelbase = body.wheelbase if body is not None else math.nan
    kind = _kind(body) if body is not None else ("car" if ego else "other")
    return Participant(kind=kind or "other", length_m=entity.length, width_m=entity.width,
                       trajectory=Trajectory(t=t.copy(), x=x, y=y, psi=h, v=v, a=a), wheelbase_m=wheelbase)


def play(scenario: str | Path, *, esmini: str | Path | None = None, ego: int | str | None = None,
         case_id: str | None = None) -> tuple[list[Case], list[Rejection]]:
    """The case of a scenario played in esmini (:func:`run_esmini`, then :func:`esmini_cases`
    with the scenario's entities); the log is not kept."""
    scenario = Path(scenario)
    with tempfile.TemporaryDirectory(prefix="precrash-esmini-") as folder:
        log = run_esmini(scenario, Path(folder) / "log.csv", esmini=esmini)
        return esmini_cases(log, scenario=scenario, ego=ego, case_id=case_id if case_id is not None else scenario.stem)
