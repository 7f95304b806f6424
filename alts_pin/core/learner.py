"""One learner update on one basis: PI² / PI²-DP (eqs. 15–20) or episodic PI^BB, with the
exploration fixed (the paper) or adapted (PI²-CMA, `core/explore.py`).

A `Branch` is one line of learning — a basis, its policy, the rollouts it reuses, its
exploration — and `step` advances it by one update. ALTS (core/alts.py) runs one branch, or
two side by side while a new basis races the old one.
"""

import functools
from dataclasses import dataclass, field, replace

import numpy as np

from . import pi2
from .basis import Basis, dominant_kernel
from .config import Config
from .dmp import DMP
from .explore import Exploration
from .response import Response


@dataclass
class Space:
    """The current basis with everything derived from it on the grid (computed once per basis,
    not per update; what only the PI² loop uses is computed when it first asks)."""

    basis: Basis
    rows: np.ndarray  # G = h B̄, (D, N+1, P)
    rows_sq: np.ndarray  # |G_t|², (D, N+1)
    dominant: np.ndarray | None  # PI²-DP: most active kernel per joint and step
    coef: np.ndarray | None  # PI²-DP: G_t,i* + G_t,i*+Γ, (D, N+1)

    @classmethod
    def of(cls, dmp: DMP, basis: Basis, dual: bool) -> "Space":
        rows = dmp.rows(basis)
        dom = dominant_kernel(dmp.s, basis) if dual else None
        coef = pi2.dual_coefficients(rows, dom) if dual else None
        return cls(basis, rows, np.einsum("dtp,dtp->dt", rows, rows), dom, coef)

    @property
    def gain2(self) -> np.ndarray:
        """E[δφ²] per unit variance of ε, (D, N+1) (`pi2.exploration_gain`, from what is here)."""
        return self.rows_sq if self.coef is None else self.coef**2

    @functools.cached_property
    def explore_t(self) -> np.ndarray:
        """δφ per unit exploration parameter, (D, n, N+1)."""
        rows = pi2.exploration_rows(self.rows, self.dominant, self.coef)
        return np.ascontiguousarray(rows.transpose(0, 2, 1))

    @functools.cached_property
    def maps(self) -> pi2.UpdateMaps:
        """The rows' part of eqs. (16)–(20)."""
        return pi2.update_maps(self.rows, self.rows.shape[1] - 1)

    @property
    def n_explore(self) -> int:
        """Exploration parameters per joint: one per kernel (PI²-DP) or per weight (PI²)."""
        return self.basis.n_kernels if self.dominant is not None else self.rows.shape[-1]


def policy_phi(space: Space, w: np.ndarray) -> np.ndarray:
    """φ of the noiseless policy, (1, D, N+1)."""
    return np.einsum("dtp,dp->dt", space.rows, w)[None]


@dataclass
class Pool:
    """The rollouts an update weighs: φ (K, D, N+1) and their costs — eq. (31) per step (K, N)
    for PI², per joint (K, D) for PI^BB — and, where the learner needs them, the weights θ
    (K, D, P) (PI^BB) and the exploration samples ε (K, D, n) (an adapted covariance)."""

    phi: np.ndarray | None
    step: np.ndarray | None = None
    joint: np.ndarray | None = None
    theta: np.ndarray | None = None
    eps: np.ndarray | None = None
    total: np.ndarray = field(init=False)  # (K,)

    def __post_init__(self):
        self.total = (self.step if self.step is not None else self.joint).sum(axis=-1)

    def phis(self, space: Space, idx) -> np.ndarray:
        """φ (k, D, N+1) of the rollouts `idx`: kept, or G θ (closed-form pricing keeps θ)."""
        if self.phi is not None:
            return self.phi[idx]
        return np.einsum("dtp,kdp->kdt", space.rows, self.theta[idx])

    def take(self, idx) -> "Pool":
        return Pool(*(None if a is None else a[idx] for a in self._arrays()))

    def joined(self, older: "Pool | None") -> "Pool":
        if older is None:
            return self
        pairs = zip(self._arrays(), older._arrays(), strict=True)
        return Pool(*(None if a is None else np.concatenate([a, b]) for a, b in pairs))

    def rebased(self, old: Space, new: Space, basis_weight: float) -> "Pool | None":
        """The same rollouts with eq. (31)'s basis term priced on another basis (φ and the
        trajectory terms do not depend on the basis); None where θ only means something in
        the old basis (PI^BB)."""
        if self.theta is not None:
            return None
        n = self.step.shape[-1]
        step = self.step + basis_weight * (new.rows_sq - old.rows_sq)[:, :n].sum(0)
        return Pool(self.phi, step, eps=self.eps)

    def _arrays(self):
        return self.phi, self.step, self.joint, self.theta, self.eps


