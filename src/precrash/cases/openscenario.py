"""Cases from trajectory-based ASAM OpenSCENARIO XML files (``.xosc``, 1.0 to 1.3).

What is read:

- **Entities** (``ScenarioObject``): an inline ``Vehicle``, ``Pedestrian`` or ``MiscObject``, or
  a ``CatalogReference`` into the catalogs of ``CatalogLocations`` (a directory of ``.xosc``
  files, or a single file as openPASS writes it) with its ``ParameterAssignments``; an
  openPASS ``ProfilesCatalog.xml`` reference is followed to its ``VehicleModel``. Kind from
  ``vehicleCategory`` (car, bicycle, motorbike -> motorcycle, truck/trailer/semitrailer ->
  truck, van/bus/train/tram -> other) or ``Pedestrian``; footprint from ``BoundingBox``
  (``Dimensions`` length x width around ``Center``); wheelbase from ``Axles``.
- **Motion**: one ``FollowTrajectoryAction`` per moving entity (in the story or the init),
  inline or from a trajectory catalog, whose shape is a ``Polyline`` of ``Vertex`` elements
  with a ``time`` and a ``WorldPosition`` (x, y, heading h; a missing h is taken from the
  path direction). ``TimeReference`` ``Timing`` (absolute or relative to the event's
  ``SimulationTimeCondition`` start, with scale and offset) is applied; ``None`` keeps the
  vertex times as simulation times, which is how openPASS writes its PCM cases.
- **Static entities** (a ``TeleportAction`` to a ``WorldPosition``, no speed, no manoeuvre)
  become view obstructions: their bounding-box rectangle, or the polygon of their ``polygon``
  property (``x1 y1 x2 y2 ...``, as precrash's writer keeps it).
- **Friction**: the ``mu`` argument, else the ego vehicle's ``FrictionCoefficient`` property
  (openPASS), else the init ``EnvironmentAction``'s ``RoadCondition frictionScaleFactor``,
  else 1.0 (dry road; ``attributes["mu_source"]`` says which).
- ``$name`` parameter references and ``${...}`` arithmetic expressions in attributes.

Positions: OpenSCENARIO places an entity by its reference point (for vehicles the rear axle);
the case model wants the geometric centre. ``centre="bounding-box"`` (the default, the
standard's meaning) adds the ``BoundingBox`` ``Center`` rotated by the heading;
``centre="axles"`` takes the point midway between the axles (``FrontAxle``/``RearAxle``
``positionX``; entities without axles use the bounding box).

Speed along the heading and longitudinal acceleration are not in OpenSCENARIO: they are
estimated from the positions (:func:`~precrash.cases.kinematics.speed_and_acceleration`),
unless the entity carries them per vertex in the properties ``precrash.speed`` and
``precrash.acceleration`` (as precrash's writer does, :mod:`~precrash.cases.xosc_writer`).

Not supported, with an :class:`~precrash.errors.InputError` naming the entity: entities that
move without a trajectory (speed actions, lane changes, routes, catalog manoeuvres),
``Clothoid``/``Nurbs`` shapes, vertices without ``time``, positions other than
``WorldPosition`` (they need the road network), more than one trajectory per entity.
"""

from __future__ import annotations

import ast
import math
import operator
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from xml.etree.ElementTree import Element

import numpy as np

from ..errors import InputError, shown
from ..geometry import body_to_world, rectangle_corners
from .kinematics import DEFAULT_WINDOW_S, speed_and_acceleration
from .model import Case, Participant, Rejection, Trajectory, given_mass
from .pcm import MAX_COORDINATE_M, MAX_RECORDING_S
from .selection import opponent_index
from .xmlsafe import child, children, descendants, local, parse_xml, path_to

#: OpenSCENARIO vehicleCategory -> precrash participant kind.
VEHICLE_KINDS: dict[str, str] = {
    "car": "car",
    "bicycle": "bicycle",
    "motorbike": "motorcycle",
    "truck": "truck",
    "trailer": "truck",
    "semitrailer": "truck",
    "van": "other",
    "bus": "other",
    "train": "other",
    "tram": "other",
}
CENTRES = ("bounding-box", "axles")
#: Private actions that move an entity without a trajectory (not supported).
_MOTION_ACTIONS = ("LongitudinalAction", "LateralAction", "RoutingAction", "SynchronizeAction", "TeleportAction")
DRY_ROAD_MU = 1.0
#: Largest footprint length or width read [m].
MAX_SIZE_M = 100.0
#: Largest heading magnitude read [rad].
MAX_HEADING_RAD = 1e4
#: How to turn a scenario on a road network into trajectories precrash reads.
ROAD_NETWORK_HINT = (
    "positions on a road network need its OpenDRIVE road to become coordinates, which precrash does not evaluate; "
    "play the scenario in esmini and read its log: `--via esmini` (docs/data-formats.md), or export it with WorldPositions"
)
#: Path speed below which a participant stands still and keeps its heading [m/s].
STANDSTILL_MPS = 0.1
#: Largest vertex time [s] and shortest step between vertices [s] read.
MAX_TIME_S = 1e6
MIN_STEP_S = 1e-6


