"""Task files: a whole task (robot, points, cost weights, method and options) as TOML, or as the
`task` a result records; read and checked key by key, and written back from a planned task.

The layout (docs/robots.md shows a file)::

    robot = "ur5"                 # a known name or a URDF path (relative to the file)
    package_dirs = ["meshes"]     # optional, as --package-dir
    frame = "tool0"               # optional
    joints = ["a", "b"]           # optional: the planned joints
    held = { c = 0.1 }            # optional: values of the joints that are not planned
    duration = 5.0                # s
    dt = 0.01                     # s
    start = [0.0, 0.1]            # joint values, a position x,y,z (m) or a pose x,y,z,r,p,y
    goal = [0.2, 0.3]
    space = "joint"               # "task": vias scored by FK (each via may say its own)
    cartesian = false             # optional: 3-number points are positions even if D = 3
    ik_seed = 0                   # optional
    [[via]]
    t = 1.5
    point = [0.4, 0.1, 0.3]       # as start; or `q` alone, or both (`q` then is its IK)
    rotation = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]  # optional, with a 3-number point: a pose
    space = "task"                # optional
    weight = 1e6                  # optional: this landmark's weight (per m²)
    [[obstacles]]                 # optional, repeatable: a sphere, box or capsule (world, m, rad)
    kind = "box"                  # as docs/collision.md; or a text: obstacles = ["sphere:…"]
    position = [0.4, 0.0, 0.2]
    size = [0.1, 0.1, 0.1]
    rpy = [0.0, 0.0, 0.0]         # optional
    [cost]                        # optional: weights of the cost's terms (docs/algorithm.md)
    acceleration = 1.0
    [planner]                     # optional
    method = "ilwr-pi2"
    seed = 0
    profile = "default"
    options = { updates = 200 }   # any Config field
"""

from __future__ import annotations

import json
import math
import os
import sys
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path

import numpy as np

from .core.config import TERM_NAMES, Config
from .errors import ConfigError, TaskError
from .files import read_bounded
from .obstacles import obstacle_from_dict, parse_obstacle
from .tasks import SPACES, Task, Via, make_task
from .urdf import load_robot

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["TOP_KEYS", "VIA_KEYS", "TaskFile", "read_task_file", "task_record"]

#: The keys of a task file and what each must be (a type, or a tuple of types).
TOP_KEYS = {
    "robot": str,
    "package_dirs": list,
    "frame": str,
    "joints": list,
    "held": dict,
    "duration": (int, float),
    "dt": (int, float),
    "start": list,
    "goal": list,
    "space": str,
    "cartesian": bool,
    "ik_seed": int,
    "ik_from": list,
    "via": list,
    "obstacles": list,
    "cost": dict,
    "planner": dict,
    "checks": dict,
}
VIA_KEYS = {
    "t": (int, float),
    "point": list,
    "q": list,
    "rotation": list,
    "space": str,
    "weight": (int, float),
}
PLANNER_KEYS = {"method": str, "seed": int, "profile": str, "options": dict}
CHECK_KEYS = {
    "acceleration_limit": (int, float, list),
    "velocity_limit": (int, float, list),
    "via_tolerance": list,
}
#: [cost] keys: the weight options of the cost's terms (`Config.weight_<key>`).
COST_KEYS = (*TERM_NAMES, "landmark", "orientation", "clearance")
#: The largest task file read (a task is a few kB).
MAX_TASK_BYTES = 1 << 20
#: How far (m) a via's recorded `q` may put the frame from its `point`.
_REACH_TOL = 1e-6


