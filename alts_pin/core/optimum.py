"""The exact minimum of a quadratic cost over the weights w for a fixed basis: the learners' best
possible answer (J*), and the exact methods' plan.

For a fixed basis the rollout is affine in the forcing and the forcing linear in w, so every
quadratic term of the cost (`Term.residuals`: eq. 31's acceleration, forcing, via and terminal
terms) is the square of an affine function of w, the basis term does not depend on w, and the
joints separate. So

    J*(basis) = Σ_d min_{w_d} |M_d w_d + b_d|² + basis term,   subject to C_d w_d + c_d = 0,

one small least-squares problem per joint with P unknowns (2Γ for iLWR, Γ for LWR), on the
null space of its constraints (`core/constraints.py`) where the cost has some. The affine map
w → rollout is read off the project's own rollouts (`alts.evaluate`) of w = 0 and of the P unit
weight vectors, so it follows whatever forcing form `evaluate` uses.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import alts  # by module: the map follows alts.evaluate even when it is replaced
from .basis import Basis
from .constraints import Constraints
from .dmp import DMP
from .learner import Space, policy_phi
from .problem import Problem, Rollouts
from .terms import Residual


@dataclass(frozen=True)
class Optimum:
    """The best weights of one basis and the cost at them (the basis term included)."""

    w: np.ndarray  # (D, P); 0 for joints with scale 0 (they carry no forcing)
    total: float  # comparable with a plan's cost["total"]
    terms: dict[str, float]  # the priced terms
    via_error: float  # max |q_m − v| over joints and vias (rad); 0 without vias
    via_errors: np.ndarray  # max |q_m − v| over joints, per via (V,)
    per_joint: np.ndarray  # (D,) every term per joint, basis term included; sums to total
    multipliers: np.ndarray | None = None  # (D, R) of the constraints at w* (KKT), or None
    constraints: Constraints | None = None  # the policies that meet them, on this basis
    # "optimum": the exact minimum; "local": a local one (Gauss–Newton); "limited": the exact
    # minimum under the limits, some of them active (`core/limited.py`)
    kind: str = "optimum"
    gradient_norm: float | None = None  # |∇J| where it is a local optimum
    # what it was solved from (the unit rollouts, residual rows and blocks, and a cache of what
    # a solve under the limits derives from them): such a solve reuses them
    parts: tuple | None = field(default=None, repr=False, compare=False)


def optimum(dmp: DMP, basis: Basis, problem: Problem) -> Optimum:
    """argmin_w of the problem's quadratic cost on `basis`, exactly (one least-squares solve per
    joint, batched over joints, on the constraints' null space)."""
    cost, tg, n = problem.cost, problem.targets, dmp.n_steps
    if not cost.quadratic:
        raise ValueError("core.optimum solves quadratic costs only (`Cost.quadratic`)")
    space = Space.of(dmp, basis, dual=False)
    units = unit_rollouts(dmp, space, problem)
    residuals = cost.residuals(n, tg)
    rows, blocks = residual_rows(units, residuals, dmp.dt)
    cons = None
    if cost.constraints:
        held = cost.constraint_rows(n, tg)
        cons = Constraints.of(affine_of(units, held, dmp.dt), held)
    w, lam = _solve(rows, cons)
    w = np.where((problem.scale != 0)[:, None], w, 0.0)  # no forcing: w has no effect, take 0
    return priced(problem, space, n, (units, rows, blocks, {}), w, lam, cons)


def priced(problem: Problem, space: Space, n: int, parts: tuple, w, lam, cons) -> Optimum:
    """The optimum record of the weights w (D, P): the cost per term and joint from the
    residual rows of `parts` (unit rollouts, rows, blocks, a cache of what is derived from
    them), the via errors."""
    units, rows, blocks, _ = parts
    cost, tg = problem.cost, problem.targets
    r = rows[..., 0] + np.einsum("drp,dp->dr", rows[..., 1:], w)  # (D, R) residuals at w*
    per_term = {t.name: 0.0 for t in cost.priced if t.quadratic}
    for k, rows_k in blocks:
        per_term[k] = per_term[k] + (r[:, rows_k] ** 2).sum(axis=-1)
    if cost.weight("basis") > 0:
        per_term["basis"] = cost.weight("basis") * space.rows_sq[:, :n].sum(axis=-1)
    per_joint = sum(per_term.values())
    errors = _via_errors(units, tg, w)
    return Optimum(
        w=w,
        total=float(per_joint.sum()),
        terms={k: float(np.sum(v)) for k, v in per_term.items()},
        via_error=float(errors.max()) if errors.size else 0.0,
        via_errors=errors,
        per_joint=per_joint,
        multipliers=lam,
        constraints=cons,
        parts=parts if tg.limits is not None else None,  # kept only where a QP may follow
    )


def unit_rollouts(dmp: DMP, space: Space, problem: Problem) -> Rollouts:
    """The project's rollouts of w = 0 and of each unit weight vector e_p (set in every joint
    at once: joints do not interact), (1+P, D, N+1): all the affine map w → rollout needs."""
    n_par = space.rows.shape[-1]
    n_joints = space.rows.shape[0]
    units = np.concatenate([np.zeros((1, n_par)), np.eye(n_par)])
    phi = np.concatenate([policy_phi(space, np.tile(u, (n_joints, 1))) for u in units])
    return alts.evaluate(dmp, space, problem, phi)


