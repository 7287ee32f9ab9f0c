"""Geometry of both engines against shapely and brute-force sampling."""

import math

import numpy as np
import pytest
from shapely.geometry import LineString, Polygon

from precrash.engine import kernel
from precrash.engine import plain_geometry as geo
from precrash.geometry import rectangle_corners, rectangles_overlap


def random_rect(rng):
    return (rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-math.pi, math.pi), rng.uniform(0.5, 5), rng.uniform(0.4, 2.5))


def test_overlap_agrees_with_shapely():
    rng = np.random.default_rng(1)
    checked = 0
    for _ in range(2000):
        a, b = random_rect(rng), random_rect(rng)
        pa, pb = Polygon(geo.rectangle(*a)), Polygon(geo.rectangle(*b))
        if abs(pa.distance(pb)) < 1e-6 and pa.intersection(pb).area < 1e-6:
            continue  # touching within rounding: either answer is right
        truth = pa.intersects(pb)
        assert geo.overlap(geo.rectangle(*a), geo.rectangle(*b)) == truth
        ca, sa, cb, sb = math.cos(a[2]), math.sin(a[2]), math.cos(b[2]), math.sin(b[2])
        assert kernel._overlap(b[0] - a[0], b[1] - a[1], ca, sa, a[3] / 2, a[4] / 2, cb, sb, b[3] / 2, b[4] / 2) == truth
        assert bool(rectangles_overlap(rectangle_corners(*a), rectangle_corners(*b))) == truth
        checked += 1
    assert checked > 1900


def test_the_enclosing_circles_shortcut_gives_the_exact_answer():
    """overlap() calls polygons apart from their enclosing circles: never where the Minkowski
    test finds an overlap, also for footprints corner to corner at the circles' reach."""
    rng = np.random.default_rng(5)
    apart = 0
    for _ in range(3000):
        a, b = random_rect(rng), random_rect(rng)
        direction = rng.uniform(-math.pi, math.pi)
        reach = math.hypot(a[3], a[4]) / 2 + math.hypot(b[3], b[4]) / 2
        distance = reach * rng.choice([rng.uniform(0.0, 1.0), 1.0 + rng.uniform(-1e-6, 1e-6)])
        b = (a[0] + distance * math.cos(direction), a[1] + distance * math.sin(direction), *b[2:])
        pa, pb = geo.rectangle(*a), geo.rectangle(*b)
        exact = geo.contains(geo.minkowski_difference(pa, pb), (0.0, 0.0))
        assert geo.overlap(pa, pb) == exact
        apart += not exact
    # two similar rectangles touching corner to corner along their common diagonal: their
    # centres are exactly the circles' reach apart, and touching is an overlap
    a, b = (0.0, 0.0, 0.0, 4.0, 2.0), (3.0, 1.5, 0.0, 2.0, 1.0)
    assert math.hypot(3.0, 1.5) == pytest.approx(math.hypot(4.0, 2.0) / 2 + math.hypot(2.0, 1.0) / 2, rel=1e-15)
    assert geo.overlap(geo.rectangle(*a), geo.rectangle(*b))
    assert 100 < apart < 2900


