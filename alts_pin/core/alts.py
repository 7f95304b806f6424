"""Alternate learning in two spaces (Algorithm 1) and basis learning (Algorithm 2).

`learn` runs PI² / PI²-DP in weight space; when the cost stalls `patience` times in a row it
re-estimates the basis (k-means → EM-GMM → projection on the phase axis), refits w to the best
trajectory so far, keeps the new basis only if the refit policy is not worse, and goes on.
With `basis_learning="none"` it is plain PI²; with "restart" the same trigger and refit happen
with the basis kept (the control that isolates what the new basis brings).
"""

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from sklearn.cluster import KMeans
from sklearn.mixture import GaussianMixture
from threadpoolctl import threadpool_limits

from . import cost as cost_mod
from . import pi2
from .basis import Basis, dominant_kernel, uniform_width
from .config import Config
from .dmp import DMP, fit_weights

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

    def take(self, idx) -> "Rollouts":
        return Rollouts(
            self.phi[idx],
            self.q[idx],
            self.qd[idx],
            self.qdd[idx],
            self.f[idx],
            self.step[idx],
            {k: v[idx] for k, v in self.terms.items()},
        )

    def rebased(self, old: "Space", new: "Space", weights: cost_mod.CostWeights) -> "Rollouts":
        """The same rollouts with eq. (31)'s basis term priced on another basis."""
        n = self.step.shape[-1]
        delta = weights.basis * (new.rows_sq - old.rows_sq)[:, :n].sum(axis=0)
        terms = dict(self.terms, basis=self.terms["basis"] + delta.sum())
        return Rollouts(self.phi, self.q, self.qd, self.qdd, self.f, self.step + delta, terms)

    @staticmethod
    def concat(a: "Rollouts", b: "Rollouts") -> "Rollouts":
        c = np.concatenate
        return Rollouts(
            c([a.phi, b.phi]),
            c([a.q, b.q]),
            c([a.qd, b.qd]),
            c([a.qdd, b.qdd]),
            c([a.f, b.f]),
            c([a.step, b.step]),
            {k: c([a.terms[k], b.terms[k]]) for k in a.terms},
        )


@dataclass
class Space:
    """The current basis with everything derived from it on the grid (computed once per basis,
    not per update)."""

    basis: Basis
    rows: np.ndarray  # G = h B̄, (D, N+1, P)
    rows_sq: np.ndarray  # |G_t|², (D, N+1)
    dominant: np.ndarray | None  # PI²-DP: most active kernel per joint and step
    coef: np.ndarray | None  # PI²-DP: G_t,i* + G_t,i*+Γ, (D, N+1)
    gain2: np.ndarray  # E[δφ²] per unit variance of ε, (D, N+1)

    @classmethod
    def of(cls, dmp: DMP, basis: Basis, dual: bool) -> "Space":
        rows = dmp.rows(basis)
        dom = dominant_kernel(dmp.s, basis) if dual else None
        coef = pi2.dual_coefficients(rows, dom) if dual else None
        rows_sq = np.einsum("dtp,dtp->dt", rows, rows)
        return cls(basis, rows, rows_sq, dom, coef, pi2.exploration_gain(rows, dom))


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


def evaluate(dmp: DMP, space: Space, problem: Problem, phi: np.ndarray) -> Rollouts:
    """Rollouts of basis values φ (K, D, N+1) and their cost, eq. (31) (Algorithm 4)."""
    f = dmp.h * phi * problem.scale[:, None]
    q, qd, qdd = dmp.integrate(problem.x0, problem.goal, f)
    terms = cost_mod.step_costs(q, qd, qdd, f, space.rows_sq, problem.targets, problem.weights)
    return Rollouts(phi, q, qd, qdd, f, cost_mod.per_step(terms), cost_mod.totals(terms))


def policy_phi(space: Space, w: np.ndarray) -> np.ndarray:
    """φ of the noiseless policy, (1, D, N+1)."""
    return np.einsum("dtp,dp->dt", space.rows, w)[None]


def learn(
    dmp: DMP,
    problem: Problem,
    basis: Basis,
    w: np.ndarray,
    config: Config,
    rng: np.random.Generator,
    dual: bool,
    basis_learning: BasisLearning = "none",
) -> Learned:
    """Algorithm 1: PI² (dual=False) or PI²-DP updates, alternating with basis learning."""
    space = Space.of(dmp, basis, dual)
    window = dmp.transient()
    cur = evaluate(dmp, space, problem, policy_phi(space, w))
    out = Learned(basis, w, cur, cur)
    best = cur
    pool: Rollouts | None = None
    stalls, alternations, n_rollouts = 0, 0, 0
    for u in range(config.updates):
        level = config.noise * config.anneal ** (u / max(config.updates - 1, 1))  # geometric
        pool, w, n_new = _pi2_update(dmp, space, problem, w, pool, config, rng, level, window)
        n_rollouts += n_new
        prev = cur
        cur = evaluate(dmp, space, problem, policy_phi(space, w))
        best = _better(best, pool, cur)
        order = np.argsort(pool.total, kind="stable")
        elites = pool.take(order[: config.elites])
        pool = pool.take(order[: config.reuse]) if config.reuse else None
        J_prev, J = float(prev.total[0]), float(cur.total[0])
        stalls = stalls + 1 if (J_prev - J) < config.stall * J_prev else 0
        if (
            basis_learning == "none"
            or stalls < config.patience
            or alternations >= config.alternations
        ):
            out.history.append(Update(u + 1, J, n_rollouts))
            continue
        stalls, alternations = 0, alternations + 1
        trial, w_new, refit = _try_basis(
            dmp, problem, space, best, elites, config, rng, basis_learning, dual
        )
        J_new = float(refit.total[0])
        kept = J_new <= J  # monotone improvement, enforced: a worse basis is reverted
        out.bases.append(BasisTrial(u + 1, trial.basis, J, J_new, kept))
        event = "kept" if kept else "reverted"
        if kept:
            # φ and the trajectory costs of the reused rollouts do not depend on the basis:
            # keep them (same rollout budget as without a change), re-priced on the new basis.
            pool = pool.rebased(space, trial, problem.weights) if pool is not None else None
            space, w, cur = trial, w_new, refit
            J = J_new
            best = _better(best, refit, refit)
        out.history.append(Update(u + 1, J, n_rollouts, kept and basis_learning == "gmm", event))
    out.basis, out.w, out.final, out.rollouts = space.basis, w, cur, n_rollouts
    return out


