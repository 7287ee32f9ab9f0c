"""Plane geometry shared by the case layer, the analysis and the reports (not the engines).

Headings (unit vectors, wrapping), footprint rectangles (corners, overlap, first overlap of two
tracks) and the onboard sensor's points (mount point, the opponent's point of recognition).
Units: metres and radians.

The engine does not use this module: its oracle (``engine/reference.py``) and its kernel
(``engine/kernel.py``) state their geometry on their own, so that tests comparing them test
the geometry too.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np


def unit(psi: float) -> np.ndarray:
    """Unit vector (2,) of heading ``psi`` [rad]."""
    return np.array([math.cos(psi), math.sin(psi)])


def left_normal(psi: float) -> np.ndarray:
    """Unit normal (2,) to the left of heading ``psi`` [rad]."""
    return np.array([-math.sin(psi), math.cos(psi)])


def wrap_angle(angle):
    """Angle [rad] wrapped to (-pi, pi]: a float for a number, an array for an array."""
    if np.ndim(angle) == 0:
        return math.atan2(math.sin(angle), math.cos(angle))
    angle = np.asarray(angle)
    return np.arctan2(np.sin(angle), np.cos(angle))


def unwrap(psi: np.ndarray) -> np.ndarray:
    """Headings (n,) [rad] without jumps of 2 pi between consecutive samples (a copy)."""
    turns = np.rint(np.diff(psi) / (2.0 * np.pi))
    if not turns.any():
        return psi.copy()
    return psi - 2.0 * np.pi * np.concatenate([[0.0], np.cumsum(turns)])


def body_to_world(x, y, psi, forward, left) -> tuple[np.ndarray, np.ndarray]:
    """World coordinates [m] of the point ``forward`` metres ahead of and ``left`` metres left
    of a body at (x, y) with heading ``psi`` [rad]; all arguments broadcast."""
    c, s = np.cos(psi), np.sin(psi)
    return x + c * forward - s * left, y + s * forward + c * left


def world_to_body(point, pose) -> np.ndarray:
    """(forward, left) [m] of a world ``point`` (2,) in the frame of the body at ``pose``
    (x [m], y [m], psi [rad]): the inverse of :func:`body_to_world`."""
    x, y, psi = pose
    c, s = np.cos(psi), np.sin(psi)
    dx, dy = point[0] - x, point[1] - y
    return np.array([c * dx + s * dy, -s * dx + c * dy])


def headings(psi) -> np.ndarray:
    """Unit vectors (..., 2) of the headings ``psi`` [rad] (array)."""
    psi = np.asarray(psi)
    return np.stack([np.cos(psi), np.sin(psi)], axis=-1)



def centre_line_points(x, y, psi, length_m: float, behind_front_m) -> np.ndarray:
    """Points (..., 2) on footprints' centre lines ``behind_front_m`` [m] behind their fronts.

    ``x``, ``y`` [m] are the footprints' centres, ``psi`` [rad] their headings and
    ``length_m`` their length: the onboard sensor's mount point (``onboard_mount_m`` behind
    the ego's front), the opponent's point of recognition (``onboard_recognition_frac`` of its
    length behind its front), the V2X antennas (MODEL.md section 3).
    """
    centre = np.stack([np.asarray(x), np.asarray(y)], axis=-1)
    return centre + (length_m / 2.0 - behind_front_m) * headings(psi)


def in_sensor_cone(mount: np.ndarray, target: np.ndarray, psi, fov_deg: float, range_m: float) -> np.ndarray:
    """Whether each ``target`` point (..., 2) lies in the cone of a sensor at ``mount`` looking
    along ``psi`` [rad]: total opening ``fov_deg`` [deg], reach ``range_m`` [m] (a target on
    the mount point counts as inside, as in the engines)."""
    sight = np.asarray(target) - np.asarray(mount)
    distance = np.hypot(sight[..., 0], sight[..., 1])
    with np.errstate(invalid="ignore", divide="ignore"):
        cosine = np.where(distance > 0.0, np.sum(sight * headings(psi), axis=-1) / distance, 1.0)
    return (distance <= range_m) & (cosine >= math.cos(math.radians(fov_deg) / 2.0))


def rectangle_corners(x, y, psi, length, width) -> np.ndarray:
    """Corners of footprint rectangles around their geometric centre.

    All arguments broadcast together; the result has shape ``broadcast + (4, 2)`` with the
    corners in the order front-left, rear-left, rear-right, front-right (counter-clockwise).
    """
    x, y, psi, length, width = np.broadcast_arrays(*map(np.asarray, (x, y, psi, length, width)))
    return turned_rectangle_corners(x, y, np.cos(psi), np.sin(psi), length, width)


def turned_rectangle_corners(x, y, cos, sin, length, width) -> np.ndarray:
    """:func:`rectangle_corners` of rectangles given the cosine and sine of their headings
    instead of the headings: arrays of one shape, the result that shape + (4, 2)."""
    half_l, half_w = length / 2.0, width / 2.0
    signs = np.array([(1, 1), (-1, 1), (-1, -1), (1, -1)], dtype=np.float64)
    local_x = signs[:, 0] * half_l[..., None]
    local_y = signs[:, 1] * half_w[..., None]
    world_x = x[..., None] + cos[..., None] * local_x - sin[..., None] * local_y
    world_y = y[..., None] + sin[..., None] * local_x + cos[..., None] * local_y
    return np.stack([world_x, world_y], axis=-1)


def rectangles_overlap(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Separating-axis test of rectangles given by corners ``(..., 4, 2)``; touching counts."""
    overlap = np.ones(np.broadcast_shapes(a.shape[:-2], b.shape[:-2]), dtype=bool)
    for rect in (a, b):
        for edge in (0, 1):
            axis = rect[..., edge + 1, :] - rect[..., edge, :]
            normal = np.stack([-axis[..., 1], axis[..., 0]], axis=-1)[..., None, :]
            proj_a = np.sum(a * normal, axis=-1)
            proj_b = np.sum(b * normal, axis=-1)
            separated = (proj_a.max(axis=-1) < proj_b.min(axis=-1)) | (proj_b.max(axis=-1) < proj_a.min(axis=-1))
            overlap &= ~separated
    return overlap