# -- parameters --------------------------------------------------------------------------------
_OPERATORS: dict[type, Callable] = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Mod: operator.mod,
    ast.Pow: operator.pow,
    ast.USub: operator.neg,
    ast.UAdd: operator.pos,
}
_FUNCTIONS: dict[str, Callable] = {
    "round": round, "floor": math.floor, "ceil": math.ceil, "sqrt": math.sqrt, "pow": pow, "min": min, "max": max, "abs": abs,
}
#: Constants an expression may name without ``$``: the booleans of OpenSCENARIO 1.x
#: (``true`` = 1, ``false`` = 0) and pi and e as esmini and other tools accept them.
CONSTANTS: dict[str, float] = {"true": 1.0, "false": 0.0, "PI": math.pi, "pi": math.pi, "E": math.e}
#: Longest ``${...}`` expression read [characters] (bounds parsing time and nesting).
MAX_EXPRESSION_CHARS = 2000
_PARAMETER_PREFIX = "_param_"


class Parameters:
    """Parameter values by name, resolving ``$name`` and ``${expression}`` attribute values."""

    def __init__(self, values: dict[str, str] | None = None, file: str = ""):
        self.values, self.file = dict(values or {}), file

    def declare(self, declarations: Element | None, overrides: dict[str, str] | None = None) -> Parameters:
        """A copy with the ``ParameterDeclaration`` children of ``declarations`` added."""
        scope = Parameters(self.values, self.file)  # a copy: declarations stay in their scope
        for declaration in children(declarations, "ParameterDeclaration") if declarations is not None else []:
            scope.values[declaration.get("name", "")] = scope.resolve(declaration.get("value", ""))
        scope.values.update(overrides or {})
        return scope

    def resolve(self, text: str, depth: int = 0) -> str:
        text = text.strip()
        if depth > 20:
            raise InputError(f"parameter references nest too deeply at {text!r}", file=self.file)
        if text.startswith("${") and text.endswith("}"):
            return repr(self._evaluate(text[2:-1], depth))
        if text.startswith("$"):
            name = text[1:]
            if name not in self.values:
                raise InputError(f"undeclared parameter ${name}", file=self.file)
            return self.resolve(self.values[name], depth + 1)
        return text

    def _evaluate(self, expression: str, depth: int) -> float:
        if len(expression) > MAX_EXPRESSION_CHARS:
            raise InputError(f"an expression of {len(expression):,} characters (at most {MAX_EXPRESSION_CHARS:,} are read)", file=self.file)
        shown = expression if len(expression) <= 80 else expression[:77] + "..."
        source = re.sub(r"\$([A-Za-z_][A-Za-z0-9_]*)", _PARAMETER_PREFIX + r"\1", expression)
        try:
            tree = ast.parse(source, mode="eval")
        except (SyntaxError, RecursionError, MemoryError, ValueError):
            raise InputError(f"cannot read the expression ${{{shown}}}", file=self.file) from None

        def value(node) -> float:
            if isinstance(node, ast.Expression):
                return value(node.body)
            if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
                return float(node.value)
            if isinstance(node, ast.Name) and node.id.startswith(_PARAMETER_PREFIX):
                name = node.id[len(_PARAMETER_PREFIX):]
                return _number(self.resolve("$" + name, depth + 1), f"${name}", self.file)
            if isinstance(node, ast.Name) and node.id in CONSTANTS:
                return CONSTANTS[node.id]
            if isinstance(node, ast.BoolOp):
                values = [value(v) != 0.0 for v in node.values]
                return float(all(values) if isinstance(node.op, ast.And) else any(values))
            if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.Not):
                return float(value(node.operand) == 0.0)
            if isinstance(node, ast.BinOp) and type(node.op) in _OPERATORS:
                return _OPERATORS[type(node.op)](value(node.left), value(node.right))
            if isinstance(node, ast.UnaryOp) and type(node.op) in _OPERATORS:
                return _OPERATORS[type(node.op)](value(node.operand))
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in _FUNCTIONS and not node.keywords:
                return float(_FUNCTIONS[node.func.id](*(value(a) for a in node.args)))
            raise InputError(f"unsupported expression ${{{shown}}} (arithmetic on numbers and parameters only)", file=self.file)

        try:
            result = float(value(tree))
        except (ArithmeticError, ValueError, TypeError, RecursionError) as error:
            raise InputError(f"cannot evaluate ${{{shown}}}: {type(error).__name__} {error}", file=self.file) from None
        if not math.isfinite(result):
            raise InputError(f"${{{shown}}} is {result}, not a finite number", file=self.file)
        return result


