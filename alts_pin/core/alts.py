"""Alternate learning in two spaces (Algorithm 1) and basis learning (Algorithm 2).

`learn` runs the learner (core/learner.py) in weight space; when the cost stalls `patience`
times in a row it re-estimates the basis (k-means → EM-GMM → projection on the phase axis),
refits w to the best trajectory so far, and keeps the new basis if it wins a race of `race`
updates against the old one (the paper, race = 0: if the refit policy is not worse), and goes
on. With `basis_learning="none"` it is plain PI²; with "restart" the same trigger and refit
happen with the basis kept (the control that isolates what the new basis brings).
"""

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np

from . import cluster
from . import cost as cost_mod
from .basis import Basis, uniform_width
from .config import Config
from .dmp import DMP, fit_weights
from .learner import Branch, Pool, Space, policy_phi, relinearised, step
from .problem import BasisTrial, Learned, Problem, Rollouts, Signals, Update
from .response import Response

BasisLearning = Literal["none", "restart", "gmm"]
SETTLED = 0.01  # the policy is within 1 % of its branch's best: it has converged (stall rule)
_POINTS = 800  # at most this many (s, a_f) points per joint go into k-means and EM-GMM
RELINEARISE = 25  # a coupled cost's exploration is shaped anew every this many updates

__all__ = ["BasisLearning", "evaluate", "integrated", "learn", "learn_basis", "policy_phi"]


def integrated(dmp: DMP, space: Space, problem: Problem, phi: np.ndarray) -> Signals:
    """The full rollouts of basis values φ (K, D, N+1) as the cost's terms read them."""
    f = dmp.forcing(phi, problem.scale)
    drive = f if problem.drive is None else f + problem.drive
    q, qd, qdd = dmp.integrate(problem.x0, problem.goal, drive)
    return Signals(
        dmp.n_steps, dmp.dt, trajectories={"q": q, "qd": qd, "qdd": qdd, "f": f},
        rows_sq=space.rows_sq,
    )  # fmt: skip