class TaskFile:
    """A task file read and checked: `spec` (the plain dict), and what it builds — `task()`,
    `options()` (Config options), `method`, `seed`, `checks` (the verdict's limits)."""

    def __init__(self, spec: Mapping, where: str) -> None:
        self.where = where
        self.spec = _checked(dict(spec), where)
        self.obstacles()  # each obstacle checked now: the error names the file

    def _error(self, key: str, message: str) -> TaskError:
        return TaskError(f"{self.where}: {key}: {message}")

    @property
    def method(self) -> str | None:
        return self.spec.get("planner", {}).get("method")

    @property
    def seed(self) -> int | None:
        return self.spec.get("planner", {}).get("seed")

    @property
    def checks(self) -> dict:
        return dict(self.spec.get("checks", {}))

    def options(self) -> dict:
        """Config options: [planner] profile and options, then the [cost] weights."""
        planner = self.spec.get("planner", {})
        options = dict(planner.get("options", {}))
        if "profile" in planner:
            options["profile"] = planner["profile"]
        for key, value in self.spec.get("cost", {}).items():
            options[f"weight_{key}"] = value
        rest = {k: v for k, v in options.items() if k != "profile"}
        try:  # names and values checked here, so that the error names the file
            Config.from_options(options.get("profile"), **rest)
        except ConfigError as exc:
            raise TaskError(f"{self.where}: [planner] or [cost]: {exc}") from None
        return options

    def obstacles(self) -> tuple:
        """The file's obstacles (alts_pin/obstacles.py), each a table or a text form."""
        out = []
        for k, item in enumerate(self.spec.get("obstacles", [])):
            where = f"{self.where}: obstacles[{k}]"
            try:
                if isinstance(item, str):
                    out.append(parse_obstacle(item))
                else:
                    out.append(obstacle_from_dict(item, where))
            except TaskError as exc:
                text = str(exc)
                raise TaskError(text if text.startswith(where) else f"{where}: {text}") from None
        return tuple(out)

    def task(self, robot=None) -> Task:
        """The task the file describes (on `robot` if given: a robot the caller loaded from
        this file's `robot`, `frame` and `package_dirs`)."""
        s = self.spec
        if robot is None:
            robot = load_robot(s["robot"], frame=s.get("frame"), package_dirs=s.get("package_dirs"))
        for key in ("start", "goal"):
            if key not in s:
                raise self._error(key, "missing: a task needs a start and a goal")
        space = s.get("space", "joint")
        vias = s.get("via", [])
        given = [(k, v) for k, v in enumerate(vias) if "q" not in v]
        task = make_task(
            robot,
            s["start"],
            s["goal"],
            [(v["t"], _point(v)) for _, v in given],
            joints=s.get("joints"),
            duration=s.get("duration", 5.0),
            dt=s.get("dt", 0.01),
            rng=np.random.default_rng(s.get("ik_seed", 0)),
            cartesian=s.get("cartesian"),
            q_fixed=s.get("held"),
            seed=s.get("ik_from"),
            space=space,
            obstacles=self.obstacles(),
        )
        made = iter(sorted(task.vias, key=lambda v: v.t))
        out = []
        for k, v in sorted(enumerate(vias), key=lambda kv: kv[1]["t"]):
            via = self._recorded(task, k, v, space) if "q" in v else next(made)
            out.append(replace(via, space=v.get("space", space), weight=v.get("weight")))
        return replace(task, vias=tuple(out))

    def _recorded(self, task: Task, k: int, v: dict, space: str) -> Via:
        """A via whose joint values are given (`q`): its landmark is `point` (and `rotation`),
        which `q` must reach, or the FK of `q`."""
        key = f"via[{k}]"
        q = np.asarray(v["q"], float)
        if q.shape != (task.n_joints,):
            raise self._error(f"{key}.q", f"expected {task.n_joints} joint values, got {q.size}")
        at = task.robot.fk(task.full_q(q))
        point = np.asarray(v.get("point", at.translation), float)
        rotation = None if "rotation" not in v else np.asarray(v["rotation"], float)
        if point.size == 6:
            from .ik import pose_from_xyzrpy

            pose = pose_from_xyzrpy(point)
            point, rotation = pose.translation.copy(), pose.rotation.copy()
        if point.size == task.n_joints and point.size != 3 and "point" in v:
            if not np.array_equal(point, q):
                raise self._error(key, "its joint point and its q differ: give one of them")
            point = at.translation
        if point.shape != (3,):
            raise self._error(f"{key}.point", f"expected 3 or 6 numbers, got {point.size}")
        miss = float(np.linalg.norm(at.translation - point))
        if miss > _REACH_TOL:
            raise self._error(key, f"its q puts the frame {miss * 1e3:.3g} mm from its point")
        return Via(v["t"], q, point, rotation, v.get("space", space), v.get("weight"))


