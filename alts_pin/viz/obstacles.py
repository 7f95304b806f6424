"""A plan's obstacles in the meshcat scene: translucent spheres, boxes and capsules.

meshcat has no capsule: a capsule is drawn as a cylinder and two balls under one node (three.js
cylinders run along their y axis, ours along z: the node turns y onto z).
"""

from __future__ import annotations

from collections.abc import Sequence

import meshcat
import meshcat.geometry as mg
import numpy as np

from ..obstacles import Box, Capsule, Obstacle, Sphere, obstacles_from_dicts

__all__ = ["OBSTACLES_NODE", "as_obstacles", "draw_obstacles", "obstacle_points"]

OBSTACLES_NODE = "obstacles"
_COLOR = 0x8C564B
_OPACITY = 0.45
_Y_TO_Z = np.array([[1.0, 0, 0, 0], [0, 0, -1.0, 0], [0, 1.0, 0, 0], [0, 0, 0, 1.0]])


def as_obstacles(items: Sequence[object] | None) -> tuple[Obstacle, ...]:
    """Obstacles from Obstacle objects or their dict form (a result read from JSON)."""
    items = tuple(items or ())
    if all(isinstance(o, (Sphere, Box, Capsule)) for o in items):
        return items
    return obstacles_from_dicts([o if isinstance(o, dict) else o.to_dict() for o in items])


def draw_obstacles(root: meshcat.Visualizer, obstacles: Sequence[Obstacle]) -> None:
    """Each obstacle under `root/obstacles/obstacle_k` (k from 1), in its place."""
    node = root[OBSTACLES_NODE]
    material = mg.MeshLambertMaterial(color=_COLOR, opacity=_OPACITY, transparent=True)
    for k, o in enumerate(obstacles, 1):
        here = node[f"obstacle_{k}"]
        if isinstance(o, Sphere):
            here.set_object(mg.Sphere(o.radius), material)
        elif isinstance(o, Box):
            here.set_object(mg.Box(list(o.size)), material)
        else:
            here["body"].set_object(mg.Cylinder(o.length, o.radius), material)
            here["body"].set_transform(_Y_TO_Z)
            for end, z in (("end_a", -0.5 * o.length), ("end_b", 0.5 * o.length)):
                here[end].set_object(mg.Sphere(o.radius), material)
                tf = np.eye(4)
                tf[2, 3] = z
                here[end].set_transform(tf)
        here.set_transform(np.array(o.placement.homogeneous))


def obstacle_points(obstacles: Sequence[Obstacle]) -> np.ndarray:
    """Points (8 per obstacle, the corners of its bounding cube) the camera should see."""
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    pts = [np.asarray(o.position) + o.bounding_radius * corners for o in obstacles]
    return np.vstack(pts) if pts else np.empty((0, 3))
