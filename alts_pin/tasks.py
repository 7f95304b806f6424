"""Tasks as data: start, goal and via points in the joint space of the planned joints.

`make_task` builds a task on any robot (the paper's presets are in alts_pin/paper/presets.py).
Cartesian points are turned into joint values in one place, `_resolve_points`, by IK seeded from
the previous point's solution, so a task stays on one IK branch and is reproducible for a seed.
Conventions: times in s, joint values in rad (or m for prismatic joints; a continuous joint is an
angle too), positions in m in Pinocchio's world frame; all of the robot's joints not in `joints`
stay at `q_fixed`, and mimic joints follow their master.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from . import arguments
from .chains import check_moves_frame
from .errors import IKError, TaskError
from .ik import pose_from_xyzrpy
from .obstacles import Box, Capsule, Obstacle, Sphere, obstacle_from_dict
from .robot import Robot
from .urdf import load_robot

__all__ = ["Task", "Via", "make_task", "via_pairs"]

_GRID_TOL = 1e-6  # how far (in steps) a time may be off the dt grid from rounding
#: The most time steps a task may have: a plan holds K rollouts × D joints × N steps at once
#: (10 × 50 × 20,000 doubles is 80 MB per array), and eq. (31) sums per step.
MAX_STEPS = 20_000
#: The most planned joints (the learning core is sized D × N × 2Γ per basis).
MAX_JOINTS = 50


def _frozen_array(value: object, what: str) -> np.ndarray:
    arr = np.array(value, dtype=float)  # a copy: the task must not change under the caller
    if arr.ndim != 1:
        raise TaskError(f"{what}: expected a 1-D list of numbers, got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise TaskError(f"{what}: values must be finite, got {arr.tolist()}")
    arr.setflags(write=False)
    return arr


SPACES = ("joint", "task")


@dataclass(frozen=True, eq=False)
class Via:
    """A via point: time `t` (s), planned-joint values `q`, Cartesian `position` (m) or None,
    the landmark's `rotation` (3, 3) where a pose was given, and the `space` it is scored in.

    `position` is the landmark of a Cartesian via point, or the FK of `q` for a joint one. A
    via in "joint" space is met by the joint values `q` (the IK of a landmark); in "task" space
    by the frame's position (and orientation, with a `rotation`) at time `t`, measured by FK.
    `weight` overrides the cost's weight of this landmark (per m²), None: the cost's.
    """

    t: float
    q: np.ndarray
    position: np.ndarray | None = None
    rotation: np.ndarray | None = None
    space: str = "joint"
    weight: float | None = None

    def __post_init__(self) -> None:
        try:
            t = float(self.t)
        except (TypeError, ValueError):
            raise TaskError(f"via time must be a number of seconds, got {self.t!r}") from None
        if not math.isfinite(t):
            raise TaskError(f"via time must be finite, got {t}")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "q", _frozen_array(self.q, f"via at {t:g} s"))
        if self.position is not None:
            p = _frozen_array(self.position, f"via at {t:g} s, position")
            if p.shape != (3,):
                raise TaskError(f"via at {t:g} s: position needs 3 coordinates, got {p.size}")
            object.__setattr__(self, "position", p)
        if self.rotation is not None:
            r = np.array(self.rotation, dtype=float)
            if r.shape != (3, 3) or not np.isfinite(r).all():
                raise TaskError(f"via at {t:g} s: rotation must be a finite 3×3 matrix")
            if np.abs(r @ r.T - np.eye(3)).max() > 1e-6 or np.linalg.det(r) < 0:
                raise TaskError(f"via at {t:g} s: rotation is not a rotation matrix")
            r.setflags(write=False)
            object.__setattr__(self, "rotation", r)
        if self.space not in SPACES:
            raise TaskError(f"via at {t:g} s: space must be joint or task, got {self.space!r}")
        if self.weight is not None:
            try:
                w = float(self.weight)
            except (TypeError, ValueError):
                raise TaskError(f"via at {t:g} s: weight must be a number") from None
            if not (math.isfinite(w) and w > 0):
                raise TaskError(f"via at {t:g} s: weight must be positive and finite, got {w}")
            object.__setattr__(self, "weight", w)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Via):
            return NotImplemented
        return (
            self.t == other.t
            and np.array_equal(self.q, other.q)
            and _same(self.position, other.position)
            and _same(self.rotation, other.rotation)
            and (self.space, self.weight) == (other.space, other.weight)
        )

    __hash__ = None  # type: ignore[assignment]  # arrays: equal-by-value, not hashable


@dataclass(frozen=True, eq=False)
class Task:
    """Move `joints` of `robot` from `start` to `goal` through `vias` in `duration` s, step `dt`.

    `start`, `goal` and each `Via.q` hold values of the planned joints only (D = len(joints));
    `q_fixed` (nq,) holds the other joints (default zeros, clipped into the limits); a mimic
    joint cannot be planned, and its value in `q_fixed` follows its master. `obstacles` are
    fixed in the world (alts_pin/obstacles.py; their dict form is accepted too).
    """

    robot: Robot
    joints: tuple[str, ...]
    start: np.ndarray
    goal: np.ndarray
    vias: tuple[Via, ...] = ()
    duration: float = 5.0
    dt: float = 0.01
    q_fixed: np.ndarray | None = field(default=None)
    obstacles: tuple[Obstacle, ...] = ()

    def __post_init__(self) -> None:
        r = self.robot
        if not isinstance(r, Robot):
            raise TaskError(f"robot must be a Robot (see load_robot), got {type(r).__name__}")
        joints = (self.joints,) if isinstance(self.joints, str) else tuple(self.joints)
        if not joints or not all(isinstance(j, str) and j.strip() for j in joints):
            raise TaskError(f"a task needs named planned joints, got {list(joints)!r}")
        if len(joints) > MAX_JOINTS:
            raise TaskError(f"{len(joints)} planned joints; at most {MAX_JOINTS} are planned")
        if len(set(joints)) != len(joints):
            raise TaskError(f"planned joints repeat a name: {', '.join(joints)}")
        idx = r.joint_indices(joints)  # TaskError on an unknown name
        r.check_plannable(joints)
        check_moves_frame(r, joints)
        object.__setattr__(self, "joints", joints)
        lo, hi = r.lower[idx], r.upper[idx]

        def planned(value: object, what: str) -> np.ndarray:
            arr = _frozen_array(value, what)
            if arr.shape != (len(joints),):
                raise TaskError(
                    f"{what}: expected {len(joints)} joint values ({', '.join(joints)}), "
                    f"got {arr.size}"
                )
            _check_limits(arr, lo, hi, joints, what)
            return arr

        object.__setattr__(self, "start", planned(self.start, "start"))
        object.__setattr__(self, "goal", planned(self.goal, "goal"))

        if self.q_fixed is None:
            qf = r.default_q_fixed()
        else:
            qf = r.follow_mimic(r.check_q(self.q_fixed))
            _check_limits(qf, r.lower, r.upper, r.joint_names, "q_fixed")
        qf.setflags(write=False)
        object.__setattr__(self, "q_fixed", qf)

        self._check_grid()

        vias = (self.vias,) if isinstance(self.vias, Via) else tuple(self.vias)
        last = 0
        for v in vias:
            if not isinstance(v, Via):
                raise TaskError(f"vias must be Via objects, got {type(v).__name__}")
            what = f"via at {v.t:g} s"
            if not 0.0 < v.t < self.duration:
                raise TaskError(f"{what}: time must lie strictly inside (0, {self.duration:g}) s")
            k = v.t / self.dt
            if abs(k - round(k)) > _GRID_TOL:
                raise TaskError(f"{what}: time is not on the dt = {self.dt:g} s grid")
            if round(k) < 1:
                raise TaskError(f"{what}: a via needs at least one step after the start (dt)")
            if round(k) >= self.n_steps:
                raise TaskError(f"{what}: a via needs at least one step before the goal (dt)")
            if round(k) <= last:
                raise TaskError(f"{what}: via times must be strictly increasing")
            last = round(k)
            planned(v.q, what)
        object.__setattr__(self, "vias", vias)
        object.__setattr__(self, "obstacles", _obstacles(self.obstacles))

    # ---- helpers -------------------------------------------------------------------------
    def _check_grid(self) -> None:
        """duration and dt as positive floats, duration a whole number (>= 2) of steps."""
        for name in ("duration", "dt"):
            value = getattr(self, name)
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise TaskError(f"{name} must be a number of seconds, got {value!r}") from None
            if not (math.isfinite(value) and value > 0):
                raise TaskError(f"{name} must be a positive number of seconds, got {value}")
            object.__setattr__(self, name, value)
        steps = self.duration / self.dt
        if steps > MAX_STEPS:  # before anything is allocated: memory grows with the steps
            raise TaskError(
                f"duration {self.duration:g} s at dt = {self.dt:g} s is {steps:.3g} time steps; "
                f"at most {MAX_STEPS} are planned: use a larger dt"
            )
        if abs(steps - round(steps)) > _GRID_TOL or round(steps) < 2:
            raise TaskError(
                f"duration {self.duration:g} s must be a whole number (>= 2) of dt = {self.dt:g} s"
            )

    def __repr__(self) -> str:
        vias = ", ".join(f"{v.t:g}" for v in self.vias)
        return (
            f"Task({self.robot.name!r}, {self.n_joints} joints, "
            f"{len(self.vias)} via{'s' * (len(self.vias) != 1)}{f' at {vias} s' if vias else ''}, "
            f"{self.duration:g} s, dt {self.dt:g} s)"
        )

    @property
    def n_joints(self) -> int:
        """D, the number of planned joints."""
        return len(self.joints)

    @property
    def joint_index(self) -> np.ndarray:
        """Indices of the planned joints into a full configuration q (nq,)."""
        return self.robot.joint_indices(self.joints)

    @property
    def n_steps(self) -> int:
        """N = round(duration / dt)."""
        return round(self.duration / self.dt)

    @property
    def via_steps(self) -> tuple[int, ...]:
        """Grid index m = round(t / dt) of each via point."""
        return tuple(round(v.t / self.dt) for v in self.vias)

    def via_position(self, via: Via) -> np.ndarray:
        """Where the frame must be at `via` (m, world): its landmark, else the FK of its q."""
        if via.position is not None:
            return via.position
        return self.robot.position(self.full_q(via.q))

    def full_q(self, qp: object) -> np.ndarray:
        """Map planned-joint values (..., D) to full configurations (..., nq) using `q_fixed`."""
        return self.robot.full_configurations(self.joints, qp, self.q_fixed)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Task):
            return NotImplemented
        return (
            (self.robot is other.robot or _same_robot(self.robot, other.robot))
            and self.joints == other.joints
            and np.array_equal(self.start, other.start)
            and np.array_equal(self.goal, other.goal)
            and self.vias == other.vias
            and self.duration == other.duration
            and self.dt == other.dt
            and np.array_equal(self.q_fixed, other.q_fixed)
            and self.obstacles == other.obstacles
        )

    __hash__ = None  # type: ignore[assignment]


def _obstacles(items: object) -> tuple[Obstacle, ...]:
    """A task's obstacles as a tuple of Obstacle objects (their dict form read)."""
    if isinstance(items, (Sphere, Box, Capsule)):
        items = (items,)
    if isinstance(items, (str, bytes)) or not hasattr(items, "__iter__"):
        raise TaskError(f"obstacles: expected a list of spheres, boxes or capsules, got {items!r}")
    out = []
    for k, o in enumerate(items, 1):
        if isinstance(o, dict):
            o = obstacle_from_dict(o, f"obstacle {k}")
        if not isinstance(o, (Sphere, Box, Capsule)):
            raise TaskError(f"obstacle {k}: expected a Sphere, Box or Capsule, got {o!r}")
        out.append(o)
    return tuple(out)


