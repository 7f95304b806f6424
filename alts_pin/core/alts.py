"""Alternate learning in two spaces (Algorithm 1) and basis learning (Algorithm 2).

`learn` runs PI² / PI²-DP in weight space; when the cost stalls `patience` times in a row it
re-estimates the basis (k-means → EM-GMM → projection on the phase axis), refits w to the best
trajectory so far, keeps the new basis only if the refit policy is not worse, and goes on.
With `basis_learning="none"` it is plain PI²; with "restart" the same trigger and refit happen
with the basis kept (the control that isolates what the new basis brings).
"""

import functools
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal

import numpy as np

from . import cluster, pi2
from . import cost as cost_mod
from .basis import Basis, dominant_kernel, uniform_width
from .config import Config
from .dmp import DMP, fit_weights
from .response import Response

if TYPE_CHECKING:  # the type only: optimum imports this module
    from .optimum import Optimum

BasisLearning = Literal["none", "restart", "gmm"]
_POINTS = 800  # at most this many (s, a_f) points per joint go into k-means and EM-GMM


@dataclass(frozen=True)
class Problem:
    """A joint-space task as the core sees it: start, goal, via targets, forcing scale."""

    x0: np.ndarray
    targets: cost_mod.Targets
    scale: np.ndarray  # (g − x0) with the paper's scaling, else ones
    weights: cost_mod.CostWeights = field(default_factory=cost_mod.CostWeights)  # eq. (31)

    @property
    def goal(self) -> np.ndarray:
        return self.targets.goal


@dataclass
class Rollouts:
    """A batch of rollouts: basis values φ (K, D, N+1), trajectories, and eq. (31) per step."""

    phi: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    f: np.ndarray
    step: np.ndarray  # (K, N) all terms, summed over joints
    terms: dict  # term → (K,) totals

    @property
    def total(self) -> np.ndarray:
        return self.step.sum(axis=-1)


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


@dataclass
class _Pool:
    """The rollouts an update weighs: φ (K, D, N+1) and eq. (31) per step (K, N) — all PI²
    needs, and what basis learning and the refit read (φ) of the elites and the best."""

    phi: np.ndarray
    step: np.ndarray
    total: np.ndarray = field(init=False)  # (K,)

    def __post_init__(self):
        self.total = self.step.sum(axis=-1)

    def take(self, idx) -> "_Pool":
        return _Pool(self.phi[idx], self.step[idx])

    def joined(self, older: "_Pool | None") -> "_Pool":
        if older is None:
            return self
        return _Pool(np.concatenate([self.phi, older.phi]), np.concatenate([self.step, older.step]))

    def rebased(self, old: Space, new: Space, weights: cost_mod.CostWeights) -> "_Pool":
        """The same rollouts with eq. (31)'s basis term priced on another basis (φ and the
        trajectory terms do not depend on the basis)."""
        n = self.step.shape[-1]
        return _Pool(
            self.phi, self.step + weights.basis * (new.rows_sq - old.rows_sq)[:, :n].sum(0)
        )


@dataclass(frozen=True)
class Update:
    """One PI² update: the noiseless policy's cost after it, rollouts so far, basis event."""

    update: int
    cost: float
    rollouts: int
    basis_changed: bool = False  # a new basis was adopted (ALTS)
    basis_event: str | None = None  # "kept" or "reverted" when basis learning ran


@dataclass(frozen=True)
class BasisTrial:
    """A basis tried by basis learning at `update`, the refit's cost, and whether it was kept."""

    update: int
    basis: Basis
    cost_before: float
    cost_after: float
    kept: bool


@dataclass
class Learned:
    """What a learning run returns: final policy, its rollout, and the history."""

    basis: Basis
    w: np.ndarray
    final: Rollouts  # the noiseless final policy (K = 1)
    initial: Rollouts  # the noiseless policy before any update
    history: list[Update] = field(default_factory=list)
    bases: list[BasisTrial] = field(default_factory=list)
    rollouts: int = 0
    optimum: "Optimum | None" = None  # J* of `basis`, when the run solved it (core/exact.py)


def evaluate(dmp: DMP, space: Space, problem: Problem, phi: np.ndarray) -> Rollouts:
    """Rollouts of basis values φ (K, D, N+1) and their cost, eq. (31) (Algorithm 4)."""
    f = dmp.forcing(phi, problem.scale)
    q, qd, qdd = dmp.integrate(problem.x0, problem.goal, f)
    terms = cost_mod.step_costs(q, qd, qdd, f, space.rows_sq, problem.targets, problem.weights)
    return Rollouts(phi, q, qd, qdd, f, cost_mod.per_step(terms), cost_mod.totals(terms))


