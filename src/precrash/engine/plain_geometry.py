"""Plain-Python geometry of the reference engine (scalars, tuples, no NumPy).

The reference states overlap questions in configuration space: a polygon ``B`` displaced by
``c`` overlaps a polygon ``A`` exactly when ``c`` lies in the Minkowski difference
``M = A (+) (-B)``, a convex polygon for convex ``A`` and ``B``. A motion ``c(t)`` that is
polynomial in ``t`` (degree <= 2) first overlaps at the first ``t`` at which it enters ``M``,
which is 0 or a root of one of ``M``'s edge constraints. The kernel answers the same
questions with per-axis separating-axis intervals; tests hold the two equal.
"""

from __future__ import annotations

import math

Point = tuple[float, float]

#: Constraint slack [m] when testing candidate entry times of a motion (absorbs rounding at
#: roots). The static overlap test (the crash) has none.
ENTRY_TOLERANCE_M = 1e-9


def rectangle(cx: float, cy: float, psi: float, length: float, width: float) -> list[Point]:
    """Corners of a footprint rectangle around its centre, counter-clockwise."""
    c, s = math.cos(psi), math.sin(psi)
    hl, hw = length / 2.0, width / 2.0
    return [
        (cx + c * lx - s * ly, cy + s * lx + c * ly)
        for lx, ly in ((hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw))
    ]


def convex_hull(points: list[Point]) -> list[Point]:
    """Convex hull, counter-clockwise, without collinear points (monotone chain: the lower
    chain over the points sorted, then the upper one over them reversed)."""
    pts = sorted(set(points))
    if len(pts) <= 2:
        return pts
    return _left_turns(pts)[:-1] + _left_turns(pts[::-1])[:-1]


def _left_turns(pts: list[Point]) -> list[Point]:
    """The points kept by one chain of :func:`convex_hull`: the last kept point ``a`` is dropped
    while the turn ``o -> a -> p`` (``o`` the one before it, ``p`` the next point) is not to the
    left, cross product ``(a - o) x (p - o) <= 0``. Written out in the loop rather than as a
    function call: this runs in every step of every reference run."""
    kept: list[Point] = []
    for p in pts:
        while len(kept) >= 2:
            (ox, oy), (ax, ay) = kept[-2], kept[-1]
            turn = (ax - ox) * (p[1] - oy) - (ay - oy) * (p[0] - ox)
            if not turn <= 0.0:  # (a NaN turn keeps the point)
                break
            kept.pop()
        kept.append(p)
    return kept


def minkowski_difference(a: list[Point], b: list[Point]) -> list[Point]:
    """``A (+) (-B)``: the displacements of ``B`` at which it overlaps ``A``."""
    return convex_hull([(pa[0] - pb[0], pa[1] - pb[1]) for pa in a for pb in b])


def swept(polygon: list[Point], dx: float, dy: float) -> list[Point]:
    """Area covered by a convex polygon translated by (dx, dy): hull of start and end."""
    return convex_hull(polygon + [(x + dx, y + dy) for x, y in polygon])


def _constraints(hull: list[Point]) -> list[tuple[float, float, float]]:
    """Edges of a counter-clockwise convex polygon as half-planes n . p <= h (n outward, unit)."""
    out = []
    for i, (x0, y0) in enumerate(hull):
        x1, y1 = hull[(i + 1) % len(hull)]
        ex, ey = x1 - x0, y1 - y0
        norm = math.hypot(ex, ey)
        nx, ny = ey / norm, -ex / norm
        out.append((nx, ny, nx * x0 + ny * y0))
    return out


def contains(hull: list[Point], p: Point, slack_m: float = 0.0) -> bool:
    """Whether a point lies in a convex polygon (boundary included, grown by ``slack_m``)."""
    return all(nx * p[0] + ny * p[1] - h <= slack_m for nx, ny, h in _constraints(hull))


def overlap(a: list[Point], b: list[Point]) -> bool:
    """Whether two convex polygons overlap (touching counts, no tolerance: MODEL.md section 2).

    Polygons whose enclosing circles are more than :data:`APART_MARGIN_M` apart are apart
    without building their Minkowski difference (most steps of a run, far from the crash)."""
    (ax, ay), ra = _enclosing_circle(a)
    (bx, by), rb = _enclosing_circle(b)
    if math.hypot(ax - bx, ay - by) > ra + rb + APART_MARGIN_M:
        return False
    return contains(minkowski_difference(a, b), (0.0, 0.0))


#: Gap [m] between two enclosing circles beyond which :func:`overlap` calls the polygons apart
#: at once: a million times the rounding of the exact test at the distances of a scene.
APART_MARGIN_M = 1e-6


