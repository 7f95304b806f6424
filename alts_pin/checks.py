"""What makes a plan safe to send to an arm, checked around planning: a time grid the integrator
can follow and points clear of the obstacles (refused up front), a trajectory that did not
diverge (an error), vias passed within a tolerance, every limit held, every moving joint's speed
checked against a known limit and no collision at any step (warnings, and `Result.ok`)."""

from __future__ import annotations

import numpy as np

from .collision import check_collisions
from .collision_report import CollisionReport
from .core.dmp import DMP
from .errors import PlanError, RobotError, TaskError
from .limits import JointLimits, LimitCheck, check_limits
from .obstacles import obstacle_label
from .result import Errors, JointLimitsEntry, Limits
from .tasks import Task

__all__ = [
    "MIN_STEPS",
    "VIA_TOLERANCE",
    "check_grid",
    "check_points_clear",
    "check_trajectory",
    "collision_verdict",
    "verdict",
]

#: A via point is passed when the plan is this close to it: (rad or m per joint, mm Cartesian).
VIA_TOLERANCE = (1e-3, 1.0)
#: A landmark's orientation is met when the frame's is this close to it (degrees).
TOLERANCE_DEG = 1.0
#: Fewer steps than this resolve neither the forcing's kernels nor eq. (31)'s sums.
MIN_STEPS = 100


def _spectral_radius(stiffness: float, damping: float, dt: float) -> float:
    """|λ|max of one semi-implicit Euler step of ẍ = −k e − c ẋ (core/dmp.py's integrator)."""
    k, c = stiffness, damping
    step = np.array([[1 - k * dt * dt, dt * (1 - c * dt)], [-k * dt, 1 - c * dt]])
    return float(np.abs(np.linalg.eigvals(step)).max())


def _largest_stable(f, hi: float) -> float:
    """The largest x in (0, hi] with f(x) < 1 (f grows with x), by bisection."""
    lo = 0.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if f(mid) < 1.0 else (lo, mid)
    return lo


def check_grid(task: Task, dmp: DMP) -> None:
    """Refuse, before any work, a grid the integrator cannot follow: fewer than MIN_STEPS steps,
    or a step at which the transformation system's Euler step is unstable (it would diverge).

    With the default τ_x = duration / 4 every grid of MIN_STEPS steps or more is stable (k dt² =
    4 α_x² / N², c dt = 4 α_x / N); a smaller `tau_x` or a larger `alpha_x` given as options can
    make it unstable."""
    n = task.n_steps
    if n < MIN_STEPS:
        raise TaskError(
            f"the task has {n} time steps (duration {task.duration:g} s, dt {task.dt:g} s); "
            f"plans need at least {MIN_STEPS}: use dt <= {task.duration / MIN_STEPS:.3g} s"
        )
    rho = _spectral_radius(dmp.stiffness, dmp.damping, dmp.dt)
    if rho < 1.0:
        return
    dt_max = 0.9 * _largest_stable(
        lambda dt: _spectral_radius(dmp.stiffness, dmp.damping, dt), dmp.dt
    )
    raise TaskError(
        f"the time grid is too coarse for the transformation system: dt = {dmp.dt:g} s with "
        f"tau_x = {dmp.tau_x:g} s and alpha_x = {dmp.alpha_x:g} makes each integration step grow "
        f"the motion by {rho:.3g}x, so the plan would diverge; use dt <= {dt_max:.3g} s, or a "
        "larger tau_x / smaller alpha_x"
    )


def check_points_clear(task: Task) -> None:
    """Refuse, before any work, obstacles that cannot be checked (a robot without collision
    geometry) and a start, via or goal at which the robot's collision geometry meets one: no
    plan through that point can be clear."""
    if not task.obstacles:
        return
    robot = task.robot
    try:
        empty = robot.collision_model.ngeoms == 0
    except RobotError as exc:
        raise TaskError(f"obstacles need the robot's collision geometry: {exc}") from None
    if empty:
        raise TaskError(
            f"{robot.name} has no collision geometry (<collision> in its URDF): its clearance to "
            "the obstacles cannot be checked; give its links <collision> shapes or plan without "
            "--obstacle"
        )
    points = [("the start", 0.0, task.start)]
    points += [(f"the via at {v.t:g} s", v.t, v.q) for v in task.vias]
    points += [("the goal", task.duration, task.goal)]
    q = np.array([p[2] for p in points])
    times = np.arange(len(points), dtype=float)  # one step per point: the check's order
    report = check_collisions(
        robot, task.joints, times, q, task.q_fixed, task.obstacles, self_collision=False
    )
    if report.collisions:
        span = min(report.collisions, key=lambda s: s.deepest.distance)
        what, _, _ = points[span.first_step]
        o = span.pair.obstacle
        raise TaskError(
            f"{what} puts link {span.pair.link} inside "
            f"{obstacle_label(task.obstacles[o], o)} ({task.obstacles[o].spec()}): no plan "
            "through it can be clear; move the obstacle or the point"
        )


