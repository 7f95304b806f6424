"""Meshcat views of a `Result`: animation at the trajectory's timing, standalone HTML, live viewer.

`animate(result)` builds the scene with Pinocchio's `MeshcatVisualizer` (visual meshes): the robot,
the via points / landmarks as spheres, start (green) and goal (blue) markers, the end-effector path
as a line and a time-scrubbable `meshcat.animation.Animation`. The scene is recorded in-process
(the same tree meshcat-server keeps), so `static_html` / `write_html` need no server, and it is
also forwarded to a live viewer when one is given (`live_viewer()` starts and stops a server).

The HTML page is meshcat's static page (its JavaScript inlined: it opens from disk, offline) with
the commands decoded synchronously, then a short script that frames the camera and reads two
optional URL fragment parameters: `#t=2.5` pauses the animation at 2.5 s, `hide=robot,path`
hides parts of the scene (robot, markers, path, grid, axes).
"""

from __future__ import annotations

import base64
import contextlib
import ctypes
import html
import io
import json
import math
import os
import selectors
import signal
import subprocess
import sys
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
import umsgpack
import zmq
from meshcat.animation import Animation
from meshcat.servers.tree import SceneTree, find_node, walk
from pinocchio.visualize import MeshcatVisualizer

from .errors import AltsPinError, RobotError
from .result import Result
from .robot import KNOWN_ROBOTS, Robot, load_robot

__all__ = [
    "LiveViewer",
    "Scene",
    "animate",
    "full_configurations",
    "live_viewer",
    "robot_of",
    "static_html",
    "write_html",
]

#: Scene paths under the viewer's root (default "/meshcat").
ROBOT_NODE = "robot"
MARKERS_NODE = "markers"
PATH_NODE = "ee_path"

_COLORS = {"start": 0x2CA02C, "goal": 0x1F77B4, "landmark": 0xD62728, "via": 0xFF7F0E}
_PATH_COLOR = 0xC800C8
_MAX_FPS = 30.0  # frames of the animation per second at most (the grid has 100 at dt = 0.01)
_FOV_DEG = 75.0  # meshcat's default perspective camera (vertical field of view)
_MAIN_JS = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"


# ---- configurations ------------------------------------------------------------------------
def full_configurations(
    robot: Robot, joint_names: Sequence[str], q: object, q_fixed: object = None
) -> np.ndarray:
    """Full configurations (..., nq) from planned-joint values (..., D) named by `joint_names`.

    Joints not planned stay at `q_fixed` (nq,), by default at 0 clipped into their limits (a
    task's default `q_fixed`: a result does not store it).
    """
    arr = np.asarray(q, dtype=float)
    names = list(joint_names)
    if arr.ndim == 0 or arr.shape[-1] != len(names):
        raise AltsPinError(
            f"expected values of {len(names)} joints ({', '.join(names)}), got shape {arr.shape}"
        )
    idx = robot.joint_indices(names)
    if q_fixed is None:
        base = np.clip(np.zeros(robot.nq), robot.lower, robot.upper)
    else:
        base = robot.check_q(q_fixed)
    out = np.broadcast_to(base, (*arr.shape[:-1], robot.nq)).copy()
    out[..., idx] = arr
    return out


def robot_of(result: Result, package_dirs: Sequence[str | os.PathLike[str]] | None = None) -> Robot:
    """Load the robot a result was planned on: its URDF file if present, else its known name."""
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


# ---- geometry -------------------------------------------------------------------------------
def _visual_model(robot: Robot) -> pin.GeometryModel:
    """The robot's visual geometry; a stick figure when its URDF has none.

    `package://NAME/...` meshes that `robot.package_dirs` miss are also looked for above the
    URDF file: in the parent of its ancestor folder named NAME (where such packages live).
    """
    try:
        geom = robot.visual_model
    except RobotError as first:
        extra = _guess_package_dirs(robot.urdf_path)
        if not extra:
            raise _with_hint(first) from None
        try:
            with _quiet_c_stderr():
                geom = pin.buildGeomFromUrdf(
                    robot.model,
                    str(robot.urdf_path),
                    pin.GeometryType.VISUAL,
                    package_dirs=[*robot.package_dirs, *extra],
                )
        except (ValueError, RuntimeError, OSError):
            raise _with_hint(first) from None
    if len(geom.geometryObjects) == 0:
        geom = _stick_figure(robot.model)
    return geom


