"""The meshcat scene of a `Result`: robot, markers, end-effector path, animation at real time.

The scene is recorded in-process (`_Recorder` keeps the same tree meshcat-server does), so a
`Scene` turns into a standalone page without a server; it is also forwarded to a live viewer
when one is given.
"""

from __future__ import annotations

import contextlib
import html
import math
import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal, get_args

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
import umsgpack
from meshcat.animation import Animation
from meshcat.servers.tree import SceneTree, find_node, walk
from pinocchio.visualize import MeshcatVisualizer

from .. import arguments
from ..arguments import hide_arguments, time_argument, view_arguments
from ..errors import AltsPinError, RobotError
from ..files import write_text
from ..result import Result
from ..robot import Robot
from . import page
from .camera import draw_grid, frame_camera, set_live_camera
from .geometry import robot_of, visual_model
from .meshes import LightMeshes, file_of
from .obstacles import OBSTACLES_NODE, as_obstacles, draw_obstacles, obstacle_points

#: Scene paths under the viewer's root (default "/meshcat").
ROBOT_NODE = "robot"
MARKERS_NODE = "markers"
PATH_NODE = "ee_path"

_COLORS = {"start": 0x2CA02C, "goal": 0x1F77B4, "landmark": 0xD62728, "via": 0xFF7F0E}
_PATH_COLOR = 0xC800C8
_MAX_FPS = 30.0  # frames of the animation per second at most (the grid has 100 at dt = 0.01)
Meshes = Literal["light", "full"]  # light: simplified to a page's budget (meshes.py); full: files
MESHES: tuple[str, ...] = get_args(Meshes)


class _Visualizer(MeshcatVisualizer):
    """Pinocchio's visualizer, drawing mesh files as `LightMeshes` when given some."""

    light: LightMeshes | None = None

    def loadMeshFromFile(self, geometry_object: pin.GeometryObject) -> object:
        g = geometry_object
        obj = None if self.light is None else self.light.object(g.meshPath, _rgba(g))
        return obj if obj is not None else super().loadMeshFromFile(geometry_object)


def _rgba(g: pin.GeometryObject) -> tuple[float, float, float, float]:
    r, gr, b, a = (float(c) for c in g.meshColor)
    return (r, gr, b, a)


#: The most key frames × visual geometries an animation holds (~100 bytes each in the page).
MAX_KEYFRAMES = 2_000_000


class _Recorder:
    """Stands in for meshcat's `ViewerWindow`: keeps the scene tree as meshcat-server does.

    Commands are also forwarded to `forward` (a live window) when given.
    """

    def __init__(self, forward: object | None = None) -> None:
        self.tree = SceneTree()
        self.forward = forward

    def send(self, command: object) -> None:
        data = command.lower()
        packed = umsgpack.packb(data)
        path = [p for p in data["path"].split("/") if p]
        kind = data["type"]
        if kind == "delete":
            if path:
                parent = find_node(self.tree, path[:-1])
                parent.pop(path[-1], None)
            else:
                self.tree = SceneTree()
        else:
            node = find_node(self.tree, path)
            if kind == "set_transform":
                node.transform = packed
            elif kind == "set_object":
                node.object, node.properties = packed, []
            elif kind == "set_property":
                node.properties.append(packed)
            elif kind == "set_animation":
                node.animation = packed
        if self.forward is not None:
            self.forward.send(command)

    def commands(self) -> list[bytes]:
        """The scene as msgpack commands, in meshcat-server's order."""
        out: list[bytes] = []
        for node in walk(self.tree):
            if node.object is not None:
                out.append(node.object)
            out.extend(node.properties)
            if node.transform is not None:
                out.append(node.transform)
            if node.animation is not None:
                out.append(node.animation)
        return out


