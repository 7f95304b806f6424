"""ROS 2 without ROS: an exported trajectory built into `trajectory_msgs/msg/JointTrajectory` by
rosbags' typestores, and checked as ros2_controllers' joint_trajectory_controller checks a goal.

`build` walks the typestore's own field definitions, so a field the export misses, adds or types
wrongly fails here as it would in a ROS node. `problems` follows the controller's
`validate_trajectory_msg`: joint names, point sizes, strictly increasing times, and (with
`allow_nonzero_velocity_at_trajectory_end` false) a last point at rest within float epsilon.
"""

from __future__ import annotations

import math

import numpy as np
from rosbags.interfaces import Nodetype

JOINT_TRAJECTORY = "trajectory_msgs/msg/JointTrajectory"
#: What the controller takes for zero at the last point: std::numeric_limits<float>::epsilon().
REST = float(np.finfo(np.float32).eps)

_NUMPY = {"float64": np.float64, "float32": np.float32, "int32": np.int32, "uint32": np.uint32}


def build(store, typename: str, value: dict):
    """The message of `typename` holding `value` (a dict as the export writes it)."""
    _, fields = store.fielddefs[typename]
    cls = store.types[typename]
    unknown = set(value) - {name for name, _ in fields}
    if unknown:
        raise KeyError(f"{typename} has no field {sorted(unknown)}")
    return cls(**{name: _field(store, kind, value[name]) for name, kind in fields})


def _field(store, kind, value):
    node, detail = kind
    if node == Nodetype.NAME:
        return build(store, detail, value)
    if node == Nodetype.BASE:
        base = detail[0]
        return str(value) if base == "string" else _NUMPY[base](value).item()
    if node == Nodetype.SEQUENCE:
        (inner, inner_detail), _ = detail
        if inner == Nodetype.BASE and inner_detail[0] in _NUMPY:
            return np.asarray(value, dtype=_NUMPY[inner_detail[0]])
        return [_field(store, (inner, inner_detail), v) for v in value]
    raise TypeError(f"field kind {node} is not used by JointTrajectory")


def problems(msg: dict, joints: list[str] | None = None, rest: float = REST) -> list[str]:
    """What joint_trajectory_controller would refuse in `msg` (a JointTrajectory dict)."""
    out = []
    names = msg["joint_names"]
    if not names or len(set(names)) != len(names) or not all(names):
        out.append(f"joint names must be distinct and non-empty: {names!r}")
    if joints is not None and set(names) != set(joints):
        out.append(f"joint names {names!r} are not the controller's joints {joints!r}")
    points = msg["points"]
    if not points:
        out.append("the trajectory has no point")
    previous = -1
    for k, p in enumerate(points):
        for key in ("positions", "velocities", "accelerations", "effort"):
            size = len(p[key])
            if (key == "positions" and size != len(names)) or size not in (0, len(names)):
                out.append(f"point {k}: {size} {key} for {len(names)} joints")
            if not all(math.isfinite(x) for x in p[key]):
                out.append(f"point {k}: {key} not finite")
        stamp = p["time_from_start"]
        if not 0 <= stamp["nanosec"] < 10**9 or stamp["sec"] < 0:
            out.append(f"point {k}: time_from_start {stamp} is not a duration")
        ns = stamp["sec"] * 10**9 + stamp["nanosec"]
        if ns <= previous:
            out.append(f"point {k}: time_from_start does not increase strictly")
        previous = ns
    if points:
        for name, v in zip(names, points[-1]["velocities"], strict=False):
            if abs(v) > rest:
                out.append(f"joint {name}: velocity {v:.3g} at the last point is not zero")
    return out
