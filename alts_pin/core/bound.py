"""Bounds over every trajectory: the minimum of a cost's quadratic terms over any trajectory of
the transformation system (the certificate's bound, which no basis and no weights can beat),
and the rest-to-rest minimum-acceleration trajectory through the same points (the smoothness
certificate's bound).

Any trajectory x from rest at x_0 is the DMP's for the forcing that makes the transformation
system follow it (`dmp.target_forcing`), and on the integrator's grid (semi-implicit Euler from
rest, see core/dmp.py) every signal a term reads is a stencil of neighbouring positions:

    ẍ_0 = (x_1 − x_0) / dt²,    ẍ_i = (x_{i+1} − 2 x_i + x_{i−1}) / dt²   (i = 1 … N−1),
    ẋ_i = (x_i − x_{i−1}) / dt,   q⃛_i = (ẍ_i − ẍ_{i−1}) / dt,
    a_f,i = τ_x² ẍ_i + α_x τ_x ẋ_i + α_x β_x x_i − α_x β_x g − drive_i.

So a quadratic term is |A x − b|² with a banded A (`Term.residuals`), the constraints are
linear equalities on x, and the minimum over x_1 … x_N is one banded least-squares problem per
joint, every joint with the same A. Without a DMP the forcing rows are left out. Pure numpy
(and scipy's sparse rows, banded Cholesky and sparse LU).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy import linalg, sparse
from scipy.sparse import linalg as splinalg

from .cost import Cost
from .dmp import DMP, demo_derivatives
from .problem import Targets
from .terms import Residual

if TYPE_CHECKING:
    from .problem import Problem


@dataclass(frozen=True)
class Bound:
    """The minimizing trajectory, (D, N+1) arrays, and its priced terms (no basis term)."""

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    terms: dict[str, float]
    per_joint: np.ndarray  # (D,) the same terms summed per joint

    @property
    def total(self) -> float:
        """The sum of `terms`, in their order."""
        return float(sum(self.terms.values()))


def bound(dmp: DMP, problem: Problem) -> Bound:
    """The lower bound of the problem's cost without its basis term for any trajectory of
    `dmp`'s transformation system (its constraints held). The forcing scale plays no part: a
    joint with g = x0 is bounded as if it could be forced."""
    return minimum(
        problem.x0, problem.targets, dmp.n_steps, dmp.dt, problem.cost, dmp, problem.drive
    )


def rest_to_rest(x0: np.ndarray, targets: Targets, n_steps: int, dt: float) -> Bound:
    """The minimum of Σ_{i<N} ẍ_i² from rest at x0 through every via exactly, ending at rest
    at the goal exactly (x_N = g, ẋ_N = 0): what any trajectory through the same points must
    spend in acceleration (its `terms["acceleration"]`).

    `minimum` of Σ ẍ² with exact vias and end, solved directly: the fixed positions (x_0, the
    vias, x_{N−1} = x_N = g) are eliminated and the rest is one banded solve."""
    x0, goal = np.asarray(x0, float), np.asarray(targets.goal, float)
    n = n_steps
    fixed = {0: x0, **{int(m): v for m, v in zip(targets.via_index, targets.via_q, strict=True)}}
    fixed |= {n - 1: goal, n: goal}
    idx = np.array(sorted(fixed))
    free = np.setdiff1d(np.arange(n + 1), idx)
    x = np.zeros((n + 1, len(x0)))
    x[idx] = np.vstack([fixed[j] for j in idx])
    # normal equations of the free positions (AᵀA restricted to them is still pentadiagonal),
    # then one refinement step against A's own residual (the scale is dt² ẍ: O(1) entries)
    gram = _gram(n)
    sub = np.zeros((3, len(free)))
    for k in range(3):  # scipy's upper banded storage: row 2 − k holds the k-th superdiagonal
        sub[2 - k, k:] = gram[free[: len(free) - k], free[k:]]
    chol = linalg.cholesky_banded(sub)
    for _ in range(2):  # the solve, then one step of refinement
        r = _second_diff(x)  # dt² ẍ of the current x, (N, D)
        x[free] -= linalg.cho_solve_banded((chol, False), _second_diff_t(r, n)[free])
    q = x.T
    qd, qdd = demo_derivatives(q, dt)
    per_joint = (qdd[:, :n] ** 2).sum(axis=1)
    return Bound(q, qd, qdd, {"acceleration": float(per_joint.sum())}, per_joint)


def minimum(
    x0: np.ndarray,
    targets: Targets,
    n_steps: int,
    dt: float,
    cost: Cost,
    dmp: DMP | None = None,
    drive: np.ndarray | None = None,
) -> Bound:
    """min over x_1 … x_N of the cost's quadratic terms (the forcing term only with a `dmp`)
    from rest at x0, its constraints held exactly."""
    x0 = np.asarray(x0, float)
    stencils = _Stencils(n_steps, dt, dmp, drive, targets.goal)
    priced = [r for _, r in cost.residuals(n_steps, targets) if dmp is not None or r.signal != "f"]
    a, b = stencils.rows(priced, len(x0))
    e, c = stencils.rows(cost.constraint_rows(n_steps, targets), len(x0))
    x = _constrained_lstsq(a, b, e, c, x0)
    q = np.vstack([x0[None], x]).T
    qd, qdd = demo_derivatives(q, dt)
    terms, per_joint = {}, np.zeros(len(x0))
    for name, r in cost.residuals(n_steps, targets):
        if dmp is None and r.signal == "f":
            continue
        ar, br = stencils.rows([r], len(x0))
        value = ((ar @ q.T - br) ** 2).sum(axis=0)  # (D,)
        terms[name] = terms.get(name, 0.0) + float(value.sum())
        per_joint = per_joint + value
    return Bound(q, qd, qdd, terms, per_joint)


def trajectory_terms(q: np.ndarray, dt: float, targets: Targets, cost: Cost) -> dict[str, float]:
    """The cost's terms that read only the trajectory (acceleration, jerk, via, terminal) of
    positions q (D, N+1) from rest, on the integrator's differences."""
    stencils = _Stencils(q.shape[-1] - 1, dt, None, None, targets.goal)
    out: dict[str, float] = {}
    for name, r in cost.residuals(q.shape[-1] - 1, targets):
        if r.signal == "f":
            continue
        ar, br = stencils.rows([r], q.shape[0])
        out[name] = out.get(name, 0.0) + float(((ar @ q.T - br) ** 2).sum())
    return out


