"""The reference of a cost that is not quadratic in the weights: a local optimum by Gauss–Newton.

The rollout is affine in the weights, so a landmark in task space (`core/landmark.py`) is a
nonlinear least-squares term of w through forward kinematics at its steps: with the quadratic
terms' rows (`optimum.residual_rows`) and the landmark's residuals and Jacobian in q (times the
affine map ∂q/∂w) the cost is |r(w)|² and Levenberg–Marquardt steps minimise it over every
joint's weights at once (the landmark couples them), on the null space of the constraints.
It starts from the optimum of the same task with the landmarks met in joint space (their IK:
`start`), and stops where the gradient (relative to the cost) or the step vanishes.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .basis import Basis
from .constraints import Constraints
from .dmp import DMP
from .learner import Space
from .optimum import Optimum, affine_of, residual_rows, unit_rollouts
from .problem import Problem
from .terms import Residual

MAX_STEPS = 60  # Levenberg–Marquardt iterations at most
GRAD_TOL = 1e-8  # stop when |∇J| · |w| / J falls below this (a stationary point)


def local_optimum(dmp: DMP, basis: Basis, problem: Problem, start: np.ndarray) -> Optimum:
    """A local minimum of the problem's cost over the weights on `basis`, from weights `start`
    (D, P), by Levenberg–Marquardt; its gradient norm says how stationary it is."""
    cost, tg, n = problem.cost, problem.targets, dmp.n_steps
    space = Space.of(dmp, basis, dual=False)
    units = unit_rollouts(dmp, space, problem)
    rows, blocks = residual_rows(units, cost.residuals(n, tg), dmp.dt)  # (D, R, 1+P)
    held = cost.constraint_rows(n, tg)
    cons = Constraints.of(affine_of(units, held, dmp.dt), held) if held else None
    coupled = [t for t in cost.priced if not t.quadratic and hasattr(t, "gauss_newton")]
    maps = [_q_map(units, t.at, dmp.dt) for t in coupled]  # (D, V, 1+P) each
    d, p = rows.shape[0], rows.shape[2] - 1
    z = np.broadcast_to(np.eye(p), (d, p, p)) if cons is None else cons.null  # (D, P, n)
    w0 = start if cons is None else cons.project(start)
    n_free = z.shape[-1]

    def weights(y: np.ndarray) -> np.ndarray:
        return w0 + (z @ y.reshape(d, n_free, 1))[..., 0]

    # The quadratic terms in closed form about w0 (no cancellation: the change from w0):
    # |M w + b|² = J0 + 2 g0ᵀy + yᵀ ZᵀMᵀMZ y per joint, so an iteration touches only the landmarks.
    m_rows, b_rows = rows[..., 1:], rows[..., 0]
    mz = m_rows @ z  # (D, R, n)
    r0 = b_rows + (m_rows @ w0[..., None])[..., 0]  # (D, R)
    quad0 = float((r0 * r0).sum())
    g0 = (mz.transpose(0, 2, 1) @ r0[..., None])[..., 0].ravel()  # ½ ∇ at y = 0
    hq = _block_diag(mz.transpose(0, 2, 1) @ mz)

    def coupled_part(y: np.ndarray):
        w = weights(y)
        parts, jacs = [], []
        for t, m in zip(coupled, maps, strict=True):
            q = m[..., 0] + (m[..., 1:] @ w[..., None])[..., 0]  # (D, V)
            r, jq = t.gauss_newton(q)  # (Rc,), (Rc, D, V)
            parts.append(r)
            # (D, Rc, V)(D, V, P)(D, P, n) → (Rc, D·n)
            jw = jq.transpose(1, 0, 2) @ m[..., 1:] @ z
            jacs.append(jw.transpose(1, 0, 2).reshape(len(r), -1))
        r = np.concatenate(parts) if parts else np.zeros(0)
        jc = np.vstack(jacs) if jacs else np.zeros((0, d * n_free))
        return r, jc

    def value_of(y: np.ndarray, r: np.ndarray) -> float:
        return quad0 + 2.0 * float(g0 @ y) + float(y @ (hq @ y)) + float(r @ r)

    y = np.zeros(d * n_free)
    r, jc = coupled_part(y)
    value, lam, grow = value_of(y, r), 1e-6, 2.0
    grad_norm = np.inf
    for _ in range(MAX_STEPS):
        h = hq + jc.T @ jc
        g = g0 + hq @ y + jc.T @ r
        grad_norm = float(np.linalg.norm(2 * g))
        scale = max(value, 1e-300)
        if grad_norm * (1.0 + np.linalg.norm(y)) <= GRAD_TOL * scale:
            break
        diag = np.diag(h).copy()
        improved = small = False
        for _ in range(30):
            step = -np.linalg.solve(h + lam * np.diag(diag + 1e-12 * diag.max()), g)
            r_new, jc_new = coupled_part(y + step)
            new = value_of(y + step, r_new)
            predicted = -(2.0 * float(g @ step) + float(step @ (h @ step)))
            if new < value:
                # Nielsen's damping (Madsen, Nielsen & Tingleff 2004, §3.2): by how well the
                # model predicted the decrease, not ×10 up and down (which here alternated)
                rho = (value - new) / max(predicted, 1e-300)
                y, r, jc, improved = y + step, r_new, jc_new, True
                small = value - new <= 1e-13 * value  # nothing left to gain
                value = new
                lam, grow = max(lam * max(1 / 3, 1 - (2 * rho - 1) ** 3), 1e-12), 2.0
                break
            lam, grow = lam * grow, grow * 2
        if not improved or small:
            break
    w = np.where((problem.scale != 0)[:, None], weights(y), 0.0)
    return _optimum(problem, space, units, rows, blocks, coupled, maps, w, grad_norm, dmp)


def _q_map(units, steps, dt) -> np.ndarray:
    (x,) = affine_of(units, [Residual("q", np.asarray(steps), 1.0)], dt).values()
    return x


def _block_diag(blocks: np.ndarray) -> np.ndarray:
    d, n, _ = blocks.shape
    out = np.zeros((d * n, d * n))
    for k in range(d):
        out[k * n : (k + 1) * n, k * n : (k + 1) * n] = blocks[k]
    return out


def _optimum(problem, space, units, rows, blocks, coupled, maps, w, grad_norm, dmp) -> Optimum:
    """The cost of w term by term, as `Optimum` (its via errors: the joint-space vias')."""
    n = dmp.n_steps
    r = rows[..., 0] + np.einsum("drp,dp->dr", rows[..., 1:], w)
    per_term = {t.name: 0.0 for t in problem.cost.priced if t.quadratic}
    for k, rows_k in blocks:
        per_term[k] = per_term[k] + (r[:, rows_k] ** 2).sum(axis=-1)
    joint_part = sum(per_term.values()) if per_term else np.zeros(len(w))
    terms = {k: float(np.sum(v)) for k, v in per_term.items()}
    coupled_total = 0.0
    for t, m in zip(coupled, maps, strict=True):
        q = m[..., 0] + np.einsum("dvp,dp->dv", m[..., 1:], w)
        value = float(t._per_via(q).sum())
        terms[t.name] = value
        coupled_total += value
    if problem.cost.weight("basis") > 0:
        basis = problem.cost.weight("basis") * space.rows_sq[:, :n].sum(axis=-1)
        terms["basis"] = float(basis.sum())
        joint_part = joint_part + basis
    tg = problem.targets
    if len(tg.via_index):
        m = _q_map(units, tg.via_index, dmp.dt)
        q = m[..., 0] + np.einsum("dvp,dp->dv", m[..., 1:], w)
        errors = np.abs(q - tg.via_q.T).max(axis=0)
    else:
        errors = np.zeros(0)
    total = float(np.sum(joint_part) + coupled_total)
    return replace(
        Optimum(
            w,
            total,
            terms,
            float(errors.max()) if errors.size else 0.0,
            errors,
            np.asarray(joint_part, float),
        ),
        kind="local",
        gradient_norm=grad_norm,
    )
