"""A plan in the formats other tools read: CSV columns and ROS `trajectory_msgs/JointTrajectory`.

CSV: a header `t,<joint>…,<joint>.velocity…,<joint>.acceleration…` and one row per grid step
(SI units: s, rad or m, rad/s, rad/s²). The position columns are named by the joints, so the
file reads back as a demonstration (`alts_pin.demo.read_csv`).
JointTrajectory: `joint_names` and `points`, each with `positions`, `velocities`,
`accelerations` and `time_from_start` ({sec, nanosec}), as JSON, or as YAML for a `.yaml` /
`.yml` path (the layout `ros2 topic pub` and `rosbag` tools show).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

from .files import write_text
from .result import Result

__all__ = ["joint_trajectory", "write_csv", "write_trajectory"]


def csv_text(result: Result) -> str:
    """The CSV of `write_csv` as text."""
    names = list(result.joint_names)
    header = ["t", *names, *(f"{n}.velocity" for n in names), *(f"{n}.acceleration" for n in names)]
    table = np.column_stack([result.t, result.q, result.qd, result.qdd])
    rows = (",".join(repr(float(x)) for x in row) for row in table)
    return "\n".join([",".join(header), *rows]) + "\n"


def write_csv(result: Result, path: str | os.PathLike) -> Path:
    """t, q, q̇, q̈ per joint on the grid, joint names in the header; written atomically."""
    return write_text(path, csv_text(result))


def joint_trajectory(result: Result) -> dict:
    """The plan as a `trajectory_msgs/JointTrajectory` message (a plain dict)."""
    points = []
    for i, t in enumerate(result.t):
        sec = math.floor(t + 1e-12)
        nanosec = min(round((t - sec) * 1e9), 999_999_999)
        points.append(
            {
                "positions": result.q[i].tolist(),
                "velocities": result.qd[i].tolist(),
                "accelerations": result.qdd[i].tolist(),
                "effort": [],
                "time_from_start": {"sec": int(sec), "nanosec": int(nanosec)},
            }
        )
    return {
        "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
        "joint_names": list(result.joint_names),
        "points": points,
    }


def write_trajectory(result: Result, path: str | os.PathLike) -> Path:
    """Write `joint_trajectory(result)`: YAML for a .yaml / .yml path, else JSON; atomically."""
    msg = joint_trajectory(result)
    if Path(path).suffix.lower() in (".yaml", ".yml"):
        return write_text(path, _yaml(msg))
    return write_text(path, json.dumps(msg, indent=1) + "\n")


def _yaml(msg: dict) -> str:
    """Block YAML of a JointTrajectory dict (numbers, strings, flat lists and nested maps)."""
    lines = [
        "header:",
        "  stamp:",
        "    sec: 0",
        "    nanosec: 0",
        "  frame_id: ''",
        "joint_names:",
        *(f"- {json.dumps(n)}" for n in msg["joint_names"]),
        "points:",
    ]
    for p in msg["points"]:
        lines += [
            f"- positions: {_flow(p['positions'])}",
            f"  velocities: {_flow(p['velocities'])}",
            f"  accelerations: {_flow(p['accelerations'])}",
            "  effort: []",
            "  time_from_start:",
            f"    sec: {p['time_from_start']['sec']}",
            f"    nanosec: {p['time_from_start']['nanosec']}",
        ]
    return "\n".join(lines) + "\n"


def _flow(values: list[float]) -> str:
    return "[" + ", ".join(repr(float(v)) for v in values) + "]"
