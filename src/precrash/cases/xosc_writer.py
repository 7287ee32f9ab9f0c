"""Cases as trajectory OpenSCENARIO XML files, written with ``scenariogeneration``.

:func:`write_xosc` writes one :class:`~precrash.cases.model.Case` as an OpenSCENARIO 1.x file
that :func:`~precrash.cases.openscenario.read_openscenario` reads back to the same
trajectories:

- entities ``Ego`` and ``Opponent``: a ``Vehicle`` (car, bicycle, motorbike, truck; other
  kinds as ``van``) or a ``Pedestrian``; the ego carries the road friction as its
  ``FrictionCoefficient`` property (the openPASS convention precrash reads);
- reference point as OpenSCENARIO means it: a vehicle's ``WorldPosition`` is its rear axle
  (``RearAxle positionX`` = 0, ``FrontAxle positionX`` = the wheelbase), taken half a wheelbase
  behind precrash's geometric centre (the axles are placed symmetrically about the centre;
  without a known wheelbase, 0.6 of the length), and the ``BoundingBox`` ``Center`` is
  relative to it (x = half the wheelbase), so the box lies exactly on precrash's footprint;
  a pedestrian's reference point is its centre (``Center`` x = 0). Read back, the centres
  are those of the case to one unit in the last place (:func:`reference_points`);
- motion: a ``TeleportAction`` to the first pose in the init and one
  ``FollowTrajectoryAction`` (absolute timing) with a ``Polyline`` of timed vertices
  (x, y, heading) per participant, in an ``Act`` whose start condition holds at simulation time
  0 (``SimulationTime >= 0``, no edge), so every participant moves from the first step;
- obstructions: one static ``MiscObject`` (category ``obstacle``) each, placed on the centre
  of its bounding rectangle; the polygon's vertices are kept exactly in its ``polygon``
  property (``x1 y1 x2 y2 ...``), which precrash reads instead of the rectangle;
- the case id is the description of the ``FileHeader``; the file name is a safe slug of it.

OpenSCENARIO has no per-vertex speed. Estimated from the positions when read back
(:mod:`~precrash.cases.kinematics`), the speeds of recorded cases differ by a few cm/s and their
accelerations by up to 1.4 m/s^2 at changes of acceleration, enough to move a stage's activation
by more than one step in 42 of 600 runs of a 100-case sample (none of its avoided flags;
``benchmarks/xosc_estimated_speeds.py``); so each participant also carries its speed and acceleration per
vertex in the properties ``precrash.speed`` and ``precrash.acceleration`` (space separated, one
value per vertex), which precrash reads instead of estimating. Other tools use the timed
positions.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from .model import Case, Participant

#: precrash kind -> OpenSCENARIO vehicleCategory.
VEHICLE_CATEGORIES = {"car": "car", "bicycle": "bicycle", "motorcycle": "motorbike", "truck": "truck", "other": "van"}
#: OpenSCENARIO minor version written (1.2 is read by every current tool; precrash reads 1.0 to 1.3).
OSC_MINOR_VERSION = 2
#: Name of the MiscObject property that carries an obstruction polygon.
POLYGON_PROPERTY = "polygon"
#: Entity properties that carry the speed [m/s] and acceleration [m/s^2] at each vertex.
SPEED_PROPERTY = "precrash.speed"
ACCELERATION_PROPERTY = "precrash.acceleration"
HEIGHTS_M = {"car": 1.5, "bicycle": 1.8, "motorcycle": 1.5, "pedestrian": 1.8, "truck": 3.5, "other": 2.0}


def safe_name(case_id: str) -> str:
    """A file-name-safe slug of a case id (letters, digits, ``-``, ``_``, ``.``; at most 80)."""
    slug = re.sub(r"[^A-Za-z0-9_.-]+", "_", case_id).strip("._") or "case"
    return slug[:80]


def _entity(xosc, name: str, participant: Participant, mu: float | None, mass_kg: float | None):
    entity = _body(xosc, name, participant, mass_kg)
    if mu is not None:
        entity.add_property("FrictionCoefficient", repr(float(mu)))
    tr = participant.trajectory
    entity.add_property(SPEED_PROPERTY, " ".join(repr(float(v)) for v in tr.v))
    entity.add_property(ACCELERATION_PROPERTY, " ".join(repr(float(a)) for a in tr.a))
    return entity


def wheelbase_m(participant: Participant) -> float:
    """The wheelbase written [m]: the participant's, else 0.6 of its length."""
    return participant.wheelbase_m if math.isfinite(participant.wheelbase_m) else 0.6 * participant.length_m


