"""The paper's tasks (Sec. V) as presets: SCARA, planar10 and UR5, one or two via points.

Built with the library's `make_task`, so a preset is a task like any user's: the SCARA and
planar10 points are joint values, the UR5 points are tool0 positions (mm in the URDF's `base`
frame) solved by IK from a fixed seed. docs/robots.md says how each point of the paper is read.
"""

from __future__ import annotations

import functools
import math
import numbers
from collections.abc import Sequence

import numpy as np

from ..arguments import paper_task_arguments
from ..errors import AltsPinError, TaskError
from ..robot import Robot
from ..tasks import Task, make_task
from ..urdf import load_robot

__all__ = ["DEFAULT_VIA_TIME", "PAPER_ROBOTS", "UR5_SEED", "paper_task", "preset_task"]

#: Robots with a preset task in the paper.
PAPER_ROBOTS = ("scara", "planar10", "ur5")

#: The via time of the paper's one-via figures (Figs. 3–5), and of a lone via point given
#: without a time.
DEFAULT_VIA_TIME = 1.5

#: Fixed IK seed of the UR5 task: the UR "ready" pose (upper arm up, elbow bent, tool down)
#: turned π/2 towards the task's side (+y in the world). All three points then lie on this
#: elbow-up branch and the largest joint move between consecutive points stays below 1.2 rad.
UR5_SEED = (math.pi / 2, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0)

# The paper's UR5 points (mm) of tool0 in the URDF's `base` frame (the UR controller's base).
_UR5_START_MM = (83.88, -175.09, 601.31)
_UR5_GOAL_MM = (91.23, -630.98, -296.22)
_UR5_LANDMARK_MM = (-325.92, -552.71, 231.54)

_SCARA = {
    "joints": ("q1", "q2", "q3"),
    "start": (0.0, 0.0, 0.0),
    "goal": (0.7068, 1.17964, 0.0),
    "via": (0.0, 0.6435, 0.0),
    "two_via": (((1.15, (0.5, 0.2, 0.0)), (1.60, (0.2, 0.8, 0.0)))),
}
_PLANAR10_VIA = (0.3, 0.2, 0.4, 0.2, 0.1, 0.2, 0.2, 0.2, 0.2, 0.2)
# The paper's planar-10 Cartesian points (2.541, 8.224) and (-0.5281, 6.654) do not fit 10 cm
# links in cm; read in units of link length (dm) they lie next to the one-via point. In metres:
_PLANAR10_TWO_VIA = ((1.15, (0.2541, 0.8224, 0.0)), (1.60, (-0.05281, 0.6654, 0.0)))


def paper_task(
    robot: Robot | str,
    via: float | Sequence[float] | None = None,
    two_via: bool = False,
    rng: np.random.Generator | None = None,
    *,
    duration: float = 5.0,
    dt: float = 0.01,
) -> Task:
    """The paper's task for `scara`, `planar10` or `ur5` (5 s, dt = 0.01 s).

    One-via: the preset via point at each time in `via` (default 1.5 s). Two-via (scara,
    planar10): the two preset points, at 1.15 s and 1.60 s or at the two times given in `via`.
    See docs/robots.md for the presets and how the Cartesian ones are read.
    """
    paper_task_arguments(robot, via, two_via, rng, duration, dt)
    if isinstance(robot, str):
        robot = load_robot(robot)
    if robot.builtin not in PAPER_ROBOTS:  # by the built-in name, never a file's <robot name>
        what = f"robot {robot.name!r}" + (" (a URDF file)" if robot.builtin is None else "")
        raise TaskError(
            f"the paper has no task for {what}: it has tasks for the built-in "
            f"{', '.join(PAPER_ROBOTS)}; build one with make_task or give start/goal/via points"
        )
    if (duration, dt) != (5.0, 0.01):  # Sec. V: eq. (31)'s sums are per step, not per second
        raise TaskError(
            f"the paper's tasks take 5 s at dt = 0.01 s (asked: {duration:g} s, dt = {dt:g} s); "
            "for another grid build the task with make_task (give start/goal/via points)"
        )
    times = _via_times(via, two_via)
    if robot.builtin == "scara":
        return _scara(robot, times, two_via, rng)
    if robot.builtin == "planar10":
        return _planar10(robot, times, two_via, rng)
    return _ur5(robot, times, two_via, rng)