def _number(text: str, what: str, file: str) -> float:
    try:
        number = float(text)
    except ValueError:
        raise InputError(f"{what} is {text!r}, not a number", file=file) from None
    if not math.isfinite(number):
        raise InputError(f"{what} is {text!r}, not a finite number", file=file)
    return number


def _attribute(element: Element, name: str, params: Parameters, default: str | None = None) -> str:
    raw = element.get(name)
    if raw is None:
        if default is None:
            raise InputError(f"<{local(element.tag)}> has no attribute {name}", file=params.file)
        return default
    return params.resolve(raw)


def _float_attribute(element: Element, name: str, params: Parameters, default: float | None = None) -> float:
    text = _attribute(element, name, params, None if default is None else repr(default))
    return _number(text, f"{local(element.tag)} {name}", params.file)


# -- catalogs ----------------------------------------------------------------------------------
@dataclass
class _Catalogs:
    """Catalog entries by catalog name and entry name, with the files they came from."""

    entries: dict[str, dict[str, tuple[Element, str]]] = field(default_factory=dict)
    folder: Path = Path(".")
    file: str = ""

    @classmethod
    def load(cls, root: Element, folder: Path, params: Parameters) -> _Catalogs:
        catalogs = cls(folder=folder, file=params.file)
        locations = child(root, "CatalogLocations")
        for location in children(locations) if locations is not None else []:
            directory = child(location, "Directory")
            if directory is None or not directory.get("path", "").strip():
                continue
            target = folder / params.resolve(directory.get("path", ""))
            files = sorted(target.glob("*.xosc")) if target.is_dir() else [target] if target.is_file() else []
            for file in files:
                catalogs._add(file)
        return catalogs

    def _add(self, file: Path) -> None:
        catalog = child(parse_xml(file), "Catalog")
        if catalog is None:
            return
        named = self.entries.setdefault(catalog.get("name", ""), {})
        for entry in children(catalog):
            if name := entry.get("name"):
                named[name] = (entry, str(file))

    def resolve(self, reference: Element, params: Parameters) -> tuple[Element, Parameters]:
        """The entry a ``CatalogReference`` names, with its parameters (declared, then assigned)."""
        catalog = _attribute(reference, "catalogName", params)
        entry = _attribute(reference, "entryName", params)
        found = self.entries.get(catalog, {}).get(entry)
        if found is None:
            model = self._openpass_profile(catalog, entry)
            matches = [hit for named in self.entries.values() if (hit := named.get(model or entry)) is not None]
            if len(matches) != 1:
                known = ", ".join(sorted(self.entries)) or "none"
                raise InputError(f"catalog entry {entry!r} of catalog {catalog!r} not found (catalogs read: {known})", file=self.file)
            found = matches[0]
        element, file = found
        assignments = path_to(reference, "ParameterAssignments")
        overrides = {
            a.get("parameterRef", ""): params.resolve(a.get("value", "")) for a in children(assignments, "ParameterAssignment")
        } if assignments is not None else {}
        scope = Parameters(params.values, file).declare(child(element, "ParameterDeclarations"), overrides)
        return element, scope

    def _openpass_profile(self, catalog: str, entry: str) -> str | None:
        """openPASS: an agent profile of ``ProfilesCatalog.xml`` names its vehicle model."""
        file = self.folder / catalog
        if not (catalog.lower().endswith(".xml") and file.is_file()):
            return None
        for profile in descendants(parse_xml(file), "AgentProfile"):
            if profile.get("Name") == entry:
                if (profile.get("Type") or "Static").lower() == "dynamic":
                    raise InputError(
                        f"agent profile {entry!r} is Dynamic: openPASS draws its vehicle at random from VehicleProfiles, so the "
                        "recorded participant has no one vehicle; precrash needs a Static profile naming its VehicleModel",
                        file=str(file),
                    )
                model = child(profile, "VehicleModel")
                return model.text.strip() if model is not None and model.text else None
        return None


# -- entities ----------------------------------------------------------------------------------
@dataclass
class _Body:
    """An entity's footprint and what it carries."""

    name: str
    category: str  # Vehicle, Pedestrian or MiscObject
    kind: str
    length: float
    width: float
    centre: tuple[float, float]  # bounding-box centre in the entity frame [m]
    axle_midpoint: float  # x of the middle between the axles in the entity frame [m] (NaN: none)
    wheelbase: float
    properties: dict[str, str]
    mass_kg: float = math.nan  # NaN: the file gives none
    mass_source: str = ""

    def offset(self, centre: str) -> tuple[float, float]:
        """Geometric centre in the entity frame for the chosen ``centre`` rule."""
        if centre == "axles" and math.isfinite(self.axle_midpoint):
            return self.axle_midpoint, 0.0
        return self.centre