@dataclass
class Scene:
    """An animated result: `static_html()`, `write_html(path)`, inline display in Jupyter."""

    result: Result
    robot: Robot
    viewer: meshcat.Visualizer = field(repr=False)
    visualizer: MeshcatVisualizer = field(repr=False)
    animation: Animation = field(repr=False)
    fps: float
    frames: int
    camera: dict = field(repr=False)  # {"target", "position"} in the world frame (m)
    _recorder: _Recorder = field(repr=False)

    @property
    def duration(self) -> float:
        """Length of the animation in seconds (the trajectory's duration)."""
        return float(self.result.t[-1])

    @property
    def parts(self) -> dict[str, list[str]]:
        """Scene-tree paths of the parts a page can hide, by name."""
        root = [p for p in self.viewer.path.lower().split("/") if p]
        return {
            "robot": [*root, ROBOT_NODE],
            "markers": [*root, MARKERS_NODE],
            "path": [*root, PATH_NODE],
            "obstacles": [*root, OBSTACLES_NODE],
            "grid": ["Grid"],
            "axes": ["Axes"],
        }

    def static_html(self, time: float | None = None, hide: Sequence[str] = ()) -> str:
        """A self-contained HTML page of the scene (no server, no network).

        `time` pauses the animation there (s) instead of playing it; `hide` hides parts of the
        scene (robot, markers, path, grid, axes). Both can also be given in the page's URL
        fragment, e.g. `file.html#t=2.5&hide=grid`.
        """
        return page.render(self, time_argument(time), hide_arguments(hide))

    def write_html(
        self, path: str | os.PathLike[str], time: float | None = None, hide: Sequence[str] = ()
    ) -> Path:
        """Write `static_html()` to `path` (folders created); return the path."""
        path = Path(arguments.path(path, "path", AltsPinError))
        path.parent.mkdir(parents=True, exist_ok=True)
        write_text(path, self.static_html(time, hide))  # whole or not at all
        return path

    def display(
        self, height: int = 480, time: float | None = None, hide: Sequence[str] = ()
    ) -> object:
        """The scene as an `IPython.display.HTML`: an iframe with the page in `srcdoc`."""
        from IPython.display import HTML

        return HTML(self.cell_html(height, time, hide))

    def cell_html(
        self, height: int = 480, time: float | None = None, hide: Sequence[str] = ()
    ) -> str:
        """The HTML of an inline view: the page inside an iframe's `srcdoc`, not a server URL."""
        # srcdoc, not an iframe to a server: the view survives in a saved notebook.
        doc = html.escape(self.static_html(time, hide), quote=True)
        return (
            f'<div style="height: {height}px; width: 100%; overflow: hidden; resize: both">'
            f'<iframe srcdoc="{doc}" style="width: 100%; height: 100%; border: none"></iframe>'
            "</div>"
        )

    def _repr_html_(self) -> str:
        return self.cell_html()


def animate(
    result: Result,
    robot: Robot | None = None,
    viewer: meshcat.Visualizer | None = None,
    *,
    max_fps: float = _MAX_FPS,
    loop: bool = True,
    q_fixed: object = None,
    obstacles: Sequence[object] | None = None,
    meshes: Meshes = "light",
) -> Scene:
    """Show `result` moving: robot meshes, markers, end-effector path, animation at real time.

    `robot` defaults to the result's robot (`robot_of`); `viewer` is a live meshcat viewer
    (see `live_viewer`) or None for an in-memory scene (HTML export, Jupyter). Frames are
    subsampled to at most `max_fps` per second; `loop` repeats the animation. Joints not
    planned stay at `q_fixed` (nq,) if given, else at `robot.default_q_fixed()`. `obstacles`
    (alts_pin.obstacles, or their dicts) are drawn too; by default the result's, if it has any.
    `meshes`: "light" simplifies the robot's meshes to what a page carries
    (`meshes.FACE_BUDGET`), "full" draws the mesh files as they are.
    """
    view_arguments(result, robot, viewer, max_fps, loop)
    if meshes not in MESHES:
        raise AltsPinError(f"meshes must be one of {', '.join(MESHES)}, got {meshes!r}")
    _check_result(result)
    robot = robot_of(result) if robot is None else robot
    if not set(result.joint_names) <= set(robot.joint_names):
        raise RobotError(
            f"the result's joints ({', '.join(result.joint_names)}) are not all joints of "
            f"{robot.name} ({', '.join(robot.joint_names)})"
        )
    recorder = _Recorder(None if viewer is None else viewer.window)
    root = meshcat.Visualizer.view_into(
        recorder, viewer.path if viewer is not None else meshcat.path.Path(("meshcat",))
    )
    if viewer is not None:
        root[ROBOT_NODE].delete()  # a previous scene in the same live viewer
        root[MARKERS_NODE].delete()
        root[PATH_NODE].delete()
        root[OBSTACLES_NODE].delete()

    t = np.asarray(result.t, dtype=float)
    _check_keyframes(t, visual_model(robot), max_fps)
    Q = robot.full_configurations(result.joint_names, result.q, q_fixed)
    # Visual geometry only: collision meshes would double the page for a hidden layer.
    geom = visual_model(robot)
    viz = _Visualizer(robot.model, None, geom)
    if meshes == "light":
        uses = [(p, _rgba(g)) for g in geom.geometryObjects if (p := file_of(g.meshPath))]
        viz.light = LightMeshes(uses)
    with _quiet_warnings():
        viz.initViewer(viewer=root)
        viz.loadViewerModel(rootNodeName=ROBOT_NODE)
    Qm = robot.model_q(Q)  # Pinocchio's own (continuous joints as cos, sin)
    viz.display(Qm[0])

    points = _draw_markers(root, robot, result, Q, q_fixed)
    shown = as_obstacles(getattr(result, "obstacles", ()) if obstacles is None else obstacles)
    draw_obstacles(root, shown)
    points = np.vstack([points, obstacle_points(shown)])
    frames, fps = _frame_indices(t, max_fps)
    anim = Animation(default_framerate=fps)
    joint_xyz = _record_frames(anim, root, viz, Qm, t, frames, fps)
    root.set_animation(anim, play=True, repetitions=10**6 if loop else 1)

    seen = np.vstack([points, joint_xyz])
    camera = frame_camera(seen, np.asarray(result.ee_path, dtype=float))
    draw_grid(root, camera)
    set_live_camera(root, camera, seen)
    return Scene(result, robot, root, viz, anim, fps, len(frames), camera, recorder)


