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

import functools
from dataclasses import dataclass, replace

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
    embed_inv: np.ndarray | None = None  # E⁺: the parameters of a weight change, (D, n, P)
    # a cost that couples the joints, shaped: one exploration block for the whole policy, each
    # parameter moving every joint (ε (K, 1, n); E⁺ then (n, D, P))
    coupled: bool = False
    gain: np.ndarray | None = None  # f per unit φ, (D, N): what the forcing rows read
    window: np.ndarray | None = None  # where the exploration's RMS is measured
    # the episodic learner's pricing (`episodic`): the quadratic terms in closed form, the
    # others (a landmark) on their own columns `apart` of X
    quad: Quadratic | None = None
    apart: np.ndarray | None = None

    @classmethod
    def of(
        cls,
        dmp: DMP,
        space,
        problem: Problem,
        window: np.ndarray,
        shaped: bool = False,
        at: np.ndarray | None = None,
    ) -> Response:
        """The map of `space` (a `learner.Space`) for `problem`; `window` is where the
        exploration's RMS is measured (`pi2.unit_rms`). With `shaped`, the episodic learner's
        exploration is shaped by the inverse of the cost's quadratic part (`_embedding`), and
        where the cost couples the joints, by that of its local quadratic model at the policy
        `at` (D, P): the coupled terms' Gauss–Newton curvature too (`_coupled_embedding`)."""
        n, cost, tg = dmp.n_steps, problem.cost, problem.targets
        layout = Layout.of(cost.needs(n, tg))
        rest = np.zeros((len(problem.x0), n + 1)) if problem.drive is None else problem.drive
        free = layout.pick(*dmp.integrate(problem.x0, problem.goal, rest))
        per_w = _unit_columns(dmp, problem, space.rows, layout)
        cons = constraints_of(dmp, problem, space.rows) if cost.constraints else None
        gain = dmp.forcing(np.ones_like(dmp.h), problem.scale)[:, :n]  # f per unit φ
        embed = embed_inv = None
        coupled = shaped and not cost.separable and space.dominant is None and at is not None
        if coupled:
            embed, embed_inv = _coupled_embedding(
                space, per_w, layout, cost, tg, gain, dmp.dt, cons, free, at
            )
        elif space.dominant is None and (cons is not None or shaped):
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
        if coupled:  # one block: the forcing RMS over every joint
            rms = np.sqrt(np.mean(rms**2, keepdims=True))
        half_gain2 = (0.5 * cost.weight("forcing")) * gain * gain
        quad = apart = None
        if embed is not None and coupled:  # the episodic learner: closed-form pricing
            m, b = _quadratic_rows(space, per_w, free, layout, cost, tg, gain, dmp.dt)
            quad = Quadratic.of(m, b, embed, coupled)
            apart = _apart_columns(layout, cost, tg, n)
        return cls(
            problem, layout, dmp.dt, half_gain2, free, per_w, per_explore, explore_t, rms,
            basis_step, basis_joint, cons, embed, embed_inv, coupled, gain, window, quad, apart,
        )  # fmt: skip

    def episodic(self, w: np.ndarray, eps: np.ndarray) -> np.ndarray:
        """The cost per joint (K, D) of rollouts θ = w + E ε (a coupled cost: every joint the
        rollout's whole cost), the quadratic terms in closed form (`Quadratic`) and the others
        on their columns: what `joints` gives from columns, in a few small products."""
        cost, tg = self.problem.cost, self.problem.targets
        d = self.per_w.shape[0]
        out = self.quad.values(w, eps, self.embed, self.coupled)  # (K, D) or (K, 1)
        others = [t for t in cost.priced if not t.quadratic and t.name != "basis"]
        if others:
            cols = self.apart
            x = self.free[:, cols] + (w[:, None, :] @ self.per_w[..., cols])[:, 0, :]
            explore = self.per_explore[..., cols]  # (D, n, M')
            if self.coupled:  # one block: ε (K, n) moves every joint, one product
                x = x[None] + np.tensordot(eps[:, 0], explore, axes=(1, 1))
            else:
                x = x[None] + (eps.transpose(1, 0, 2) @ explore).transpose(1, 0, 2)
            sig = Signals(self.basis_step.shape[0], self.dt, x=x, layout=self._apart_layout)
            for t in others:
                if t.separable and not self.coupled:
                    v = t.joints(sig, tg)
                else:
                    v = t.steps(sig, tg).sum(axis=-1, keepdims=True)
                # a term 0 for every rollout (the limit term within the limits) is not added:
                # `+` would give the sum another memory layout, and the order of the learner's
                # later sums over its axes (their bits) follows that layout
                if v.any():
                    out = out + v
        out = out + (self.basis_joint.sum() if self.coupled else self.basis_joint)
        return np.broadcast_to(out, (eps.shape[0], d)) if self.coupled else out

    @functools.cached_property
    def _apart_layout(self) -> Layout:
        return Layout.of(
            [t.needs(self.basis_step.shape[0], self.problem.targets)
             for t in self.problem.cost.priced if not t.quadratic and t.name != "basis"]
        )  # fmt: skip

    def at(self, space, w: np.ndarray) -> Response:
        """The same map with a coupled exploration shaped by the local quadratic model at the
        policy w (D, P) (the learner re-linearises as it moves: `learner.relinearised`)."""
        cost, tg = self.problem.cost, self.problem.targets
        embed, embed_inv = _coupled_embedding(
            space, self.per_w, self.layout, cost, tg, self.gain, self.dt, self.constraints,
            self.free, w, self.quad.H if self.quad.H.any() else None,
        )  # fmt: skip
        explore_t = (space.rows @ embed).transpose(0, 2, 1)  # matrix products: (D, n, N+1)
        gain2 = np.einsum("dnt,dnt->dt", explore_t, explore_t)
        rms = pi2.unit_rms(gain2, self.problem.scale, self.window)
        return replace(
            self,
            per_explore=embed.transpose(0, 2, 1) @ self.per_w,
            explore_t=explore_t,
            rms=np.sqrt(np.mean(rms**2, keepdims=True)),
            embed=embed,
            embed_inv=embed_inv,
            quad=self.quad.reshaped(embed, self.coupled),
        )

    @property
    def n_explore(self) -> int:
        """Exploration parameters per joint."""
        return self.per_explore.shape[1]

    def policy(self, space, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """The noiseless policy w: its φ = G·w (D, N+1), its columns X (D, M), its cost."""
        gw = (space.rows @ w[:, :, None])[..., 0]
        x = self.free + (w[:, None, :] @ self.per_w)[:, 0, :]
        if self.coupled and self.quad is not None:  # priced as its rollouts are: closed form
            return gw, x, float(self.episodic(w, np.zeros((1, 1, self.n_explore)))[0, 0])
        return gw, x, float(self.steps(gw[None], x[None]).sum())

    def noisy(self, phi: np.ndarray, x: np.ndarray, eps: np.ndarray) -> np.ndarray:
        """The cost per step (K, N) of rollouts φ (K, D, N+1) = policy + perturbation by ε
        (K, D, n), the policy's columns being x (D, M)."""
        return self.steps(phi, self._perturbed(x, eps))

    def joints(self, phi: np.ndarray, x: np.ndarray, eps: np.ndarray) -> np.ndarray:
        """The cost per joint (K, D) of the rollouts of `noisy`: the per-joint credit's costs.
        A cost that couples the joints gives every joint the rollout's whole cost (episodic
        credit of the whole policy: a joint's share of a coupled term is not defined)."""
        sig = self._signals(phi, self._perturbed(x, eps))
        cost, k, d = self.problem.cost, *phi.shape[:2]
        if cost.separable:
            return cost.price_joints(sig, self.problem.targets, k, d)
        total = cost.price_steps(sig, self.problem.targets, k).sum(axis=-1)
        return np.broadcast_to(total[:, None], (k, d))

    def steps(self, phi: np.ndarray, x: np.ndarray) -> np.ndarray:
        """The cost per step, summed over joints, (K, N), of φ (K, D, N+1) and X (K, D, M)."""
        sig = self._signals(phi, x)
        return self.problem.cost.price_steps(sig, self.problem.targets, phi.shape[0])

    def project(self, w: np.ndarray) -> np.ndarray:
        """w on the constraints' subspace (itself without constraints)."""
        return w if self.constraints is None else self.constraints.project(w)

    def lift(self, eps: np.ndarray) -> np.ndarray:
        """The weight change (K, D, P) of exploration ε (K, D, n) (PI^BB's θ − w)."""
        if self.embed is None:
            return eps
        if self.coupled:
            return np.tensordot(eps[:, 0], self.embed, axes=(1, 2))
        return np.einsum("dpn,kdn->kdp", self.embed, eps)

    def coords(self, dev: np.ndarray) -> np.ndarray:
        """The exploration coordinates (K, D, n) of weight changes θ − w (K, D, P)."""
        if self.embed is None:
            return dev
        if self.coupled:
            flat = dev.reshape(len(dev), -1)  # (K, D·P)
            return (flat @ self.embed_inv.reshape(len(self.embed_inv), -1).T)[:, None, :]
        return np.einsum("dnp,kdp->kdn", self.embed_inv, dev)

    def spread(self, eps: np.ndarray) -> np.ndarray:
        """ε as every joint's exploration parameters, (K, D, n): one block is every joint's."""
        if not self.coupled:
            return eps
        return np.broadcast_to(eps, (eps.shape[0], self.per_w.shape[0], eps.shape[2]))

    def blocks(self, P: np.ndarray) -> np.ndarray:
        """Per-joint probabilities (K, D) as the exploration blocks' (K, 1 with one block)."""
        return P[:, :1] if self.coupled else P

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


def _coupled_embedding(space, per_w, layout, cost, targets, gain, dt, cons, free, at, hess=None):
    """E (D, P, n) and E⁺ (n, D, P) of one exploration block for the whole policy: along the
    constraints' null space, times L with L Lᵀ the inverse of the cost's local quadratic model
    at the policy `at` — the quadratic terms' Hessian per joint plus the coupled terms'
    Gauss–Newton curvature JᵀJ (a landmark's, through the frame Jacobian), which joins the
    joints: exploring along the landmark costs as much as along the motion, so the learner can
    move along the redundant directions without leaving the landmark."""
    d, p = per_w.shape[:2]
    z = np.broadcast_to(np.eye(p), (d, p, p)) if cons is None else cons.null
    nz = z.shape[-1]
    if hess is None:  # the quadratic terms' (`Quadratic.H`: the same, once per basis)
        hess = _hessian(space, per_w, layout, cost, targets, gain, dt)
    hq = z.transpose(0, 2, 1) @ hess @ z
    h = np.zeros((d * nz, d * nz))
    for k in range(d):
        h[k * nz : (k + 1) * nz, k * nz : (k + 1) * nz] = hq[k]
    x = free + (at[:, None, :] @ per_w)[:, 0, :]
    for t in cost.priced:
        if t.separable or not hasattr(t, "gauss_newton"):
            continue
        cols = layout.columns("q", t.at)
        _, jq = t.gauss_newton(x[:, cols])  # (R, D, V)
        # ∂r/∂ε through q = per_w·w and w = Z ε: (D, R, V)(D, V, P)(D, P, nz), then (R, D·nz)
        jw = jq.transpose(1, 0, 2) @ per_w[..., cols].transpose(0, 2, 1) @ z
        jw = jw.transpose(1, 0, 2).reshape(len(jq), -1)
        h += jw.T @ jw
    h += 1e-12 * np.trace(h) / len(h) * np.eye(len(h))
    vals, vecs = np.linalg.eigh(h)
    keep = vals > 1e-12 * vals[-1]
    vals, vecs = vals[keep], vecs[:, keep]
    v = vecs.reshape(d, nz, -1)
    embed = np.einsum("dpk,dkj,j->dpj", z, v, 1.0 / np.sqrt(vals))
    embed_inv = np.einsum("j,dkj,dpk->jdp", np.sqrt(vals), v, z)
    return embed, embed_inv


def _quadratic_rows(space, per_w, free, layout, cost, targets, gain, dt):
    """The priced quadratic terms as |M w + b|² per joint: M (D, R, P) and b (D, R), read off
    the columns (per unit weight `per_w`, and `free` at w = 0) and the control rows."""
    n = gain.shape[1]
    ms, bs = [], []
    d = per_w.shape[0]
    for _, r in cost.residuals(n, targets):
        if r.signal == "f":  # f = gain · G w: nothing at w = 0
            a = gain[:, r.steps, None] * space.rows[:, r.steps, :]
            c = np.zeros((d, len(r.steps)))
        elif r.signal == "jerk":
            cols = layout.columns("qdd", np.arange(n))
            qdd, q0 = per_w[..., cols].transpose(0, 2, 1), free[:, cols]
            a = (qdd - np.concatenate([np.zeros_like(qdd[:, :1]), qdd[:, :-1]], 1)) / dt
            c = (q0 - np.concatenate([np.zeros_like(q0[:, :1]), q0[:, :-1]], 1)) / dt
            a, c = a[:, r.steps], c[:, r.steps]
        else:
            cols = layout.columns(r.signal, r.steps)
            a, c = per_w[..., cols].transpose(0, 2, 1), free[:, cols]
        if r.target is not None:
            c = c - np.asarray(r.target).T
        ms.append(r.scale * a)
        bs.append(r.scale * c)
    if not ms:
        return np.zeros((d, 0, per_w.shape[1])), np.zeros((d, 0))
    return np.concatenate(ms, axis=1), np.concatenate(bs, axis=1)


def _hessian(space, per_w, layout, cost, targets, gain, dt) -> np.ndarray:
    """Σ over the priced quadratic terms' residual rows of rowᵀ row, per joint (D, P, P): the
    cost's quadratic part in the weights (its constant part aside); the identity without one."""
    m, _ = _quadratic_rows(
        space, per_w, np.zeros(per_w.shape[::2]), layout, cost, targets, gain, dt
    )
    if not m.shape[1]:
        return np.broadcast_to(np.eye(per_w.shape[1]), (per_w.shape[0],) + (per_w.shape[1],) * 2)
    return np.einsum("drp,drq->dpq", m, m)


@dataclass(frozen=True)
class Quadratic:
    """The priced quadratic terms of one basis in closed form, per joint: value wᵀH w + 2 hᵀw +
    c at weights w, and for rollouts θ = w + E ε the exploration's Gram EᵀH E (one block for a
    coupled cost): what the episodic learner prices its rollouts with instead of columns."""

    H: np.ndarray  # (D, P, P)
    h: np.ndarray  # (D, P)
    c: np.ndarray  # (D,)
    gram: np.ndarray  # (D, n, n), or (1, n, n) for one coupled block

    @classmethod
    def of(cls, m: np.ndarray, b: np.ndarray, embed: np.ndarray, coupled: bool) -> Quadratic:
        H = m.transpose(0, 2, 1) @ m
        gram = embed.transpose(0, 2, 1) @ H @ embed
        if coupled:
            gram = gram.sum(axis=0, keepdims=True)
        return cls(H, np.einsum("drp,dr->dp", m, b), np.einsum("dr,dr->d", b, b), gram)

    def reshaped(self, embed: np.ndarray, coupled: bool) -> Quadratic:
        """The same terms with the Gram of another exploration embedding."""
        gram = embed.transpose(0, 2, 1) @ self.H @ embed  # matrix products, not a 3-way einsum
        return replace(self, gram=gram.sum(axis=0, keepdims=True) if coupled else gram)

    def values(self, w: np.ndarray, eps: np.ndarray, embed: np.ndarray, coupled: bool):
        """Per joint (K, D) — coupled: the sum, (K, 1) — of the rollouts θ = w + E ε."""
        hw = np.einsum("dpq,dq->dp", self.H, w) + self.h  # (D, P): ½ ∇ at w
        at_w = np.einsum("dp,dp->d", w, hw + self.h) + self.c  # wᵀHw + 2hᵀw + c
        if coupled:  # matrix products (n is every joint's parameters: a 3-way einsum crawls)
            e = eps[:, 0]  # (K, n)
            lin = hw.reshape(-1) @ embed.reshape(-1, embed.shape[-1])  # (n,)
            quad = ((e @ self.gram[0]) * e).sum(axis=1)
            return (at_w.sum() + 2.0 * e @ lin + quad)[:, None]
        lin = np.einsum("dp,dpn->dn", hw, embed)  # (D, n)
        quad = np.einsum("kdn,dnm,kdm->kd", eps, self.gram, eps)
        return at_w[None] + 2.0 * np.einsum("dn,kdn->kd", lin, eps) + quad


def _apart_columns(layout: Layout, cost, targets, n: int) -> np.ndarray:
    """Where the columns of the terms priced apart (not quadratic, not the basis term) lie in
    the layout, in their own layout's order."""
    others = [t.needs(n, targets) for t in cost.priced if not t.quadratic and t.name != "basis"]
    own = Layout.of(others)
    idx = [np.arange(layout.size)[layout.columns(k, st)] for k, st in own.steps.items()]
    return np.concatenate(idx) if idx else np.zeros(0, dtype=int)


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
