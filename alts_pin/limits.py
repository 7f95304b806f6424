"""The limit check of a planned trajectory: per joint, peak |q̇|, |q̈| and the position range
against the robot's limits (the URDF's, tightened or completed by limits the user gives;
accelerations against a limit the user gives, since URDF has none), each limit's peak ratio and
when it happens.

A ratio is the used share of a limit: |q̇| / velocity limit, |q̈| / acceleration limit, and for
positions the distance from the middle of [lower, upper] over half its width, so that a ratio
above 1 is a violation in every case. Unbounded limits (continuous joints, a velocity limit of
0 or inf meaning "not given") give ratio 0; a joint that moves without a known velocity limit
is *unverified*, and not ok.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .core.problem import Bounds
from .errors import TaskError
from .robot import Robot

__all__ = ["KINDS", "JointLimits", "LimitCheck", "check_limits", "limits_given", "plan_bounds"]

KINDS = ("position", "velocity", "acceleration")
_SLACK = 1e-9  # rounding: IK results sit on the limits exactly, integration may overshoot by ulps


@dataclass(frozen=True)
class JointLimits:
    """One joint's use of its limits over the trajectory."""

    joint: str
    q_min: float
    q_max: float
    lower: float | None  # None: unbounded (a continuous joint)
    upper: float | None
    peak_velocity: float  # max |q̇| (rad/s or m/s)
    velocity_limit: float | None  # the URDF's, or the user's where lower; None: not known
    peak_acceleration: float  # max |q̈|
    acceleration_limit: float | None
    worst: str  # which of KINDS has the largest ratio
    ratio: float  # that largest ratio; > 1 is a violation
    t: float  # when it happens (s)
    # When each kind's ratio peaks (s); None where that limit is not given, or in results
    # written before these were recorded (then `t` is the worst one's).
    position_t: float | None = None
    velocity_t: float | None = None
    acceleration_t: float | None = None

    @property
    def exceeded(self) -> tuple[str, ...]:
        """The KINDS whose limit the trajectory exceeds, in KINDS order."""
        return tuple(k for k in KINDS if self.ratio_of(k) > 1.0 + _SLACK)

    @property
    def unverified(self) -> bool:
        """The joint moves but no velocity limit is known (URDF's velocity 0 or missing, none
        given): its speed could not be checked."""
        return self.velocity_limit is None and self.peak_velocity > 0

    @property
    def ok(self) -> bool:
        """Every limit held, and the speed was checked."""
        return self.ratio <= 1.0 + _SLACK and not self.unverified

    def ratio_of(self, kind: str) -> float:
        """The peak ratio of one of KINDS (0 where that limit is not given)."""
        if kind == "position":
            ends = np.array([self.q_min, self.q_max])
            if self.lower is None or self.upper is None:
                return 0.0
            return float(_position_ratio(ends, self.lower, self.upper).max())
        peak, limit = {
            "velocity": (self.peak_velocity, self.velocity_limit),
            "acceleration": (self.peak_acceleration, self.acceleration_limit),
        }[kind]
        return 0.0 if limit is None else peak / limit

    def time_of(self, kind: str) -> float | None:
        """When the ratio of `kind` peaks (s); None if not known."""
        t = getattr(self, f"{kind}_t")
        return self.t if t is None and kind == self.worst else t


@dataclass(frozen=True)
class LimitCheck:
    """Every checked joint (the planned ones and those that follow them), and the verdict."""

    joints: tuple[JointLimits, ...]

    @property
    def ok(self) -> bool:
        return all(j.ok for j in self.joints)

    @property
    def violations(self) -> tuple[JointLimits, ...]:
        """The joints that exceed a limit."""
        return tuple(j for j in self.joints if j.exceeded)

    @property
    def unverified(self) -> tuple[JointLimits, ...]:
        """The joints that move without a known velocity limit."""
        return tuple(j for j in self.joints if j.unverified)


