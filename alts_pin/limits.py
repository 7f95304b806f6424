"""The limit check of a planned trajectory: per joint, peak |q̇|, |q̈| and the position range
against the robot's limits (the URDF's; accelerations against a limit the user gives, since URDF
has none), the worst ratio and when it happens.

A ratio is the used share of a limit: |q̇| / velocity limit, |q̈| / acceleration limit, and for
positions the distance from the middle of [lower, upper] over half its width, so that a ratio
above 1 is a violation in every case. Unbounded limits (continuous joints, a velocity limit of
0 or inf meaning "not given") give ratio 0.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .errors import TaskError
from .robot import Robot

__all__ = ["JointLimits", "LimitCheck", "check_limits"]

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
    velocity_limit: float | None
    peak_acceleration: float  # max |q̈|
    acceleration_limit: float | None
    worst: str  # which of KINDS has the largest ratio
    ratio: float  # that largest ratio; > 1 is a violation
    t: float  # when it happens (s)

    @property
    def ok(self) -> bool:
        return self.ratio <= 1.0 + _SLACK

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


@dataclass(frozen=True)
class LimitCheck:
    """Every checked joint (the planned ones and those that follow them), and the verdict."""

    joints: tuple[JointLimits, ...]

    @property
    def ok(self) -> bool:
        return all(j.ok for j in self.joints)

    @property
    def violations(self) -> tuple[JointLimits, ...]:
        return tuple(j for j in self.joints if not j.ok)


def check_limits(
    robot: Robot,
    joints: Sequence[str],
    t: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    q_fixed: np.ndarray | None = None,
    acceleration_limit: float | Sequence[float] | None = None,
) -> LimitCheck:
    """Check a trajectory of the planned `joints` (q, qd, qdd: (N+1, D) on the grid `t`).

    Joints that are not planned but move with them (mimic joints, through the robot's full
    configurations) are checked too, by the integrator's differences. `acceleration_limit` is
    one value for every joint or one per planned joint (rad/s² or m/s²); None: not checked.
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
    acc_lim = _acceleration_limits(acceleration_limit, robot, planned)
    moving = np.flatnonzero(np.ptp(full, axis=0) > 0)
    checked = sorted(set(planned.tolist()) | set(moving.tolist()))
    out = []
    for k in checked:  # a handful of joints, after planning: not a hot path
        name = robot.joint_names[k]
        ratios = {
            "position": _position_ratio(full[:, k], robot.lower[k], robot.upper[k]),
            "velocity": _ratio(vel[:, k], robot.velocity_limit[k]),
            "acceleration": _ratio(acc[:, k], acc_lim[k]),
        }
        worst = max(KINDS, key=lambda kind: ratios[kind].max())
        i = int(np.argmax(ratios[worst]))
        out.append(
            JointLimits(
                joint=name,
                q_min=float(full[:, k].min()),
                q_max=float(full[:, k].max()),
                lower=_finite(robot.lower[k]),
                upper=_finite(robot.upper[k]),
                peak_velocity=float(np.abs(vel[:, k]).max()),
                velocity_limit=_given(robot.velocity_limit[k]),
                peak_acceleration=float(np.abs(acc[:, k]).max()),
                acceleration_limit=_given(acc_lim[k]),
                worst=worst,
                ratio=float(ratios[worst][i]),
                t=float(t[i]),
            )
        )
    return LimitCheck(tuple(out))


def _acceleration_limits(limit, robot: Robot, planned: np.ndarray) -> np.ndarray:
    """Per configuration component; inf where none is given."""
    out = np.full(robot.nq, np.inf)
    if limit is None:
        return out
    arr = np.asarray(limit, float)
    if arr.ndim == 0:
        arr = np.full(planned.size, float(arr))
    if arr.shape != (planned.size,) or not (np.all(arr > 0) and np.all(~np.isnan(arr))):
        raise TaskError(
            f"acceleration limit: expected one positive value or {planned.size} (one per planned "
            f"joint), got {np.asarray(limit).tolist()}"
        )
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
