"""The loading path's compiled and vectorised parts against the plain NumPy/shapely code they
replaced, bit for bit: np.interp and geometry.unwrap, the paper filter's faces (per-pair
shapely intersection), the probe poses past the first touch, and the obstructions' shapely
checks."""

from __future__ import annotations

import math

import numpy as np
import pytest
from shapely.geometry import Polygon

from factories import varied_cases
from precrash.cases import filters as F
from precrash.cases.caseset import _interp_track, resample_case
from precrash.cases.model import obstruction_shapes
from precrash.cases.sources import default_cases
from precrash.geometry import rectangle_corners, unwrap, world_to_body


def _recording(rng):
    """Times (strictly increasing, on grids or not) and five columns of random values."""
    m = int(rng.choice([2, 3, 5, 20, 100, 1000]))
    how = rng.integers(4)
    if how == 0:
        t = float(rng.choice([0.1, 0.01, 0.001])) * np.arange(m) + float(rng.choice([0.0, 0.05, -3.0]))
    elif how == 1:
        gaps = rng.exponential(0.05, m) + rng.choice([0.0, 1e-12], m)
        t = np.cumsum(np.maximum(gaps, 1e-15)) + rng.uniform(-5, 5)
    elif how == 2:
        t = 1e6 + 0.04 * np.arange(m)
    else:
        t = np.unique(np.concatenate([[0.0, 1.0], rng.uniform(0, 30, m)]))
    m = t.shape[0]
    scale = float(rng.choice([1.0, 1e3, 1e7, 1e-6]))
    columns = [np.cumsum(rng.normal(0, 1, m)) * scale for _ in range(5)]
    columns[2] = rng.uniform(-np.pi, np.pi, m) if rng.random() < 0.5 else np.cumsum(rng.normal(0, 0.5, m))
    if rng.random() < 0.3:  # repeated values and signed zeros
        for column in columns:
            column[rng.integers(m, size=m // 3 + 1)] = rng.choice([0.0, -0.0, 5.0])
    return t, columns


def _grid(rng, t):
    dt = float(rng.choice([0.01, 0.02, 0.005, 0.0123]))
    t0 = float(t[0]) + float(rng.choice([0.0, 0.0, -0.5, 0.013]))
    t_end = float(t[-1]) + float(rng.choice([0.0, 0.0, 0.2, -0.05]))
    n = max(int(np.floor((t_end - t0) / dt + 1e-6)) + 1, 1)
    return t0 + dt * np.arange(n)


def test_compiled_interpolation_is_np_interp_bit_for_bit():
    rng = np.random.default_rng(1)
    for _ in range(1500):
        t, (x, y, psi, v, a) = _recording(rng)
        grid = _grid(rng, t)
        plain, out = _interp_track(grid, t, x, y, psi, v, a)
        assert plain
        expected = [np.interp(grid, t, column) for column in (x, y, unwrap(psi), v, a)]
        assert all(row.tobytes() == e.tobytes() for row, e in zip(out, expected))


def test_recordings_the_compiled_pass_declines_are_left_to_np_interp():
    t = np.array([0.0, 0.1, 0.1, 0.3])
    assert not _interp_track(np.arange(3) * 0.1, t, t, t, t, t, t)[0]
    t = np.array([0.0, 0.1, 0.2])
    assert not _interp_track(np.arange(3) * 0.1, t, t, t * np.nan, t, t, t)[0]
    assert not _interp_track(np.arange(3) * 0.1, t, t, t[:2], t, t, t)[0]  # a short column: np.interp's error


def _old_faces(poses, sizes):
    """The faces as one pair at a time found them (shapely, then a loop over the segments)."""
    rectangles = [Polygon(rectangle_corners(*pose, *size)) for pose, size in zip(poses, sizes)]
    overlap = rectangles[0].intersection(rectangles[1])
    if overlap.geom_type != "Polygon" or overlap.is_empty:
        overlap = overlap.convex_hull
    coords = np.asarray(overlap.exterior.coords if overlap.geom_type == "Polygon" else overlap.coords)
    share = [dict.fromkeys(F.FACES, 0.0) for _ in poses]
    for start, end in zip(coords[:-1], coords[1:]):
        middle, length = (start + end) / 2.0, float(np.hypot(*(end - start)))
        for body, (pose, size) in enumerate(zip(poses, sizes)):
            local = world_to_body(middle, pose)
            half_l, half_w = size[0] / 2.0, size[1] / 2.0
            gaps = {"front": half_l - local[0], "rear": half_l + local[0], "left": half_w - local[1], "right": half_w + local[1]}
            face = min(gaps, key=lambda name: abs(gaps[name]))
            if abs(gaps[face]) <= F._ON_FACE_M:
                share[body][face] += length
    return tuple(max(faces, key=lambda face: faces[face]) for faces in share)


def _pairs(rng, n):
    """Random footprint pairs that overlap, and axis-aligned ones (dyadic numbers) that touch
    exactly face to face or corner to corner, coincide or overlap by a dyadic depth."""
    for _ in range(n):
        if rng.random() < 0.5:
            sizes = ((float(rng.uniform(0.3, 12)), float(rng.uniform(0.3, 3))), (float(rng.uniform(0.3, 12)), float(rng.uniform(0.3, 3))))
            ego = np.array([rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(-4, 4)]) + [float(rng.choice([0.0, 1e5, 1e7])), 0.0, 0.0]
            opp = ego + [rng.uniform(-2.5, 2.5), rng.uniform(-2.5, 2.5), rng.uniform(-4, 4)]
        else:
            (el, ew), (ol, ow) = sizes = tuple((float(rng.integers(1, 40)) / 4, float(rng.integers(1, 12)) / 4) for _ in range(2))
            turn = [0.0, math.pi / 2, math.pi, -math.pi / 2]
            ego = np.array([float(rng.integers(-20, 20)) / 4, float(rng.integers(-20, 20)) / 4, float(rng.choice(turn))])
            side, mode = float(rng.choice([-1.0, 1.0])), rng.integers(4)
            if mode == 0:
                offset = [side * (el + ol) / 2, float(rng.integers(-4, 4)) / 4]
            elif mode == 1:
                offset = [side * (el + ol) / 2, side * (ew + ow) / 2]
            elif mode == 2:
                offset, sizes = [0.0, 0.0], ((el, ew), (el, ew))
            else:
                offset = [side * ((el + ol) / 2 - float(rng.integers(0, 4)) / 8), float(rng.integers(-4, 4)) / 4]
            opp = np.array([ego[0] + offset[0], ego[1] + offset[1], float(rng.choice(turn)) if mode != 2 else ego[2]])
        yield (ego, opp), sizes


def test_faces_of_many_pairs_are_those_of_one_pair_at_a_time():
    rng = np.random.default_rng(2)
    pairs, old = [], []
    for poses, sizes in _pairs(rng, 4000):
        try:
            old.append(_old_faces(poses, sizes))
        except NotImplementedError:  # apart: no overlap (below)
            continue
        pairs.append((poses, sizes))
    assert len(pairs) > 2000
    assert F._faces_of([poses for poses, _ in pairs], [sizes for _, sizes in pairs]) == old
    assert len(set(old)) >= 8  # every kind of outcome, touching ones among them


def test_faces_of_apart_footprints_fail_as_before():
    apart = ((np.array([0.0, 0.0, 0.0]), np.array([10.0, 0.0, 0.0])), ((4.0, 2.0), (4.0, 2.0)))
    with pytest.raises(NotImplementedError) as old:
        _old_faces(*apart)
    with pytest.raises(NotImplementedError) as new:
        F._faces_of([apart[0]], [apart[1]])
    assert str(old.value) == str(new.value)


def _old_probe(ego_track, opp_track, k, sizes):
    """The probe poses as NumPy found them, one small array at a time."""
    ego_before, ego_now = F._pose(ego_track, k, 0.0), F._pose(ego_track, k)
    opp_before, opp_now = F._pose(opp_track, k, 0.0), F._pose(opp_track, k)
    (el, ew), (ol, ow) = sizes
    _, high = F._touch_bracket(ego_before, ego_now, opp_before, opp_now, float(el), float(ew), float(ol), float(ow), F._TOUCH_ITERATIONS)
    step = (ego_now - ego_before)[:2] - (opp_now - opp_before)[:2]
    fraction = min(1.0, high + F._PROBE_DEPTH_M / max(float(np.hypot(*step)), 1e-12))
    return F._pose(ego_track, k, fraction), F._pose(opp_track, k, fraction)


def test_compiled_probe_poses_are_the_numpy_ones():
    checked = 0
    for case in default_cases()[:300] + varied_cases(300, seed=3):
        sample = resample_case(case)
        if not sample.contact:
            continue
        old = np.array(_old_probe(sample.ego, sample.opp, sample.contact, F._sizes(case)))
        assert np.array(F._probe_poses(sample.ego, sample.opp, sample.contact, F._sizes(case))).tobytes() == old.tobytes()
        checked += 1
    assert checked > 300


def test_obstruction_shapes_are_shapely_one_polygon_at_a_time():
    rng = np.random.default_rng(0)
    polygons = []
    for _ in range(600):  # collinear, repeated points, lattice (touching edges), far, bow ties
        p = rng.normal(0, 10, (int(rng.integers(3, 9)), 2))
        how = rng.integers(6)
        if how == 0:
            p[:, 1] = 2 * p[:, 0] + 1
        elif how == 1:
            p[1] = p[0]
        elif how == 2:
            p = np.round(p)
        elif how == 3:
            p = p * 1e6
        elif how == 4:
            p[-1] = p[1]
        polygons.append(p)
    base = default_cases()[0]
    cases = [base.replace(case_id=f"p{i}", obstructions=tuple(polygons[i : i + 3])) for i in range(0, len(polygons), 3)]
    shapes = [s for per_case in obstruction_shapes(cases) for s in per_case]
    found = [(Polygon(p).convex_hull.area, Polygon(p).is_valid) for case in cases for p in case.obstructions]
    near = [bool((np.abs(p) <= 1e7).all()) for case in cases for p in case.obstructions]
    assert [s is not None for s in shapes] == near  # the far ones are rejected before shapely is asked
    assert [s for s, ok in zip(shapes, near) if ok] == [f for f, ok in zip(found, near) if ok]
    assert {valid for (_, valid), ok in zip(found, near) if ok} == {True, False}