def _with_hint(exc: RobotError) -> RobotError:
    return RobotError(
        f"{exc}; give the folder that package:// URIs resolve against "
        "(--package-dir DIR, or load_robot(..., package_dirs=[DIR]))"
    )


def _guess_package_dirs(urdf: Path | None) -> list[str]:
    if urdf is None or not Path(urdf).is_file():
        return []
    text = Path(urdf).read_text(encoding="utf-8", errors="replace")
    names = {m.split("/", 1)[0] for m in text.split("package://")[1:] if m}
    found = []
    for parent in Path(urdf).resolve().parents:
        if parent.name in names and parent.parent not in found:
            found.append(str(parent.parent))
    return found


@contextlib.contextmanager
def _quiet_c_stderr() -> Iterator[None]:
    # urdfdom prints parse messages on the C-level stderr; the error we raise says what failed.
    try:
        fd = sys.stderr.fileno()
    except (AttributeError, ValueError, io.UnsupportedOperation):
        yield
        return
    saved = os.dup(fd)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), fd)
        yield
    finally:
        os.dup2(saved, fd)
        os.close(saved)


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


# ---- the in-process scene ------------------------------------------------------------------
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

    def static_html(self, time: float | None = None, hide: Sequence[str] = ()) -> str:
        """A self-contained HTML page of the scene (no server, no network).

        `time` pauses the animation there (s) instead of playing it; `hide` hides parts of the
        scene (robot, markers, path, grid, axes). Both can also be given in the page's URL
        fragment, e.g. `file.html#t=2.5&hide=grid`.
        """
        return _page(self, time, tuple(hide))

    def write_html(
        self, path: str | os.PathLike[str], time: float | None = None, hide: Sequence[str] = ()
    ) -> Path:
        """Write `static_html()` to `path` (folders created); return the path."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(self.static_html(time, hide), encoding="utf-8")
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
) -> Scene:
    """Show `result` moving: robot meshes, markers, end-effector path, animation at real time.

    `robot` defaults to the result's robot (`robot_of`); `viewer` is a live meshcat viewer
    (see `live_viewer`) or None for an in-memory scene (HTML export, Jupyter). Frames are
    subsampled to at most `max_fps` per second; `loop` repeats the animation. Joints not
    planned stay at `q_fixed` (nq,) if given, else at 0 clipped into their limits.
    """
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

    t = np.asarray(result.t, dtype=float)
    Q = full_configurations(robot, result.joint_names, result.q, q_fixed)
    # Visual geometry only: collision meshes would double the page for a hidden layer.
    viz = MeshcatVisualizer(robot.model, None, _visual_model(robot))
    with _quiet_warnings():
        viz.initViewer(viewer=root)
        viz.loadViewerModel(rootNodeName=ROBOT_NODE)
    viz.display(Q[0])

    points = _draw_markers(root, robot, result, Q, q_fixed)
    frames, fps = _frame_indices(t, max_fps)
    anim = Animation(default_framerate=fps)
    joint_xyz = _record_frames(anim, root, viz, Q, t, frames, fps)
    root.set_animation(anim, play=True, repetitions=10**6 if loop else 1)

    seen = np.vstack([points, joint_xyz])
    camera = _frame_camera(seen, np.asarray(result.ee_path, dtype=float))
    _draw_grid(root, camera)
    _set_live_camera(root, camera, seen)
    return Scene(result, robot, root, viz, anim, fps, len(frames), camera, recorder)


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
    goal = robot.position(full_configurations(robot, result.joint_names, result.goal, q_fixed))
    vias = []
    for v in result.vias:
        if v.get("position") is not None:
            vias.append(("landmark", np.asarray(v["position"], dtype=float)))
        else:
            q = full_configurations(robot, result.joint_names, v["q"], q_fixed)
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


# ---- camera --------------------------------------------------------------------------------
def _frame_camera(points: np.ndarray, path: np.ndarray) -> dict:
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


def _draw_grid(root: meshcat.Visualizer, camera: dict) -> None:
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


def _three(p: Sequence[float]) -> list[float]:
    """World (z up) to the camera's parent frame in meshcat (three.js, y up)."""
    return [float(p[0]), float(p[2]), -float(p[1])]


