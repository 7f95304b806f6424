"""The exact minimum-acceleration trajectory through the via points: the reference row.

On the planner's grid (semi-implicit Euler from rest, see core/dmp.py) the accelerations are
second differences of the positions,

    ẍ_0 = (x_1 − x_0) / dt²,    ẍ_i = (x_{i+1} − 2 x_i + x_{i−1}) / dt²  (i = 1 … N−1),

because ẋ_0 = 0 and ẋ_{i+1} = (x_{i+1} − x_i) / dt. Eq. (31)'s acceleration term
½ w_a Σ_{i<N} ẍ_i² is then a least-squares objective in x, and "meets the vias and the goal
exactly, at rest" fixes x_0 = start, x_m = via, x_{N−1} = x_N = goal (ẋ_N = 0). Eliminating the
fixed values leaves one small unconstrained least-squares problem; every joint shares the same
matrix, so all joints are one solve with D right-hand sides.

`soft_optimum` is the core's `core.bound.soft_minimum` for the paper's tables, in this module's
time-first layout: the same three trajectory terms with their weights and no hard constraint
(a lower bound for any trajectory from rest) and, given a DMP, eq. (31)'s forcing term too
(`core.bound.bound`: a lower bound on eq. (31) without its basis term for any DMP with that
transformation system). Pure numpy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core import bound as bound_mod
from ..core import cost as cost_mod
from ..core.bound import second_differences
from ..core.dmp import DMP, demo_derivatives

__all__ = [
    "TRAJECTORY_TERMS",
    "WEIGHTS",
    "Reference",
    "derivatives",
    "for_task",
    "min_acceleration",
    "second_differences",
    "soft_for_task",
    "soft_optimum",
    "trajectory_terms",
]

TRAJECTORY_TERMS = bound_mod.TRAJECTORY_TERMS
WEIGHTS = bound_mod.WEIGHTS  # eq. (31)


@dataclass(frozen=True)
class Reference:
    """A trajectory on the grid, (N+1, D) arrays, and its trajectory-only cost terms."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    terms: dict[str, float]  # acceleration, via, terminal (, forcing) of eq. (31)

    @property
    def cost(self) -> float:
        """The sum of `terms`: acceleration + via + terminal (+ forcing) terms of eq. (31)."""
        return float(sum(self.terms.values()))


