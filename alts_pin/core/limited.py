"""The optimum of a fixed basis under the robot's limits: J* of `core.optimum` subject to
lower ≤ q_i ≤ upper, |q̇_i| ≤ velocity and |q̈_i| ≤ acceleration limit at every state i.

Per joint the rollout is affine in the weights (`core.optimum` reads the map), so on the null
space w = w_p + Z z of the exact vias and end (`core/constraints.py`) this is a small convex QP:
min |A z + c|² subject to l ≤ C z ≤ u, with n = P − R unknowns and a few rows per state. It is
solved by proxsuite's dense ProxQP (the QP solver of Pinocchio's ecosystem; dense suits a
problem of ~20 unknowns and ~1500 rows). A joint whose unconstrained optimum holds its limits
keeps it bit for bit, and no QP runs: the limits change only the joints they bound.
"""

from __future__ import annotations

import numpy as np

from .basis import Basis
from .dmp import DMP
from .learner import Space
from .optimum import Optimum, optimum, priced
from .problem import Problem

#: The QP holds each used share |x − centre| / half-width within 1 − MARGIN, so that the
#: solver's tolerance stays inside the limit (the check allows 1 + 1e-9: `limits.py`).
MARGIN = 1e-7
#: A used share up to 1 + SLACK holds the limit (the check's rounding, `limits.py`).
SLACK = 1e-9
_EPS = 1e-10  # ProxQP's absolute tolerance on the scaled problem
_NEAR = 0.9  # a row whose share exceeds this joins the QP (constraint generation)
_ROUNDS = 20  # at most this many rounds; the last holds every row
_ITER, _ITER_IN = 100, 30  # ProxQP's outer and inner iteration budgets
_STILL = 1e-9  # a row this short beside the longest (scaled): no weight moves it


class OutsideLimits(Exception):
    """No weights on the basis hold the limits of `joints` (indices): the caller says what
    to do (the planner: the time scale that works, `alts_pin/retime.py`)."""

    def __init__(self, joints: np.ndarray):
        super().__init__(f"no weights hold the limits of joints {joints.tolist()}")
        self.joints = joints


def used(opt: Optimum, problem: Problem) -> np.ndarray:
    """The largest used share of any limit at any state, per joint (D,), of the optimum's
    weights (0 where the problem has no limits)."""
    lim = problem.targets.limits
    if lim is None:
        return np.zeros(len(problem.x0))
    return _used(_limit_rows(opt.parts, lim), opt.w, len(problem.x0))


def _used(rows: list[np.ndarray], w: np.ndarray, d: int) -> np.ndarray:
    out = np.zeros(d)
    for mat in rows:  # (D, S, 1+P): the used share is |col 0 + cols 1… · w|
        share = np.abs(mat[..., 0] + np.einsum("dsp,dp->ds", mat[..., 1:], w))
        out = np.maximum(out, share.max(axis=-1, initial=0.0))
    return out


def within_limits(
    dmp: DMP, basis: Basis, problem: Problem, opt: Optimum | None = None
) -> tuple[Optimum, np.ndarray]:
    """The optimum on `basis` under the problem's limits (`Targets.limits`), and the joints
    (D,) bool for which no weights hold them. `opt` is the unconstrained optimum where solved;
    it comes back unchanged (the same object) when it holds every limit or there are none."""
    if problem.targets.limits is None or not problem.cost.quadratic:
        # no limits, or a cost the QP does not hold (task-space landmarks: checked after only)
        return (opt or optimum(dmp, basis, problem)), np.zeros(len(problem.x0), dtype=bool)
    if opt is None or opt.parts is None:
        opt = optimum(dmp, basis, problem)
    rows = opt.parts[1]
    lim_rows = _limit_rows(opt.parts, problem.targets.limits)
    over = _used(lim_rows, opt.w, len(problem.x0)) > 1.0 + SLACK
    none = np.zeros(len(problem.x0), dtype=bool)
    if not over.any():
        return opt, none
    cons = opt.constraints
    n_par = rows.shape[-1] - 1
    if cons is not None:
        wp = cons.project(np.zeros((len(problem.x0), n_par)))
        null = cons.null
    else:
        wp = np.zeros((len(problem.x0), n_par))
        null = np.broadcast_to(np.eye(n_par), (len(problem.x0), n_par, n_par))
    w = opt.w.copy()
    # one QP per joint that exceeds a limit: joints do not interact, and each is a different
    # dense QP (ProxQP's batch interface runs them on threads, which this project keeps to 1)
    for d in np.flatnonzero(over):
        w_d = _qp(rows[d], [m[d] for m in lim_rows], wp[d], null[d])
        if w_d is None:
            none[d] = True
        else:
            w[d] = w_d
    space = Space.of(dmp, basis, dual=False)
    # the multipliers of the equalities alone no longer make the KKT point: none are given
    out = priced(problem, space, dmp.n_steps, opt.parts, w, None, cons)
    return _as_limited(out), none


