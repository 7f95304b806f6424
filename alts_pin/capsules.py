"""Capsules around a robot's collision geometry: one per geometry object, in its joint's frame.

Each capsule holds every point of its geometry (a mesh's vertices, a box's corners, a cylinder's
rims; a sphere or capsule is kept as it is), so its distance to anything is a lower bound of the
geometry's: a clearance kept on the capsules is kept on the robot. The fit tries the geometry's
principal axes and its frame's axes and keeps the capsule of least volume; on each axis the
radius is the smallest circle around the points' projections and the segment the shortest that
covers every point (a sphere when none is needed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.spatial import ConvexHull, QhullError

from .errors import RobotError

__all__ = ["LinkCapsule", "fit_capsule", "link_capsules"]

_RIM_POINTS = 32  # points on a cylinder's or cone's rim (the polygon is widened to hold the circle)


@dataclass(frozen=True, eq=False)
class LinkCapsule:
    """The points within `radius` (m) of the segment a–b, fixed in the frame of `joint`.

    `link` is the link (body frame) the geometry `geometry` belongs to.
    """

    link: str
    geometry: str
    joint: int
    a: np.ndarray  # (3,) in the joint's frame (m)
    b: np.ndarray
    radius: float

    @property
    def volume(self) -> float:
        """m³: the cylinder between the cap centres and the two half-balls."""
        return _volume((self.a, self.b, self.radius))


def link_capsules(model: pin.Model, geometry: pin.GeometryModel) -> tuple[LinkCapsule, ...]:
    """One capsule per object of `geometry` (collision or visual), in Pinocchio's order."""
    out = []
    for g in geometry.geometryObjects:
        link = model.frames[g.parentFrame].name if g.parentFrame < len(model.frames) else g.name
        a, b, r = _fit_object(g)
        out.append(LinkCapsule(link, g.name, int(g.parentJoint), a, b, r))
    return tuple(out)


def _fit_object(g: pin.GeometryObject) -> tuple[np.ndarray, np.ndarray, float]:
    """The capsule (a, b, radius) of one geometry object, in its joint's frame."""
    import coal

    M = g.placement
    shape = g.geometry
    R, t = np.array(M.rotation), np.array(M.translation)
    if isinstance(shape, coal.Sphere):
        return t.copy(), t.copy(), float(shape.radius)
    if isinstance(shape, coal.Capsule):
        half = float(shape.halfLength) * R[:, 2]
        return t - half, t + half, float(shape.radius)
    return fit_capsule(_points(shape, g.name) @ R.T + t, extra_axes=R.T)


def _volume(fit: tuple[np.ndarray, np.ndarray, float]) -> float:
    a, b, r = fit
    return math.pi * r * r * (float(np.linalg.norm(b - a)) + 4.0 * r / 3.0)


def _points(shape: object, name: str) -> np.ndarray:
    """Points (n, 3) in the shape's frame whose convex hull holds the shape."""
    import coal

    if isinstance(shape, coal.Box):
        h = np.array(shape.halfSide)
        signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
        return signs * h
    if isinstance(shape, (coal.Cylinder, coal.Cone)):
        # The rim polygon circumscribes the circle: its vertices at radius r / cos(π / n).
        ang = np.linspace(0.0, 2 * math.pi, _RIM_POINTS, endpoint=False)
        r = float(shape.radius) / math.cos(math.pi / _RIM_POINTS)
        rim = np.column_stack([r * np.cos(ang), r * np.sin(ang), np.zeros_like(ang)])
        up = np.array([0.0, 0.0, float(shape.halfLength)])
        top = rim + up if isinstance(shape, coal.Cylinder) else up[None, :]  # a cone's apex
        return np.vstack([rim - up, top])
    if isinstance(shape, coal.Ellipsoid):
        return _points(coal.Box(*(2 * np.array(shape.radii))), name)
    if isinstance(shape, coal.BVHModelBase):
        pts = np.asarray(shape.vertices(), dtype=float).reshape(-1, 3)
    elif isinstance(shape, coal.ConvexBase):
        pts = np.asarray(shape.points(), dtype=float).reshape(-1, 3)
    else:
        kind = type(shape).__name__
        raise RobotError(f"geometry {name}: cannot bound a {kind} by a capsule (unbounded?)")
    if len(pts) == 0 or not np.isfinite(pts).all():
        raise RobotError(f"geometry {name}: its mesh has no (finite) vertices")
    return pts