def centre_ahead_m(participant: Participant) -> float:
    """How far precrash's geometric centre lies ahead of the written reference point [m]: half
    the wheelbase for a vehicle (reference point the rear axle), 0 for a pedestrian."""
    return 0.0 if participant.kind == "pedestrian" else wheelbase_m(participant) / 2.0


def reference_points(x: np.ndarray, y: np.ndarray, psi: np.ndarray, ahead: float) -> tuple[np.ndarray, np.ndarray]:
    """The reference points [m] ``ahead`` metres behind the centres (x, y) [m] along ``psi`` [rad].

    Read back (the reference point plus the rotated box centre,
    :func:`~precrash.geometry.body_to_world`), 88 % of the default set's centre coordinates
    come back to the last bit and the others to one unit in the last place of the reference
    point (at most 1.4e-14 m): where the reference point lies a power of two further from 0
    than the centre, its floats are twice as far apart and no float gives the centre exactly.
    """
    psi = np.asarray(psi, dtype=np.float64)
    return np.asarray(x, dtype=np.float64) - np.cos(psi) * ahead, np.asarray(y, dtype=np.float64) - np.sin(psi) * ahead


def _body(xosc, name: str, participant: Participant, mass_kg: float | None):
    """The entity; its ``mass`` [kg] only when the case knows it (a pedestrian, whose mass the
    standard requires, gets 0: unknown). A vehicle's reference point is its rear axle; its box
    centre lies :func:`centre_ahead_m` ahead of it."""
    height = HEIGHTS_M.get(participant.kind, 1.5)
    box = xosc.BoundingBox(participant.width_m, participant.length_m, height, centre_ahead_m(participant), 0.0, height / 2.0)
    if participant.kind == "pedestrian":
        return xosc.Pedestrian(name, mass_kg if mass_kg is not None else 0, xosc.PedestrianCategory.pedestrian, box)
    category = getattr(xosc.VehicleCategory, VEHICLE_CATEGORIES.get(participant.kind, "van"))
    front = xosc.Axle(0.5, 0.6, max(participant.width_m - 0.2, 0.1), wheelbase_m(participant), 0.3)
    rear = xosc.Axle(0.0, 0.6, max(participant.width_m - 0.2, 0.1), 0.0, 0.3)
    return xosc.Vehicle(name, category, box, front, rear, 70.0, 10.0, 12.0, mass=mass_kg)


def reference_trajectory(participant: Participant) -> tuple[np.ndarray, np.ndarray]:
    """The written reference point's x and y [m] per sample (see :func:`reference_points`)."""
    tr = participant.trajectory
    return reference_points(tr.x, tr.y, tr.psi, centre_ahead_m(participant))


def _trajectory_action(xosc, name: str, participant: Participant):
    tr = participant.trajectory
    x, y = reference_trajectory(participant)
    positions = [xosc.WorldPosition(float(px), float(py), 0.0, float(h)) for px, py, h in zip(x, y, tr.psi)]
    trajectory = xosc.Trajectory(f"{name}_trajectory", False)
    trajectory.add_shape(xosc.Polyline([float(t) for t in tr.t], positions))
    return xosc.FollowTrajectoryAction(
        trajectory, xosc.FollowingMode.position, xosc.ReferenceContext.absolute, 1, 0
    )