def static_html(
    result: Result,
    robot: Robot | None = None,
    *,
    time: float | None = None,
    hide: Sequence[str] = (),
    meshes: Meshes = "light",
) -> str:
    """The self-contained HTML page of `animate(result, robot)` (see `Scene.static_html`)."""
    return animate(result, robot, meshes=meshes).static_html(time, hide)


def write_html(
    result: Result,
    path: str | os.PathLike[str],
    robot: Robot | None = None,
    *,
    time: float | None = None,
    hide: Sequence[str] = (),
    meshes: Meshes = "light",
) -> Path:
    """Write the self-contained HTML page of `result` to `path`; return the path."""
    return animate(result, robot, meshes=meshes).write_html(path, time, hide)


def _check_result(result: Result) -> None:
    """AltsPinError unless t, q and ee_path have consistent shapes and finite values."""
    t = np.asarray(result.t, dtype=float)
    q = np.asarray(result.q, dtype=float)
    ee = np.asarray(result.ee_path, dtype=float)
    d = len(result.joint_names)
    problems = []
    if t.ndim != 1 or len(t) < 2:
        problems.append(f"t has shape {t.shape}, expected (N+1,) with N >= 1")
    elif q.shape != (len(t), d):
        problems.append(f"q has shape {q.shape}, expected ({len(t)}, {d}) for {d} joints")
    elif ee.shape != (len(t), 3):
        problems.append(f"ee_path has shape {ee.shape}, expected ({len(t)}, 3)")
    elif not (np.isfinite(t).all() and np.isfinite(q).all() and np.isfinite(ee).all()):
        problems.append("t, q or ee_path holds non-finite values")
    elif not (np.diff(t) > 0).all():
        problems.append("t is not increasing")
    if problems:
        raise AltsPinError(f"cannot animate this result: {problems[0]}")


def check_scene(robot: Robot, n_steps: int, dt: float, max_fps: float = _MAX_FPS) -> None:
    """Before a plan is made: the robot's meshes load (RobotError naming the mesh) and its
    animation on a grid of `n_steps` steps of `dt` s stays within MAX_KEYFRAMES."""
    _check_keyframes(np.arange(n_steps + 1) * dt, visual_model(robot), max_fps)


def _check_keyframes(t: np.ndarray, geom: pin.GeometryModel, max_fps: float) -> None:
    frames = len(_frame_indices(t, max_fps)[0])
    count = frames * len(geom.geometryObjects)
    if count > MAX_KEYFRAMES:
        raise AltsPinError(
            f"the animation would hold {frames:,} frames × {len(geom.geometryObjects):,} "
            f"meshes = {count:,} key frames; at most {MAX_KEYFRAMES:,}: use a larger dt or "
            "fewer frames per second (max_fps)"
        )