def policy_phi(space: Space, w: np.ndarray) -> np.ndarray:
    """φ of the noiseless policy, (1, D, N+1)."""
    return np.einsum("dtp,dp->dt", space.rows, w)[None]


# 67 lines on purpose: Algorithm 1 is one loop whose state (the pool, the best rollout, the
# stall count, the basis) every step reads; split into helpers it would no longer read as the
# paper's algorithm.
def learn(
    dmp: DMP,
    problem: Problem,
    basis: Basis,
    w: np.ndarray,
    config: Config,
    rng: np.random.Generator,
    dual: bool,
    basis_learning: BasisLearning = "none",
    progress: Callable[[int], None] | None = None,
) -> Learned:
    """Algorithm 1: PI² (dual=False) or PI²-DP updates, alternating with basis learning;
    `progress(u)` is called before update u (for a progress bar).

    The updates run on `Response` (costs per step, no trajectories); the initial and final
    policies and every refit are rolled out in full by `evaluate`.
    """
    space = Space.of(dmp, basis, dual)
    window = dmp.transient()
    resp = Response.of(dmp, space, problem, window)
    first = evaluate(dmp, space, problem, policy_phi(space, w))
    out = Learned(basis, w, first, first)
    gw, x, J = resp.policy(space, w)
    best = (gw[None], J)  # φ and cost of the lowest-cost single rollout so far
    pool: _Pool | None = None
    stalls, alternations, n_rollouts = 0, 0, 0
    for u in range(config.updates):
        if progress is not None:
            progress(u)
        level = config.noise * config.anneal ** (u / max(config.updates - 1, 1))  # geometric
        pool, w, n_new = _pi2_update(space, resp, w, gw, x, pool, config, rng, level)
        n_rollouts += n_new
        J_prev = J
        gw, x, J = resp.policy(space, w)
        best = _better(best, pool, gw, J)
        order = np.argsort(pool.total, kind="stable")
        elites = order[: config.elites]
        stalls = stalls + 1 if (J_prev - J) < config.stall * J_prev else 0
        if (
            basis_learning == "none"
            or stalls < config.patience
            or alternations >= config.alternations
        ):
            pool = pool.take(order[: config.reuse]) if config.reuse else None
            out.history.append(Update(u + 1, J, n_rollouts))
            continue
        stalls, alternations = 0, alternations + 1
        trial, w_new, refit = _try_basis(
            dmp, problem, space, best, pool.phi[elites], config, rng, basis_learning, dual
        )
        pool = pool.take(order[: config.reuse]) if config.reuse else None
        J_new = float(refit.total[0])
        kept = J_new <= J  # monotone improvement, enforced: a worse basis is reverted
        out.bases.append(BasisTrial(u + 1, trial.basis, J, J_new, kept))
        if kept:
            # φ and the trajectory costs of the reused rollouts do not depend on the basis:
            # keep them (same rollout budget as without a change), re-priced on the new basis.
            if trial is not space:  # the restart control keeps its basis: nothing to redo
                pool = pool.rebased(space, trial, problem.weights) if pool is not None else None
                resp = Response.of(dmp, trial, problem, window)
            space, w, J = trial, w_new, J_new
            gw, x, _ = resp.policy(space, w)
            best = _better(best, None, gw, J)
        event = "kept" if kept else "reverted"
        out.history.append(Update(u + 1, J, n_rollouts, kept and basis_learning == "gmm", event))
    final = evaluate(dmp, space, problem, policy_phi(space, w))
    out.basis, out.w, out.final, out.rollouts = space.basis, w, final, n_rollouts
    return out


def _pi2_update(space, resp, w, gw, x, pool, config, rng, level):
    """One PI² / PI²-DP update (eqs. 15–20) from the policy w (φ = gw, columns x): new noisy
    rollouts joined to the reused pool, path probabilities, Δw. Returns (pool, w, new rollouts)."""
    n_new = config.rollouts if pool is None else config.rollouts - config.reuse
    eps = pi2.sample(rng, n_new, pi2.sigma_for(resp.rms, level), space.n_explore)
    phi = gw[None] + pi2.perturbation(space.rows, eps, explore_t=space.explore_t)
    pool = _Pool(phi, resp.noisy(phi, x, eps)).joined(pool)
    P = pi2.probabilities(pi2.cost_to_go(pool.step), config.eliteness)
    return pool, w + pi2.update(space.rows, pool.phi, w, P, space.maps, gw), n_new