def check_limits(
    robot: Robot,
    joints: Sequence[str],
    t: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    q_fixed: np.ndarray | None = None,
    acceleration_limit: float | Sequence[float] | None = None,
    velocity_limit: float | Sequence[float] | None = None,
) -> LimitCheck:
    """Check a trajectory of the planned `joints` (q, qd, qdd: (N+1, D) on the grid `t`).

    Joints that are not planned but move with them (mimic joints, through the robot's full
    configurations) are checked too, by the integrator's differences. `acceleration_limit` and
    `velocity_limit` are one value for every joint or one per planned joint (rad/s² or m/s²,
    rad/s or m/s); a velocity limit given tightens the URDF's or stands in for a missing one.
    None: accelerations not checked, velocities against the URDF's limits alone.
    """
    q, qd, qdd = (np.asarray(a, float) for a in (q, qd, qdd))
    full = robot.full_configurations(joints, q, q_fixed)  # (N+1, nq)
    dt = float(t[1] - t[0])
    vel = np.zeros_like(full)
    vel[1:] = np.diff(full, axis=0) / dt  # semi-implicit Euler: q[i+1] = q[i] + dt q̇[i+1]
    acc = np.zeros_like(full)
    acc[:-1] = np.diff(vel, axis=0) / dt
    planned = robot.joint_indices(joints)
    vel[:, planned], acc[:, planned] = qd, qdd  # exact values where the planner has them
    vel_lim, acc_lim = limits_given(robot, joints, velocity_limit, acceleration_limit)
    moving = np.flatnonzero(np.ptp(full, axis=0) > 0)
    checked = sorted(set(planned.tolist()) | set(moving.tolist()))
    out = []
    for k in checked:  # a handful of joints, after planning: not a hot path
        ratios = {
            "position": _position_ratio(full[:, k], robot.lower[k], robot.upper[k]),
            "velocity": _ratio(vel[:, k], vel_lim[k]),
            "acceleration": _ratio(acc[:, k], acc_lim[k]),
        }
        given = {
            "position": _finite(robot.lower[k]) is not None and robot.upper[k] > robot.lower[k],
            "velocity": _given(vel_lim[k]) is not None,
            "acceleration": _given(acc_lim[k]) is not None,
        }
        peak = {kind: int(np.argmax(r)) for kind, r in ratios.items()}
        worst = max(KINDS, key=lambda kind: ratios[kind].max())
        out.append(
            JointLimits(
                joint=robot.joint_names[k],
                q_min=float(full[:, k].min()),
                q_max=float(full[:, k].max()),
                lower=_finite(robot.lower[k]),
                upper=_finite(robot.upper[k]),
                peak_velocity=float(np.abs(vel[:, k]).max()),
                velocity_limit=_given(vel_lim[k]),
                peak_acceleration=float(np.abs(acc[:, k]).max()),
                acceleration_limit=_given(acc_lim[k]),
                worst=worst,
                ratio=float(ratios[worst][peak[worst]]),
                t=float(t[peak[worst]]),
                **{f"{kind}_t": float(t[peak[kind]]) if given[kind] else None for kind in KINDS},
            )
        )
    return LimitCheck(tuple(out))


def plan_bounds(
    robot: Robot,
    joints: Sequence[str],
    velocity_limit: float | Sequence[float] | None = None,
    acceleration_limit: float | Sequence[float] | None = None,
) -> Bounds:
    """The limits a plan of the planned `joints` is held to (`core.problem.Bounds`, (D,) each):
    the URDF's position range, the velocities and accelerations of `limits_given`."""
    idx = robot.joint_indices(joints)
    vel, acc = limits_given(robot, joints, velocity_limit, acceleration_limit)
    lower, upper = robot.lower[idx], robot.upper[idx]
    ranged = np.isfinite(lower) & np.isfinite(upper) & (upper > lower)
    return Bounds(
        np.where(ranged, lower, -np.inf), np.where(ranged, upper, np.inf), vel[idx], acc[idx]
    )


def limits_given(
    robot: Robot,
    joints: Sequence[str],
    velocity_limit: float | Sequence[float] | None = None,
    acceleration_limit: float | Sequence[float] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The velocity and acceleration limits a plan of `joints` is held to, per configuration
    component (nq,): the URDF's velocity limits, lowered where `velocity_limit` is lower or
    the URDF has none; the accelerations given; inf where no limit is known."""
    planned = robot.joint_indices(joints)
    urdf = np.where(robot.velocity_limit > 0, robot.velocity_limit, np.inf)  # 0: not given
    velocity = np.minimum(urdf, _user_limits(velocity_limit, robot, planned, "velocity limit"))
    return velocity, _user_limits(acceleration_limit, robot, planned, "acceleration limit")


def _user_limits(limit, robot: Robot, planned: np.ndarray, what: str) -> np.ndarray:
    """A user's limit per configuration component: one value for every joint, or one per
    planned joint (the others unlimited); inf where none is given."""
    out = np.full(robot.nq, np.inf)
    if limit is None:
        return out
    try:
        arr = np.asarray(limit, float)
    except (TypeError, ValueError):
        arr = np.array([np.nan])
    ok = arr.ndim == 0 or arr.shape == (planned.size,)
    if not (ok and np.all(arr > 0) and np.all(~np.isnan(arr))):
        raise TaskError(
            f"{what}: expected one positive value or {planned.size} (one per planned joint), "
            f"got {np.asarray(limit, dtype=object).tolist()}"
        )
    if arr.ndim == 0:
        out[:] = float(arr)
    else:
        out[planned] = arr
    return out


def _finite(value: float) -> float | None:
    return float(value) if np.isfinite(value) else None


def _given(limit: float) -> float | None:
    return float(limit) if 0 < limit < np.inf else None


def _ratio(values: np.ndarray, limit: float) -> np.ndarray:
    if not 0 < limit < np.inf:
        return np.zeros_like(values)
    return np.abs(values) / limit


def _position_ratio(values: np.ndarray, lower: float, upper: float) -> np.ndarray:
    if not (np.isfinite(lower) and np.isfinite(upper)) or upper <= lower:
        return np.zeros_like(values)
    mid, half = 0.5 * (lower + upper), 0.5 * (upper - lower)
    return np.abs(values - mid) / half