def _same(a: np.ndarray | None, b: np.ndarray | None) -> bool:
    return (a is None and b is None) or (a is not None and b is not None and np.array_equal(a, b))


def _same_robot(a: Robot, b: Robot) -> bool:
    return (a.name, a.frame, a.urdf_path, a.joint_names) == (
        b.name,
        b.frame,
        b.urdf_path,
        b.joint_names,
    )


def _check_limits(arr, lo, hi, names, what) -> None:
    # A small slack: IK results are clipped exactly, hand-written values may round.
    bad = np.flatnonzero((arr < lo - 1e-9) | (arr > hi + 1e-9))
    if bad.size:
        j = int(bad[0])
        raise TaskError(
            f"{what}: {names[j]} = {arr[j]:.6g} is outside its limits [{lo[j]:.6g}, {hi[j]:.6g}]"
        )


# ---- Cartesian -> joint: the one place ---------------------------------------------------
def _is_pose(value: object) -> bool:
    # Duck-typed pinocchio.SE3, so that tasks.py need not import Pinocchio (robot.py does).
    return hasattr(value, "translation") and hasattr(value, "rotation") and hasattr(value, "act")


# 68 lines on purpose: one pass over the labelled points keeps the IK seeding chain (each point
# seeded from the previous one's solution, which makes a task reproducible) in one place.
def _resolve_points(
    robot: Robot,
    joints: tuple[str, ...],
    q_fixed: np.ndarray,
    points: Sequence[tuple[str, object]],
    *,
    cartesian: bool | None,
    seed: object,
    rng: np.random.Generator,
) -> list[tuple[np.ndarray, np.ndarray, np.ndarray | None]]:
    """Planned-joint values, Cartesian position (m) and the rotation where a pose was given, of
    each labelled point, in order.

    A point is joint values (D numbers), a Cartesian position (3 numbers), a pose (6 numbers:
    x, y, z, roll, pitch, yaw, R = Rz·Ry·Rx as Pinocchio's `rpy.rpyToMatrix` reads them) — the
    last two with D == 3 or 6 only if `cartesian` is True — or an SE3. Cartesian points and
    poses are solved by IK moving only `joints`,
    seeded from `seed` for the first one (default: the previous point, else `q_fixed`) and from
    the previous point's solution afterwards, `seed` then being the next posture tried (before
    the neutral one, the middle of the limits and the random restarts of `Robot.ik`).
    """
    D = len(joints)
    idx = robot.joint_indices(joints)
    prev: np.ndarray | None = None
    given = None
    if seed is not None:  # its planned joints only: IK holds the others at q_fixed
        posture = _posture(robot, seed, "IK seed", joints, q_fixed)
        given = robot.full_configurations(joints, posture[idx], q_fixed)
    first = True
    out = []
    for label, value in points:
        if _is_pose(value):
            target: object = value
        else:
            arr = np.asarray(value, dtype=float)
            if arr.ndim != 1:
                raise TaskError(f"{label}: expected a list of numbers, got shape {arr.shape}")
            if not np.isfinite(arr).all():
                raise TaskError(f"{label}: values must be finite, got {arr.tolist()}")
            cart = arr.size in (3, 6) and (
                cartesian is True or (cartesian is None and D != arr.size)
            )
            if arr.size == D and not cart:
                q = robot.full_configurations(joints, arr, q_fixed)
                out.append((arr.copy(), robot.position(q), None))
                prev = q
                continue
            if not cart:
                hint = (
                    f" ({D} values are Cartesian only with cartesian=True)" if D in (3, 6) else ""
                )
                what = "" if cartesian is False else " or a position x,y,z (m) or pose x,y,z,r,p,y"
                raise TaskError(
                    f"{label}: expected {D} joint values ({', '.join(joints)}){what}, "
                    f"got {arr.size}{hint}"
                )
            target = arr if arr.size == 3 else pose_from_xyzrpy(arr)
        start = prev if prev is not None else q_fixed
        if given is None:
            extra: tuple[np.ndarray, ...] = ()
        elif first:
            start, extra = given, (start,)
        else:
            extra = (given,)
        first = False
        try:
            q = robot.ik(target, start, rng, joints=joints, seeds=extra)
        except IKError as exc:
            raise IKError(f"{label}: {exc}") from None
        if _is_pose(target):
            out.append((q[idx].copy(), target.translation.copy(), target.rotation.copy()))
        else:
            out.append((q[idx].copy(), np.asarray(target, float), None))
        prev = q
    return out


