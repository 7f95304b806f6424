"""Meshcat views of a `Result`: animation at the trajectory's timing, standalone HTML, live viewer.

`animate(result)` builds the scene with Pinocchio's `MeshcatVisualizer` (visual meshes): the robot,
the via points / landmarks as spheres, start (green) and goal (blue) markers, the end-effector path
as a line and a time-scrubbable `meshcat.animation.Animation` (`scene`). The scene is recorded
in-process, so `static_html` / `write_html` need no server (`page`), and it is also forwarded to
a live viewer when one is given (`live_viewer()` starts and stops a server: `server`).
"""

from __future__ import annotations

from ..robot import Robot
from .geometry import robot_of
from .page import LARGE_PAGE, large_page_note
from .scene import Scene, animate, static_html, write_html
from .server import LiveViewer, live_viewer

__all__ = [
    "LARGE_PAGE",
    "LiveViewer",
    "Scene",
    "animate",
    "full_configurations",
    "large_page_note",
    "live_viewer",
    "robot_of",
    "static_html",
    "write_html",
]

#: `full_configurations(robot, joint_names, q, q_fixed=None)`: Robot's own method, named here
#: as before (not a second implementation).
full_configurations = Robot.full_configurations
