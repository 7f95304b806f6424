"""The exact minimum-acceleration trajectory through the via points: the reference row.

On the planner's grid (semi-implicit Euler from rest, see core/dmp.py) the accelerations are
second differences of the positions, and "meets the vias and the goal exactly, at rest" fixes
x_0 = start, x_m = via, x_{N−1} = x_N = goal (ẋ_N = 0): the rest-to-rest minimum of Σ ẍ²
(`core.bound.rest_to_rest`, the plans' smoothness certificate), priced here by eq. (31)'s
trajectory terms.

`soft_optimum` is the core's `core.bound.minimum` for the paper's tables, in this module's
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
from ..core.problem import Targets

__all__ = [
    "EQ31",
    "TRAJECTORY_TERMS",
    "Reference",
    "derivatives",
    "for_task",
    "min_acceleration",
    "second_differences",
    "soft_for_task",
    "soft_optimum",
    "trajectory_terms",
]

TRAJECTORY_TERMS = ("acceleration", "via", "terminal")
EQ31 = cost_mod.eq31()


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
    cost: cost_mod.Cost = EQ31,
) -> dict[str, float]:
    """The cost's trajectory terms (eq. 31: acceleration, via, terminal) of positions q (N+1, D)
    from rest, on the integrator's differences (`core.bound.trajectory_terms`)."""
    q = np.asarray(q)
    terms = bound_mod.trajectory_terms(q.T, dt, _targets(goal, via_steps, via_q, q.shape[1]), cost)
    return {k: terms[k] for k in TRAJECTORY_TERMS if k in terms}


def _targets(goal, via_steps, via_q, n_joints: int) -> Targets:
    return Targets(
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
    cost: cost_mod.Cost = EQ31,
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
    b = bound_mod.rest_to_rest(start, Targets(goal, steps, vq), n_steps, dt)
    q = b.q.T.copy()
    q[0], q[-2:] = start, goal  # held exactly (the solve meets them to rounding)
    q[steps] = vq
    qd, qdd = derivatives(q, dt)
    t = np.arange(n_steps + 1) * dt
    return Reference(t, q, qd, qdd, trajectory_terms(q, dt, goal, steps, vq, cost))


def soft_optimum(
    start: np.ndarray,
    goal: np.ndarray,
    via_steps: tuple[int, ...] | np.ndarray,
    via_q: np.ndarray,
    n_steps: int,
    dt: float,
    cost: cost_mod.Cost = EQ31,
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
    b = bound_mod.minimum(start, Targets(goal, steps, vq), n_steps, dt, cost, forcing)
    t = np.arange(n_steps + 1) * dt
    return Reference(t, b.q.T, b.qd.T, b.qdd.T, dict(b.terms))


def for_task(task, cost: cost_mod.Cost = EQ31) -> Reference:
    """`min_acceleration` for a `tasks.Task` (its start, goal, joint vias and grid)."""
    vq = np.array([v.q for v in task.vias]).reshape(-1, task.n_joints)
    return min_acceleration(task.start, task.goal, task.via_steps, vq, task.n_steps, task.dt, cost)


def soft_for_task(task, cost: cost_mod.Cost = EQ31, forcing: DMP | None = None) -> Reference:
    """`soft_optimum` for a `tasks.Task`; a DMP as `forcing` adds eq. (31)'s forcing term."""
    vq = np.array([v.q for v in task.vias]).reshape(-1, task.n_joints)
    return soft_optimum(
        task.start, task.goal, task.via_steps, vq, task.n_steps, task.dt, cost, forcing
    )
