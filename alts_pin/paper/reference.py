"""The exact minimum-acceleration trajectory through the via points: the reference row.

On the planner's grid (semi-implicit Euler from rest, see core/dmp.py) the accelerations are
second differences of the positions,

    ẍ_0 = (x_1 − x_0) / dt²,    ẍ_i = (x_{i+1} − 2 x_i + x_{i−1}) / dt²  (i = 1 … N−1),

because ẋ_0 = 0 and ẋ_{i+1} = (x_{i+1} − x_i) / dt. Eq. (31)'s acceleration term
½ w_a Σ_{i<N} ẍ_i² is then a least-squares objective in x, and "meets the vias and the goal
exactly, at rest" fixes x_0 = start, x_m = via, x_{N−1} = x_N = goal (ẋ_N = 0). Eliminating the
fixed values leaves one small unconstrained least-squares problem; every joint shares the same
matrix, so all joints are one solve with D right-hand sides.

`soft_optimum` minimises the same three trajectory terms of eq. (31) with their weights and no
hard constraint: the true lower bound of acceleration + via + terminal for any trajectory that
starts at rest at the start. Given a DMP, it adds eq. (31)'s forcing term, the forcing being
`core.dmp.target_forcing` of the trajectory. Pure numpy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core import cost as cost_mod
from ..core.dmp import DMP, demo_derivatives, target_forcing

TRAJECTORY_TERMS = ("acceleration", "via", "terminal")
WEIGHTS = cost_mod.CostWeights()  # eq. (31)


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


def second_differences(n_steps: int, dt: float) -> np.ndarray:
    """A (N, N+1) with (A x)_i = ẍ_i of the integrator's grid, from rest at x_0."""
    a = np.zeros((n_steps, n_steps + 1))
    a[0, 0], a[0, 1] = -1.0, 1.0  # ẋ_0 = 0: the ghost x_{−1} equals x_0
    i = np.arange(1, n_steps)
    a[i, i - 1], a[i, i], a[i, i + 1] = 1.0, -2.0, 1.0
    return a / dt**2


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
    qd, qdd = derivatives(q, dt)
    qT, qdT, qddT = q.T, qd.T, qdd.T
    targets = cost_mod.Targets(
        np.asarray(goal, float),
        np.asarray(via_steps, dtype=int),
        np.asarray(via_q, float).reshape(-1, q.shape[1]),
    )
    zeros = np.zeros_like(qT)
    terms = cost_mod.step_costs(qT, qdT, qddT, zeros, zeros, targets, weights)
    tot = cost_mod.totals(terms)
    return {k: float(tot[k]) for k in TRAJECTORY_TERMS}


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
    """
    start, goal, steps, vq = _points(start, goal, via_steps, via_q)
    n, d = n_steps, len(start)
    acc = second_differences(n, dt)
    blocks, rhs = [np.sqrt(0.5 * weights.acceleration) * acc], [np.zeros((n, d))]
    if forcing is not None:
        # a_f = F x − α_x β_x g (target_forcing at x = ẋ = ẍ = 0). The offset is written as this
        # product, not taken from target_forcing, whose α_x (β_x g) rounds differently: the
        # bound keeps its bits in the tables.
        blocks.append(np.sqrt(0.5) * _forcing_rows(forcing, acc, dt))
        rhs.append(np.sqrt(0.5) * forcing.alpha_x * forcing.beta_x * np.broadcast_to(goal, (n, d)))
    for m, v in zip(steps, vq, strict=True):
        row = np.zeros((1, n + 1))
        row[0, m] = np.sqrt(weights.via)
        blocks.append(row)
        rhs.append(np.sqrt(weights.via) * v[None])
    vel = np.zeros((1, n + 1))
    vel[0, n - 1], vel[0, n] = -1.0 / dt, 1.0 / dt
    pos = np.zeros((1, n + 1))
    pos[0, n] = 1.0
    blocks += [np.sqrt(weights.terminal) * vel, np.sqrt(weights.terminal) * pos]
    rhs += [np.zeros((1, d)), np.sqrt(weights.terminal) * goal[None]]
    a, b = np.vstack(blocks), np.vstack(rhs)
    # x_0 = start is fixed: move its column to the right-hand side
    b = b - a[:, :1] * start[None]
    # equilibrate the columns' scale so lstsq sees an O(1) matrix despite the 1e10 via weight
    scale = np.linalg.norm(a[:, 1:], axis=0)
    x = np.linalg.lstsq(a[:, 1:] / scale, b, rcond=None)[0] / scale[:, None]
    q = np.vstack([start[None], x])
    qd, qdd = derivatives(q, dt)
    t = np.arange(n + 1) * dt
    terms = trajectory_terms(q, dt, goal, steps, vq, weights)
    if forcing is not None:
        f = target_forcing(forcing, q.T, qd.T, qdd.T, goal)  # the core's is time-last
        terms["forcing"] = float(0.5 * (f[:, :-1] ** 2).sum())
    return Reference(t, q, qd, qdd, terms)


def _forcing_rows(dmp: DMP, acc: np.ndarray, dt: float) -> np.ndarray:
    """F (N, N+1): the part of a_f of steps i < N that is linear in the positions x (N+1,).

    `target_forcing` is affine in (x, ẋ, ẍ), and ẋ, ẍ are linear in x on the grid: applied with
    g = 0 to the rows that pick x_i, ẋ_i and ẍ_i (ẍ_i = `acc`), it gives F.
    """
    n = acc.shape[0]
    vel_rows = np.zeros((n, n + 1))  # ẋ_i for i < N: ẋ_0 = 0, ẋ_i = (x_i − x_{i−1}) / dt
    i = np.arange(1, n)
    vel_rows[i, i], vel_rows[i, i - 1] = 1.0 / dt, -1.0 / dt
    pos_rows = np.eye(n, n + 1)
    return target_forcing(dmp, pos_rows, vel_rows, acc, np.zeros(n))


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
