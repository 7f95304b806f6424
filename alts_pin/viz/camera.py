"""Framing a scene: where the camera looks from, and a ground grid sized to the scene.

Positions are in the world frame (z up, m); `three` turns them into meshcat's (three.js, y up).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import meshcat
import meshcat.geometry as mg
import numpy as np

_FOV_DEG = 75.0  # meshcat's default perspective camera (vertical field of view)


def frame_camera(points: np.ndarray, path: np.ndarray) -> dict:
    """A camera target and position (world, m) that keep every point in view.

    A `path` (the end effector's) in a horizontal plane is seen from high above; a 3-D one
    from a lower, oblique angle.
    """
    points = np.vstack([points, np.zeros(3)])  # the robot's base sits at the origin
    lo, hi = points.min(axis=0), points.max(axis=0)
    target = (lo + hi) / 2
    radius = max(float(np.linalg.norm(points - target, axis=1).max()), 0.1)
    span = np.ptp(path, axis=0)
    flat = span[2] < 0.15 * max(float(span[:2].max()), 1e-9)
    elevation = math.radians(55.0 if flat else 25.0)
    azimuth = math.radians(-60.0)  # from the -y side, slightly towards +x
    direction = np.array(
        [
            math.cos(elevation) * math.cos(azimuth),
            math.cos(elevation) * math.sin(azimuth),
            math.sin(elevation),
        ]
    )
    return {
        "target": target.tolist(),
        "position": (target + _distance(points, target, direction) * direction).tolist(),
        "direction": direction.tolist(),
        "radius": radius,
    }


def _distance(points: np.ndarray, target: np.ndarray, direction: np.ndarray) -> float:
    """How far along `direction` from `target` the camera sees every point (with margins)."""
    # A point at offset o from the target is in view when its distance from the view axis is
    # at most tan(fov/2) times its depth d - o·dir. Margins: 25 % of the half field of view,
    # and a few cm around each point for the links' thickness.
    o = points - target
    along = o @ direction
    across = np.linalg.norm(o - np.outer(along, direction), axis=1)
    pad = 0.04 + 0.05 * float(np.linalg.norm(o, axis=1).max())
    tan = 0.75 * math.tan(math.radians(_FOV_DEG / 2))
    return float(np.max(along + pad + (across + pad) / tan))


def draw_grid(root: meshcat.Visualizer, camera: dict) -> None:
    """Replace meshcat's 20 m grid by one in the plane z = 0 sized to the scene.

    Cells are a round length (1, 2 or 5 × 10^k m) so that they can be read as a scale; the grid
    stays in front of the camera (headless SwiftShader drops lines that cross the camera plane).
    """
    target = np.asarray(camera["target"])
    half = 1.3 * camera["radius"]
    cell = _round_up(half / 6)
    n = math.ceil(half / cell)
    cx, cy = (round(float(v) / cell) * cell for v in target[:2])
    ticks = np.arange(-n, n + 1) * cell
    segments = []
    for d in ticks:
        segments += [(cx + d, cy - n * cell), (cx + d, cy + n * cell)]
        segments += [(cx - n * cell, cy + d), (cx + n * cell, cy + d)]
    xyz = np.zeros((3, len(segments)), dtype=np.float32)
    xyz[:2] = np.array(segments, dtype=np.float32).T
    grid = mg.LineSegments(mg.PointsGeometry(xyz), mg.LineBasicMaterial(color=0x9A9A9A))
    root["/Grid"].set_object(grid)
    camera["grid_cell"] = cell


def _round_up(x: float) -> float:
    """The smallest of 1, 2, 5 × 10^k that is >= x."""
    k = math.floor(math.log10(x))
    for m in (1.0, 2.0, 5.0, 10.0):
        if m * 10.0**k >= x * (1 - 1e-9):
            return m * 10.0**k
    return 10.0 ** (k + 1)  # pragma: no cover


def three(p: Sequence[float]) -> list[float]:
    """World (z up) to the camera's parent frame in meshcat (three.js, y up)."""
    return [float(p[0]), float(p[2]), -float(p[1])]


def set_live_camera(root: meshcat.Visualizer, camera: dict, points: np.ndarray) -> None:
    """Place a live viewer's camera on the line of sight of `camera`, every point in view."""
    # meshcat 0.3.2 cannot move the orbit target (it stays at the origin) over the wire: place
    # the camera on the same line of sight, far enough to see every point from the origin.
    direction = np.asarray(camera["direction"])
    distance = _distance(np.vstack([points, np.zeros(3)]), np.zeros(3), direction)
    cam = root["/Cameras/default/rotated/<object>"]
    cam.set_property("position", three(distance * direction))