def _as_limited(opt: Optimum) -> Optimum:
    return Optimum(**{**vars(opt), "kind": "limited"})


def _limit_rows(parts: tuple, lim) -> list[np.ndarray]:
    """Each limited signal's used share as an affine map of w, signed: (D, N+1, 1+P) per
    signal, column 0 at w = 0 (the share is |that|: ≤ 1 holds the limit). Kept in the parts'
    cache: a plan checks its optimum against the limits up to three times."""
    units, cache = parts[0], parts[3]
    key = ("limits", id(lim))
    if cache.get(key, (None,))[0] is not lim:
        cache[key] = (lim, _rows_of(units, lim))
    return cache[key][1]


def _rows_of(units, lim) -> list[np.ndarray]:
    out = []
    for name, (mid, k) in lim.inverse().items():
        if not k.any():
            continue
        x = np.moveaxis(getattr(units, name), 0, -1).copy()  # (D, N+1, 1+P)
        x[..., 1:] -= x[..., :1]
        x[..., 0] -= mid[:, None]
        out.append(x * k[:, None, None])
    return out


def _qp(rows: np.ndarray, shares: list[np.ndarray], wp: np.ndarray, null: np.ndarray):
    """argmin |M w + b|² of one joint (rows (R, 1+P): b, M) on w = wp + Z z with every used
    share in [−1, 1]; None where no z holds them (a limit no weight can meet)."""
    from proxsuite import proxqp  # here: a plan that holds its limits without a QP never loads it

    m, b = rows[:, 1:], rows[:, 0]
    a = m @ null
    c = b + m @ wp
    share = np.concatenate(shares)  # (S, 1+P)
    s_rows = share[:, 1:] @ null
    s_off = share[:, 0] + share[:, 1:] @ wp
    # unit diagonal: y = z · √H_ii (the rows of A weigh very unlike units otherwise)
    h = a.T @ a
    scale = np.sqrt(np.where(np.diag(h) > 0, np.diag(h), 1.0))
    h = h / scale[:, None] / scale[None, :]
    g = (a.T @ c) / scale
    # unit rows: ProxQP declared feasible problems infeasible after one iteration when the
    # rows were ~1e-3 long (UR5, via at 0.45 s); rows no weight moves are checked, not solved
    rows_in = s_rows / scale[None, :]
    norm = np.linalg.norm(rows_in, axis=1)
    moves = norm > _STILL * max(norm.max(initial=0.0), 1e-300)
    if np.any(np.abs(s_off[~moves]) > 1.0 + SLACK):  # a state no weight moves is outside
        return None
    # constraint generation: the QP of the rows near or past their limit at the unconstrained
    # optimum, then of those its answer leaves near or past theirs too, until it holds all
    # (then it is the full QP's answer); ~50 of ~1500 rows on UR5: 22 ms → 2 ms per joint
    y = np.linalg.lstsq(a, -c, rcond=None)[0] * scale  # the unconstrained optimum, scaled
    active = np.zeros(len(norm), dtype=bool)
    # a state no weight moves on a limit (a start, via or goal there: IK puts points on limits)
    # leaves its neighbours no room for the margin; then the QP holds the limit itself
    pinned = np.any(np.abs(s_off[~moves]) > 1.0 - MARGIN)
    bound = 1.0 if pinned else 1.0 - MARGIN
    for _ in range(_ROUNDS):
        share = np.abs(s_off + rows_in @ y)
        near = moves & ~active & (share > _NEAR)
        if active.any() and not (moves & (share > 1.0 + SLACK)).any():
            break
        active |= near if near.any() else moves
        k = norm[active]
        qp = proxqp.dense.QP(len(g), 0, int(active.sum()))
        qp.settings.eps_abs, qp.settings.eps_rel = _EPS, 0.0
        # bounded work: on a problem with no feasible point ProxQP's default budget (10,000
        # outer × 1,500 inner iterations) ran for minutes without declaring it infeasible; a
        # feasible one takes ~25 (10 outer) here, so one that does not converge in the budget
        # counts as infeasible (a time scale's search then errs on the long side)
        qp.settings.max_iter, qp.settings.max_iter_in = _ITER, _ITER_IN
        qp.settings.verbose = False
        qp.init(h, g, None, None, rows_in[active] / k[:, None], (-bound - s_off[active]) / k,
                (bound - s_off[active]) / k)  # fmt: skip
        qp.solve()
        if qp.results.info.status != proxqp.QPSolverOutput.PROXQP_SOLVED:
            return None  # infeasible (or beyond the budget: then the time scale's search says)
        y = np.asarray(qp.results.x)
        if not np.isfinite(y).all():
            return None
    z = y / scale
    held = np.abs(s_off + s_rows @ z).max() <= 1.0 + SLACK
    return wp + null @ z if held else None