def affine_of(r: Rollouts, residuals: list[Residual], dt: float) -> dict:
    """What the residuals read of the rollouts as affine signals {(signal, steps): (D, S, 1+P)}:
    column 0 the response at w = 0, columns 1… the response per unit weight."""
    out = {}
    for res in residuals:
        key = (res.signal, tuple(np.asarray(res.steps).tolist()))
        if key not in out:
            x = np.moveaxis(_signal(r, res.signal, np.asarray(res.steps), dt), 0, -1).copy()
            x[..., 1:] -= x[..., :1]
            out[key] = x
    return out


def residual_rows(r: Rollouts, residuals: list[tuple[str, Residual]], dt: float):
    """The residuals as |M w + b|² per joint: rows (D, R, 1+P) — column 0 is b, columns 1…
    are M — and (term, slice of rows) of each block, in the order given (heaviest first)."""
    affine = affine_of(r, [res for _, res in residuals], dt)
    blocks = []
    for name, res in residuals:
        x = affine[(res.signal, tuple(np.asarray(res.steps).tolist()))]
        if res.target is None:
            blocks.append((name, res.scale * x))
        else:
            offset = np.zeros(x.shape[-1])
            offset[0] = 1.0  # a target subtracts from the constant column only
            blocks.append((name, res.scale * (x - np.asarray(res.target).T[..., None] * offset)))
    rows = np.concatenate([b for _, b in blocks], axis=1)
    ends = np.cumsum([b.shape[1] for _, b in blocks])
    return rows, [(k, slice(e - b.shape[1], e)) for (k, b), e in zip(blocks, ends, strict=True)]


def _signal(r: Rollouts, name: str, steps: np.ndarray, dt: float) -> np.ndarray:
    """Signal `name` of full rollouts at `steps`, (K, D, S)."""
    if name == "f":
        return r.f[..., steps]
    if name == "jerk":  # (q̈_i − q̈_{i−1}) / dt from rest
        qdd = r.qdd
        prev = np.concatenate([np.zeros_like(qdd[..., :1]), qdd[..., :-1]], axis=-1)
        return (qdd[..., steps] - prev[..., steps]) / dt
    return {"q": r.q, "qd": r.qd, "qdd": r.qdd}[name][..., steps]


def _solve(rows: np.ndarray, cons: Constraints | None):
    """argmin_w |M w + b|² per joint, on the constraints' null space; the KKT multipliers."""
    m, b = rows[..., 1:], rows[..., 0]
    if cons is None:
        return _lstsq(m, b), None
    wp = cons.project(np.zeros((m.shape[0], m.shape[2])))  # the least-norm w that meets them
    y = _lstsq(np.einsum("drp,dpn->drn", m, cons.null), b + np.einsum("drp,dp->dr", m, wp))
    w = wp + np.einsum("dpn,dn->dp", cons.null, y)
    # ∇_w |M w + b|² + Cᵀ λ = 0 at w*: λ = −2 C⁺ᵀ Mᵀ (M w* + b)
    grad = 2.0 * np.einsum("drp,dr->dp", m, b + np.einsum("drp,dp->dr", m, w))
    return w, -np.einsum("dpr,dp->dr", cons.pinv, grad)


def _via_errors(r: Rollouts, tg, w: np.ndarray) -> np.ndarray:
    """max |q_m − v| over joints of the weights w (D, P), per via (V,)."""
    if not len(tg.via_index):
        return np.zeros(0)
    (x,) = affine_of(r, [Residual("q", np.asarray(tg.via_index), 1.0)], 0.0).values()
    q_via = x[..., 0] + np.einsum("dvp,dp->dv", x[..., 1:], w)
    return np.abs(q_via - tg.via_q.T).max(axis=0)


def _lstsq(M: np.ndarray, b: np.ndarray) -> np.ndarray:
    """argmin_w |M w + b|² per joint for M (D, R, P), b (D, R), batched over joints.

    The columns are scaled to unit norm, and the heavy rows come first (see `residual_rows`):
    the via rows weigh √1e10 beside √0.5, which normal equations would square into the
    condition number. A QR of [M | b] reduces each joint to P+1 rows; singular values of the
    P×P factor below numpy's lstsq cutoff (eps · max(R, P) · s_max) are dropped (minimum norm).
    """
    norm = np.linalg.norm(M, axis=1)  # (D, P)
    norm = np.where(norm > 0, norm, 1.0)
    r = np.linalg.qr(np.concatenate([M / norm[:, None, :], b[..., None]], axis=-1), mode="r")
    n_par = M.shape[-1]
    u, s, vt = np.linalg.svd(r[:, :n_par, :n_par], full_matrices=False)
    cutoff = np.finfo(float).eps * max(M.shape[1:]) * s[:, :1]
    inv = np.divide(1.0, s, out=np.zeros_like(s), where=s > cutoff)
    y = -np.einsum("dkp,dk->dp", vt, inv * np.einsum("drk,dr->dk", u, r[:, :n_par, n_par]))
    return y / norm