def fit_capsule(
    points: np.ndarray, extra_axes: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, float]:
    """The capsule (a (3,), b (3,), radius) of least volume that holds `points` (n, 3), among
    those along the points' principal axes and the rows of `extra_axes` (k, 3)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    centred = pts - pts.mean(axis=0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    extra = np.eye(3) if extra_axes is None else np.asarray(extra_axes, float).reshape(-1, 3)
    axes = [*vt, *extra]
    fits = [_capsule_along(pts, u / np.linalg.norm(u)) for u in axes if np.linalg.norm(u) > 0]
    return min(fits, key=_volume)


def _capsule_along(pts: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """The capsule with axis direction `u` that holds `pts`: the smallest circle around the
    projections, then the shortest segment with every point within the radius."""
    e1 = np.cross(u, [1.0, 0.0, 0.0] if abs(u[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(u, e1)
    xy = np.column_stack([pts @ e1, pts @ e2])
    centre = _enclosing_circle_centre(xy)
    rho = np.linalg.norm(xy - centre, axis=1)
    r = float(rho.max())
    s = pts @ u
    reach = np.sqrt(np.maximum(r * r - rho * rho, 0.0))
    lo, hi = float((s + reach).min()), float((s - reach).max())
    if lo > hi:  # every point within r of one point of the axis: a sphere
        lo = hi = 0.5 * (lo + hi)
    base = centre[0] * e1 + centre[1] * e2
    return base + lo * u, base + hi * u, r


def _enclosing_circle_centre(xy: np.ndarray) -> np.ndarray:
    """The centre (2,) of the smallest circle around the points (Welzl's incremental algorithm
    on their convex hull, in a fixed shuffled order: expected linear time)."""
    try:
        pts = xy[ConvexHull(xy).vertices]
    except QhullError:  # collinear or repeated points: the hull is degenerate, keep them all
        pts = np.unique(xy, axis=0)
    pts = pts[np.random.default_rng(0).permutation(len(pts))].tolist()  # floats: small loops
    c, r2 = pts[0], 0.0
    for i in range(1, len(pts)):
        if _outside(pts[i], c, r2):
            c, r2 = pts[i], 0.0
            for j in range(i):
                if _outside(pts[j], c, r2):
                    c = [0.5 * (pts[i][0] + pts[j][0]), 0.5 * (pts[i][1] + pts[j][1])]
                    r2 = _d2(pts[i], c)
                    for k in range(j):
                        if _outside(pts[k], c, r2):
                            c, r2 = _circumcircle(pts[i], pts[j], pts[k])
    return np.array(c, dtype=float)


def _d2(p: list[float], c: list[float]) -> float:
    return (p[0] - c[0]) ** 2 + (p[1] - c[1]) ** 2


def _outside(p: list[float], c: list[float], r2: float) -> bool:
    return _d2(p, c) > r2 * (1 + 1e-12) + 1e-30


def _circumcircle(a: list[float], b: list[float], c: list[float]) -> tuple[list[float], float]:
    """Centre and squared radius of the circle through three points (their widest pair's circle
    when they are collinear)."""
    abx, aby, acx, acy = b[0] - a[0], b[1] - a[1], c[0] - a[0], c[1] - a[1]
    den = 2.0 * (abx * acy - aby * acx)
    if abs(den) < 1e-18:
        p, q = max(((a, b), (a, c), (b, c)), key=lambda pq: _d2(pq[0], pq[1]))
        m = [0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1])]
        return m, _d2(p, m)
    sb, sc = abx * abx + aby * aby, acx * acx + acy * acy
    centre = [a[0] + (acy * sb - aby * sc) / den, a[1] + (abx * sc - acx * sb) / den]
    return centre, _d2(a, centre)