@dataclass
class Branch:
    """One line of learning: the basis (space, resp), the policy w with its φ = gw, columns x
    and cost J, the reused rollouts, the exploration (None: the paper's fixed σ per joint), the
    stall count, and the best noiseless policy of this branch (cost, w)."""

    space: Space
    resp: Response
    w: np.ndarray
    gw: np.ndarray
    x: np.ndarray
    J: float
    pool: Pool | None = None
    explore: Exploration | None = None
    stalls: int = 0
    best: tuple[float, np.ndarray] | None = None

    @classmethod
    def start(cls, space, resp, w, config: Config, explore=None, pool=None) -> "Branch":
        """A branch at policy w; with an adapting or episodic learner, its exploration."""
        gw, x, J = resp.policy(space, w)
        if explore is None and (config.adapt > 0 or config.learner == "pibb"):
            explore = Exploration.isotropic(_sigma(resp, config, gw, x), resp.n_explore)
        return cls(space, resp, w, gw, x, J, pool, explore, best=(J, w))

    def on(self, space, resp, w, config: Config) -> "Branch":
        """A branch on another basis (or a refit on this one) that explores as this one does now
        and reuses its rollouts where they mean something there."""
        explore = self.explore
        if explore is not None and space is not self.space:
            gw, x, _ = resp.policy(space, w)
            explore = explore.rescaled(_sigma(resp, config, gw, x), resp.n_explore)
        pool = self.pool
        if pool is not None and space is not self.space:
            pool = pool.rebased(self.space, space, resp.problem.cost.weight("basis"))
        elif pool is not None and pool.theta is not None:
            pool = None  # θ − w of a refit's w is no sample of its exploration
        return Branch.start(space, resp, w, config, explore, pool)


def relinearised(b: Branch, config: Config) -> Branch:
    """The branch with its coupled exploration shaped anew at its policy (the landmark's
    curvature changes as the arm moves along its redundancy), isotropic there at the `spread`
    level times the step size reached; its rollouts are kept (their θ mean the same)."""
    resp = b.resp.at(b.space, b.w)
    fresh = Exploration.isotropic(_sigma(resp, config, b.gw, b.x), resp.n_explore)
    explore = replace(fresh, step=None if b.explore is None else b.explore.step)
    return replace(b, resp=resp, explore=explore)


def _sigma(resp: Response, config: Config, gw: np.ndarray, x: np.ndarray) -> np.ndarray:
    """The exploration's initial σ per block. The fair protocol (§7): the forcing's RMS
    perturbation is `noise`. Shaped (`Response.embed`: a unit step costs as much in every
    direction), a sample of n parameters adds about σ² n to the cost, set to `spread` × the
    policy's cost of that block."""
    if not resp.coupled:
        return pi2.sigma_for(resp.rms, config.noise)
    now = resp.blocks(resp.joints(gw[None], x, np.zeros((1, *resp.per_explore.shape[:2]))))[0]
    return np.sqrt(config.spread * np.maximum(now, 0.0) / resp.n_explore)


def _policy_joints(resp: Response, b: Branch) -> np.ndarray:
    """The policy's own cost per joint (1, D), as its rollouts are priced."""
    if resp.coupled and resp.quad is not None:  # `Response.policy` priced it so: its J
        return np.full((1, b.w.shape[0]), b.J)
    if resp.quad is not None:
        return resp.episodic(b.w, np.zeros((1, resp.blocks(b.w.T).shape[1], resp.n_explore)))
    return resp.joints(b.gw[None], b.x, np.zeros((1, *resp.per_explore.shape[:2])))