def second_differences(n_steps: int, dt: float) -> np.ndarray:
    """A (N, N+1) with (A x)_i = ẍ_i of the integrator's grid, from rest at x_0."""
    return _Stencils(n_steps, dt, None, None, None).signal("qdd", np.arange(n_steps)).toarray()


class _Stencils:
    """Each signal at given steps as sparse rows over x_0 … x_N (and a constant per joint)."""

    def __init__(self, n: int, dt: float, dmp: DMP | None, drive: np.ndarray | None, goal):
        self.n, self.dt, self.dmp, self.drive, self.goal = n, dt, dmp, drive, goal

    def signal(self, name: str, steps: np.ndarray) -> sparse.csr_array:
        steps = np.asarray(steps, dtype=int)
        if name == "qdd" and np.any(steps >= self.n):
            raise ValueError("ẍ_N is not a stencil of the trajectory (it is the forcing's)")
        if name == "f":
            d = self.dmp
            return (
                d.tau_x**2 * self.signal("qdd", steps)
                + d.alpha_x * d.tau_x * self.signal("qd", steps)
                + d.alpha_x * d.beta_x * self.signal("q", steps)
            ).tocsr()
        return _every_step(name, self.n, self.dt)[steps]

    def constant(self, name: str, steps: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """The part of the signal that does not depend on x, (S, D): the forcing's goal and
        drive (a_f = F x − α_x β_x g − drive); 0 for every other signal."""
        if name != "f":
            return np.zeros((len(steps), len(goal)))
        d = self.dmp
        out = -d.alpha_x * d.beta_x * np.broadcast_to(goal, (len(steps), len(goal)))
        return out if self.drive is None else out - self.drive[:, steps].T

    def rows(self, residuals: list[Residual], d: int) -> tuple[sparse.csr_array, np.ndarray]:
        """A (R, N+1) and b (R, D) of the residuals as |A x − b|² per joint."""
        if not residuals:
            return sparse.csr_array((0, self.n + 1)), np.zeros((0, d))
        goal = np.zeros(d) if self.goal is None else np.asarray(self.goal, float)
        a_blocks, b_blocks = [], []
        for r in residuals:
            a_blocks.append(r.scale * self.signal(r.signal, r.steps))
            target = 0.0 if r.target is None else np.asarray(r.target, float)
            const = self.constant(r.signal, r.steps, goal)
            b_blocks.append(r.scale * (np.broadcast_to(target, const.shape) - const))
        return sparse.vstack(a_blocks).tocsr(), np.vstack(b_blocks)


def _second_diff(x: np.ndarray) -> np.ndarray:
    """dt² ẍ_i of positions x (N+1, D), i = 0 … N−1, from rest (ẋ_0 = 0)."""
    out = np.empty((len(x) - 1, x.shape[1]))
    out[0] = x[1] - x[0]
    out[1:] = x[2:] - 2.0 * x[1:-1] + x[:-2]
    return out


def _second_diff_t(r: np.ndarray, n: int) -> np.ndarray:
    """Aᵀ r of `_second_diff`'s A (N, N+1), r (N, D): (N+1, D)."""
    out = np.zeros((n + 1, r.shape[1]))
    out[0] -= r[0]
    out[1] += r[0]
    out[:-2] += r[1:]
    out[1:-1] -= 2.0 * r[1:]
    out[2:] += r[1:]
    return out


@functools.lru_cache(maxsize=16)
def _gram(n: int) -> np.ndarray:
    """AᵀA of `_second_diff` (N+1, N+1), dense: read on the band only."""
    eye = np.eye(n + 1)
    return _second_diff_t(_second_diff(eye), n)


@functools.lru_cache(maxsize=16)
def _every_step(name: str, n: int, dt: float) -> sparse.csr_array:
    """Signal `name` at every step 0 … N (q̈: 0 … N−1) as rows over x_0 … x_N, from rest."""
    steps = np.arange(n if name in ("qdd", "jerk") else n + 1)
    if name == "q":
        return sparse.eye_array(n + 1, format="csr")
    if name == "qd":  # ẋ_0 = 0 (from rest)
        rows = _band(steps, {-1: -1.0 / dt, 0: 1.0 / dt}, n).tolil()
        rows[0, 0] = 0.0
        return rows.tocsr()
    if name == "qdd":
        rows = _band(steps, {-1: 1.0, 0: -2.0, 1: 1.0}, n).tolil()
        rows[0, 0], rows[0, 1] = -1.0, 1.0  # ẋ_0 = 0: the ghost x_{−1} equals x_0
        return (rows.tocsr() / dt**2).tocsr()
    if name == "jerk":  # q⃛_i = (ẍ_i − ẍ_{i−1}) / dt, ẍ_{−1} = 0
        qdd = _every_step("qdd", n, dt)
        prev = sparse.vstack([sparse.csr_array((1, n + 1)), qdd[:-1]])
        return ((qdd - prev) / dt).tocsr()
    raise ValueError(f"unknown signal {name!r}")


def _band(steps: np.ndarray, offsets: dict[int, float], n: int) -> sparse.csr_array:
    """Rows (S, N+1) with value v at column step + offset for each (offset, v)."""
    rows, cols, vals = [], [], []
    for off, v in offsets.items():
        c = steps + off
        ok = (c >= 0) & (c <= n)
        rows.append(np.flatnonzero(ok))
        cols.append(c[ok])
        vals.append(np.full(ok.sum(), v))
    return sparse.csr_array(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
        shape=(len(steps), n + 1),
    )


def _constrained_lstsq(a, b, e, c, x0: np.ndarray) -> np.ndarray:
    """argmin over x_1 … x_N of |a x − b|² subject to e x = c, x_0 = x0, per joint (N, D).

    A constraint row that leaves one position free fixes it (a via, the goal, then ẋ_N = 0
    fixes x_{N−1}): those positions are eliminated and the rest stays one banded solve; rows
    that couple several free positions go to a KKT system."""
    n1 = a.shape[1]
    fixed = {0: np.asarray(x0, float)}
    e = e.tocsr()
    pending = list(range(e.shape[0]))
    while pending:
        left = []
        for i in pending:
            cols = e.indices[e.indptr[i] : e.indptr[i + 1]]
            vals = dict(zip(cols.tolist(), e.data[e.indptr[i] : e.indptr[i + 1]], strict=True))
            free = [j for j in vals if j not in fixed]
            if len(free) == 1:
                j = free[0]
                rest = sum((v * fixed[k] for k, v in vals.items() if k != j), 0.0)
                fixed[j] = (c[i] - rest) / vals[j]
            elif free:
                left.append(i)
        if len(left) == len(pending):
            break
        pending = left
    idx = np.array(sorted(fixed))
    val = np.vstack([fixed[j] for j in idx])
    free = np.setdiff1d(np.arange(n1), idx)
    b = b - a[:, idx] @ val
    a = a[:, free].tocsr()
    x = np.empty((n1, len(x0)))
    x[idx] = val
    if pending:
        e2, c2 = e[pending][:, free].tocsr(), c[pending] - e[pending][:, idx] @ val
        x[free] = _kkt(a, b, e2, c2)
    else:
        x[free] = _banded_lstsq(a, b)
    return x[1:]


def _kkt(a, b, e, c) -> np.ndarray:
    """argmin |a x − b|² subject to e x = c (sparse, columns scaled; one refinement step)."""
    scale = np.sqrt(_col_sq(a) + _col_sq(e))
    scale = np.where(scale > 0, scale, 1.0)
    inv = sparse.diags_array(1.0 / scale)
    a_s, e_s = (a @ inv).tocsr(), (e @ inv).tocsr()
    kkt = sparse.bmat([[a_s.T @ a_s, e_s.T], [e_s, None]], format="csc")
    lu = splinalg.splu(kkt)
    rhs = np.vstack([a_s.T @ b, c])
    sol = lu.solve(rhs)
    sol = sol + lu.solve(rhs - kkt @ sol)  # one step of refinement
    return sol[: a.shape[1]] / scale[:, None]


def _col_sq(a) -> np.ndarray:
    """Σ_r a_rc² per column c, (C,)."""
    return np.asarray(a.multiply(a).sum(axis=0)).ravel()


def _banded_lstsq(a: sparse.csr_array, b: np.ndarray) -> np.ndarray:
    """argmin_x |a x − b|² for a sparse a (R, N) whose rows touch a few neighbouring columns.

    The columns are scaled to unit norm (the via rows weigh √1e10 beside √0.5); the normal
    equations of the scaled a are banded and solved by Cholesky in O(N), and one step of
    refinement against a's own residual brings the solution to a dense lstsq's (1e-12 on the
    paper's tasks; a dense SVD of this 1000 × 500 matrix took 70 ms).
    """
    scale = np.sqrt((a * a).sum(axis=0))
    scale = np.where(scale > 0, scale, 1.0)
    a = (a @ sparse.diags_array(1.0 / scale)).tocsr()
    gram = (a.T @ a).todia()
    n = a.shape[1]
    band = int(np.max(np.abs(gram.offsets))) if gram.offsets.size else 0
    upper = np.zeros((band + 1, n))  # scipy's upper banded storage of aᵀa
    for k in range(band + 1):
        upper[band - k, k:] = gram.diagonal(k)
    chol = linalg.cholesky_banded(upper)
    x = linalg.cho_solve_banded((chol, False), a.T @ b)
    x = x + linalg.cho_solve_banded((chol, False), a.T @ (b - a @ x))
    return x / scale[:, None]
