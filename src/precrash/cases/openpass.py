"""openPASS PCM cases: ``sceneryConfiguration.xml`` with its ``Scenario.xosc`` (or the legacy layout).

A scenery whose ``<PCM>`` root holds ``<Trajectories>`` is the legacy layout of 2017 (vehicles
in ``runConfiguration.xml``), read by :mod:`~precrash.cases.openpass_legacy`; the rest of this
docstring is about the later layout.

openPASS ships a PCM case as a configuration folder: ``sceneryConfiguration.xml`` (the PCM
scenery: road marks, roadside, objects, view obstructions, intended course, as ``<line>`` /
``<point>`` elements), ``Scenario.xosc`` (the participants' trajectories as timed
``WorldPosition`` polylines), ``VehicleModelsCatalog.xosc`` (footprints, axles, friction) and
``ProfilesCatalog.xml`` (which entity uses which vehicle model). The scenario file is the one
``simulationConfig.xml`` names (``Scenario.xosc`` without one).

Reference point: openPASS places vehicles by their rear axle (its PCM importer moves the PCM
centre of gravity back by WHEELBASE - DISTCGFA). The catalog's ``BoundingBox Center`` written
by that importer is LENGTH - CGFRONT, which is not the rear-axle-to-centre distance, so this
reader shifts the rear axle forward by half the wheelbase (``centre="axles"`` of
:func:`~precrash.cases.openscenario.read_openscenario`): the centre midway between the axles,
the same rule as the PCM 5.0 reader. For case 1000232 this reproduces the centres of its PCM
tables (within 1e-8 m).

Mapping: participant 1 (``ego_participant``) is the first entity (openPASS ``Agent_0``); the
friction is the ego vehicle's ``FrictionCoefficient``; ``view_object`` lines become obstruction
polygons (the repeated closing point dropped), every other scenery element goes to
``Case.scenery`` under its tag. The case id is the number that ends the folder's name when it
ends in four or more digits; for openPASS's ``configs`` folder the nearest of the three folders
above it that does (``.../1000232/0-0-0/Default/configs`` -> ``1000232``); else the folder name.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ..errors import InputError
from .kinematics import DEFAULT_WINDOW_S
from .model import Case, Rejection, validate_polygon
from .openpass_legacy import is_legacy_scenery, read_openpass_legacy
from .openscenario import foreign_format_message, read_openscenario
from .xmlsafe import child, children, local, parse_xml, path_to

SCENERY_FILE = "sceneryConfiguration.xml"
SIMULATION_CONFIG = "simulationConfig.xml"
DEFAULT_SCENARIO = "Scenario.xosc"
_CASE_NUMBER = re.compile(r"(\d{4,})$")


def read_openpass(
    path: str | Path,
    *,
    ego_participant: int = 1,
    case_id: str | None = None,
    window_s: float = DEFAULT_WINDOW_S,
) -> tuple[list[Case], list[Rejection]]:
    """The case of an openPASS PCM configuration (see the module docstring).

    Args:
        path: the folder, its ``sceneryConfiguration.xml`` or its ``simulationConfig.xml``.
        ego_participant: 1-based entity number of the ego (PCM participant number).
        case_id: the case id (default: from the folder names, see above).
        window_s: smoothing window of the speed and acceleration estimate [s].
    """
    folder, scenery_file = _locate(Path(path))
    if scenery_file is not None:
        root = parse_xml(scenery_file)
        if local(root.tag) == "PCM" and is_legacy_scenery(root):
            scenery = _scenery(scenery_file)
            for number, polygon in enumerate(scenery.get("view_object", [])):
                scenery["view_object"][number] = _checked_polygon(polygon, number, scenery_file)
            return read_openpass_legacy(
                folder, scenery_file, root, ego_participant=ego_participant,
                case_id=case_id if case_id is not None else _case_id(folder), scenery=scenery,
            )
    scenario = _scenario_file(folder)
    [case], rejected = read_openscenario(
        scenario,
        ego=ego_participant,
        case_id=case_id if case_id is not None else _case_id(folder),
        centre="axles",
        window_s=window_s,
    )
    scenery = _scenery(scenery_file) if scenery_file is not None else {}
    obstructions = list(scenery.pop("view_object", []))
    for number, polygon in enumerate(obstructions):
        assert scenery_file is not None  # obstructions come only from a scenery file
        obstructions[number] = _checked_polygon(polygon, number, scenery_file)
    attributes = dict(case.attributes, source_format="openpass", scenario=str(scenario))
    case = case.replace(
        obstructions=tuple(obstructions) + case.obstructions,
        scenery={name: lines for name, lines in scenery.items() if lines},
        source=str(folder),
        attributes=attributes,
    )
    return [case], rejected


def _checked_polygon(polygon: np.ndarray, number: int, scenery_file: Path) -> np.ndarray:
    """A view_object line as an obstruction polygon (repeated closing point dropped), checked."""
    if polygon.shape[0] >= 2 and np.array_equal(polygon[0], polygon[-1]):
        polygon = polygon[:-1]
    try:
        validate_polygon(polygon, number)
    except InputError as error:
        raise InputError(error.message, file=str(scenery_file), table="view_object", row=number + 1) from None
    return polygon


def _locate(path: Path) -> tuple[Path, Path | None]:
    """The configuration folder and its scenery file (None when the folder has none)."""
    if path.is_dir():
        scenery = path / SCENERY_FILE
        return path, scenery if scenery.is_file() else None
    if not path.is_file():
        raise InputError("no such file or folder", file=str(path))
    parsed = parse_xml(path)
    root = local(parsed.tag)
    if root == "PCM":
        return path.parent, path
    if root == "simulationConfig":
        scenery = path.parent / SCENERY_FILE
        return path.parent, scenery if scenery.is_file() else None
    foreign = foreign_format_message(parsed)
    if foreign is not None:
        raise InputError(f"not a case precrash reads: {foreign}", file=str(path))
    raise InputError(f"not an openPASS PCM case file (root element <{root}>, expected <PCM> or <simulationConfig>)", file=str(path))


def _scenario_file(folder: Path) -> Path:
    config = folder / SIMULATION_CONFIG
    name = DEFAULT_SCENARIO
    if config.is_file():
        named = path_to(parse_xml(config), "Scenario", "OpenScenarioFile")
        if named is not None and named.text and named.text.strip():
            name = named.text.strip()
    scenario = folder / name
    shown = name if len(name) <= 80 else f"{name[:80]}... ({len(name)} characters)"
    try:
        found = scenario.is_file()
    except (OSError, ValueError) as error:  # a name longer than the file system allows, a NUL
        raise InputError(f"the scenario file {shown!r} is not a usable path ({error.strerror if isinstance(error, OSError) else error})",
                         file=str(folder / SIMULATION_CONFIG)) from None
    if not found:
        raise InputError(f"the openPASS case has no scenario file {shown}", file=str(folder))
    return scenario


def _case_id(folder: Path) -> str:
    """The folder's own number; for a ``configs`` folder of openPASS's result layout
    (``<case>/<variant>/<run>/configs``) that of the nearest of the three folders above it; else
    the folder's name. Other ancestors are not asked: ``/data/2024/a`` and ``/data/2024/b`` are
    cases ``a`` and ``b``, not both ``2024``."""
    resolved = folder.resolve()
    candidates = [resolved, *resolved.parents[:3]] if resolved.name == "configs" else [resolved]
    for part in candidates:
        match = _CASE_NUMBER.search(part.name)
        if match:
            return match.group(1)
    return resolved.name


def _scenery(file: Path) -> dict[str, list[np.ndarray]]:
    """Every element of the PCM scenery that holds ``<line>`` elements: tag -> polylines."""
    root = parse_xml(file)
    if local(root.tag) != "PCM":
        raise InputError(f"not an openPASS PCM scenery (root element <{local(root.tag)}>)", file=str(file))
    scenery: dict[str, list[np.ndarray]] = {}
    for element in root.iter():
        lines = children(element, "line")
        if not lines:
            continue
        name = local(element.tag)
        polylines = scenery.setdefault(name, [])
        for line in lines:
            points: list[list[float]] = []
            for point in children(line, "point"):
                values = []
                for axis in ("x", "y"):
                    node = child(point, axis)
                    text = node.text.strip() if node is not None and node.text else ""
                    try:
                        value = float(text)
                    except ValueError:
                        value = float("nan")
                    if not np.isfinite(value):
                        raise InputError(
                            f"point {point.get('id', '?')} of line {line.get('id', '?')}: {text!r} is not a finite number",
                            file=str(file),
                            table=name,
                            column=axis,
                            row=len(points) + 1,
                        )
                    values.append(value)
                points.append(values)
            polylines.append(np.array(points, dtype=np.float64).reshape(-1, 2))
    return scenery