def _body(name: str, element: Element, params: Parameters, catalogs: _Catalogs) -> _Body | None:
    target = None
    for candidate in children(element):
        if local(candidate.tag) in ("Vehicle", "Pedestrian", "MiscObject", "CatalogReference"):
            target = candidate
            break
    if target is None:
        return None
    if local(target.tag) == "CatalogReference":
        target, params = catalogs.resolve(target, params)
        params = params.declare(None)
    else:
        params = params.declare(child(target, "ParameterDeclarations"))
    category = local(target.tag)
    where = f"entity {name}"
    if category == "Vehicle":
        kind = VEHICLE_KINDS.get(_attribute(target, "vehicleCategory", params, "car").lower(), "other")
    elif category == "Pedestrian":
        kind = "pedestrian" if _attribute(target, "pedestrianCategory", params, "pedestrian").lower() != "animal" else "other"
    elif category == "MiscObject":
        kind = "other"
    else:
        raise InputError(f"{where}: a {category} is not a participant precrash can use", file=params.file)
    box = child(target, "BoundingBox")
    dimensions, centre = path_to(box, "Dimensions"), path_to(box, "Center")
    if dimensions is None or centre is None:
        raise InputError(f"{where}: no BoundingBox with Center and Dimensions", file=params.file, table=name)
    length = _float_attribute(dimensions, "length", params)
    width = _float_attribute(dimensions, "width", params)
    for what, size in (("length", length), ("width", width)):
        if not 0.0 < size <= MAX_SIZE_M:
            raise InputError(f"{where}: BoundingBox {what} {size:g} m is not a footprint size in (0, {MAX_SIZE_M:g}] m", file=params.file, table=name)
    centre_xy = (_float_attribute(centre, "x", params), _float_attribute(centre, "y", params, 0.0))
    front, rear = path_to(target, "Axles", "FrontAxle"), path_to(target, "Axles", "RearAxle")
    if front is not None and rear is not None:
        front_x, rear_x = _float_attribute(front, "positionX", params), _float_attribute(rear, "positionX", params)
        midpoint, wheelbase = (front_x + rear_x) / 2.0, front_x - rear_x
    else:
        midpoint = wheelbase = math.nan
    declared = child(target, "Properties")
    properties = {p.get("name", ""): params.resolve(p.get("value", "")) for p in children(declared, "Property")} if declared is not None else {}
    mass, mass_source = _mass(target, properties, params, where)
    return _Body(name, category, kind, length, width, centre_xy, midpoint, wheelbase, properties, mass, mass_source)


def _mass(target: Element, properties: dict[str, str], params: Parameters, where: str) -> tuple[float, str]:
    """An entity's mass [kg] and where it was read: the ``mass`` attribute of the Vehicle or
    Pedestrian (OpenSCENARIO 1.1 and later), else a ``Mass`` property (openPASS vehicle
    catalogs); (NaN, "") when the file gives neither, or 0."""
    if target.get("mass") is not None:
        mass, source = _float_attribute(target, "mass", params), f"{local(target.tag)} attribute mass"
    elif "Mass" in properties:
        mass, source = _number(properties["Mass"], f"{where}: property Mass", params.file), "property Mass"
    else:
        return math.nan, ""
    try:
        known = given_mass(mass)
    except ValueError as error:
        raise InputError(f"{where}: {source}: {error}", file=params.file) from None
    return (known, source) if known is not None else (math.nan, "")


# -- motion ------------------------------------------------------------------------------------
@dataclass
class _Motion:
    """What the file says about one entity's motion."""

    pose: tuple[float, float, float] | None = None  # init WorldPosition x, y, h
    speed: float | None = None  # init absolute target speed [m/s]
    trajectories: list[tuple[Element, float | None, Parameters]] = field(default_factory=list)  # (action, start time, params)
    maneuvers: list[str] = field(default_factory=list)  # other motion actions (unsupported)


def _start_time(event: Element, params: Parameters) -> float | None:
    """Start time of an event from a SimulationTimeCondition trigger (0 without one; None: unknown)."""
    trigger = child(event, "StartTrigger")
    if trigger is None:
        return 0.0
    conditions = list(descendants(trigger, "SimulationTimeCondition"))
    if len(conditions) != 1:
        return None
    condition = conditions[0]
    if _attribute(condition, "rule", params, "greaterThan") not in ("greaterThan", "greaterOrEqual", "equalTo"):
        return None
    return max(_float_attribute(condition, "value", params), 0.0)