def translation_overlap_interval(a: np.ndarray, b: np.ndarray, w) -> tuple[float, float] | None:
    """Times t at which rectangle ``b + w t`` overlaps the fixed rectangle ``a``.

    ``a`` and ``b`` are (4, 2) corner arrays, ``w`` the velocity of ``b`` relative to ``a``.
    For convex polygons under translation the overlap set is one closed interval
    ``(t_enter, t_exit)`` (possibly unbounded); None when they never overlap.
    """
    w = np.asarray(w, dtype=np.float64)
    t_enter, t_exit = -np.inf, np.inf
    for rect in (a, b):
        for edge in (0, 1):
            axis = rect[edge + 1] - rect[edge]
            normal = np.array([-axis[1], axis[0]]) / np.hypot(axis[0], axis[1])
            pa, pb = a @ normal, b @ normal
            speed = float(w @ normal)
            low, high = pa.min() - pb.max(), pa.max() - pb.min()  # offsets of b that overlap
            if abs(speed) < 1e-15:
                if low > 0.0 or high < 0.0:
                    return None
                continue
            t1, t2 = sorted((low / speed, high / speed))
            t_enter, t_exit = max(t_enter, t1), min(t_exit, t2)
    return (t_enter, t_exit) if t_enter <= t_exit else None


@nb.njit(cache=True)
def _first_overlap(ex, ey, epsi, el, ew, ox, oy, opsi, ol, ow):
    """Index of the first sample at which two footprint rectangles overlap, or -1 (SAT)."""
    for k in range(ex.shape[0]):
        ce, se, co, so = np.cos(epsi[k]), np.sin(epsi[k]), np.cos(opsi[k]), np.sin(opsi[k])
        dx, dy = ox[k] - ex[k], oy[k] - ey[k]
        separated = False
        for axis in range(4):
            if axis == 0:
                ax, ay = ce, se
            elif axis == 1:
                ax, ay = -se, ce
            elif axis == 2:
                ax, ay = co, so
            else:
                ax, ay = -so, co
            reach = (el / 2 * abs(ce * ax + se * ay) + ew / 2 * abs(-se * ax + ce * ay)
                     + ol / 2 * abs(co * ax + so * ay) + ow / 2 * abs(-so * ax + co * ay))
            if abs(dx * ax + dy * ay) > reach:
                separated = True
                break
        if not separated:
            return k
    return -1


def first_overlap_index(ego: dict, opp: dict, ego_size, opp_size) -> int | None:
    """Index of the first sample at which the two footprints overlap (touching counts), or None.

    ``ego`` and ``opp`` hold arrays ``x``, ``y``, ``psi`` of equal length; sizes are (length, width).
    """
    k = _first_overlap(ego["x"], ego["y"], ego["psi"], float(ego_size[0]), float(ego_size[1]),
                       opp["x"], opp["y"], opp["psi"], float(opp_size[0]), float(opp_size[1]))
    return None if k < 0 else int(k)
