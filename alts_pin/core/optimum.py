"""The exact minimum of eq. (31) over the weights w for a fixed basis: PI²'s best possible answer.

For a fixed basis the rollout is affine in the forcing and the forcing linear in w, so every
w-dependent term of eq. (31) (acceleration, forcing, via, terminal) is the square of an affine
function of w; the basis term does not depend on w; and joints separate. So

    J*(basis) = Σ_d min_{w_d} |M_d w_d + b_d|² + basis term,

one small linear least-squares problem per joint with P unknowns (2Γ for iLWR, Γ for LWR).
The affine map w → (q, q̇, q̈, f) is read off the project's own rollout (`alts.evaluate`) of
w = 0 and of the P unit weight vectors, so it follows whatever forcing form `evaluate` uses.
"""

from dataclasses import dataclass

import numpy as np

from . import alts  # by module: the map follows alts.evaluate even when it is replaced
from . import cost as cost_mod
from .basis import Basis
from .dmp import DMP

_W_TERMS = ("acceleration", "forcing", "via", "terminal")  # the terms of eq. (31) that w moves


@dataclass(frozen=True)
class Optimum:
    """The best weights of one basis and eq. (31) at them (the basis term included)."""

    w: np.ndarray  # (D, P); 0 for joints with scale 0 (they carry no forcing)
    total: float  # comparable with a plan's cost["total"]
    terms: dict[str, float]  # the keys of cost.TERMS
    via_error: float  # max |q_m − v| over joints and vias (rad); 0 without vias
    per_joint: np.ndarray  # (D,) every term per joint, basis term included; sums to total


def optimum(dmp: DMP, basis: Basis, problem: alts.Problem) -> Optimum:
    """argmin_w of eq. (31) on `basis` with the problem's weights, exactly (one least-squares
    solve per joint, batched over joints)."""
    space = alts.Space.of(dmp, basis, dual=False)
    x = _affine(unit_rollouts(dmp, space, problem), problem.targets.via_index, dmp.n_steps)
    n, tg = dmp.n_steps, problem.targets
    rows, blocks = _residual_rows(x, tg, problem.weights, n)
    w = _lstsq(rows[..., 1:], rows[..., 0])
    w = np.where((problem.scale != 0)[:, None], w, 0.0)  # no forcing: w has no effect, take 0
    r = rows[..., 0] + np.einsum("drp,dp->dr", rows[..., 1:], w)  # (D, R) residuals at w*
    per_term = dict.fromkeys(_W_TERMS, 0.0)
    for k, rows_k in blocks:
        per_term[k] = per_term[k] + (r[:, rows_k] ** 2).sum(axis=-1)
    per_term["basis"] = problem.weights.basis * space.rows_sq[:, :n].sum(axis=-1)
    per_joint = sum(per_term.values())
    q_via = x["via"][..., 0] + np.einsum("dvp,dp->dv", x["via"][..., 1:], w)
    via_err = np.abs(q_via - tg.via_q.T)
    return Optimum(
        w=w,
        total=float(per_joint.sum()),
        terms={k: float(v.sum()) for k, v in per_term.items()},
        via_error=float(via_err.max()) if via_err.size else 0.0,
        per_joint=per_joint,
    )


def unit_rollouts(dmp: DMP, space: alts.Space, problem: alts.Problem) -> alts.Rollouts:
    """The project's rollouts of w = 0 and of each unit weight vector e_p (set in every joint
    at once: joints do not interact), (1+P, D, N+1): all the affine map w → rollout needs."""
    n_par = space.rows.shape[-1]
    n_joints = space.rows.shape[0]
    units = np.concatenate([np.zeros((1, n_par)), np.eye(n_par)])
    phi = np.concatenate([alts.policy_phi(space, np.tile(u, (n_joints, 1))) for u in units])
    return alts.evaluate(dmp, space, problem, phi)


def _affine(r: alts.Rollouts, via: np.ndarray, n: int) -> dict[str, np.ndarray]:
    """What eq. (31) reads of the rollouts as affine signals (D, ·, 1+P): column 0 the free
    response, columns 1… the response per unit weight. Keys: "via" (q at the vias), "end"
    (q and q̇ at step N), "qdd" and "f" (steps 0…N−1)."""
    picked = {
        "via": r.q[..., via],
        "end": np.stack([r.q[..., n], r.qd[..., n]], axis=-1),
        "qdd": r.qdd[..., :n],
        "f": r.f[..., :n],
    }
    out = {}
    for k, v in picked.items():
        x = np.moveaxis(v, 0, -1).copy()
        x[..., 1:] -= x[..., :1]
        out[k] = x
    return out


def _residual_rows(x: dict, targets: cost_mod.Targets, weights: cost_mod.CostWeights, n: int):
    """Eq. (31)'s w-dependent terms as |M w + b|² per joint, as `cost.step_costs` writes them.

    Returns rows (D, R, 1+P) — column 0 is b, columns 1… are M — and (term, slice of rows) of
    each block.
    """
    offset = np.zeros(x["via"].shape[-1])
    offset[0] = 1.0  # a target subtracts from the constant column only
    # heaviest rows first: Householder QR of a stiffly weighted problem is accurate then
    blocks = [
        ("via", np.sqrt(weights.via) * (x["via"] - targets.via_q.T[..., None] * offset)),
        ("terminal", np.sqrt(weights.terminal) * x["end"][:, 1:2]),
        (
            "terminal",
            np.sqrt(weights.terminal) * (x["end"][:, :1] - targets.goal[:, None, None] * offset),
        ),
        ("acceleration", np.sqrt(0.5 * weights.acceleration) * x["qdd"]),
        ("forcing", np.sqrt(0.5) * x["f"]),
    ]
    rows = np.concatenate([b for _, b in blocks], axis=1)
    ends = np.cumsum([b.shape[1] for _, b in blocks])
    return rows, [(k, slice(e - b.shape[1], e)) for (k, b), e in zip(blocks, ends, strict=True)]


def _lstsq(M: np.ndarray, b: np.ndarray) -> np.ndarray:
    """argmin_w |M w + b|² per joint for M (D, R, P), b (D, R), batched over joints.

    The columns are scaled to unit norm, and the heavy rows come first (see `_residual_rows`):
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
