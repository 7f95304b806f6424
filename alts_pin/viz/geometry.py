"""The robot to draw: the result's robot (`robot_of`) and its visual geometry.

Meshes are found and checked by `Robot.visual_model` (alts_pin/meshes.py); a URDF without any
visual geometry is drawn as a stick figure.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from .. import arguments
from ..errors import RobotError
from ..result import Result
from ..robot import Robot
from ..urdf import KNOWN_ROBOTS, load_robot


def robot_of(result: Result, package_dirs: Sequence[str | os.PathLike[str]] | None = None) -> Robot:
    """Load the robot a result was planned on: its URDF file if present, else its known name."""
    if not isinstance(result, Result):
        raise RobotError(f"result must be a Result, got {type(result).__name__}")
    package_dirs = arguments.paths(package_dirs, "package_dirs", RobotError)
    if result.urdf and Path(result.urdf).is_file():
        return load_robot(Path(result.urdf), frame=result.frame, package_dirs=package_dirs)
    if result.robot in KNOWN_ROBOTS:
        # A result written on another machine: the same robot from this machine's files.
        robot = load_robot(result.robot, frame=result.frame, package_dirs=package_dirs)
        if set(result.joint_names) <= set(robot.joint_names):
            return robot
    where = f"its URDF {result.urdf} is missing" if result.urdf else "it names no URDF file"
    raise RobotError(
        f"cannot load the robot {result.robot!r} of this result: {where}; "
        "pass robot=load_robot(...)"
    )


def visual_model(robot: Robot) -> pin.GeometryModel:
    """The robot's visual geometry (`Robot.visual_model`: its meshes found and checked, a
    failure naming the mesh); a stick figure when its URDF has none."""
    geom = robot.visual_model
    if len(geom.geometryObjects) == 0:
        geom = _stick_figure(robot.model)
    return geom


def _stick_figure(model: pin.Model) -> pin.GeometryModel:
    """Spheres at the joints and cylinders along the links, for a URDF without visuals."""
    import coal

    geom = pin.GeometryModel()
    lengths = [
        np.linalg.norm(model.jointPlacements[j].translation) for j in range(1, model.njoints)
    ]
    r = max(0.01, 0.08 * float(np.median([x for x in lengths if x > 0] or [0.1])))
    for j in range(1, model.njoints):
        ball = pin.GeometryObject(f"joint_{j}", j, pin.SE3.Identity(), coal.Sphere(1.5 * r))
        ball.meshColor = np.array([0.55, 0.55, 0.58, 1.0])
        geom.addGeometryObject(ball)
        parent, v = model.parents[j], np.array(model.jointPlacements[j].translation)
        length = float(np.linalg.norm(v))
        if length < 1e-6:
            continue
        # A cylinder along z in the parent joint's frame, turned onto the link vector.
        R = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), v / length).matrix()
        link = pin.GeometryObject(f"link_{j}", parent, pin.SE3(R, v / 2), coal.Cylinder(r, length))
        link.meshColor = np.array([0.20, 0.40, 0.80, 1.0])
        geom.addGeometryObject(link)
    return geom