def collision_verdict(task: Task, t: np.ndarray, q: np.ndarray) -> tuple[CollisionReport, bool]:
    """The exact collision check of the plan (alts_pin/collision.py) against the task's obstacles
    and the robot itself at every step, and whether it passed: no collision found. A robot
    without collision geometry is unverified and passes (nothing to find: docs/collision.md)."""
    report = check_collisions(task.robot, task.joints, t, q, task.q_fixed, task.obstacles)
    return report, report.ok


def check_trajectory(task: Task, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> None:
    """Stop with an error when learning diverged: non-finite values, or positions far beyond
    anything the task and the limits imply."""
    if not (np.isfinite(q).all() and np.isfinite(qd).all() and np.isfinite(qdd).all()):
        raise PlanError(
            "the plan diverged (non-finite joint values): lower the exploration (--noise), "
            "or check the options given with --set (tau_x, alpha_x)"
        )
    idx = task.joint_index
    lo, hi = task.robot.lower[idx], task.robot.upper[idx]
    span = np.where(np.isfinite(hi - lo), hi - lo, 2 * np.pi)
    far = np.abs(q - task.start).max(axis=0) > 1e3 * (span + np.abs(task.goal - task.start))
    if far.any():
        name = task.joints[int(np.argmax(far))]
        raise PlanError(
            f"the plan diverged: joint {name} went {np.abs(q - task.start).max():.3g} away from "
            "its start, a thousand times its range; lower the exploration (--noise)"
        )


def verdict(
    task: Task,
    t: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    errors: Errors,
    acceleration_limit: object = None,
    via_tolerance: tuple[float, float] = VIA_TOLERANCE,
    velocity_limit: object = None,
) -> tuple[Limits, bool, list[str]]:
    """The limit check, whether the plan is ok (every limit held, every moving joint's speed
    checked, every via within tolerance), and a warning for each exceeded limit of each joint,
    each unverified joint and each missed via."""
    tol_rad, tol_mm = tolerance(via_tolerance)
    check = check_limits(
        task.robot,
        task.joints,
        t,
        q,
        qd,
        qdd,
        task.q_fixed,
        acceleration_limit=acceleration_limit,
        velocity_limit=velocity_limit,
    )
    warnings = [line for j in check.violations for line in _limit_warnings(j)]
    warnings += [_unverified_warning(j) for j in check.unverified]
    for v in errors.vias:
        if v.space == "task":  # a landmark: where the frame is, not its IK's joint values
            deg = v.orientation_deg
            if v.cartesian_mm > tol_mm or (deg is not None and deg > TOLERANCE_DEG):
                angle = "" if deg is None else f" / {deg:.2f}°"
                warnings.append(
                    f"landmark at {v.t:g} s missed by {v.cartesian_mm:.2f} mm{angle} (tolerance "
                    f"{tol_mm:g} mm / {TOLERANCE_DEG:g}°)"
                )
        elif v.joint_rad > tol_rad or v.cartesian_mm > tol_mm:
            warnings.append(
                f"via at {v.t:g} s missed by {v.joint_rad:.2e} rad / {v.cartesian_mm:.2f} mm "
                f"(tolerance {tol_rad:g} rad / {tol_mm:g} mm)"
            )
    return _limits_part(check), not warnings, warnings


def tolerance(via_tolerance: object) -> tuple[float, float]:
    try:
        rad, mm = (float(x) for x in via_tolerance)  # type: ignore[union-attr]
    except (TypeError, ValueError):
        raise TaskError(
            f"via tolerance: expected (rad, mm), two positive numbers, got {via_tolerance!r}"
        ) from None
    if not (rad > 0 and mm > 0 and np.isfinite(rad) and np.isfinite(mm)):
        raise TaskError(f"via tolerance: expected two positive numbers, got {via_tolerance!r}")
    return rad, mm


def _limit_warnings(j: JointLimits) -> list[str]:
    """One line per limit the joint exceeds, position, velocity and acceleration alike."""
    out = []
    for kind in j.exceeded:
        if kind == "position":
            over = max(j.lower - j.q_min, j.q_max - j.upper)
            what = (
                f"position range [{j.q_min:.4g}, {j.q_max:.4g}] leaves [{j.lower:.4g}, "
                f"{j.upper:.4g}] by {over:.3g}"
            )
        elif kind == "velocity":
            what = (
                f"|velocity| {j.peak_velocity:.4g} is {j.ratio_of(kind):.2f}x its limit "
                f"{j.velocity_limit:.4g}"
            )
        else:
            peak, limit = j.peak_acceleration, j.acceleration_limit
            what = f"|acceleration| {peak:.4g} is {j.ratio_of(kind):.2f}x the limit {limit:.4g}"
        out.append(f"joint {j.joint}: {what} (worst at t = {j.time_of(kind):.2f} s)")
    return out


def _unverified_warning(j: JointLimits) -> str:
    return (
        f"joint {j.joint} is unverified: it has no velocity limit in the URDF (velocity 0 or "
        f"missing) and none was given, so its |velocity| {j.peak_velocity:.4g} was not checked; "
        "give one with --velocity-limit (plan(..., velocity_limit=...))"
    )


def _limits_part(check: LimitCheck) -> Limits:
    joints = tuple(JointLimitsEntry(**vars(j)) for j in check.joints)
    return Limits(check.ok, joints)