def step(b: Branch, config: Config, rng: np.random.Generator, anneal: float) -> tuple[Branch, int]:
    """One update of branch b, its exploration scaled by `anneal` (the annealing schedule's factor):
    new rollouts joined to the reused ones, path probabilities, the new policy and, when
    adapting, the new covariance. Returns (branch, new rollouts)."""
    n_new = config.rollouts if b.pool is None else config.rollouts - config.reuse
    space, resp = b.space, b.resp
    if b.explore is None:  # the paper: σ per joint from the fair protocol, annealed
        eps = pi2.sample(rng, n_new, pi2.sigma_for(resp.rms, config.noise * anneal), resp.n_explore)
    else:
        eps = b.explore.sample(rng, n_new, anneal)
    keep = b.explore is not None and config.adapt > 0
    # step control serves a coupled cost (one block, shaped by a local model); a cost that
    # separates keeps the learner of before it, bit for bit
    control = config.step_control and resp.coupled
    if config.learner == "pibb":
        theta = b.w[None] + resp.lift(eps)
        if resp.quad is not None:  # closed-form pricing: no rollout is integrated
            new = Pool(None, joint=resp.episodic(b.w, eps), theta=theta)
        else:
            phi = b.gw[None] + pi2.perturbation(space.rows, eps, explore_t=resp.explore_t)
            new = Pool(phi, joint=resp.joints(phi, b.x, eps), theta=theta)
        pool = new.joined(b.pool)
        dev = pool.theta - b.w[None]
        if control:
            # the policy itself competes as a rollout with ε = 0 (the mean of an elitist
            # strategy stays where no rollout beats it) and the step size follows the 1/5 rule
            now = _policy_joints(resp, b)  # (1, D)
            P = pi2.probabilities(np.concatenate([pool.joint, now]), config.eliteness)[:-1]
            explore = b.explore.stepped((resp.blocks(new.joint) < resp.blocks(now)).mean(0))
        else:
            P = pi2.probabilities(pool.joint, config.eliteness)  # (K, D): per joint, episodic
            explore = b.explore
        w = resp.project(b.w + np.einsum("kd,kdp->dp", P, dev))  # (on the constraints)
        if keep:  # the covariance learns from the rollouts' own weights
            P_k = P / P.sum(axis=0, keepdims=True) if control else P
            explore = _adapt(explore, resp.coords(dev), resp.blocks(P_k), config)
    else:
        phi = b.gw[None] + pi2.perturbation(space.rows, eps, explore_t=resp.explore_t)
        pool = Pool(phi, resp.noisy(phi, b.x, eps), eps=eps if keep else None).joined(b.pool)
        P = pi2.probabilities(pi2.cost_to_go(pool.step), config.eliteness)
        # PI²-DP's ε varies in time: its rollouts leave the constraints, the policy is put back
        w = resp.project(b.w + pi2.update(space.rows, pool.phi, b.w, P, space.maps, b.gw))
        explore = b.explore
        if keep:  # one probability per rollout for the covariance: eq. (20)'s weights (N − t)
            P_k = np.broadcast_to(_time_average(P), pool.eps.shape[:2])
            explore = _adapt(b.explore, pool.eps, P_k, config)
    gw, x, J = resp.policy(space, w)
    best = b.best if b.best[0] <= J else (J, w)
    return replace(b, w=w, gw=gw, x=x, J=J, pool=pool, explore=explore, best=best), n_new


def _adapt(explore: Exploration, eps, P, config: Config) -> Exploration:
    return explore.adapted(eps, P, config.adapt, config.cov_floor, config.cov_cap)


def _time_average(P: np.ndarray) -> np.ndarray:
    """Per rollout, P (K, N) averaged over time with eq. (20)'s weights (N − t), as (K, 1)."""
    n = P.shape[1]
    tw = (n - np.arange(n)).astype(float)
    return (P @ tw / tw.sum())[:, None]