def _set_live_camera(root: meshcat.Visualizer, camera: dict, points: np.ndarray) -> None:
    # meshcat 0.3.2 cannot move the orbit target (it stays at the origin) over the wire: place
    # the camera on the same line of sight, far enough to see every point from the origin.
    direction = np.asarray(camera["direction"])
    distance = _distance(np.vstack([points, np.zeros(3)]), np.zeros(3), direction)
    cam = root["/Cameras/default/rotated/<object>"]
    cam.set_property("position", _three(distance * direction))


# ---- the page ------------------------------------------------------------------------------
_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#alts-pin-caption {{ position: absolute; left: 8px; top: 6px; font: 13px sans-serif;
  color: #222; background: rgba(255, 255, 255, 0.7); padding: 2px 6px; border-radius: 3px; }}
</style></head>
<body>
<div id="meshcat-pane"></div>
<div id="alts-pin-caption">{caption}</div>
<script>
{main_js}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {{
  // The scene, decoded synchronously (meshcat's own page fetches data: URLs asynchronously):
  // every object exists before the camera and the animation time are set below.
  var commands = {commands};
  for (var i = 0; i < commands.length; i++) {{
    var s = atob(commands[i]), bytes = new Uint8Array(s.length);
    for (var j = 0; j < s.length; j++) bytes[j] = s.charCodeAt(j);
    viewer.handle_command_bytearray(bytes);
  }}
  var cam = {camera};
  viewer.controls.target.set(cam.target[0], cam.target[1], cam.target[2]);
  viewer.camera.position.set(cam.position[0], cam.position[1], cam.position[2]);
  viewer.controls.update();
  var nodes = {nodes};
  var opts = {{t: {time}, hide: {hide}}};
  var query = (window.location.hash || "").replace(/^#/, "").split("&");
  for (var k = 0; k < query.length; k++) {{
    var kv = query[k].split("=");
    if (kv[0] === "t" && kv.length > 1 && !isNaN(parseFloat(kv[1]))) opts.t = parseFloat(kv[1]);
    if (kv[0] === "hide" && kv.length > 1) opts.hide = opts.hide.concat(kv[1].split(","));
  }}
  opts.hide.forEach(function (name) {{
    if (nodes[name]) viewer.scene_tree.find(nodes[name]).set_property("visible", false);
  }});
  if (opts.t !== null) {{
    viewer.animator.pause();
    viewer.animator.seek(opts.t);
    viewer.animator.display_progress(opts.t);
  }}
  viewer.set_dirty();
}})();
</script>
</body>
</html>
"""


def _page(scene: Scene, time: float | None, hide: tuple[str, ...]) -> str:
    r = scene.result
    root = [p for p in scene.viewer.path.lower().split("/") if p]
    nodes = {
        "robot": [*root, ROBOT_NODE],
        "markers": [*root, MARKERS_NODE],
        "path": [*root, PATH_NODE],
        "grid": ["Grid"],
        "axes": ["Axes"],
    }
    unknown = sorted(set(hide) - set(nodes))
    if unknown:
        raise AltsPinError(f"cannot hide {', '.join(unknown)}: choose from {', '.join(nodes)}")
    if time is not None and not math.isfinite(float(time)):
        raise AltsPinError(f"time must be a finite number of seconds, got {time}")
    cam = scene.camera
    vias = ", ".join(f"{v['t']:g} s" for v in r.vias) or "none"
    caption = f"{r.robot} · {r.method} · via {vias} · {scene.duration:g} s"
    return _PAGE.format(
        title=html.escape(f"alts-pin: {r.robot} ({r.method}, seed {r.seed})"),
        caption=html.escape(caption),
        main_js=_MAIN_JS.read_text(encoding="utf-8"),
        commands=json.dumps(
            [base64.b64encode(c).decode("ascii") for c in scene._recorder.commands()]
        ),
        camera=json.dumps({"target": _three(cam["target"]), "position": _three(cam["position"])}),
        nodes=json.dumps(nodes),
        time="null" if time is None else repr(float(time)),
        hide=json.dumps(list(hide)),
    )


def static_html(
    result: Result,
    robot: Robot | None = None,
    *,
    time: float | None = None,
    hide: Sequence[str] = (),
) -> str:
    """The self-contained HTML page of `animate(result, robot)` (see `Scene.static_html`)."""
    return animate(result, robot).static_html(time, hide)


def write_html(
    result: Result,
    path: str | os.PathLike[str],
    robot: Robot | None = None,
    *,
    time: float | None = None,
    hide: Sequence[str] = (),
) -> Path:
    """Write the self-contained HTML page of `result` to `path`; return the path."""
    return animate(result, robot).write_html(path, time, hide)


@contextlib.contextmanager
def _quiet_warnings() -> Iterator[None]:
    # Pinocchio warns about geometries meshcat cannot draw; the rest of the robot still shows.
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        yield


# ---- live viewer ---------------------------------------------------------------------------
@dataclass
class LiveViewer:
    """A running meshcat server: open `url` in a browser, draw into `viewer`."""

    viewer: meshcat.Visualizer
    url: str
    zmq_url: str
    process: subprocess.Popen = field(repr=False)

    @property
    def pid(self) -> int:
        """Process id of the meshcat server."""
        return self.process.pid


def _libc_prctl() -> object | None:
    try:
        return ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None


# Looked up here, not in the child: loading a library between fork and exec can deadlock.
_PRCTL = _libc_prctl() if sys.platform.startswith("linux") else None


def _die_with_parent() -> None:  # pragma: no cover - runs in the child before exec
    # Linux: the server gets SIGTERM when the thread that started it dies, even by SIGKILL
    # (when no finally runs). PR_SET_PDEATHSIG = 1.
    _PRCTL(1, signal.SIGTERM)


@contextlib.contextmanager
def live_viewer(timeout: float = 30.0) -> Iterator[LiveViewer]:
    """Start a meshcat server for the `with` block and stop it after, whatever happens."""
    proc = subprocess.Popen(
        [sys.executable, "-u", "-m", "meshcat.servers.zmqserver"],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        start_new_session=True,  # its own process group: Ctrl-C reaches us, we stop it
        preexec_fn=_die_with_parent if _PRCTL is not None else None,
    )
    window = None
    try:
        urls = _read_urls(proc, timeout)
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL: we do
            window = meshcat.visualizer.ViewerWindow(urls["zmq_url"], False, [])
        # A request to a dead server would block forever: time out instead.
        window.zmq_socket.setsockopt(zmq.RCVTIMEO, int(timeout * 1000))
        window.zmq_socket.setsockopt(zmq.LINGER, 0)
        viewer = meshcat.Visualizer(window=window)
        yield LiveViewer(viewer, urls["web_url"], urls["zmq_url"], proc)
    finally:
        if window is not None:
            window.zmq_socket.close(linger=0)
        _stop(proc)


def _read_urls(proc: subprocess.Popen, timeout: float) -> dict[str, str]:
    """The two lines `zmq_url=...` and `web_url=...` the server prints when it is ready."""
    # Raw reads: a buffered readline() could hold the second line while select() waits.
    fd = proc.stdout.fileno()
    urls: dict[str, str] = {}
    buffer = b""
    deadline = time.monotonic() + timeout
    with selectors.DefaultSelector() as sel:
        sel.register(fd, selectors.EVENT_READ)
        while len(urls) < 2:
            left = deadline - time.monotonic()
            if left <= 0 or not sel.select(left):
                raise AltsPinError(f"the meshcat server did not start within {timeout:g} s")
            chunk = os.read(fd, 4096)
            if not chunk:
                proc.wait(5)
                raise AltsPinError(f"the meshcat server exited with code {proc.returncode}")
            buffer += chunk
            *lines, buffer = buffer.split(b"\n")
            for line in lines:
                key, sep, value = line.decode("utf-8", "replace").strip().partition("=")
                if sep and key in ("zmq_url", "web_url"):
                    urls[key] = value
    return urls


def _stop(proc: subprocess.Popen) -> None:
    """Stop the server's process group: SIGTERM, then SIGKILL after 5 s."""
    for sig, wait in ((signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
        if proc.poll() is not None:
            break
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, sig)
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(wait)
    if proc.stdout is not None:
        proc.stdout.close()