def evaluate(dmp: DMP, space: Space, problem: Problem, phi: np.ndarray) -> Rollouts:
    """Rollouts of basis values φ (K, D, N+1) and their cost per term (Algorithm 4)."""
    sig = integrated(dmp, space, problem, phi)
    t = sig.trajectories
    terms = problem.cost.step_costs(sig, problem.targets)
    return Rollouts(
        phi, t["q"], t["qd"], t["qdd"], t["f"], cost_mod.per_step(terms), cost_mod.totals(terms)
    )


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
    policies and every refit are rolled out in full by `evaluate`. The episodic learner
    (`config.learner == "pibb"`) explores every weight, so `dual` applies to "pi2" only.
    """
    dual = dual and config.learner == "pi2"
    space = Space.of(dmp, basis, dual)
    run = _Run(dmp, problem, config, rng, progress)
    resp = Response.of(dmp, space, problem, run.window, run.shaped, at=w)
    w = resp.project(w)  # the LfD policy on the constraints (none: itself)
    first = evaluate(dmp, space, problem, policy_phi(space, w))
    run.out = Learned(basis, w, first, first)
    b = Branch.start(space, resp, w, config)
    run.best, run.answer = (b.gw[None], b.J), (b.J, space, w, 0)
    alternations = 0
    while run.can_go(b):
        b, order = run.advance(b)
        if (
            basis_learning == "none"
            or b.stalls < config.patience
            or alternations >= config.alternations
        ):
            b.pool = _reused(b.pool, order, config)
            run.record(b)
            continue
        b.stalls, alternations = 0, alternations + 1
        elites = b.pool.phis(b.space, order[: config.elites])
        trial, resp_new, w_new, refit = _try_basis(run, b, elites, basis_learning, dual)
        b.pool = _reused(b.pool, order, config)
        b = run.contest(b, trial, resp_new, w_new, float(refit.total[0]), basis_learning)
    if config.best:
        _, space, w, run.out.best_update = run.answer
    else:
        space, w = b.space, b.w
    out = run.out
    out.basis, out.w, out.rollouts = space.basis, w, run.n_rollouts
    out.final = evaluate(dmp, space, problem, policy_phi(space, w))
    return out


@dataclass
class _Run:
    """The state of a learning run that outlives a branch: update and rollout counts, the best
    single rollout (what a refit imitates), the answer (the best noiseless policy: cost, space,
    w, update) and the history."""

    dmp: DMP
    problem: Problem
    config: Config
    rng: np.random.Generator
    progress: Callable[[int], None] | None
    u: int = 0
    n_rollouts: int = 0
    best: tuple | None = None
    answer: tuple | None = None
    out: Learned | None = None

    def __post_init__(self):
        self.window = self.dmp.transient()
        self.shaped = self.config.shape and self.config.learner == "pibb"
        c = self.config
        self.budget = c.rollouts + (c.updates - 1) * (c.rollouts - c.reuse)  # 2,505 by default

    def can_go(self, b: Branch) -> bool:
        """Another update fits: fewer than `updates` so far and its rollouts within the budget."""
        need = self.config.rollouts if b.pool is None else self.config.rollouts - self.config.reuse
        return self.u < self.config.updates and self.n_rollouts + need <= self.budget

    def advance(self, b: Branch) -> tuple[Branch, np.ndarray]:
        """One update of b; returns it with its stall count, and its pool's order by cost."""
        c = self.config
        if self.progress is not None:
            self.progress(self.u)
        anneal = c.anneal ** (self.u / max(c.updates - 1, 1))  # geometric
        if b.resp.coupled and self.u and self.u % RELINEARISE == 0:
            b = relinearised(b, c)
        before = self._judged(b)
        b, n_new = step(b, c, self.rng, anneal)
        self.u, self.n_rollouts = self.u + 1, self.n_rollouts + n_new
        self.best = _better(self.best, b.pool, b.gw, b.J, b.space)
        self._offer(b.J, b.space, b.w)
        # a stall: the cost the learner answers with fell by less than `stall` (relative); with
        # `best`, only while the policy is at that answer (within SETTLED): a policy that wanders
        # above its best while a too wide exploration contracts has not converged
        stalled = (before - self._judged(b)) < c.stall * before
        if c.best and b.J > (1.0 + SETTLED) * b.best[0]:
            stalled = False
        b.stalls = b.stalls + 1 if stalled else 0
        return b, np.argsort(b.pool.total, kind="stable")

    def record(self, b: Branch, kept: bool = False, event: str | None = None) -> None:
        """The history entry of the update just made (the answer's cost if `best`, else b's)."""
        cost = self.answer[0] if self.config.best else b.J
        self.out.history.append(Update(self.u, cost, self.n_rollouts, kept, event))

    def contest(self, b: Branch, trial: Space, resp, w_new, J_new: float, basis_learning) -> Branch:
        """Keep the candidate (trial, w_new, its refit's cost J_new) or the incumbent b.

        race = 0 (the paper): the candidate is kept if its refit is not worse than b now.
        race > 0: both continue `race` updates each, in turn, on the budget, and the one whose
        best policy is lower is kept — the refit's own cost predicts little (docs §12).
        """
        cand = b.on(trial, resp, w_new, self.config)
        cand.J, cand.best = J_new, (J_new, w_new)  # the refit's full rollout prices it
        self._offer(J_new, trial, w_new)
        self.best = _better(self.best, None, cand.gw, J_new)
        before = b.J
        if self.config.race:
            self.record(b)  # the update that stalled
            racing = [b, cand]
            for _ in range(self.config.race):
                for i, r in enumerate(racing):
                    if self.can_go(r):
                        r, order = self.advance(r)
                        r.pool = _reused(r.pool, order, self.config)
                        self.record(r)
                        racing[i] = r
            b, cand = racing
            before, after = b.best[0], cand.best[0]
            kept = after < before
            self.out.history.pop()  # its last entry is written again below, with the event
        else:
            after = J_new
            kept = J_new <= b.J  # monotone improvement, enforced: a worse basis is reverted
        self.out.bases.append(BasisTrial(self.u, trial.basis, before, after, kept))
        winner = cand if kept else b
        winner.stalls = 0
        self.record(winner, kept and basis_learning == "gmm", "kept" if kept else "reverted")
        return winner

    def _judged(self, b: Branch) -> float:
        return b.best[0] if self.config.best else b.J

    def _offer(self, J: float, space: Space, w: np.ndarray) -> None:
        if J < self.answer[0]:
            self.answer = (J, space, w, self.u)


def _reused(pool: Pool, order: np.ndarray, config: Config) -> Pool | None:
    """The best `reuse` rollouts of the pool, for the next update (None without reuse)."""
    return pool.take(order[: config.reuse]) if config.reuse else None


def _try_basis(run: _Run, b: Branch, elites, basis_learning, dual):
    """A candidate basis (learned, or the same for the restart control), its `Response`, and
    the LfD refit of the best trajectory so far on it: (space, response, w, noiseless rollout).
    """
    dmp, problem, config, space = run.dmp, run.problem, run.config, b.space
    if basis_learning == "gmm":
        phi = np.concatenate([elites, run.best[0]])
        basis = learn_basis(dmp, problem, space.basis, phi, config, run.rng)
    else:
        basis = space.basis
    trial = space if basis is space.basis else Space.of(dmp, basis, dual)
    f = dmp.forcing(run.best[0][0], problem.scale)
    w = fit_weights(trial.rows, f, problem.scale, config.ridge)
    if trial is space:
        resp = b.resp
    else:
        resp = Response.of(dmp, trial, problem, run.window, run.shaped, at=w)
    w = resp.project(w)
    return trial, resp, w, evaluate(dmp, trial, problem, policy_phi(trial, w))


def _better(best: tuple, pool: Pool | None, gw: np.ndarray, J: float, space=None) -> tuple:
    """(φ (1, D, N+1), cost) of the lowest-cost single rollout among the best so far, a pool
    (its rollouts on `space`) and the policy (φ = gw, cost J)."""
    phi, cost = best
    if pool is not None:
        i = int(np.argmin(pool.total))
        if pool.total[i] < cost:
            phi, cost = pool.phis(space, slice(i, i + 1)), float(pool.total[i])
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