def _scara(robot: Robot, times: tuple[float, ...], two_via: bool, rng) -> Task:
    if two_via:
        presets = _SCARA["two_via"]
        ts = times or tuple(p[0] for p in presets)
        vias = [(t, q) for t, (_, q) in zip(ts, presets, strict=True)]
    else:
        vias = [(t, _SCARA["via"]) for t in times or (DEFAULT_VIA_TIME,)]
    return make_task(
        robot, _SCARA["start"], _SCARA["goal"], vias, _SCARA["joints"], rng=rng, cartesian=False
    )


def _planar10(robot: Robot, times: tuple[float, ...], two_via: bool, rng) -> Task:
    joints = tuple(f"q{k}" for k in range(1, 11))
    if two_via:
        ts = times or tuple(p[0] for p in _PLANAR10_TWO_VIA)
        vias = [(t, p) for t, (_, p) in zip(ts, _PLANAR10_TWO_VIA, strict=True)]
        seed: object = _PLANAR10_VIA  # the redundant arm stays near the one-via posture
    else:
        vias = [(t, _PLANAR10_VIA) for t in times or (DEFAULT_VIA_TIME,)]
        seed = None
    return make_task(robot, np.zeros(10), np.full(10, 0.5), vias, joints, rng=rng, seed=seed)


def _ur5(robot: Robot, times: tuple[float, ...], two_via: bool, rng) -> Task:
    if two_via:
        raise TaskError("the paper has no two-via task for ur5: use --task one-via")
    if robot.frame != "tool0":
        raise TaskError(
            f"the paper's UR5 points are positions of tool0, but the robot was loaded with frame "
            f"{robot.frame!r}"
        )
    try:
        base = robot.frame_placement("base")
    except AltsPinError:
        raise TaskError("ur5: the URDF has no 'base' frame for the paper's points") from None

    def world(mm: tuple[float, float, float]) -> np.ndarray:
        return base.act(np.asarray(mm, dtype=float) / 1000.0)

    vias = [(t, world(_UR5_LANDMARK_MM)) for t in times or (DEFAULT_VIA_TIME,)]
    return make_task(robot, world(_UR5_START_MM), world(_UR5_GOAL_MM), vias, rng=rng, seed=UR5_SEED)


def _via_times(via: float | Sequence[float] | None, two_via: bool) -> tuple[float, ...]:
    """The via times asked for, () for the presets; TaskError on a wrong count."""
    if via is None:
        return ()
    times = (via,) if isinstance(via, numbers.Real) else tuple(via)
    try:
        times = tuple(float(t) for t in times)
    except (TypeError, ValueError):
        raise TaskError(f"via times must be numbers of seconds, got {via!r}") from None
    if two_via and len(times) != 2:
        raise TaskError(f"a two-via task needs two via times, got {len(times)}")
    if not times:
        raise TaskError("give at least one via time")
    return times


# ---- cached per process: a sweep's runs share their robot and tasks -----------------------------
@functools.cache
def _robot(name: str) -> Robot:
    """The robot, loaded once per process (each joblib / dask worker has its own cache)."""
    return load_robot(name)


@functools.lru_cache(maxsize=64)
def preset_task(robot: str, task: str, via: tuple[float, ...]) -> Task:
    """The paper's `task` ("one-via" or "two-via") for robot `robot` at via times `via`, cached."""
    return paper_task(_robot(robot), via=via, two_via=task == "two-via")