def _frame_indices(t: np.ndarray, max_fps: float) -> tuple[np.ndarray, float]:
    """Grid indices of the animation frames (every `stride`-th, and the last) and the fps."""
    if len(t) < 2:
        return np.arange(len(t)), float(max_fps)
    dt = float(t[1] - t[0])
    stride = max(1, math.ceil(1.0 / (dt * max_fps) - 1e-9))
    idx = np.arange(0, len(t), stride)
    if idx[-1] != len(t) - 1:
        idx = np.append(idx, len(t) - 1)
    return idx, 1.0 / (dt * stride)


def _record_frames(
    anim: Animation,
    root: meshcat.Visualizer,
    viz: MeshcatVisualizer,
    Q: np.ndarray,
    t: np.ndarray,
    frames: np.ndarray,
    fps: float,
) -> np.ndarray:
    """Key frames of every visual geometry; returns the joint origins seen (for the camera)."""
    model, data = viz.model, viz.data
    gmodel, gdata = viz.visual_model, viz.visual_data
    # Node names relative to `root`, e.g. "robot/visuals/base_link_0".
    names = [viz.getViewerNodeName(g, pin.GeometryType.VISUAL) for g in gmodel.geometryObjects]
    seen = []
    for i in frames:
        pin.forwardKinematics(model, data, Q[i])
        pin.updateGeometryPlacements(model, data, gmodel, gdata)
        seen.extend(np.array(m.translation) for m in list(data.oMi)[1:])
        # Key times in frames of `fps`: t[i] * fps is a whole number except for the last frame.
        frame = anim.at_frame(root, float(t[i] - t[0]) * fps)
        for k, name in enumerate(names):
            M = gdata.oMg[k]
            quat = pin.Quaternion(M.rotation).coeffs()  # x, y, z, w as three.js wants
            node = frame[name]
            # Position and orientation only: the mesh scale stays as set by display().
            node.set_property("position", "vector3", M.translation.tolist())
            node.set_property("quaternion", "quaternion", quat.tolist())
    return np.array(seen).reshape(-1, 3)


def _draw_markers(
    root: meshcat.Visualizer, robot: Robot, result: Result, Q: np.ndarray, q_fixed: object
) -> np.ndarray:
    """Start, goal and via spheres and the end-effector path; returns the points drawn."""
    ee = np.asarray(result.ee_path, dtype=float).reshape(-1, 3)
    start = robot.position(Q[0])
    goal = robot.position(robot.full_configurations(result.joint_names, result.goal, q_fixed))
    vias = []
    for v in result.vias:
        if v.position is not None:
            vias.append(("landmark", np.asarray(v.position, dtype=float)))
        else:
            q = robot.full_configurations(result.joint_names, v.q, q_fixed)
            vias.append(("via", robot.position(q)))
    pts = np.vstack([ee, start, goal, *[p for _, p in vias]])
    extent = float(np.ptp(pts, axis=0).max()) if len(pts) > 1 else 0.0
    radius = max(0.008, 0.025 * extent)

    markers = root[MARKERS_NODE]
    items = [("start", "start", start), ("goal", "goal", goal)]
    items += [(f"via_{k}", kind, p) for k, (kind, p) in enumerate(vias, 1)]
    for name, kind, p in items:
        r = radius * (1.0 if kind in ("landmark", "via") else 0.8)
        material = mg.MeshLambertMaterial(color=_COLORS[kind], opacity=0.85, transparent=True)
        markers[name].set_object(mg.Sphere(r), material)
        tf = np.eye(4)
        tf[:3, 3] = p
        markers[name].set_transform(tf)
    line = mg.Line(
        mg.PointsGeometry(ee.T.astype(np.float32)),
        mg.LineBasicMaterial(color=_PATH_COLOR, linewidth=2),
    )
    root[PATH_NODE].set_object(line)
    return pts


@contextlib.contextmanager
def _quiet_warnings() -> Iterator[None]:
    # Pinocchio warns about geometries meshcat cannot draw; the rest of the robot still shows.
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        yield