def _motions(root: Element, params: Parameters, file: str) -> tuple[dict[str, _Motion], float | None]:
    """Per entity its init pose and speed, trajectories and other manoeuvres; the road friction."""
    motions: dict[str, _Motion] = {}
    friction = None
    storyboard = child(root, "Storyboard")
    if storyboard is None:
        raise InputError("no Storyboard", file=file)
    actions = path_to(storyboard, "Init", "Actions")
    for scale in descendants(actions, "RoadCondition") if actions is not None else []:
        friction = _float_attribute(scale, "frictionScaleFactor", params)
    for private in children(actions, "Private") if actions is not None else []:
        motion = motions.setdefault(_attribute(private, "entityRef", params), _Motion())
        for action in children(private, "PrivateAction"):
            _init_action(action, motion, params)
    for story in children(storyboard, "Story"):
        story_params = params.declare(child(story, "ParameterDeclarations"))  # valid at Story level (1.x)
        for group in descendants(story, "ManeuverGroup"):
            cast = child(group, "Actors")
            actors = [_attribute(ref, "entityRef", story_params) for ref in descendants(cast, "EntityRef")] if cast is not None else []
            for maneuver in children(group):
                if local(maneuver.tag) == "CatalogReference":
                    for actor in actors:
                        motions.setdefault(actor, _Motion()).maneuvers.append("a catalog manoeuvre")
                    continue
                if local(maneuver.tag) != "Maneuver":
                    continue
                scope = story_params.declare(child(maneuver, "ParameterDeclarations"))  # and at Maneuver level
                for event in descendants(maneuver, "Event"):
                    start = _start_time(event, scope)
                    for action in descendants(event, "PrivateAction"):
                        for actor in actors:
                            _story_action(action, motions.setdefault(actor, _Motion()), start, scope)
    return motions, friction


def _init_action(action: Element, motion: _Motion, params: Parameters) -> None:
    world = path_to(action, "TeleportAction", "Position", "WorldPosition")
    teleport = child(action, "TeleportAction")
    if world is not None:
        motion.pose = (_float_attribute(world, "x", params), _float_attribute(world, "y", params), _float_attribute(world, "h", params, 0.0))
    elif teleport is not None:
        position = path_to(teleport, "Position")
        kind = local(children(position)[0].tag) if position is not None and children(position) else "nothing"
        motion.maneuvers.append(f"an init position given as {kind} (only WorldPosition is supported: {ROAD_NETWORK_HINT})")
    target = path_to(action, "LongitudinalAction", "SpeedAction", "SpeedActionTarget", "AbsoluteTargetSpeed")
    if target is not None:
        motion.speed = _float_attribute(target, "value", params)
    elif path_to(action, "LongitudinalAction") is not None:
        motion.maneuvers.append("a LongitudinalAction other than an absolute target speed")
    follow = path_to(action, "RoutingAction", "FollowTrajectoryAction")
    if follow is not None:
        motion.trajectories.append((follow, 0.0, params))
    elif path_to(action, "RoutingAction") is not None or path_to(action, "LateralAction") is not None:
        motion.maneuvers.append(local(children(action)[0].tag))


def _story_action(action: Element, motion: _Motion, start: float | None, params: Parameters) -> None:
    follow = path_to(action, "RoutingAction", "FollowTrajectoryAction")
    if follow is not None:
        motion.trajectories.append((follow, start, params))
        return
    for part in children(action):
        if local(part.tag) in _MOTION_ACTIONS:
            detail = children(part)[0] if children(part) else part
            motion.maneuvers.append(local(detail.tag))