def _point(v: dict) -> object:
    """A via's value for make_task: its point, a pose where a rotation is given."""
    point = v["point"]
    if "rotation" not in v:
        return point
    import pinocchio as pin

    return pin.SE3(np.asarray(v["rotation"], float), np.asarray(point, float))


def read_task_file(path: str | os.PathLike[str]) -> TaskFile:
    """A task file (TOML), or the task a result (JSON, `plan --json`) recorded: its method, seed
    and options included."""
    path = Path(path)
    data = read_bounded(path, MAX_TASK_BYTES, "task file", TaskError)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise TaskError(f"{path}: a task file is UTF-8 text") from None
    where = str(path)
    if path.suffix.lower() == ".json":
        try:
            record = json.loads(text)
        except json.JSONDecodeError as exc:
            raise TaskError(f"{where}: not JSON: {exc}") from None
        if not isinstance(record, dict) or not isinstance(record.get("task"), dict):
            raise TaskError(f"{where}: a result without a recorded task (plan it again)")
        return TaskFile(record["task"], where)
    try:
        spec = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise TaskError(f"{where}: not TOML: {exc}") from None
    file = TaskFile(spec, where)
    _relative_to(file.spec, path.parent)
    return file


def _relative_to(spec: dict, folder: Path) -> None:
    """A TOML file's URDF path and package folders are relative to the file's folder."""
    robot = spec["robot"]
    if ("/" in robot or robot.lower().endswith((".urdf", ".xml"))) and not Path(
        robot
    ).is_absolute():
        spec["robot"] = str(folder / robot)
    spec["package_dirs"] = [
        p if Path(p).is_absolute() else str(folder / p) for p in spec.get("package_dirs", [])
    ]
    if not spec["package_dirs"]:
        del spec["package_dirs"]


def _kind(value: object, kinds) -> bool:
    kinds = kinds if isinstance(kinds, tuple) else (kinds,)
    if isinstance(value, bool) and bool not in kinds:
        return False  # TOML's true is not a number
    return isinstance(value, kinds)


def _names(kinds) -> str:
    kinds = kinds if isinstance(kinds, tuple) else (kinds,)
    words = {
        str: "text",
        list: "a list",
        dict: "a table",
        int: "a whole number",
        float: "a number",
        bool: "true or false",
    }
    return " or ".join(dict.fromkeys(words[k] for k in kinds))


def _table(spec: dict, keys: Mapping, where: str, prefix: str = "") -> None:
    """Every key known and of its type; numbers finite."""
    for key, value in spec.items():
        name = f"{prefix}{key}"
        if key not in keys:
            known = ", ".join(keys)
            raise TaskError(f"{where}: unknown key {name!r} (known: {known})")
        if not _kind(value, keys[key]):
            raise TaskError(f"{where}: {name}: expected {_names(keys[key])}, got {value!r}")
        _finite(value, name, where)


def _finite(value: object, name: str, where: str) -> None:
    if isinstance(value, float) and not math.isfinite(value):
        raise TaskError(f"{where}: {name}: must be finite, got {value!r}")
    if isinstance(value, list):
        for k, item in enumerate(value):
            _finite(item, f"{name}[{k}]", where)