def derivatives(q: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """ẋ, ẍ of positions (N+1, D) by the integrator's differences; ẍ_N = 0 (at rest after)."""
    qd, qdd = demo_derivatives(np.asarray(q).T, dt)  # the core's, which is time-last
    return qd.T, qdd.T


def trajectory_terms(
    q: np.ndarray,
    dt: float,
    goal: np.ndarray,
    via_steps: tuple[int, ...] | np.ndarray,
    via_q: np.ndarray,
    weights: cost_mod.CostWeights = WEIGHTS,
) -> dict[str, float]:
    """Acceleration, via and terminal terms of eq. (31) for positions q (N+1, D) from rest.

    Computed by `core.cost.step_costs`, the planner's own cost, so the numbers compare exactly.
    """
    q = np.asarray(q)
    return bound_mod.trajectory_terms(
        q.T, dt, _targets(goal, via_steps, via_q, q.shape[1]), weights
    )


def _targets(goal, via_steps, via_q, n_joints: int) -> cost_mod.Targets:
    return cost_mod.Targets(
        np.asarray(goal, float),
        np.asarray(via_steps, dtype=int).reshape(-1),
        np.asarray(via_q, float).reshape(-1, n_joints),
    )


def _points(start, goal, via_steps, via_q) -> tuple[np.ndarray, ...]:
    """start, goal (D,), via steps (V,) and via values (V, D) as float / int arrays."""
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    steps = np.asarray(via_steps, dtype=int).reshape(-1)
    return start, goal, steps, np.asarray(via_q, float).reshape(len(steps), len(start))


def min_acceleration(
    start: np.ndarray,
    goal: np.ndarray,
    via_steps: tuple[int, ...] | np.ndarray,
    via_q: np.ndarray,
    n_steps: int,
    dt: float,
    weights: cost_mod.CostWeights = WEIGHTS,
) -> Reference:
    """The minimum-acceleration trajectory from rest meeting every via and the goal exactly.

    start, goal (D,); via_steps (V,) grid indices in 1 … N−2; via_q (V, D). Zero end velocity
    means x_{N−1} = x_N = goal.
    """
    start, goal, steps, vq = _points(start, goal, via_steps, via_q)
    if n_steps < 3:
        raise ValueError(f"need at least 3 steps, got {n_steps}")
    if np.any(steps < 1) or np.any(steps > n_steps - 2) or len(set(steps.tolist())) != len(steps):
        raise ValueError(f"via steps must be distinct and in 1 … {n_steps - 2}, got {steps}")
    a = second_differences(n_steps, dt)
    fixed_idx = np.concatenate([[0], steps, [n_steps - 1, n_steps]])
    fixed_val = np.vstack([start, vq, goal, goal])  # (F, D)
    free = np.setdiff1d(np.arange(n_steps + 1), fixed_idx)
    q = np.empty((n_steps + 1, len(start)))
    q[fixed_idx] = fixed_val
    # min |A_free x_free + A_fixed x_fixed|²: scaling A by dt² keeps the matrix O(1)
    a_s = a * dt**2
    rhs = -a_s[:, fixed_idx] @ fixed_val
    q[free] = np.linalg.lstsq(a_s[:, free], rhs, rcond=None)[0]
    qd, qdd = derivatives(q, dt)
    t = np.arange(n_steps + 1) * dt
    return Reference(t, q, qd, qdd, trajectory_terms(q, dt, goal, steps, vq, weights))


def soft_optimum(
    start: np.ndarray,
    goal: np.ndarray,
    via_steps: tuple[int, ...] | np.ndarray,
    via_q: np.ndarray,
    n_steps: int,
    dt: float,
    weights: cost_mod.CostWeights = WEIGHTS,
    forcing: DMP | None = None,
) -> Reference:
    """The minimum of acceleration + via + terminal terms of eq. (31), start fixed, from rest.

    A lower bound on any planner's trajectory-only cost (the vias and goal are soft here, as in
    eq. 31), so it may stop short of the goal when the terminal weight is weak. With a DMP as
    `forcing` the forcing term ½ Σ a_f² is minimised too, a_f being the forcing that makes the
    DMP's transformation system follow the trajectory (`core.dmp.target_forcing`): then it is a
    lower bound on eq. (31) without its basis term for any DMP with that transformation system.
    Computed by the core (`core.bound.soft_minimum`), the planner's certificate's bound.
    """
    start, goal, steps, vq = _points(start, goal, via_steps, via_q)
    targets = cost_mod.Targets(goal, steps, vq)
    b = bound_mod.soft_minimum(start, targets, n_steps, dt, weights, forcing)
    t = np.arange(n_steps + 1) * dt
    return Reference(t, b.q.T, b.qd.T, b.qdd.T, dict(b.terms))


def for_task(task, weights: cost_mod.CostWeights = WEIGHTS) -> Reference:
    """`min_acceleration` for a `tasks.Task` (its start, goal, joint vias and grid)."""
    vq = np.array([v.q for v in task.vias]).reshape(-1, task.n_joints)
    return min_acceleration(
        task.start, task.goal, task.via_steps, vq, task.n_steps, task.dt, weights
    )


def soft_for_task(
    task,
    weights: cost_mod.CostWeights = WEIGHTS,
    forcing: DMP | None = None,
) -> Reference:
    """`soft_optimum` for a `tasks.Task`; a DMP as `forcing` adds eq. (31)'s forcing term."""
    vq = np.array([v.q for v in task.vias]).reshape(-1, task.n_joints)
    return soft_optimum(
        task.start, task.goal, task.via_steps, vq, task.n_steps, task.dt, weights, forcing
    )