def _polyline(name: str, follow: Element, start: float | None, params: Parameters, catalogs: _Catalogs):
    """Times and reference-point poses of one FollowTrajectoryAction."""
    table = f"trajectory of {name}"
    # OpenSCENARIO 1.0 puts the trajectory in the action, 1.1+ in a TrajectoryRef
    trajectory_ref = child(follow, "TrajectoryRef")
    holder = trajectory_ref if trajectory_ref is not None else follow
    trajectory, reference = child(holder, "Trajectory"), child(holder, "CatalogReference")
    if trajectory is None and reference is not None:
        trajectory, params = catalogs.resolve(reference, params)
    if trajectory is None:
        raise InputError("FollowTrajectoryAction without a Trajectory", file=params.file, table=table)
    params = params.declare(child(trajectory, "ParameterDeclarations"))
    offset = _float_attribute(follow, "initialDistanceOffset", params, 0.0)
    if offset != 0.0:
        raise InputError(f"initialDistanceOffset {offset:g} m is not supported", file=params.file, table=table)
    shape = child(trajectory, "Shape")
    polyline = children(shape)[0] if shape is not None and children(shape) else None
    kind = local(polyline.tag) if polyline is not None else "nothing"
    if polyline is None or kind != "Polyline":
        raise InputError(f"the trajectory shape is {kind}; only a Polyline of timed WorldPositions is supported", file=params.file, table=table)
    times, poses = [], []
    for number, vertex in enumerate(children(polyline, "Vertex"), start=1):
        if vertex.get("time") is None:
            raise InputError("a vertex without time: the trajectory's timing is undefined", file=params.file, table=table, column="time", row=number)
        world = path_to(vertex, "Position", "WorldPosition")
        if world is None:
            position = path_to(vertex, "Position")
            what = local(children(position)[0].tag) if position is not None and children(position) else "no position"
            raise InputError(f"vertex position is {what}; only WorldPosition is supported: {ROAD_NETWORK_HINT}", file=params.file, table=table, row=number)
        times.append(_float_attribute(vertex, "time", params))
        heading = world.get("h")
        h = math.nan if heading is None else _float_attribute(world, "h", params)
        if abs(h) > MAX_HEADING_RAD:
            raise InputError(f"heading {h:g} rad is beyond {MAX_HEADING_RAD:g} rad", file=params.file, table=table, column="h", row=number)
        poses.append((_float_attribute(world, "x", params), _float_attribute(world, "y", params), h))
    t = np.array(times, dtype=np.float64)
    timing = path_to(follow, "TimeReference", "Timing")
    if timing is not None:
        scale, shift = _float_attribute(timing, "scale", params, 1.0), _float_attribute(timing, "offset", params, 0.0)
        t = t * scale + shift
        if _attribute(timing, "domainAbsoluteRelative", params, "absolute") == "relative":
            if start is None:
                raise InputError("relative trajectory timing needs an event started by a SimulationTimeCondition", file=params.file, table=table)
            t = t + start
    if t.shape[0] < 2:
        raise InputError(f"the trajectory has {t.shape[0]} vertex; at least 2 are needed", file=params.file, table=table)
    if (far := np.flatnonzero(np.abs(t) > MAX_TIME_S)).size:
        raise InputError(f"vertex time {t[far[0]]:g} s is beyond {MAX_TIME_S:g} s", file=params.file, table=table, column="time", row=int(far[0]) + 1)
    steps = np.diff(t)
    if (bad := np.flatnonzero(steps < MIN_STEP_S)).size:
        row = int(bad[0]) + 2
        what = "is not increasing" if steps[bad[0]] <= 0.0 else f"steps by less than {MIN_STEP_S:g} s"
        raise InputError(f"time {what}: {shown(t[row - 1])} s follows {shown(t[row - 2])} s", file=params.file, table=table, column="time", row=row)
    if t[-1] - t[0] > MAX_RECORDING_S:
        raise InputError(f"the trajectory lasts {t[-1] - t[0]:g} s (more than {MAX_RECORDING_S:g} s)", file=params.file, table=table, column="time")
    pose = np.array(poses, dtype=np.float64)
    for column, axis in (("x", 0), ("y", 1)):
        if (far := np.flatnonzero(np.abs(pose[:, axis]) > MAX_COORDINATE_M)).size:
            raise InputError(f"position {pose[far[0], axis]:g} m is beyond {MAX_COORDINATE_M:g} m", file=params.file, table=table, column=column, row=int(far[0]) + 1)
    if np.isnan(pose[:, 2]).any():
        pose[:, 2] = np.where(np.isnan(pose[:, 2]), path_heading(t, pose[:, 0], pose[:, 1]), pose[:, 2])
    return t, pose