def _obstruction(xosc, number: int, polygon: np.ndarray):
    """A static MiscObject on the polygon's bounding rectangle along its first edge, the polygon as a property."""
    edge = polygon[1] - polygon[0]
    heading = math.atan2(edge[1], edge[0])
    c, s = math.cos(heading), math.sin(heading)
    along = polygon @ np.array([c, s])
    across = polygon @ np.array([-s, c])
    length, width = float(np.ptp(along)), float(np.ptp(across))
    mid_along, mid_across = (along.max() + along.min()) / 2.0, (across.max() + across.min()) / 2.0
    cx, cy = mid_along * c - mid_across * s, mid_along * s + mid_across * c
    box = xosc.BoundingBox(max(width, 1e-3), max(length, 1e-3), 3.0, 0.0, 0.0, 1.5)
    misc = xosc.MiscObject(f"obstruction_{number}", 1000.0, xosc.MiscObjectCategory.obstacle, box)
    misc.add_property(POLYGON_PROPERTY, " ".join(repr(float(v)) for v in polygon.reshape(-1)))
    return misc, xosc.WorldPosition(float(cx), float(cy), 0.0, heading)


def write_xosc(case: Case, path: str | Path, *, description: str | None = None) -> Path:
    """Write ``case`` as a trajectory OpenSCENARIO file at ``path`` (see the module docstring)."""
    from scenariogeneration import xosc

    path = Path(path)
    entities = xosc.Entities()
    init = xosc.Init()
    story_board = xosc.StoryBoard(init, xosc.ValueTrigger("stop", 0, xosc.ConditionEdge.none, xosc.SimulationTimeCondition(_end_time(case) + 1.0, xosc.Rule.greaterThan), "stop"))
    act = xosc.Act("precrash_act", _at_start(xosc, "act_start"))
    for name, role, participant, mu in (("Ego", "ego", case.ego, case.mu), ("Opponent", "opponent", case.opponent, None)):
        mass = case.attributes.get(f"{role}_mass_kg")
        entities.add_scenario_object(name, _entity(xosc, name, participant, mu, float(mass) if mass is not None else None))
        x, y = reference_trajectory(participant)
        init.add_init_action(name, xosc.TeleportAction(xosc.WorldPosition(float(x[0]), float(y[0]), 0.0, float(participant.trajectory.psi[0]))))
        event = xosc.Event(f"{name}_event", xosc.Priority.override)
        event.add_action(f"{name}_follow", _trajectory_action(xosc, name, participant))
        event.add_trigger(_at_start(xosc, f"{name}_start"))
        maneuver = xosc.Maneuver(f"{name}_maneuver")
        maneuver.add_event(event)
        group = xosc.ManeuverGroup(f"{name}_group")
        group.add_actor(name)
        group.add_maneuver(maneuver)
        act.add_maneuver_group(group)
    story = xosc.Story("precrash_story")
    story.add_act(act)
    story_board.add_story(story)
    for number, polygon in enumerate(case.obstructions, start=1):
        misc, pose = _obstruction(xosc, number, np.asarray(polygon, dtype=np.float64))
        entities.add_scenario_object(f"obstruction_{number}", misc)
        init.add_init_action(f"obstruction_{number}", xosc.TeleportAction(pose))
    scenario = xosc.Scenario(
        description or case.case_id, "precrash", xosc.ParameterDeclarations(), entities, story_board,
        xosc.RoadNetwork(), xosc.Catalog(), osc_minor_version=OSC_MINOR_VERSION,
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    scenario.write_xml(str(path))
    return path


def _at_start(xosc, name: str):
    """A trigger that holds from simulation time 0 on (``SimulationTime >= 0``, no edge: a
    rising edge of ``> 0`` would fire one step late and leave the first step still)."""
    return xosc.ValueTrigger(name, 0, xosc.ConditionEdge.none, xosc.SimulationTimeCondition(0, xosc.Rule.greaterOrEqual))


def _end_time(case: Case) -> float:
    return float(max(case.ego.trajectory.t[-1], case.opponent.trajectory.t[-1]))