def _pi2_update(dmp, space, problem, w, pool, config, rng, level, window):
    """One PI² / PI²-DP update (eqs. 15–20): new noisy rollouts joined to the reused pool,
    path probabilities, Δw. Returns (pool, w, number of new rollouts)."""
    sigma = pi2.noise_sigma(space.gain2, problem.scale, window, level)
    n_new = config.rollouts if pool is None else config.rollouts - config.reuse
    n_par = space.basis.n_kernels if space.dominant is not None else space.rows.shape[-1]
    eps = pi2.sample(rng, n_new, sigma, n_par)
    phi = policy_phi(space, w) + pi2.perturbation(space.rows, eps, space.dominant, space.coef)
    new = evaluate(dmp, space, problem, phi)
    pool = new if pool is None else Rollouts.concat(new, pool)
    P = pi2.probabilities(pi2.cost_to_go(pool.step), config.eliteness)
    return pool, w + pi2.update(space.rows, pool.phi, w, P), n_new


def _try_basis(dmp, problem, space, best, elites, config, rng, basis_learning, dual):
    """A candidate basis (learned, or the same for the restart control) and the LfD refit of
    the best trajectory so far on it: (space, w, noiseless rollout)."""
    if basis_learning == "gmm":
        basis = learn_basis(dmp, problem, space.basis, [elites, best], config, rng)
    else:
        basis = space.basis
    trial = Space.of(dmp, basis, dual)
    w = fit_weights(trial.rows, best.f[0], problem.scale, config.ridge)
    return trial, w, evaluate(dmp, trial, problem, policy_phi(trial, w))


def _better(best: Rollouts, pool: Rollouts, cur: Rollouts) -> Rollouts:
    """The lowest-cost single trajectory among the best so far, a pool and the current policy."""
    i = int(np.argmin(pool.total))
    for cand in (pool.take([i]), cur):
        if cand.total[0] < best.total[0]:
            best = cand
    return best


def learn_basis(
    dmp: DMP,
    problem: Problem,
    basis: Basis,
    elites: list[Rollouts],
    config: Config,
    rng: np.random.Generator,
) -> Basis:
    """Algorithm 2: per joint, k-means seeds EM-GMM on (s_t, a_f / (τ_x² (g − x0))) of the
    elites in the transient; each component projected on the phase axis gives (c_j, σ_j).

    Joints that carry no forcing (scale 0) keep their kernels.
    """
    window = np.flatnonzero(dmp.transient())
    phi = np.concatenate([e.phi for e in elites])
    # The elites' curves nearly coincide: every `stride`-th step keeps ≤ _POINTS points per
    # joint, the same shape at a third of the EM cost.
    window = window[:: -(-len(window) * len(phi) // _POINTS)]  # ceil: at most _POINTS
    s = dmp.s[window]
    # a_f / (τ² (g − x0)) = h φ / τ²: the function the basis represents, per joint
    y = dmp.h[window] * phi[:, :, window] / dmp.tau_x**2
    n_k = basis.n_kernels
    centers, widths = basis.centers.copy(), basis.widths.copy()
    active = problem.scale != 0
    with threadpool_limits(1):
        for d in np.flatnonzero(active):  # a handful of sklearn fits, not a hot path
            pts = np.column_stack([np.tile(s, y.shape[0]), y[:, d, :].ravel()])
            c, sig = _project(pts, n_k, rng)
            sig = np.clip(sig, config.width_floor * uniform_width(n_k), 1.0)
            order = np.argsort(c)
            centers[d], widths[d] = c[order], sig[order]
    return Basis(centers, widths)


def _project(pts: np.ndarray, n_k: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """k-means → full-covariance EM-GMM on standardized points → centres and widths on s."""
    mu, sd = pts.mean(axis=0), pts.std(axis=0)
    sd = np.where(sd > 0, sd, 1.0)  # a flat forcing has no spread in y: nothing to scale
    z = (pts - mu) / sd
    seed = int(rng.integers(2**31 - 1))
    km = KMeans(n_clusters=n_k, init="k-means++", n_init=1, random_state=seed).fit(z)
    gmm = GaussianMixture(
        n_components=n_k,
        covariance_type="full",
        means_init=km.cluster_centers_,
        random_state=seed,
        reg_covar=1e-6,
    ).fit(z)
    vals, vecs = np.linalg.eigh(gmm.covariances_)  # (Γ, 2), (Γ, 2, 2), columns are Υ
    j = np.argmax(np.abs(vecs[:, 0, :]), axis=-1)  # the eigenvector most aligned with s
    nu = vals[np.arange(n_k), j]
    ups_s = vecs[np.arange(n_k), 0, j]
    sigma = np.sqrt(nu) * np.abs(ups_s) * sd[0]  # |proj_s(√ν Υ)|, back in phase units
    center = np.clip(gmm.means_[:, 0] * sd[0] + mu[0], 0.0, 1.0)
    return center, sigma