def _try_basis(dmp, problem, space, best, elites, config, rng, basis_learning, dual):
    """A candidate basis (learned, or the same for the restart control) and the LfD refit of
    the best trajectory so far on it: (space, w, noiseless rollout)."""
    if basis_learning == "gmm":
        phi = np.concatenate([elites, best[0]])
        basis = learn_basis(dmp, problem, space.basis, phi, config, rng)
    else:
        basis = space.basis
    trial = space if basis is space.basis else Space.of(dmp, basis, dual)
    f = dmp.forcing(best[0][0], problem.scale)
    w = fit_weights(trial.rows, f, problem.scale, config.ridge)
    return trial, w, evaluate(dmp, trial, problem, policy_phi(trial, w))


def _better(best: tuple, pool: _Pool | None, gw: np.ndarray, J: float) -> tuple:
    """(φ (1, D, N+1), cost) of the lowest-cost single rollout among the best so far, a pool
    and the policy (φ = gw, cost J)."""
    phi, cost = best
    if pool is not None:
        i = int(np.argmin(pool.total))
        if pool.total[i] < cost:
            phi, cost = pool.phi[i : i + 1], float(pool.total[i])
    if J < cost:
        phi, cost = gw[None], J
    return phi, cost


def learn_basis(
    dmp: DMP,
    problem: Problem,
    basis: Basis,
    phi: np.ndarray,
    config: Config,
    rng: np.random.Generator,
) -> Basis:
    """Algorithm 2: per joint, k-means seeds EM-GMM on (s_t, a_f / (τ_x² (g − x0))) of the
    elites' basis values φ (K, D, N+1) in the transient; each component projected on the phase
    axis gives (c_j, σ_j).

    Joints that carry no forcing (scale 0) keep their kernels.
    """
    window = np.flatnonzero(dmp.transient())
    # The elites' curves nearly coincide: every `stride`-th step keeps ≤ _POINTS points per
    # joint, the same shape at a third of the EM cost.
    window = window[:: -(-len(window) * len(phi) // _POINTS)]  # ceil: at most _POINTS
    s = dmp.s[window]
    # a_f / (τ² (g − x0)) = φ / τ² (f = φ (g − x0), `DMP.forcing`): what the basis represents
    y = phi[:, :, window] / dmp.tau_x**2
    n_k = basis.n_kernels
    centers, widths = basis.centers.copy(), basis.widths.copy()
    active = np.flatnonzero(problem.scale != 0)
    if active.size == 0:
        return Basis(centers, widths)
    # per joint the points (s_t, y_t) of every elite, (J, n, 2), all joints fitted at once
    ys = y[:, active, :].transpose(1, 0, 2).reshape(len(active), -1)
    pts = np.stack([np.broadcast_to(np.tile(s, y.shape[0]), ys.shape), ys], axis=-1)
    c, sig = _project(pts, n_k, rng)
    sig = np.clip(sig, config.width_floor * uniform_width(n_k), 1.0)
    order = np.argsort(c, axis=-1)
    centers[active] = np.take_along_axis(c, order, axis=-1)
    widths[active] = np.take_along_axis(sig, order, axis=-1)
    return Basis(centers, widths)


def _project(pts: np.ndarray, n_k: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Per joint, k-means → full-covariance EM-GMM on standardized points (J, n, 2) → centres
    and widths on s, (J, Γ) each. The seeds are drawn from rng one joint after another."""
    mu, sd = pts.mean(axis=1, keepdims=True), pts.std(axis=1, keepdims=True)
    sd = np.where(sd > 0, sd, 1.0)  # a flat forcing has no spread in y: nothing to scale
    z = (pts - mu) / sd
    seeds = [int(rng.integers(2**31 - 1)) for _ in range(len(z))]
    labels, centres = cluster.kmeans(z, n_k, seeds)
    mix = cluster.fit(z, labels, centres, reg_covar=1e-6)
    vals, vecs = np.linalg.eigh(mix.covariances)  # (J, Γ, 2), (J, Γ, 2, 2), columns are Υ
    j = np.argmax(np.abs(vecs[..., 0, :]), axis=-1)[..., None]  # eigenvector most aligned with s
    nu = np.take_along_axis(vals, j, axis=-1)[..., 0]
    ups_s = np.take_along_axis(vecs[..., 0, :], j, axis=-1)[..., 0]
    sigma = np.sqrt(nu) * np.abs(ups_s) * sd[..., 0]  # |proj_s(√ν Υ)|, back in phase units
    center = np.clip(mix.means[..., 0] * sd[..., 0] + mu[..., 0], 0.0, 1.0)
    return center, sigma