def brute_force_entry(a, b, w, q, t_max, step=2e-4):
    """First sampled t at which b displaced by w t + q t^2 overlaps a.

    Only the samples at which the rectangles' circumscribed circles meet can overlap, so only
    those are tested (in order, a block at a time): the same first sample as testing them all.
    """
    t = np.arange(0.0, t_max + step, step)
    corners_a = rectangle_corners(*a)
    bx = b[0] + w[0] * t + q[0] * t * t
    by = b[1] + w[1] * t + q[1] * t * t
    reach = math.hypot(a[3], a[4]) / 2 + math.hypot(b[3], b[4]) / 2 + 1e-6  # (rounding: test more, never fewer)
    near = np.flatnonzero(np.hypot(bx - a[0], by - a[1]) <= reach)
    for block in np.array_split(near, max(1, len(near) // 500)):
        corners_b = rectangle_corners(bx[block], by[block], b[2], b[3], b[4])
        hits = np.flatnonzero(rectangles_overlap(corners_a[None], corners_b))
        if hits.size:
            return t[block[hits[0]]]
    return None


def test_linear_first_entry_against_sampling():
    rng = np.random.default_rng(2)
    found = 0
    for _ in range(300):
        a, b = random_rect(rng), random_rect(rng)
        b = (b[0] * 3, b[1] * 3) + b[2:]
        aim = rng.uniform(0.1, 1.0)  # mostly towards a, so that about half the draws meet
        w = ((a[0] - b[0]) * aim + rng.uniform(-3, 3), (a[1] - b[1]) * aim + rng.uniform(-3, 3))
        truth = brute_force_entry(a, b, w, (0.0, 0.0), 3.0)
        plain = geo.first_entry(geo.minkowski_difference(geo.rectangle(*a), geo.rectangle(*b)), w, t_max=3.0)
        ca, sa, cb, sb = math.cos(a[2]), math.sin(a[2]), math.cos(b[2]), math.sin(b[2])
        fast = kernel._linear_entry(b[0] - a[0], b[1] - a[1], w[0], w[1], ca, sa, a[3] / 2, a[4] / 2, cb, sb, b[3] / 2, b[4] / 2, 3.0)
        if truth is None:
            assert plain is None and fast == math.inf
        else:
            found += 1
            assert plain == pytest.approx(truth, abs=3e-4)
            assert fast == pytest.approx(plain, abs=1e-9)
    assert found > 100


def test_quadratic_hits_against_sampling():
    rng = np.random.default_rng(3)
    hits = misses = 0
    for _ in range(300):
        a, b = random_rect(rng), random_rect(rng)
        b = (b[0] * 3, b[1] * 3) + b[2:]
        w = (rng.uniform(-8, 8), rng.uniform(-8, 8))
        q = (rng.uniform(-3, 3), rng.uniform(-3, 3))
        truth = brute_force_entry(a, b, w, q, 3.0)
        if truth is not None and truth < 1e-3:
            continue
        plain = geo.first_entry(geo.minkowski_difference(geo.rectangle(*a), geo.rectangle(*b)), w, q, 3.0)
        ca, sa, cb, sb = math.cos(a[2]), math.sin(a[2]), math.cos(b[2]), math.sin(b[2])
        fast = kernel._quadratic_hits(b[0] - a[0], b[1] - a[1], w[0], w[1], q[0], q[1], ca, sa, a[3] / 2, a[4] / 2, cb, sb, b[3] / 2, b[4] / 2, 3.0)
        if truth is None:
            # a graze shorter than the sampling step may be missed by sampling only
            assert fast == (plain is not None)
            misses += 1
        else:
            hits += 1
            assert plain == pytest.approx(truth, abs=3e-4)
            assert fast
    assert hits > 30 and misses > 30


def random_polygon(rng):
    """A star-shaped simple polygon around a random centre."""
    n = rng.integers(3, 8)
    angles = np.sort(rng.uniform(0, 2 * math.pi, n))
    radii = rng.uniform(1, 6, n)
    cx, cy = rng.uniform(-10, 10, 2)
    return [(cx + r * math.cos(t), cy + r * math.sin(t)) for r, t in zip(radii, angles)]


def test_sight_blocked_agrees_with_shapely():
    rng = np.random.default_rng(4)
    blocked = clear = 0
    for _ in range(3000):
        polygon = random_polygon(rng)
        shape = Polygon(polygon)
        if not shape.is_valid:
            continue
        p, q = tuple(rng.uniform(-15, 15, 2)), tuple(rng.uniform(-15, 15, 2))
        segment = LineString([p, q])
        if segment.distance(shape.exterior) < 1e-7 and not segment.crosses(shape) and not shape.contains(segment):
            continue  # grazing a vertex within rounding
        truth = segment.intersects(shape)
        assert geo.sight_blocked(p, q, polygon) == truth
        verts = np.array(polygon)
        assert kernel._sight_blocked(p[0], p[1], q[0], q[1], verts, 0, len(polygon)) == truth
        blocked += truth
        clear += not truth
    assert blocked > 300 and clear > 300


def test_segment_inside_polygon_is_blocked():
    square = [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)]
    assert geo.sight_blocked((2.0, 2.0), (3.0, 3.0), square)
    assert kernel._sight_blocked(2.0, 2.0, 3.0, 3.0, np.array(square), 0, 4)


def test_body_frame_round_trip_and_centre_line_points():
    from precrash.geometry import body_to_world, centre_line_points, world_to_body

    pose = (3.0, -1.0, 2.2)
    x, y = body_to_world(*pose, 1.5, -0.4)
    np.testing.assert_allclose(world_to_body((x, y), pose), [1.5, -0.4], atol=1e-12)
    mount = centre_line_points(3.0, -1.0, 2.2, 4.0, 0.25)  # 0.25 m behind the front of a 4 m body
    np.testing.assert_allclose(mount, body_to_world(*pose, 1.75, 0.0), atol=1e-12)


def test_sensor_cone_edges_and_wrapped_angles():
    from precrash.geometry import in_sensor_cone, wrap_angle

    mount = np.zeros((4, 2))
    targets = np.array([[10.0, 0.0], [10.0, 10.0 * np.tan(np.radians(59.0))], [10.0, 10.0 * np.tan(np.radians(61.0))], [0.0, 0.0]])
    np.testing.assert_array_equal(in_sensor_cone(mount, targets, np.zeros(4), 120.0, 30.0), [True, True, False, True])
    assert not in_sensor_cone(mount[:1], np.array([[31.0, 0.0]]), np.zeros(1), 120.0, 30.0)[0]  # out of range
    assert wrap_angle(3.0 * np.pi / 2.0) == pytest.approx(-np.pi / 2.0)
    np.testing.assert_allclose(wrap_angle(np.array([-3.0 * np.pi / 2.0, 0.1])), [np.pi / 2.0, 0.1])
