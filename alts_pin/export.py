"""A plan in the formats other tools read: CSV columns and ROS `trajectory_msgs/JointTrajectory`.

CSV (the `csv` module): a header `t,<joint>…,<joint>.velocity…,<joint>.acceleration…` and one
row per grid step (SI units: s, rad or m, rad/s, rad/s²), numbers by `repr` (read back bit for
bit). A header cell that a spreadsheet would run as a formula (it starts with = + - @, a tab or
a CR, as OWASP lists them) or that starts with a quote gets a leading `'` (`csv_cell`), which
`csv_name` takes off again: the file reads back as a demonstration (`alts_pin.demo.read_csv`)
whatever the joints are named; the header is quoted when a name needs it (a comma, a quote, a
line break, outer spaces).
JointTrajectory: `header` (`frame_id`, `stamp`), `joint_names` and `points`, each with
`positions`, `velocities`, `accelerations` and `time_from_start` ({sec, nanosec}), as JSON, or as
YAML (PyYAML's safe dumper: every name and number reads back through `yaml.safe_load`, YAML 1.1
floats such as 1.0e-05 included) for a `.yaml` / `.yml` path. `thin` keeps fewer points (a
rate, or a count), always the ends and the vias, each point exactly as planned.
"""

from __future__ import annotations

import csv
import heapq
import io
import itertools
import json
import math
import os
from pathlib import Path

import numpy as np

from . import arguments
from .errors import ExportError
from .files import write_text
from .result import Result

__all__ = [
    "csv_cell",
    "csv_name",
    "csv_text",
    "joint_trajectory",
    "thin",
    "trajectory_text",
    "write_csv",
    "write_trajectory",
]

#: What makes a spreadsheet read a cell as a formula (OWASP's list), and the quote itself, so
#: that a name that starts with a quote reads back too.
_FORMULA_START = ("=", "+", "-", "@", "\t", "\r", "'")
_YAML_BREAKS = {
    c: f"\\u{c:04x}" for c in (0x7F, *range(0x80, 0xA0), 0x2028, 0x2029, 0xFEFF, 0xFFFE, 0xFFFF)
}


def csv_cell(name: str) -> str:
    """A text cell no spreadsheet runs: a leading `'` before a formula-like start."""
    return f"'{name}" if name.startswith(_FORMULA_START) else name


def csv_name(cell: str) -> str:
    """The name a `csv_cell` holds (one leading `'` taken off)."""
    return cell[1:] if cell.startswith("'") else cell


def _needs_quotes(cell: str) -> bool:
    return cell != cell.strip() or not cell or any(c in cell for c in ',"\r\n')


def _checked(result: Result) -> tuple[np.ndarray, ...]:
    """t, q, q̇, q̈ as float arrays of one length, all finite; ExportError names the array (or
    says that `result` is no Result, or that a joint name is no UTF-8 text)."""
    if not isinstance(result, Result):
        raise ExportError(f"result must be a Result (alts_pin.plan), got {type(result).__name__}")
    for name in result.joint_names:
        if not isinstance(name, str) or not arguments.is_text(name):
            raise ExportError(f"cannot export: joint name {name!r:.40} is no UTF-8 text")
    arrays = tuple(np.asarray(getattr(result, k), dtype=float) for k in ("t", "q", "qd", "qdd"))
    n = len(result.joint_names)
    for name, arr in zip(("t", "q", "qd", "qdd"), arrays, strict=True):
        shape = (len(arrays[0]),) if name == "t" else (len(arrays[0]), n)
        if arr.shape != shape:
            raise ExportError(f"cannot export: {name} has shape {arr.shape}, expected {shape}")
        if not np.isfinite(arr).all():
            raise ExportError(f"cannot export: {name} holds non-finite values (NaN or inf)")
    return arrays


def csv_text(result: Result) -> str:
    """The CSV of `write_csv` as text."""
    t, q, qd, qdd = _checked(result)
    names = list(result.joint_names)
    header = ["t", *names, *(f"{n}.velocity" for n in names), *(f"{n}.acceleration" for n in names)]
    header = [csv_cell(c) for c in header]
    out = io.StringIO()
    quoting = csv.QUOTE_ALL if any(map(_needs_quotes, header)) else csv.QUOTE_MINIMAL
    csv.writer(out, lineterminator="\n", quoting=quoting).writerow(header)
    table = np.column_stack([t, q, qd, qdd]).tolist()
    csv.writer(out, lineterminator="\n").writerows([repr(x) for x in row] for row in table)
    return out.getvalue()


def write_csv(result: Result, path: str | os.PathLike) -> Path:
    """t, q, q̇, q̈ per joint on the grid, joint names in the header; written atomically."""
    return write_text(arguments.path(path, "path", ExportError), csv_text(result))