def _enclosing_circle(polygon: list[Point]) -> tuple[Point, float]:
    """A circle holding every vertex: centred on their mean, through the farthest one [m]."""
    n = len(polygon)
    cx, cy = sum(x for x, _ in polygon) / n, sum(y for _, y in polygon) / n
    return (cx, cy), max(math.hypot(x - cx, y - cy) for x, y in polygon)


def _roots(qa: float, qb: float, qc: float) -> list[float]:
    """Real roots of qa t^2 + qb t + qc, numerically stable.

    The plain formula ``(-qb +- sqrt(disc)) / 2 qa`` cancels when ``qa`` is tiny (a quadratic
    term that is 0 up to rounding): the small root loses every digit. The sign-aware form
    computes ``q = -(qb + sign(qb) sqrt(disc)) / 2`` without cancellation and takes the roots
    ``q / qa`` and ``qc / q`` (the citardauq form), so a nearly linear constraint gets its
    linear root ``-qc / qb`` to full precision and a far-away second root.
    """
    if qa == 0.0:
        return [] if qb == 0.0 else [-qc / qb]
    disc = qb * qb - 4.0 * qa * qc
    if disc < 0.0:
        return []
    q = -0.5 * (qb + math.copysign(math.sqrt(disc), qb))
    if q == 0.0:  # qb = 0 and qc = 0: a double root at 0
        return [0.0]
    return [q / qa, qc / q]


def first_entry(hull: list[Point], c1: Point, c2: Point = (0.0, 0.0), t_max: float = math.inf) -> float | None:
    """First t in [0, t_max] at which ``c(t) = c1 t + c2 t^2`` lies in the convex ``hull``.

    The set of such t is bounded by roots of the edge constraints, so the first entry is 0 or
    a root. Each candidate is tested with :data:`ENTRY_TOLERANCE_M` of slack (a root lands
    on its constraint only up to rounding), and so is the middle of every gap between
    consecutive candidates: an overlap that begins at a root which rounding put just outside
    is still found there, however short it lasts.
    """
    constraints = _constraints(hull)
    roots = {0.0}
    for nx, ny, h in constraints:
        for t in _roots(nx * c2[0] + ny * c2[1], nx * c1[0] + ny * c1[1], -h):
            if 0.0 < t <= t_max:
                roots.add(t)
    candidates = sorted(roots)
    if math.isfinite(t_max) and candidates[-1] < t_max:
        candidates.append(t_max)

    def inside(t: float) -> bool:
        px, py = c1[0] * t + c2[0] * t * t, c1[1] * t + c2[1] * t * t
        for nx, ny, h in constraints:
            if not nx * px + ny * py - h <= ENTRY_TOLERANCE_M:  # (NaN: outside)
                return False
        return True

    for j, t in enumerate(candidates):
        if inside(t):
            return t
        if j + 1 < len(candidates) and inside(0.5 * (t + candidates[j + 1])):
            return t
    return None


def _orientation(p: Point, q: Point, r: Point) -> float:
    return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])


def segments_intersect(p1: Point, p2: Point, q1: Point, q2: Point) -> bool:
    """Whether two closed segments share a point."""
    d1, d2 = _orientation(q1, q2, p1), _orientation(q1, q2, p2)
    d3, d4 = _orientation(p1, p2, q1), _orientation(p1, p2, q2)
    if ((d1 > 0 > d2) or (d1 < 0 < d2)) and ((d3 > 0 > d4) or (d3 < 0 < d4)):
        return True

    def on_segment(a: Point, b: Point, p: Point) -> bool:
        return min(a[0], b[0]) <= p[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= p[1] <= max(a[1], b[1])

    return (
        (d1 == 0 and on_segment(q1, q2, p1))
        or (d2 == 0 and on_segment(q1, q2, p2))
        or (d3 == 0 and on_segment(p1, p2, q1))
        or (d4 == 0 and on_segment(p1, p2, q2))
    )


def point_in_polygon(p: Point, polygon: list[Point]) -> bool:
    """Even-odd rule for a simple (possibly concave) polygon."""
    inside = False
    n = len(polygon)
    for i in range(n):
        (x0, y0), (x1, y1) = polygon[i], polygon[(i + 1) % n]
        if (y0 > p[1]) != (y1 > p[1]):
            x_cross = x0 + (p[1] - y0) * (x1 - x0) / (y1 - y0)
            if p[0] < x_cross:
                inside = not inside
    return inside


def sight_blocked(p: Point, q: Point, polygon: list[Point]) -> bool:
    """Whether the segment p-q meets the polygon (crosses an edge or lies inside it)."""
    n = len(polygon)
    for i in range(n):
        if segments_intersect(p, q, polygon[i], polygon[(i + 1) % n]):
            return True
    return point_in_polygon(p, polygon) or point_in_polygon(q, polygon)
