"""The learner's rollouts of one basis as an affine map of the weights and the exploration.

The DMP is linear in its forcing, and the cost's terms read of a rollout only its forcing and
some signals (q̈, q, q̇ at some steps: `Layout`). So per basis the response of those to each
weight and to each exploration parameter is integrated once (`DMP.integrate`), and a batch of
K noisy rollouts is priced by small matrix products: at K = 10, a quarter of the time per
rollout of `alts.evaluate` (docs/performance.md), the same costs to 1e-9 relative
(tests/core/test_alts.py). Where the cost has constraints, the exploration moves in their null
space (`core/constraints.py`) and every rollout meets them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import pi2
from .constraints import Constraints
from .dmp import DMP
from .problem import Layout, Problem, Signals


@dataclass(frozen=True)
class Response:
    """The learner's rollouts of one basis as an affine map (the DMP is linear in its forcing).

    With the cost's signals as the columns X (D, M) (`layout`), a policy w has X = free +
    w·per_w, and its noisy rollouts X + ε·per_explore. Built once per basis, by
    `DMP.integrate`.
    """

    problem: Problem
    layout: Layout
    dt: float
    half_gain2: np.ndarray  # ½ w_f (f per unit φ)² of steps 0..N−1, (D, N): the forcing term
    free: np.ndarray  # X of w = 0, (D, M)
    per_w: np.ndarray  # X per unit weight, (D, P, M)
    per_explore: np.ndarray  # X per unit exploration parameter, (D, n, M)
    explore_t: np.ndarray  # δφ per unit exploration parameter, (D, n, N+1)
    rms: np.ndarray  # forcing RMS per unit σ of ε, (D,): `pi2.unit_rms`
    basis_step: np.ndarray  # the basis term per step, summed over joints, (N,)
    basis_joint: np.ndarray  # the basis term per joint, summed over steps, (D,)
    constraints: Constraints | None  # None: the cost has none
    embed: np.ndarray | None = None  # weight change per exploration parameter E, (D, P, n)
    embed_inv: np.ndarray | None = None  # E⁺, (D, n, P): the parameters of a weight change

    @classmethod
    def of(
        cls, dmp: DMP, space, problem: Problem, window: np.ndarray, shaped: bool = False
    ) -> Response:
        """The map of `space` (a `learner.Space`) for `problem`; `window` is where the
        exploration's RMS is measured (`pi2.unit_rms`). With `shaped`, the episodic learner's
        exploration is shaped by the inverse of the cost's quadratic part (`_shape`)."""
        n, cost, tg = dmp.n_steps, problem.cost, problem.targets
        layout = Layout.of(cost.needs(n, tg))
        rest = np.zeros((len(problem.x0), n + 1)) if problem.drive is None else problem.drive
        free = layout.pick(*dmp.integrate(problem.x0, problem.goal, rest))
        per_w = _unit_columns(dmp, problem, space.rows, layout)
        cons = constraints_of(dmp, problem, space.rows) if cost.constraints else None
        gain = dmp.forcing(np.ones_like(dmp.h), problem.scale)[:, :n]  # f per unit φ
        embed = embed_inv = None
        if space.dominant is None and (cons is not None or shaped):
            embed, embed_inv = _embedding(
                space, per_w, layout, cost, tg, gain, dmp.dt, cons, shaped
            )
        if embed is not None:  # ε moves along E: the null space, the shape
            explore_t = np.einsum("dtp,dpn->dnt", space.rows, embed)
            per_explore = np.einsum("dpm,dpn->dnm", per_w, embed)
            gain2 = np.einsum("dnt,dnt->dt", explore_t, explore_t)
        elif space.dominant is None:  # plain PI²: ε moves the weights themselves
            explore_t, per_explore, gain2 = space.explore_t, per_w, space.gain2
        else:
            explore_t, gain2 = space.explore_t, space.gain2
            per_explore = _unit_columns(dmp, problem, explore_t.transpose(0, 2, 1), layout)
        basis_term = cost.weight("basis") * space.rows_sq[:, :n]
        basis_step, basis_joint = basis_term.sum(axis=0), basis_term.sum(axis=1)
        rms = pi2.unit_rms(gain2, problem.scale, window)
        half_gain2 = (0.5 * cost.weight("forcing")) * gain * gain
        return cls(
            problem, layout, dmp.dt, half_gain2, free, per_w, per_explore, explore_t, rms,
            basis_step, basis_joint, cons, embed, embed_inv,
        )  # fmt: skip

    @property
    def n_explore(self) -> int:
        """Exploration parameters per joint."""
        return self.per_explore.shape[1]

    def policy(self, space, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """The noiseless policy w: its φ = G·w (D, N+1), its columns X (D, M), its cost."""
        gw = (space.rows @ w[:, :, None])[..., 0]
        x = self.free + (w[:, None, :] @ self.per_w)[:, 0, :]
        return gw, x, float(self.steps(gw[None], x[None]).sum())

    def noisy(self, phi: np.ndarray, x: np.ndarray, eps: np.ndarray) -> np.ndarray:
        """The cost per step (K, N) of rollouts φ (K, D, N+1) = policy + perturbation by ε
        (K, D, n), the policy's columns being x (D, M)."""
        return self.steps(phi, self._perturbed(x, eps))

    def joints(self, phi: np.ndarray, x: np.ndarray, eps: np.ndarray) -> np.ndarray:
        """The cost per joint (K, D) of the rollouts of `noisy`: the per-joint credit's costs."""
        sig = self._signals(phi, self._perturbed(x, eps))
        return self.problem.cost.price_joints(sig, self.problem.targets, *phi.shape[:2])

    def steps(self, phi: np.ndarray, x: np.ndarray) -> np.ndarray:
        """The cost per step, summed over joints, (K, N), of φ (K, D, N+1) and X (K, D, M)."""
        sig = self._signals(phi, x)
        return self.problem.cost.price_steps(sig, self.problem.targets, phi.shape[0])

    def project(self, w: np.ndarray) -> np.ndarray:
        """w on the constraints' subspace (itself without constraints)."""
        return w if self.constraints is None else self.constraints.project(w)

    def lift(self, eps: np.ndarray) -> np.ndarray:
        """The weight change (K, D, P) of exploration ε (K, D, n) (PI^BB's θ − w)."""
        return eps if self.embed is None else np.einsum("dpn,kdn->kdp", self.embed, eps)

    def coords(self, dev: np.ndarray) -> np.ndarray:
        """The exploration coordinates (K, D, n) of weight changes θ − w (K, D, P)."""
        return dev if self.embed is None else np.einsum("dnp,kdp->kdn", self.embed_inv, dev)

    def _perturbed(self, x: np.ndarray, eps: np.ndarray) -> np.ndarray:
        """The columns (K, D, M) of the policy's (x, (D, M)) rollouts perturbed by ε."""
        return (x[:, None, :] + eps.transpose(1, 0, 2) @ self.per_explore).transpose(1, 0, 2)

    def _signals(self, phi: np.ndarray, x: np.ndarray) -> Signals:
        n = self.basis_step.shape[0]
        return Signals(
            n, self.dt, x=x, layout=self.layout, phi=phi[:, :, :n], half_gain2=self.half_gain2,
            basis_step=self.basis_step, basis_joint=self.basis_joint,
        )  # fmt: skip


def _embedding(space, per_w, layout, cost, targets, gain, dt, cons, shaped):
    """E (D, P, n) and E⁺ (D, n, P): the weight change per exploration parameter. Along the
    constraints' null space Z (orthonormal), and with `shaped`, times L with L Lᵀ the inverse of
    the cost's quadratic part on it, ZᵀHZ — PI²'s exploration Σ_ε ∝ R⁻¹, R the control cost
    (Theodorou et al. 2010), here every quadratic term: a perturbation of unit size costs the
    same in every direction, so the learner sees a round valley where the weights see a long
    one. The scale of E does not matter: `noise` sets the forcing RMS of the exploration."""
    d, p = per_w.shape[:2]
    z = np.broadcast_to(np.eye(p), (d, p, p)) if cons is None else cons.null
    if not shaped:
        return z, z.transpose(0, 2, 1)
    hz = np.einsum(
        "dpn,dpq,dqm->dnm", z, _hessian(space, per_w, layout, cost, targets, gain, dt), z
    )
    hz = hz + 1e-12 * np.einsum("dnn->d", hz)[:, None, None] * np.eye(hz.shape[-1])
    vals, vecs = np.linalg.eigh(hz)  # L = V Λ^{-1/2}: L Lᵀ = (ZᵀHZ)⁻¹
    ok = vals > 1e-12 * vals[:, -1:]
    inv_sqrt = np.where(ok, 1.0 / np.sqrt(np.where(ok, vals, 1.0)), 0.0)
    sqrt = np.where(ok, np.sqrt(np.where(ok, vals, 0.0)), 0.0)
    embed = np.einsum("dpn,dnm,dm->dpm", z, vecs, inv_sqrt)
    embed_inv = np.einsum("dm,dnm,dpn->dmp", sqrt, vecs, z)
    return embed, embed_inv


def _hessian(space, per_w, layout, cost, targets, gain, dt) -> np.ndarray:
    """Σ over the priced quadratic terms' residual rows of rowᵀ row, per joint (D, P, P): the
    cost's quadratic part in the weights (its constant part aside)."""
    n = gain.shape[1]
    rows = []
    for _, r in cost.residuals(n, targets):
        if r.signal == "f":  # f = gain · G w
            a = gain[:, r.steps, None] * space.rows[:, r.steps, :]
        elif r.signal == "jerk":
            qdd = per_w[..., layout.columns("qdd", np.arange(n))].transpose(0, 2, 1)
            prev = np.concatenate([np.zeros_like(qdd[:, :1]), qdd[:, :-1]], axis=1)
            a = ((qdd - prev) / dt)[:, r.steps]
        else:
            a = per_w[..., layout.columns(r.signal, r.steps)].transpose(0, 2, 1)
        rows.append(r.scale * a)
    if not rows:
        return np.broadcast_to(np.eye(per_w.shape[1]), (per_w.shape[0],) + (per_w.shape[1],) * 2)
    m = np.concatenate(rows, axis=1)
    return np.einsum("drp,drq->dpq", m, m)


def constraints_of(dmp: DMP, problem: Problem, rows: np.ndarray) -> Constraints:
    """The constraints of `problem`'s cost on the basis of control rows G (D, N+1, P)."""
    n, tg = dmp.n_steps, problem.targets
    residuals = problem.cost.constraint_rows(n, tg)
    layout = Layout.of([{r.signal: r.steps} for r in residuals])
    rest = np.zeros((len(problem.x0), n + 1)) if problem.drive is None else problem.drive
    free = layout.pick(*dmp.integrate(problem.x0, problem.goal, rest))
    per_w = _unit_columns(dmp, problem, rows, layout)
    affine = {}
    for r in residuals:
        cols = layout.columns(r.signal, r.steps)
        a = np.concatenate([free[:, None, cols], per_w[..., cols]], axis=1)  # (D, 1+P, S)
        affine[(r.signal, tuple(np.asarray(r.steps).tolist()))] = a.transpose(0, 2, 1)
    return Constraints.of(affine, residuals)


def _unit_columns(dmp: DMP, problem: Problem, units: np.ndarray, layout: Layout) -> np.ndarray:
    """The layout's columns of the rollout from rest of each unit φ = units[..., p]
    (D, N+1, P): the response per unit parameter, (D, P, M). A few units at a time."""
    n_joints, n_par = units.shape[0], units.shape[-1]
    zero = np.zeros(n_joints)
    out = np.empty((n_joints, n_par, layout.size))
    step = max(1, 32 // n_joints)
    for a in range(0, n_par, step):
        phi = np.moveaxis(units[..., a : a + step], -1, 0)  # (p, D, N+1)
        q, qd, qdd = dmp.integrate(zero, zero, dmp.forcing(phi, problem.scale))
        out[:, a : a + step] = layout.pick(q, qd, qdd).transpose(1, 0, 2)
    return out