def _checked(spec: dict, where: str) -> dict:
    """The spec with every key known, typed, and every via inside the duration."""
    _table(spec, TOP_KEYS, where)
    if "robot" not in spec:
        raise TaskError(f"{where}: robot: missing (a known name or a URDF path)")
    if spec.get("space", "joint") not in SPACES:
        raise TaskError(f"{where}: space: expected joint or task, got {spec['space']!r}")
    for name in ("start", "goal", "ik_from", "joints", "package_dirs"):
        item = str if name in ("joints", "package_dirs") else (int, float)
        for k, x in enumerate(spec.get(name, [])):
            if not _kind(x, item):
                raise TaskError(f"{where}: {name}[{k}]: expected {_names(item)}, got {x!r}")
    for joint, value in spec.get("held", {}).items():
        if not _kind(value, (int, float)):
            raise TaskError(f"{where}: held.{joint}: expected a number, got {value!r}")
    duration = spec.get("duration", 5.0)
    for k, via in enumerate(spec.get("via", [])):
        key = f"via[{k}]"
        if not isinstance(via, dict):
            raise TaskError(f"{where}: {key}: expected a table ([[via]]), got {via!r}")
        _table(via, VIA_KEYS, where, f"{key}.")
        if "t" not in via:
            raise TaskError(f"{where}: {key}.t: missing (the via's time, s)")
        if not 0.0 < via["t"] < duration:
            raise TaskError(
                f"{where}: {key}.t: {via['t']:g} s is outside the duration (0, {duration:g}) s"
            )
        if "point" not in via and "q" not in via:
            raise TaskError(f"{where}: {key}: give its point (or its joint values q)")
        if via.get("space", "joint") not in SPACES:
            raise TaskError(f"{where}: {key}.space: expected joint or task, got {via['space']!r}")
    for k, item in enumerate(spec.get("obstacles", [])):
        if not isinstance(item, (dict, str)):
            raise TaskError(
                f"{where}: obstacles[{k}]: expected a table ([[obstacles]]) or a text such as "
                f"'sphere:0.4,0,0.3,0.05', got {item!r}"
            )
    _table(spec.get("planner", {}), PLANNER_KEYS, where, "planner.")
    _table(spec.get("checks", {}), CHECK_KEYS, where, "checks.")
    _table(spec.get("cost", {}), dict.fromkeys(COST_KEYS, (int, float)), where, "cost.")
    return spec


def task_record(task: Task) -> dict:
    """The task as a task file's dict (what a result records): joint values for the start and
    goal, each via's time, joint values (its IK), landmark and rotation, space and weight."""
    robot = task.robot
    source = robot.builtin or (str(robot.urdf_path) if robot.urdf_path else robot.name)
    held = {
        j: float(task.q_fixed[i]) for i, j in enumerate(robot.joint_names) if j not in task.joints
    }
    vias = []
    for v in task.vias:
        via = {"t": float(v.t), "q": [float(x) for x in v.q]}
        if v.space == "task" or v.rotation is not None:
            via["point"] = [float(x) for x in v.position]
        if v.rotation is not None:
            via["rotation"] = [[float(x) for x in row] for row in v.rotation]
        via["space"] = v.space
        if v.weight is not None:
            via["weight"] = float(v.weight)
        vias.append(via)
    record = {
        "robot": source,
        "package_dirs": list(robot.package_dirs),
        "frame": robot.frame,
        "joints": list(task.joints),
        "held": held,
        "duration": float(task.duration),
        "dt": float(task.dt),
        "start": [float(x) for x in task.start],
        "goal": [float(x) for x in task.goal],
        "cartesian": False,
        "via": vias,
    }
    if task.obstacles:
        record["obstacles"] = [o.to_dict() for o in task.obstacles]
    return record


def _plain(value: object) -> object:
    """A limit as the record holds it: a number or a list of numbers."""
    arr = np.asarray(value, float)
    return float(arr) if arr.ndim == 0 else [float(x) for x in arr]


def planner_record(method: str, seed: int, config: dict, checks: dict) -> dict:
    """The [planner] and [checks] tables of a recorded task."""
    limits = {k: _plain(v) for k, v in checks.items() if v is not None}
    return {"planner": {"method": method, "seed": seed, "options": dict(config)}, "checks": limits}
