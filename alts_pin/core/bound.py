"""The any-trajectory bound: the minimum of eq. (31) without its basis term over every trajectory
of the transformation system, which no basis and no weights can beat.

Any trajectory x from rest at x_0 is the DMP's for the forcing that makes the transformation
system follow it (`dmp.target_forcing`), and on the integrator's grid (semi-implicit Euler from
rest, see core/dmp.py) that forcing and the accelerations are stencils of three positions:

    ẍ_0 = (x_1 − x_0) / dt²,    ẍ_i = (x_{i+1} − 2 x_i + x_{i−1}) / dt²   (i = 1 … N−1),
    ẋ_i = (x_i − x_{i−1}) / dt,   a_f,i = τ_x² ẍ_i + α_x τ_x ẋ_i + α_x β_x x_i − α_x β_x g.

So eq. (31)'s acceleration, forcing, via and terminal terms are |A x − b|² with a banded A, and
their minimum over x_1 … x_N is one least-squares problem per joint, every joint with the same A.
Without a DMP the forcing rows are left out: the minimum of the three trajectory terms alone.
Pure numpy (and scipy's sparse rows and banded Cholesky).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy import linalg, sparse

from . import cost as cost_mod
from .dmp import DMP, demo_derivatives, target_forcing

if TYPE_CHECKING:  # the type only: alts imports far more than this module needs
    from .alts import Problem

TRAJECTORY_TERMS = ("acceleration", "via", "terminal")
WEIGHTS = cost_mod.CostWeights()  # eq. (31)


@dataclass(frozen=True)
class Bound:
    """The minimizing trajectory, (D, N+1) arrays, and its terms of eq. (31) (no basis term)."""

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    terms: dict[str, float]  # acceleration, via, terminal (, forcing with a DMP)
    per_joint: np.ndarray  # (D,) the same terms summed per joint

    @property
    def total(self) -> float:
        """The sum of `terms`, in their order."""
        return float(sum(self.terms.values()))


def bound(dmp: DMP, problem: Problem) -> Bound:
    """The lower bound of eq. (31) without its basis term for any trajectory of `dmp`'s
    transformation system on `problem` (an `alts.Problem`: start, targets, weights).

    The forcing scale plays no part: a joint with g = x0 is bounded as if it could be forced.
    """
    return soft_minimum(problem.x0, problem.targets, dmp.n_steps, dmp.dt, problem.weights, dmp)


def soft_minimum(
    x0: np.ndarray,
    targets: cost_mod.Targets,
    n_steps: int,
    dt: float,
    weights: cost_mod.CostWeights = WEIGHTS,
    dmp: DMP | None = None,
) -> Bound:
    """min over x_1 … x_N of eq. (31)'s acceleration + via + terminal (+ forcing with a `dmp`)
    terms, from rest at x0; vias and goal are soft, as in eq. (31)."""
    x0 = np.asarray(x0, float)
    a, b = _rows(x0, targets, n_steps, dt, weights, dmp)
    a0 = a[:, [0]].toarray()  # x_0 = x0 is fixed: its column goes to the right-hand side
    x = _banded_lstsq(a[:, 1:], b - a0 * x0[None])
    q = np.vstack([x0[None], x]).T
    qd, qdd = demo_derivatives(q, dt)
    steps = _trajectory_costs(q, qd, qdd, targets, weights)
    terms = {k: float(v) for k, v in cost_mod.totals(steps).items()}
    per_joint = sum(v.sum(axis=-1) for v in steps.values())
    if dmp is not None:
        f = target_forcing(dmp, q, qd, qdd, targets.goal)
        terms["forcing"] = float(0.5 * (f[:, :-1] ** 2).sum())
        per_joint = per_joint + 0.5 * (f[:, :-1] ** 2).sum(axis=-1)
    return Bound(q, qd, qdd, terms, per_joint)


def trajectory_terms(
    q: np.ndarray, dt: float, targets: cost_mod.Targets, weights: cost_mod.CostWeights
) -> dict[str, float]:
    """Acceleration, via and terminal terms of eq. (31) of positions q (D, N+1) from rest, by
    `cost.step_costs` (the planner's own cost) on the integrator's differences."""
    steps = _trajectory_costs(q, *demo_derivatives(q, dt), targets, weights)
    return {k: float(v) for k, v in cost_mod.totals(steps).items()}


def _trajectory_costs(q, qd, qdd, targets, weights) -> dict[str, np.ndarray]:
    """The three trajectory terms per joint and step, (D, N) each."""
    zeros = np.zeros_like(q)
    terms = cost_mod.step_costs(q, qd, qdd, zeros, zeros, targets, weights)
    return {k: terms[k] for k in TRAJECTORY_TERMS}


def second_differences(n_steps: int, dt: float) -> np.ndarray:
    """A (N, N+1) with (A x)_i = ẍ_i of the integrator's grid, from rest at x_0."""
    acc, cols = _acceleration_stencil(n_steps, dt)
    rows = np.broadcast_to(np.arange(n_steps)[:, None], cols.shape)
    keep = cols >= 0
    a = np.zeros((n_steps, n_steps + 1))
    a[rows[keep], cols[keep]] = acc[keep]
    return a


def _acceleration_stencil(n: int, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """ẍ_i of the integrator's grid, from rest at x_0, as coefficients (N, 3) on the columns
    (i − 1, i, i + 1) (N, 3); step 0's column −1 has coefficient 0."""
    cols = np.arange(n)[:, None] + np.arange(-1, 2)
    acc = np.tile([1.0, -2.0, 1.0], (n, 1))
    acc[0] = [0.0, -1.0, 1.0]  # ẋ_0 = 0: the ghost x_{−1} equals x_0
    return acc / dt**2, cols


def _rows(x0, targets, n, dt, weights, dmp) -> tuple[sparse.csr_array, np.ndarray]:
    """A (R, N+1), sparse, and b (R, D) of the terms as |A x − b|², x = (x_0 … x_N) per joint.

    Rows in blocks: acceleration (N), forcing (N, with a DMP), one per via, terminal velocity
    and position. Step i's stencils act on the columns (i − 1, i, i + 1).
    """
    d = len(x0)
    goal = np.asarray(targets.goal, float)
    acc, cols = _acceleration_stencil(n, dt)
    blocks = [(np.sqrt(0.5 * weights.acceleration) * acc, cols)]
    rhs = [np.zeros((n, d))]
    if dmp is not None:
        vel = np.tile([-1.0, 1.0, 0.0], (n, 1)) / dt  # ẋ_i = (x_i − x_{i−1}) / dt, ẋ_0 = 0
        vel[0] = 0.0
        pos = np.tile([0.0, 1.0, 0.0], (n, 1))
        # a_f = F x − α_x β_x g: target_forcing is affine in (x, ẋ, ẍ), so at g = 0 it maps the
        # stencils of x_i, ẋ_i, ẍ_i to F's. The offset is written as this product, not taken from
        # target_forcing, whose α_x (β_x g) rounds differently.
        blocks.append((np.sqrt(0.5) * target_forcing(dmp, pos, vel, acc, np.zeros(n)), cols))
        rhs.append(np.sqrt(0.5) * dmp.alpha_x * dmp.beta_x * np.broadcast_to(goal, (n, d)))
    for m, v in zip(targets.via_index, np.asarray(targets.via_q).reshape(-1, d), strict=True):
        blocks.append((np.array([[np.sqrt(weights.via)]]), np.array([[m]])))
        rhs.append(np.sqrt(weights.via) * v[None])
    vel_n = np.sqrt(weights.terminal) * np.array([[-1.0 / dt, 1.0 / dt]])
    pos_n = np.array([[np.sqrt(weights.terminal)]])
    blocks += [(vel_n, np.array([[n - 1, n]])), (pos_n, np.array([[n]]))]
    rhs += [np.zeros((1, d)), np.sqrt(weights.terminal) * goal[None]]
    starts = np.cumsum([0] + [len(v) for v, _ in blocks])
    row = np.concatenate(
        [np.broadcast_to((f + np.arange(len(v)))[:, None], v.shape).ravel()
         for f, (v, _) in zip(starts, blocks, strict=False)]
    )  # fmt: skip
    col = np.concatenate([np.broadcast_to(c, v.shape).ravel() for v, c in blocks])
    val = np.concatenate([v.ravel() for v, _ in blocks])
    keep = col >= 0
    a = sparse.csr_array((val[keep], (row[keep], col[keep])), shape=(starts[-1], n + 1))
    return a, np.vstack(rhs)


_BAND = 2  # every row touches three neighbouring positions: AᵀA is pentadiagonal


def _banded_lstsq(a: sparse.csr_array, b: np.ndarray) -> np.ndarray:
    """argmin_x |a x − b|² for a sparse a (R, N) whose rows touch ≤ 3 neighbouring columns.

    The columns are scaled to unit norm (the via rows weigh √1e10 beside √0.5); the normal
    equations of the scaled a are banded and solved by Cholesky in O(N), and one step of
    refinement against a's own residual brings the solution to a dense lstsq's (1e-12 on the
    paper's tasks; a dense SVD of this 1000 × 500 matrix took 70 ms).
    """
    scale = np.sqrt((a * a).sum(axis=0))
    a = (a @ sparse.diags_array(1.0 / scale)).tocsr()
    gram = (a.T @ a).todia()
    n = a.shape[1]
    upper = np.zeros((_BAND + 1, n))  # scipy's upper banded storage of aᵀa
    for k in range(_BAND + 1):
        upper[_BAND - k, k:] = gram.diagonal(k)
    chol = linalg.cholesky_banded(upper)
    x = linalg.cho_solve_banded((chol, False), a.T @ b)
    x = x + linalg.cho_solve_banded((chol, False), a.T @ (b - a @ x))
    return x / scale[:, None]