# ---- thinning ------------------------------------------------------------------------------
def thin(result: Result, rate: float | None = None, points: int | None = None) -> np.ndarray:
    """Grid indices of the points to keep: every k-th step for `rate` Hz (k = round(1 / (rate ·
    dt)), at least 1), or `points` points spread evenly; the ends and the vias always. All of
    them without either."""
    t = _checked(result)[0]
    n = len(t) - 1
    vias = [int(np.argmin(np.abs(t - v.t))) for v in result.vias]
    keep = sorted({0, n, *vias})
    if rate is not None and points is not None:
        raise ExportError("thin a trajectory by a rate or by a number of points, not both")
    if rate is not None:
        if not (isinstance(rate, int | float) and math.isfinite(rate) and rate > 0):
            raise ExportError(f"the rate must be a positive number of Hz, got {rate!r}")
        dt = float(t[1] - t[0]) if n else 1.0
        stride = max(1, round(1.0 / (rate * dt)))
        return np.array(sorted({*range(0, n + 1, stride), *keep}), dtype=int)
    if points is None:
        return np.arange(n + 1)
    if isinstance(points, bool) or not isinstance(points, int | np.integer):
        raise ExportError(f"the number of points must be a whole number, got {points!r}")
    if points < len(keep):
        raise ExportError(
            f"{points} points cannot hold the ends and the {len(vias)} via(s): give at least "
            f"{len(keep)}"
        )
    return _spread(keep, min(int(points), n + 1))


def _spread(keep: list[int], count: int) -> np.ndarray:
    """`keep` and more indices, each in the middle of the widest gap left, up to `count`."""
    gaps = [(-(b - a), a, b) for a, b in itertools.pairwise(keep) if b - a > 1]
    heapq.heapify(gaps)
    out = set(keep)
    while len(out) < count:
        _, a, b = heapq.heappop(gaps)
        mid = (a + b) // 2
        out.add(mid)
        for lo, hi in ((a, mid), (mid, b)):
            if hi - lo > 1:
                heapq.heappush(gaps, (-(hi - lo), lo, hi))
    return np.array(sorted(out), dtype=int)


# ---- JointTrajectory -----------------------------------------------------------------------
def _stamp(seconds: float, what: str) -> dict:
    """{sec, nanosec} of a time in seconds (nanoseconds rounded, carried into sec)."""
    if isinstance(seconds, bool) or not isinstance(seconds, int | float):
        raise ExportError(f"{what} must be a number of seconds, got {seconds!r}")
    if not (math.isfinite(seconds) and 0 <= seconds < 2**31):
        raise ExportError(f"{what} must be in [0, 2^31) s, got {seconds!r}")
    sec, nanosec = divmod(round(seconds * 1e9), 10**9)
    return {"sec": int(sec), "nanosec": int(nanosec)}


def joint_trajectory(
    result: Result,
    indices: object = None,
    *,
    frame_id: str = "",
    stamp: float = 0.0,
) -> dict:
    """The plan as a `trajectory_msgs/JointTrajectory` message (a plain dict): the grid points
    `indices` (default all; see `thin`), `header.frame_id` and `header.stamp` (s; 0: start on
    receipt)."""
    t, q, qd, qdd = _checked(result)
    if not isinstance(frame_id, str):
        raise ExportError(f"frame_id must be a string, got {type(frame_id).__name__}")
    try:
        idx = np.arange(len(t)) if indices is None else np.asarray(indices, dtype=int)
    except (TypeError, ValueError, OverflowError):
        raise ExportError(
            f"indices must be grid indices (whole numbers), got {indices!r:.40}"
        ) from None
    if idx.ndim != 1 or (idx.size and (idx.min() < 0 or idx.max() >= len(t))):
        raise ExportError(f"indices must be a list of grid indices in [0, {len(t) - 1}]")
    points = []
    for i in idx.tolist():
        points.append(
            {
                "positions": q[i].tolist(),
                "velocities": qd[i].tolist(),
                "accelerations": qdd[i].tolist(),
                "effort": [],
                "time_from_start": _stamp(float(t[i] - t[0]), "a point's time"),
            }
        )
    ns = [p["time_from_start"]["sec"] * 10**9 + p["time_from_start"]["nanosec"] for p in points]
    if any(b <= a for a, b in itertools.pairwise(ns)):
        raise ExportError("points closer than 1 ns: time_from_start would not increase")
    return {
        "header": {"stamp": _stamp(stamp, "the stamp"), "frame_id": frame_id},
        "joint_names": list(result.joint_names),
        "points": points,
    }


def trajectory_text(msg: dict, fmt: str = "yaml") -> str:
    """A JointTrajectory dict as YAML (PyYAML's safe dumper) or JSON, both UTF-8 text."""
    if fmt == "json":
        text = json.dumps(msg, indent=1, ensure_ascii=False, allow_nan=False)
        # characters a YAML reader takes for line breaks or a byte-order mark, escaped (only
        # strings can hold them): the JSON file also reads back through yaml.safe_load
        return text.translate(_YAML_BREAKS) + "\n"
    import yaml  # here: planning imports this module (through demo) and needs no YAML

    dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)  # libyaml when present: faster
    return yaml.dump(
        msg, Dumper=dumper, sort_keys=False, allow_unicode=True, default_flow_style=None
    )


def trajectory_format(path: str | os.PathLike) -> str:
    """ "yaml" for a .yaml / .yml path and for "-" (stdout), else "json"."""
    name = os.fspath(path)
    return "yaml" if name == "-" or Path(name).suffix.lower() in (".yaml", ".yml") else "json"


def write_trajectory(
    result: Result,
    path: str | os.PathLike,
    *,
    rate: float | None = None,
    points: int | None = None,
    frame_id: str = "",
    stamp: float = 0.0,
) -> Path:
    """Write `joint_trajectory(result)`, thinned by `rate` or `points` (`thin`): YAML for a
    .yaml / .yml path, else JSON; atomically."""
    name = arguments.path(path, "path", ExportError)
    msg = joint_trajectory(result, thin(result, rate, points), frame_id=frame_id, stamp=stamp)
    return write_text(name, trajectory_text(msg, trajectory_format(name)))
