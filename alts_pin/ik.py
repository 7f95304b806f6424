"""Inverse kinematics of a `Robot` (called as `Robot.ik`): damped least squares from several seeds.

Works in the robot's joint values (angles; Pinocchio's cos/sin only inside `model_q`), moves only
the active joints, and says on failure whether the point lies beyond the chain's reach or merely
was not found within the joint limits.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from .errors import IKError, TaskError

if TYPE_CHECKING:  # robot.py imports this module: the type only, no import cycle
    from .robot import Robot

__all__ = ["reach", "solve"]

_TWO_PI = 2.0 * math.pi

#: The farthest a Cartesian target may lie (m): IK squares its errors, 1e308 would overflow.
MAX_COORDINATE = 1e6


def solve(
    robot: Robot,
    target: object,
    q0: object,
    rng: np.random.Generator | None,
    joints: Sequence[str] | None,
    seeds: Sequence[object],
    tol: float,
    max_iter: int,
    restarts: int,
    damping: float,
) -> np.ndarray:
    """`Robot.ik` (see there): a configuration (nq,) putting the frame at `target`."""
    is_pose = isinstance(target, pin.SE3)
    where = f"{robot.name} IK target"
    if is_pose:
        _check_point(target.translation, where)
    goal = target.copy() if is_pose else _check_point(target, where)
    names = robot.free_joints if joints is None else tuple(joints)
    robot.check_plannable(names)
    active = robot.joint_indices(names)
    seed = robot.follow_mimic(robot.neutral() if q0 is None else robot.check_q(q0))
    rng = np.random.default_rng(0) if rng is None else rng
    lo, hi = robot.sampling_box()

    starts = _starts(robot, seed, active, seeds)
    best_q, best_err = seed, math.inf
    for attempt in range(len(starts) + restarts):
        if attempt < len(starts):
            start = starts[attempt]
        else:  # the rng drives only these, so a task is reproducible for a seed
            start = seed.copy()
            start[active] = lo[active] + rng.random(active.size) * (hi[active] - lo[active])
            start = robot.follow_mimic(start)
        q = _dls(robot, start, goal, is_pose, active, tol, max_iter, damping)
        q = _into_limits(robot, q, seed)  # nearest the caller's seed: stay on its branch
        err = _error(robot, q, goal, is_pose)
        if err < best_err:
            best_q, best_err = q, err
        # Wrapping by 2π and clipping a rounding slack may cost a few ulps: allow for them.
        if err <= tol * (1 + 1e-6) + 1e-14:
            return q
    raise IKError(_failure(robot, goal, is_pose, best_q, len(starts) + restarts, active))


def _starts(
    robot: Robot, seed: np.ndarray, active: np.ndarray, seeds: Sequence[object]
) -> list[np.ndarray]:
    """The deterministic starts: the seed, the given postures, neutral, middle of the limits.

    Only the active joints come from each posture (the others stay held at the seed's values);
    a start equal to an earlier one is tried once.
    """
    out = [seed.copy()]
    for posture in [*(robot.check_q(s) for s in seeds), robot.neutral(), robot.middle()]:
        start = seed.copy()
        start[active] = posture[active]
        start = robot.follow_mimic(start)
        if not any(np.array_equal(start, s) for s in out):
            out.append(start)
    return out


def _residual(
    robot: Robot, q: np.ndarray, goal: object, is_pose: bool, active: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Error vector e and its Jacobian de/dq over the active joints."""
    model, data, fid = robot.model, robot.data, robot.frame_id
    # computeJointJacobians also runs the forward kinematics; computeFrameJacobian left
    # data.oMi stale here, so the frame placement lagged one iteration behind.
    pin.computeJointJacobians(model, data, robot.model_q(q))
    M = pin.updateFramePlacement(model, data, fid)
    if is_pose:
        J = pin.getFrameJacobian(model, data, fid, pin.LOCAL)
        iMd = M.actInv(goal)
        e = -pin.log6(iMd).vector  # error of the current pose, in the local frame
        J = pin.Jlog6(iMd.inverse()) @ J
    else:
        J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        J = J[:3]
        e = M.translation - goal
    return e, robot.with_mimic_columns(J)[:, active]


def _dls(robot, q, goal, is_pose, active, tol, max_iter, damping) -> np.ndarray:
    q = q.copy()
    best, since = math.inf, 0
    for _ in range(max_iter):
        e, J = _residual(robot, q, goal, is_pose, active)
        err = float(np.linalg.norm(e))
        if err <= tol:
            break
        # Stop an attempt that no longer improves (unreachable target, local minimum).
        if err < best * (1 - 1e-6):
            best, since = err, 0
        else:
            since += 1
            if since >= 25:
                break
        # Levenberg-Marquardt-like damping: strong far from the target (robust near
        # singularities), vanishing close to it (quadratic convergence).
        lam = damping + 1e-3 * err * err
        JJt = J @ J.T + lam * np.eye(J.shape[0])
        dq = -J.T @ np.linalg.solve(JJt, e)
        step = float(np.linalg.norm(dq))
        if step > 0.5:  # rad (or m): keep each step in the linear regime
            dq *= 0.5 / step
        # In joint values a step is an addition, for continuous joints too (an angle); it is
        # what pin.integrate did on the revolute and prismatic joints, bit for bit.
        q = q.copy()
        q[active] += dq
        q = robot.follow_mimic(q)
    return q


def _into_limits(robot: Robot, q: np.ndarray, seed: np.ndarray) -> np.ndarray:
    """Shift revolute angles by 2π multiples into the limits (nearest the seed), then clip."""
    q = q.copy()
    slack = 1e-10
    for j in np.flatnonzero(robot.revolute):
        lo, hi = robot.lower[j], robot.upper[j]
        if not (np.isfinite(lo) and np.isfinite(hi)):
            continue
        kmin = math.ceil((lo - slack - q[j]) / _TWO_PI)
        kmax = math.floor((hi + slack - q[j]) / _TWO_PI)
        if kmin <= kmax:
            k = min(max(round((seed[j] - q[j]) / _TWO_PI), kmin), kmax)
            q[j] += k * _TWO_PI
    # Clipping moves q only by the slack, or (out of limits) makes the error visible.
    return robot.follow_mimic(np.clip(q, robot.lower, robot.upper))


def _error(robot: Robot, q: np.ndarray, goal: object, is_pose: bool) -> float:
    M = robot.fk(q)
    if is_pose:
        return float(np.linalg.norm(pin.log6(M.actInv(goal)).vector))
    return float(np.linalg.norm(M.translation - goal))


def reach(robot: Robot, q: object, active: np.ndarray) -> tuple[str, np.ndarray, float] | None:
    """(joint, origin, R): the first joint of the frame's chain that moves, its origin and the
    farthest (m) the frame can be from it when the `active` joints move; None if none does.

    A revolute joint keeps the distance between its origin and the next one; a prismatic joint
    changes its own segment's length, longest at one end of its travel. R sums the longest
    segments, a bound that no posture exceeds.
    """
    model = robot.model
    moving = set(active.tolist())
    masters = {robot.joint_names[k] for k in moving}
    moving |= {robot.joint_names.index(m.joint) for m in robot.mimic if m.master in masters}
    path, j = [], model.frames[robot.frame_id].parentJoint
    while j > 0:  # joint id j is configuration index j - 1: every joint has one value
        path.append(j)
        j = model.parents[j]
    path = path[::-1]
    movers = [j for j in path if j - 1 in moving]
    if not movers:
        return None
    chain = path[path.index(movers[0]) :]
    q = robot.check_q(q)
    points = _chain_points(robot, q, chain)
    lengths = np.linalg.norm(np.diff(points, axis=0), axis=1)
    followers = {robot.joint_names.index(m.joint) for m in robot.mimic}
    for i, j in enumerate(chain):  # segment i ends at joint j: only q[j - 1] changes it
        k, lo, hi = j - 1, robot.lower[j - 1], robot.upper[j - 1]
        if k not in moving or robot.revolute[k]:
            continue
        if k in followers or not (np.isfinite(lo) and np.isfinite(hi)):
            lengths[i] += hi - lo  # moved through its master, or without limits: a bound
            continue
        for value in (lo, hi):
            qq = q.copy()
            qq[k] = value
            end = _chain_points(robot, robot.follow_mimic(qq), chain)[i : i + 2]
            lengths[i] = max(lengths[i], float(np.linalg.norm(end[1] - end[0])))
    return model.names[chain[0]], points[0], float(np.sum(lengths))


def _chain_points(robot: Robot, q: np.ndarray, chain: list[int]) -> np.ndarray:
    """The first joint's origin before its motion, each joint's origin, then the frame (m)."""
    model, data = robot.model, robot.data
    M = robot.fk(q)  # also places the joints (data.oMi)
    first = chain[0]
    origin = (data.oMi[model.parents[first]] * model.jointPlacements[first]).translation
    return np.array([origin, *(data.oMi[j].translation for j in chain), M.translation])


def _failure(
    robot: Robot, goal: object, is_pose: bool, q: np.ndarray, attempts: int, active: np.ndarray
) -> str:
    M = robot.fk(q)
    where = goal.translation if is_pose else goal
    dist = np.linalg.norm(M.translation - where) * 1e3
    point = f"({', '.join(f'{x * 1e3:.2f}' for x in where)}) mm"
    best = f"the best of {attempts} attempts stayed {dist:.3f} mm away"
    head = f"IK for {robot.name} (frame {robot.frame}): "
    span = reach(robot, q, active)
    far = None if span is None else float(np.linalg.norm(where - span[1]))
    if span is not None and far > span[2] + 1e-9:
        msg = (
            f"{head}{point} is outside the workspace: {far * 1e3:.1f} mm from {span[0]}, "
            f"farther than the {span[2] * 1e3:.1f} mm its chain reaches; {best}"
        )
    else:
        msg = f"{head}no configuration within the joint limits reaches {point}; {best}"
    if is_pose:
        angle = np.degrees(np.linalg.norm(pin.log3(M.rotation.T @ goal.rotation)))
        msg += f" and {angle:.3f}° in orientation"
    if span is not None and far <= span[2] + 1e-9:
        msg += (
            f" (the point is within the {span[2] * 1e3:.1f} mm its chain reaches: seed the IK "
            "from a posture near it, or plan more joints)"
        )
    return msg


def _check_point(p: object, what: str) -> np.ndarray:
    arr = np.asarray(p, dtype=float)
    if arr.shape != (3,):
        raise TaskError(
            f"{what}: expected 3 Cartesian coordinates (x, y, z) in m, got shape {arr.shape}"
        )
    if not np.isfinite(arr).all():
        raise TaskError(f"{what}: coordinates must be finite, got {arr.tolist()}")
    if (np.abs(arr) > MAX_COORDINATE).any():
        raise TaskError(
            f"{what}: {arr.tolist()} lies beyond ±{MAX_COORDINATE:g} m, where no arm reaches"
        )
    return arr.copy()


def pose_from_xyzrpy(values: np.ndarray) -> pin.SE3:
    """The pose of 6 numbers x, y, z (m), roll, pitch, yaw (rad): R = Rz(yaw)·Ry(pitch)·Rx(roll),
    as Pinocchio's `rpy.rpyToMatrix` reads them."""
    v = np.asarray(values, dtype=float)
    return pin.SE3(pin.rpy.rpyToMatrix(*v[3:]), v[:3].copy())