def _posture(robot: Robot, value: object, what: str, joints=None, base=None) -> np.ndarray:
    """`Robot.posture`, its TaskError saying which argument was wrong."""
    try:
        return robot.posture(value, joints, base)
    except TaskError as exc:
        raise TaskError(f"{what}: {exc}") from None


def via_pairs(
    times: Sequence[float], points: Sequence[object], default_time: float | None = None
) -> list[tuple[float, object]]:
    """(t, point) pairs from via times and via points given apart: one point per time, or one
    point for every time; a single point without a time is placed at `default_time`."""
    times, points = list(times), list(points)
    if points and not times and default_time is not None and len(points) == 1:
        times = [default_time]
    if not points and not times:
        return []
    if not points:
        raise TaskError(f"{len(times)} via time(s) but no via point: give a point for them")
    if not times:
        raise TaskError(f"{len(points)} via points but no via time: give one time per point")
    if len(points) == 1:
        points = points * len(times)
    if len(points) != len(times):
        raise TaskError(
            f"{len(points)} via points for {len(times)} via times: give one point per time, "
            "or a single point for every time"
        )
    return list(zip(times, points, strict=True))


def make_task(
    robot: Robot | str,
    start: object,
    goal: object,
    vias: Sequence[tuple[float, object]] = (),
    joints: Sequence[str] | None = None,
    duration: float = 5.0,
    dt: float = 0.01,
    rng: np.random.Generator | None = None,
    *,
    cartesian: bool | None = None,
    q_fixed: object = None,
    seed: object = None,
    space: str = "joint",
    obstacles: Sequence[Obstacle] = (),
) -> Task:
    """A task on any robot; start, goal and each via value may be joint values or Cartesian.

    `vias` is a list of (t, value) pairs (sorted by time here). A value of D = len(joints)
    numbers is joint values, of 3 numbers a position (m, world) solved by IK — when D == 3 only
    with `cartesian=True` (then every 3-value point is Cartesian); `cartesian=False` means joint
    values only. An SE3 value is a full pose. `joints` defaults to `robot.default_joints` (the
    chain from the base to the frame); `q_fixed` holds the others: nq values or a {joint: value}
    mapping over `default_q_fixed()`. `seed` (a posture: D planned or nq values, or a mapping)
    seeds the first IK and is tried for every later one; `rng` (default seeded 0) drives the
    IK restarts. `space` "task" scores every via by the frame's pose at its time (a landmark)
    instead of by its IK's joint values ("joint", the paper's way). `obstacles` (spheres, boxes,
    capsules of alts_pin/obstacles.py) are fixed in the world.
    """
    arguments.task_arguments(
        robot, start, goal, vias, joints, duration, dt, rng, cartesian, q_fixed, seed
    )
    if space not in SPACES:
        raise TaskError(f"space must be joint or task, got {space!r}")
    if isinstance(robot, str):
        robot = load_robot(robot)
    if isinstance(joints, str):
        joints = (joints,)
    joints = tuple(robot.default_joints if joints is None else joints)
    robot.joint_indices(joints)  # unknown names fail here, before any IK
    robot.check_plannable(joints)
    check_moves_frame(robot, joints)
    qf = robot.default_q_fixed() if q_fixed is None else _posture(robot, q_fixed, "q_fixed")
    rng = np.random.default_rng(0) if rng is None else rng

    pairs = []
    for item in vias:
        try:
            t, value = item
            t = float(t)
        except (TypeError, ValueError):
            raise TaskError(f"each via must be a (time, value) pair, got {item!r}") from None
        pairs.append((t, value))
    pairs.sort(key=lambda p: p[0])  # stable: equal times keep their order (Task rejects them)

    labelled = [("start", start), *((f"via at {t:g} s", v) for t, v in pairs), ("goal", goal)]
    resolved = _resolve_points(robot, joints, qf, labelled, cartesian=cartesian, seed=seed, rng=rng)
    (q_start, _, _), *mid, (q_goal, _, _) = resolved
    via_objs = tuple(Via(t, q, p, r, space) for (t, _), (q, p, r) in zip(pairs, mid, strict=True))
    return Task(robot, joints, q_start, q_goal, via_objs, duration, dt, qf, obstacles)