def path_heading(t: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Heading of the path direction [rad] per vertex, held where the participant stands still.

    Where the path speed (central differences) is below :data:`STANDSTILL_MPS`, the direction
    of the noise is not a heading: the last heading is kept (before the first motion, the
    first one); a participant that never moves faces +x.
    """
    vx, vy = np.gradient(x, t), np.gradient(y, t)
    moving = np.hypot(vx, vy) >= STANDSTILL_MPS
    if not moving.any():
        return np.zeros_like(t)
    direction = np.arctan2(vy, vx)
    last = np.maximum.accumulate(np.where(moving, np.arange(t.shape[0]), -1))
    last = np.where(last < 0, int(np.flatnonzero(moving)[0]), last)
    return direction[last]


# -- the reader --------------------------------------------------------------------------------
def read_openscenario(
    path: str | Path,
    *,
    ego: int | str | None = None,
    opponent: int | str | None = None,
    case_id: str | None = None,
    centre: str = "bounding-box",
    mu: float | None = None,
    window_s: float = DEFAULT_WINDOW_S,
) -> tuple[list[Case], list[Rejection]]:
    """The case of a trajectory-based OpenSCENARIO file (see the module docstring).

    Args:
        path: the ``.xosc`` file.
        ego: the ego entity: its name, or its 1-based position among the entities (default: the
            entity named ``Ego``, else the first entity that follows a trajectory).
        opponent: the opponent entity, likewise (default: the only other moving entity, or
            the one whose footprint touches the ego's first).
        case_id: the case id (default: the file name without suffix).
        centre: ``bounding-box`` or ``axles``, how the geometric centre is found.
        mu: road friction [-] (default: from the file, see above).
        window_s: width of the window that smooths the speed and acceleration estimate [s].

    Returns:
        ``([case], [])``; a file that yields no case raises :class:`InputError`.
    """
    path = Path(path)
    file = str(path)
    if centre not in CENTRES:
        raise InputError(f"unknown centre rule {centre!r} (known: {', '.join(CENTRES)})", file=file)
    root, params, catalogs, bodies = _scenario(path)
    motions, friction = _motions(root, params, file)

    moving, obstructions = [], []
    for name, body in bodies.items():
        motion = motions.get(name, _Motion())
        if len(motion.trajectories) > 1:
            raise InputError(f"entity {name} has {len(motion.trajectories)} FollowTrajectoryActions; one per entity is supported", file=file)
        if motion.trajectories and motion.maneuvers:
            how = ", ".join(dict.fromkeys(motion.maneuvers))
            raise InputError(f"entity {name} follows a trajectory and also moves by {how}; only the trajectory is supported", file=file)
        if motion.trajectories:
            moving.append(name)
            continue
        if motion.maneuvers or (motion.speed or 0.0) != 0.0:
            how = ", ".join(dict.fromkeys(motion.maneuvers)) or f"an init speed of {motion.speed:g} m/s"
            raise InputError(
                f"entity {name} moves by {how} without a trajectory; only FollowTrajectoryAction with a Polyline of timed "
                "WorldPositions is supported",
                file=file,
            )
        if motion.pose is not None:
            obstructions.append(_polygon_property(body, file) if "polygon" in body.properties else _footprint(body, motion.pose, centre))
    names = list(bodies)
    ego_name = _choose(ego, names, moving, "ego", file) if ego is not None else next(
        (n for n in moving if n.lower() == "ego"), moving[0] if moving else None
    )
    if ego_name is None or ego_name not in moving:
        raise InputError(f"no entity follows a trajectory to be the ego (entities: {', '.join(names) or 'none'})", file=file)
    participants = {name: _participant(bodies[name], *motions[name].trajectories[0], catalogs, centre, window_s) for name in moving}
    if opponent is not None:
        others = [_choose(opponent, names, moving, "opponent", file)]
        if others[0] == ego_name:
            raise InputError(f"the opponent {others[0]} is the ego", file=file)
    else:
        others = [n for n in moving if n != ego_name]
    if not others:
        raise InputError(f"only {ego_name} follows a trajectory; a crash needs two moving participants", file=file)
    opponent_name = others[opponent_index(participants[ego_name], [participants[n] for n in others])]

    mu_value, mu_source = road_friction(mu, bodies[ego_name], friction, file)
    case = Case(
        case_id=case_id if case_id is not None else path.stem,
        ego=participants[ego_name],
        opponent=participants[opponent_name],
        mu=mu_value,
        obstructions=tuple(obstructions),
        source=file,
        attributes={
            "source_format": "openscenario",
            "ego_entity": ego_name,
            "opponent_entity": opponent_name,
            "mu_source": mu_source,
            "centre_rule": centre,
            **{key: value for role, name in (("ego", ego_name), ("opponent", opponent_name))
               for key, value in mass_attributes(role, bodies[name]).items()},
        },
    )
    return [case], []


def _scenario(path: Path) -> tuple[Element, Parameters, _Catalogs, dict[str, _Body]]:
    """The parsed root of a scenario file, its parameters and catalogs, and its entities by name."""
    root = parse_xml(path)
    check_scenario_root(root, str(path))
    params = Parameters(file=str(path)).declare(child(root, "ParameterDeclarations"))
    catalogs = _Catalogs.load(root, path.parent, params)
    entities = child(root, "Entities")
    bodies = {}
    for element in children(entities, "ScenarioObject") if entities is not None else []:
        name = _attribute(element, "name", params)
        if (body := _body(name, element, params, catalogs)) is not None:
            bodies[name] = body
    return root, params, catalogs, bodies


def road_friction(mu: float | None, ego: _Body, friction: float | None, file: str) -> tuple[float, str]:
    """The road friction [-] and where it came from: ``mu``, else the ego's
    ``FrictionCoefficient`` property, else the init ``RoadCondition``, else a dry road."""
    if mu is not None:
        return float(mu), "argument"
    if "FrictionCoefficient" in ego.properties:
        return _number(ego.properties["FrictionCoefficient"], f"FrictionCoefficient of {ego.name}", file), f"FrictionCoefficient of {ego.name}"
    if friction is not None:
        return friction, "RoadCondition frictionScaleFactor"
    return DRY_ROAD_MU, "assumed dry road"


def scenario_bodies(path: str | Path) -> tuple[dict[str, _Body], float | None]:
    """The entities of a scenario file (kind, footprint, axles, properties, mass) by name, and
    the init ``RoadCondition`` friction (None: none), without reading how they move."""
    root, params, _, bodies = _scenario(Path(path))
    actions = path_to(root, "Storyboard", "Init", "Actions")
    friction = None
    for scale in descendants(actions, "RoadCondition") if actions is not None else []:
        friction = _float_attribute(scale, "frictionScaleFactor", params)
    return bodies, friction


def mass_attributes(role: str, body: _Body) -> dict[str, Any]:
    """``<role>_mass_kg`` and ``<role>_mass_source`` of a case's attributes (none without a mass)."""
    if not math.isfinite(body.mass_kg):
        return {}
    return {f"{role}_mass_kg": body.mass_kg, f"{role}_mass_source": f"{body.name}: {body.mass_source}"}


def foreign_format_message(root: Element) -> str | None:
    """Why a file with this root is not a case precrash reads, for formats users bring (None: no idea)."""
    tag = local(root.tag)
    if tag.lower() == "commonroad":
        return (
            "a CommonRoad scenario, which precrash does not read: write the trajectories of its ego and dynamic obstacles "
            "(time, x, y, orientation, velocity per state) as trajectory tables (docs/data-formats.md)"
        )
    if tag == "OpenSCENARIO" and child(root, "ParameterValueDistribution") is not None:
        target = path_to(root, "ParameterValueDistribution", "ScenarioFile")
        named = f" ({target.get('filepath')})" if target is not None and target.get("filepath") else ""
        return (
            f"an OpenSCENARIO parameter-distribution file: it describes variations of the scenario it names{named}, not "
            "one crash; set the parameter values in that scenario and read it"
        )
    if tag == "OpenSCENARIO" and child(root, "Catalog") is not None:
        return "an OpenSCENARIO catalog file: read the scenario that references it"
    return None


def check_scenario_root(root: Element, file: str) -> None:
    """Raise a clear InputError unless ``root`` is an OpenSCENARIO scenario with a storyboard."""
    message = foreign_format_message(root)
    if message is not None:
        raise InputError(f"not a scenario precrash reads: {message}", file=file)
    if local(root.tag) != "OpenSCENARIO":
        raise InputError(f"not an OpenSCENARIO file (root element <{local(root.tag)}>)", file=file)


def _choose(selector: int | str, names: list[str], moving: list[str], role: str, file: str) -> str:
    if isinstance(selector, (int, np.integer)) and not isinstance(selector, bool):
        if not 1 <= selector <= len(names):
            raise InputError(f"there is no entity number {selector} for the {role} ({len(names)} entities)", file=file)
        name = names[selector - 1]
    else:
        name = str(selector)
        if name not in names:
            raise InputError(f"no entity {name!r} for the {role} (entities: {', '.join(names)})", file=file)
    if name not in moving:
        raise InputError(f"the {role} {name} follows no trajectory", file=file)
    return name


def _participant(body: _Body, follow: Element, start, params: Parameters, catalogs: _Catalogs, centre: str, window_s: float) -> Participant:
    t, pose = _polyline(body.name, follow, start, params, catalogs)
    dx, dy = body.offset(centre)
    x, y = body_to_world(pose[:, 0], pose[:, 1], pose[:, 2], dx, dy)
    v, a = _carried_series(body, "precrash.speed", t, params.file), _carried_series(body, "precrash.acceleration", t, params.file)
    if v is None or a is None:
        v, a = speed_and_acceleration(t, x, y, pose[:, 2], window_s)
    trajectory = Trajectory(t=t, x=x, y=y, psi=pose[:, 2], v=v, a=a)
    return Participant(kind=body.kind, length_m=body.length, width_m=body.width, trajectory=trajectory, wheelbase_m=body.wheelbase)


def _polygon_property(body: _Body, file: str) -> np.ndarray:
    """The exact polygon precrash's writer keeps in a static entity's ``polygon`` property."""
    text = body.properties["polygon"]
    try:
        values = np.array([float(v) for v in text.split()], dtype=np.float64)
    except ValueError:
        values = np.array([math.nan])
    if values.size < 6 or values.size % 2 or not np.isfinite(values).all() or np.abs(values).max() > MAX_COORDINATE_M:
        raise InputError(f"entity {body.name}: property polygon must be finite x y pairs (at least 3 vertices)", file=file)
    return values.reshape(-1, 2)


def _carried_series(body: _Body, name: str, t: np.ndarray, file: str) -> np.ndarray | None:
    """A per-vertex series precrash's writer keeps in an entity property (None when absent)."""
    text = body.properties.get(name)
    if text is None:
        return None
    try:
        values = np.array([float(v) for v in text.split()], dtype=np.float64)
    except ValueError:
        values = np.array([math.nan])
    if values.shape != t.shape or not np.isfinite(values).all() or np.abs(values).max(initial=0.0) > 1e3:
        raise InputError(f"entity {body.name}: property {name} must hold one finite value per trajectory vertex ({t.shape[0]})", file=file)
    return values


def _footprint(body: _Body, pose: tuple[float, float, float], centre: str) -> np.ndarray:
    """The rectangle a static entity covers, as an obstruction polygon."""
    x, y, h = pose
    dx, dy = body.offset(centre)
    cx, cy = body_to_world(x, y, h, dx, dy)
    return rectangle_corners(cx, cy, h, body.length, body.width)

