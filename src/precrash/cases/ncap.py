"""The Euro NCAP junction and crossing test points as built-in cases (source ``ncap:...``).

``ncap_cases("2026")`` builds every junction/crossing test point of Euro NCAP's Crash
Avoidance - Frontal Collisions protocol v1.1 (2026); ``"2023"`` those of the AEB Car-to-Car
test protocol v4.3.1 (2023). A spec narrows the set: ``"2026/CCCscp"``,
``"2026/CCCscp/StandardRange"``, ``"2023/CCFtap"``. The cases are built from the protocols'
facts (speeds, paths, impact points, target sizes, parked vehicles, see :mod:`.ncap_layout`),
not read from files; each ends at its first contact, like every precrash case.

Vocabulary (Euro NCAP): VUT the vehicle under test (precrash's ego), GVT the Global Vehicle
Target, EBT the bicycle target, EMT the motorcycle target; a *test point* is one cell of a
protocol's test matrix (with the side the target comes from where the protocol has two).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ..errors import InputError
from .builders import lay_on_grid
from .caseset import DEFAULT_DT_S
from .model import Case
from .ncap_layout import (
    BICYCLE_SPEED_KMH,
    TARGET_KIND,
    TARGETS,
    VUT,
    Layout,
    bicycle_layout,
    crossing_layout,
    turn_layout,
)
from .ncap_motion import CONTROL_POINTS, Body, TurnGeometry

#: The protocols, by the year of their implementation.
PROTOCOLS: dict[str, str] = {
    "2023": "Euro NCAP AEB Car-to-Car test protocol v4.3.1 (2023)",
    "2026": "Euro NCAP Crash Avoidance - Frontal Collisions protocol v1.1 (2026)",
}
RANGES: tuple[str, ...] = ("StandardRange", "ExtendedRange")
#: Seconds of recording before the first contact.
DEFAULT_DURATION_S = 8.0
#: Road friction of the test track [-] (the protocols ask for a dry surface, peak braking
#: coefficient at least 0.9).
DEFAULT_MU = 1.0

#: CCFtap/CMFtap turn paths by VUT speed [km/h]: R1, R2 [m], alpha, beta [deg] (protocol table;
#: 25 km/h uses the 20 km/h path, as Vector's 2026 variation files do).
TURN_PATHS: dict[float, TurnGeometry] = {
    10.0: TurnGeometry(1500.0, 9.0, 20.62, 48.76),
    15.0: TurnGeometry(1500.0, 11.75, 20.93, 48.14),
    20.0: TurnGeometry(1500.0, 14.75, 21.79, 46.42),
    25.0: TurnGeometry(1500.0, 14.75, 21.79, 46.42),
}

_CROSSING_2023 = [(e, t) for e in (20, 30, 40, 50, 60) for t in (20, 30, 40, 50, 60)]
_CROSSING_2026_EXTENDED = [(20, 70), (20, 80), (30, 70), (30, 80), (70, 20), (70, 30), (80, 20), (80, 30)]
_TURN_STANDARD = [(e, t) for e in (10, 15, 20) for t in (30, 45, 60)]
_TURN_2026_EXTENDED = [(10, 80), (15, 80), (20, 80), (25, 30), (25, 45), (25, 60), (25, 80)]
_BICYCLE_VUT = (10, 20, 30, 40, 50, 60)


@dataclass(frozen=True)
class Family:
    """One test (CCCscp, CCFtap, ...) of one protocol and its test matrix.

    ``points`` maps a range name ('' where the protocol has none) to the (VUT speed, target
    speed or impact location) pairs; ``kind`` is 'crossing', 'turn' or 'bicycle'.
    """

    name: str
    kind: str
    target: str
    points: dict[str, Sequence[tuple[float, float]]]
    parked_in: tuple[str, ...] = ()  # ranges whose test points have parked vehicles


FAMILIES: dict[str, dict[str, Family]] = {
    "2023": {
        "CCCscp": Family("CCCscp", "crossing", "GVT", {"": _CROSSING_2023}),
        "CCFtap": Family("CCFtap", "turn", "GVT", {"": _TURN_STANDARD}),
    },
    "2026": {
        "CCCscp": Family("CCCscp", "crossing", "GVT", {"StandardRange": _CROSSING_2023, "ExtendedRange": _CROSSING_2026_EXTENDED}, ("StandardRange",)),
        "CMCscp": Family("CMCscp", "crossing", "EMT", {"StandardRange": _CROSSING_2023, "ExtendedRange": _CROSSING_2026_EXTENDED}, ("StandardRange",)),
        "CCFtap": Family("CCFtap", "turn", "GVT", {"StandardRange": _TURN_STANDARD, "ExtendedRange": _TURN_2026_EXTENDED}),
        "CMFtap": Family("CMFtap", "turn", "EMT", {"StandardRange": _TURN_STANDARD, "ExtendedRange": _TURN_2026_EXTENDED}),
        "CBNA": Family("CBNA", "bicycle", "EBT", {"StandardRange": [(v, il) for v in _BICYCLE_VUT for il in (50, 75)],
                                                  "ExtendedRange": [(v, il) for v in _BICYCLE_VUT for il in (10, 25, 90)]}, RANGES),
        "CBNAO": Family("CBNAO", "bicycle", "EBT", {"StandardRange": [(v, il) for v in _BICYCLE_VUT for il in (50, 75)],
                                                    "ExtendedRange": [(v, il) for v in _BICYCLE_VUT for il in (10, 25, 90)]}, RANGES),
        "CBFA": Family("CBFA", "bicycle", "EBT", {"StandardRange": [(v, il) for v in _BICYCLE_VUT for il in (25, 50)],
                                                  "ExtendedRange": [(v, il) for v in _BICYCLE_VUT for il in (10, 75, 90)]}, RANGES),
    },
}


@dataclass(frozen=True)
class Selection:
    """A parsed spec: protocol, families, ranges."""

    protocol: str
    families: tuple[str, ...]
    ranges: tuple[str, ...] | None  # None: every range


def parse_spec(spec: str) -> Selection:
    """``"2026"``, ``"2026/CCCscp"``, ``"2026/CCCscp/StandardRange"`` (or ``/Standard``), ``"2026/ExtendedRange"``."""
    parts = [part for part in str(spec).strip().strip("/").split("/") if part]
    where = f" (ncap:{spec})"  # a spec names a protocol and a family, not a file: named after the message
    if not parts or parts[0] not in FAMILIES:
        raise InputError(f"unknown Euro NCAP protocol {parts[0] if parts else spec!r} (known: {', '.join(FAMILIES)}){where}")
    protocol, rest = parts[0], parts[1:]
    known = FAMILIES[protocol]
    by_lower = {name.lower(): name for name in known}
    families = tuple(known)
    ranges = None
    for part in rest:
        if part.lower() in by_lower:
            families = (by_lower[part.lower()],)
        elif part.lower() in {r.lower() for r in RANGES} | {r.lower().removesuffix("range") for r in RANGES}:
            if protocol == "2023":
                raise InputError(f"the Euro NCAP {protocol} protocol has no {part}: its test points have no ranges{where}")
            ranges = tuple(r for r in RANGES if part.lower() in (r.lower(), r.lower().removesuffix("range")))
        else:
            elsewhere = [p for p, names in FAMILIES.items() if part.lower() in {n.lower() for n in names}]
            what = (f"has no family {part} (a family of the {' and '.join(elsewhere)} protocol)" if elsewhere
                    else f"has no family or range {part!r}")
            ranges_known = "" if protocol == "2023" else f"; its ranges are {', '.join(RANGES)}"
            raise InputError(f"the Euro NCAP {protocol} protocol {what}: its families are {', '.join(known)}{ranges_known}{where}")
    return Selection(protocol, families, ranges)


def ncap_cases(
    spec: str = "2026",
    *,
    vut: Body = VUT,
    control_point: str = "front_axle",
    duration_s: float = DEFAULT_DURATION_S,
    mu: float = DEFAULT_MU,
    dt: float = DEFAULT_DT_S,
) -> list[Case]:
    """The test points of ``spec`` as cases (see the module docstring).

    Args:
        spec: protocol year, optionally with a family and a range (``"2026/CCCscp/StandardRange"``).
        vut: the VUT's footprint, wheelbase and centre (default: a compact MPV, 4.36 m x 1.82 m).
        control_point: the VUT's point that follows the CCFtap/CMFtap turn path: the protocol's
            ``"front_axle"``, or ``"rear_axle"`` as OpenSCENARIO players (esmini) render it.
        duration_s: recording before the first contact [s].
        mu: road friction [-].
        dt: grid step [s].
    """
    if control_point not in CONTROL_POINTS:
        raise InputError(f"unknown control point {control_point!r} (known: {', '.join(CONTROL_POINTS)})")
    selection = parse_spec(spec)
    cases = []
    for name in selection.families:
        family = FAMILIES[selection.protocol][name]
        for range_name, points in family.points.items():
            if selection.ranges is not None and range_name not in selection.ranges:
                continue
            for point in points:
                for side in ("near", "far") if family.kind == "crossing" else ("",):
                    cases.append(_test_point(selection.protocol, family, range_name, point, side, vut, control_point, duration_s, mu, dt))
    return cases


def point_id(protocol: str, family: str, vut_kmh: float, second: float, side: str = "") -> str:
    """``2026-CCCscp-far-20-30`` (VUT and target speed), ``2026-CBNA-30-IL50`` (impact location)."""
    parts = [protocol, family] + ([side] if side else [])
    tail = f"IL{second:g}" if family in ("CBNA", "CBNAO", "CBFA") else f"{second:g}"
    return "-".join(parts + [f"{vut_kmh:g}", tail])


def _test_point(protocol: str, family: Family, range_name: str, point, side: str, vut: Body, control_point: str,
                duration_s: float, mu: float, dt: float) -> Case:
    vut_kmh, second = float(point[0]), float(point[1])
    parked = range_name in family.parked_in
    attributes = {
        "protocol": protocol,
        "protocol_document": PROTOCOLS[protocol],
        "family": family.name,
        "range": range_name.replace("Range", "") if range_name else "",
        "side": side,
        "target": family.target,
        "vut_speed_kmh": vut_kmh,
        "obstructed": parked,
    }
    if family.kind == "crossing":
        layout: Layout = crossing_layout(vut, family.target, side, vut_kmh, second, parked=parked, duration_s=duration_s)
        impact = "VUT front centre at 25 % of the GVT's length" if family.target == "GVT" else "EMT front at 10 % of the VUT's length"
        attributes.update(target_speed_kmh=second, impact_location=impact, crash_type="straight_crossing")
    elif family.kind == "turn":
        layout = turn_layout(vut, family.target, TURN_PATHS[vut_kmh], vut_kmh, second, control_point=control_point, duration_s=duration_s)
        attributes.update(target_speed_kmh=second, impact_location="turn across path", crash_type="turn_across_path",
                          control_point=control_point)
    else:
        layout = bicycle_layout(vut, family.name, vut_kmh, second, duration_s=duration_s)
        attributes.update(target_speed_kmh=BICYCLE_SPEED_KMH[family.name], impact_location_pct=second,
                          impact_location=f"{second:g} % of the VUT's width", crash_type="straight_crossing")
    variant = [f"{side} side" if side else "", f"{attributes['range']} Range" if range_name else "", "obstructed" if parked else ""]
    attributes["variant"] = ", ".join(part for part in variant if part)
    case_id = point_id(protocol, family.name, vut_kmh, second, side)
    attributes["test_point"] = case_id
    target = TARGETS[layout.target]
    return lay_on_grid(
        case_id,
        layout.vut_motion,
        layout.target_motion,
        ego_size_m=vut.size_m,
        opp_size_m=target.size_m,
        opp_kind=TARGET_KIND[layout.target],
        duration_s=duration_s,
        dt=dt,
        ego_wheelbase_m=vut.wheelbase_m,
        mu=mu,
        obstructions=layout.obstructions,
        source=f"ncap:{protocol}/{family.name}",
        attributes=attributes,
    )


def family_names(protocol: str) -> list[str]:
    """The families of a protocol, in matrix order."""
    return list(FAMILIES[protocol])


__all__ = ["FAMILIES", "PROTOCOLS", "RANGES", "TURN_PATHS", "ncap_cases", "parse_spec", "point_id", "family_names"]
