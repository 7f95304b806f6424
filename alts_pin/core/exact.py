"""Exact methods: the weights of eq. (31) solved exactly (`core.optimum`) instead of learned by
PI², and, with basis learning, the basis searched on J*(basis) itself.

`solve` with `basis_learning="none"` is iLWR-exact: w = w*(basis), no rollout. With "gmm" it is
the paper's alternation in two spaces with the weight space solved exactly (ALTS-exact):

1. proposals, each kept per joint only where it lowers J*: the GMM of Algorithm 2
   (`alts.learn_basis`) fitted on the forcing of the optimum's rollout, and uniform kernels
   compressed onto [0, e] for a few ends e (J*(basis) has many local minima; these starts
   reach the deep ones that a descent from the uniform basis misses);
2. a few quasi-Newton (BFGS) steps on J*(c, log σ) per joint. J* separates by joint, so every
   step moves all joints at once and each joint keeps its move only where its J* decreased. By
   the envelope theorem ∂J*/∂θ = ∂J(θ, w*)/∂θ (J is stationary in w at w*), so the gradient
   needs no re-solve: central differences of the cost of the fixed w* on perturbed bases, two
   rollouts per parameter, all in one batched `alts.evaluate` (the perturbed bases are stacked
   as extra joints: joints do not interact).

A joint stops when its J* (without the basis term) is within `GAP_TOL` of its any-trajectory
bound (`core.bound`): no basis can gain more there. Centres stay in [0, 1] and widths in
[width_floor × uniform width, 1], Algorithm 2's bounds.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from . import alts
from .basis import Basis, uniform_width
from .bound import bound
from .config import Config
from .dmp import DMP
from .learner import Space, policy_phi
from .limited import OutsideLimits, within_limits
from .optimum import Optimum, affine_of, optimum
from .problem import BasisTrial, Learned, Problem, Rollouts, Targets
from .response import constraints_of

STEPS = 15  # BFGS steps at most (each: one gradient batch and one to three solves)
GAP_TOL = 1e-3  # a joint within this of its bound is done (J* / bound − 1, basis term aside)
ENDS = (0.5, 0.6, 0.7, 0.8, 0.9)  # the compressed uniform proposals: kernels on [0, e]
_FD = 1e-6  # central-difference step in (c, log σ)
_FIRST = 0.05  # length of a steepest-descent step in (c, log σ) units
_PROGRESS = 1e-5  # a joint whose step gained less than this of its J* has converged
_SHRINK = (1.0, 0.25, 0.0625)  # step lengths a joint tries before the step counts as failed


def solve(
    dmp: DMP,
    problem: Problem,
    basis: Basis,
    w0: np.ndarray,
    config: Config,
    rng: np.random.Generator,
    basis_learning: alts.BasisLearning = "none",
    known: Optimum | None = None,
) -> Learned:
    """The policy w*(basis) (with "gmm": on the basis `search_basis` finds), as `alts.learn`
    returns a run: final and initial (LfD `w0`) rollouts, no PI² update, no rollout spent.
    `known` is the optimum of `basis` where it was solved already."""
    start = Space.of(dmp, basis, dual=False)
    if problem.cost.constraints:  # the LfD policy on the constraints, as the learners start
        cons = known.constraints if known is not None else None
        w0 = (cons or constraints_of(dmp, problem, start.rows)).project(w0)
    initial = alts.evaluate(dmp, start, problem, policy_phi(start, w0))
    trials: list[BasisTrial] = []
    if basis_learning == "gmm":
        # the basis is searched on J* without the limits (its gradient is the envelope
        # theorem's on the equalities), then solved under them below
        plain = replace(problem, targets=replace(problem.targets, limits=None))
        basis, trials = search_basis(dmp, plain, basis, config, rng, _plain(known))
    elif basis_learning != "none":
        raise ValueError(f"an exact solve has no {basis_learning!r} basis learning")
    opt = known if known is not None and basis is start.basis else optimum(dmp, basis, problem)
    opt, outside = within_limits(dmp, basis, problem, opt)
    if basis is not start.basis and (outside.any() or opt.kind == "limited"):
        # the searched basis was best without the limits: a joint keeps the initial one
        # where that holds them and the searched one does not, or does so at a lower J*
        first, out0 = within_limits(dmp, start.basis, problem, known)
        take = ~out0 & (outside | (first.per_joint < opt.per_joint))
        if take.any():
            basis = _mix(basis, start.basis, take)
            opt, outside = within_limits(dmp, basis, problem)
    if outside.any():
        raise OutsideLimits(np.flatnonzero(outside))
    space = start if basis is start.basis else Space.of(dmp, basis, dual=False)
    final = alts.evaluate(dmp, space, problem, policy_phi(space, opt.w))
    return Learned(basis, opt.w, final, initial, [], trials, 0, opt)


def _plain(opt: Optimum | None) -> Optimum | None:
    """An optimum as the search without limits knows it (the unconstrained one)."""
    return None if opt is None or opt.kind == "limited" else opt


def search_basis(
    dmp: DMP,
    problem: Problem,
    basis: Basis,
    config: Config,
    rng: np.random.Generator,
    known: Optimum | None = None,
) -> tuple[Basis, list[BasisTrial]]:
    """A basis of lower J* than `basis`, joint by joint: proposals, then BFGS steps.

    Returns it and the trials: the GMM proposal, the best compressed uniform basis per joint
    (each kept = for at least one joint), then the basis after each BFGS step that lowered J*;
    `update` numbers them from 1.
    """
    start = known if known is not None else optimum(dmp, basis, problem)
    gmm = alts.learn_basis(dmp, problem, basis, _phi(dmp, basis, start), config, rng)
    family = [_compressed(basis.centers.shape, end) for end in ENDS]
    per_joint, ws, lams = _each(dmp, problem, [gmm, *family])  # (C, D), (C, D, P), (C, D, R)
    best = 1 + np.argmin(per_joint[1:], axis=0)  # per joint, the best compressed basis
    rows = np.arange(len(best))
    proposals = [(gmm, per_joint[0], ws[0], lams[0])]
    proposals.append(
        (_pick([gmm, *family], best), per_joint[best, rows], ws[best, rows], lams[best, rows])
    )
    J, W, L, trials = start.per_joint, start.w, _lam(start), []
    for k, (proposal, pj, w, lam) in enumerate(proposals, 1):
        better = pj < J
        trials.append(BasisTrial(k, proposal, float(J.sum()), float(pj.sum()), bool(better.any())))
        basis = _mix(basis, proposal, better)
        J, W = np.where(better, pj, J), np.where(better[:, None], w, W)
        L = np.where(better[:, None], lam, L)
    floor = config.width_floor * uniform_width(basis.n_kernels)
    lo = bound(dmp, problem).per_joint
    basis, more = _descend(dmp, problem, basis, J, W, L, lo, floor, len(trials))
    return _sorted(basis), trials + more


def _descend(dmp, problem, basis, J, W, L, lo, floor, done: int):
    """BFGS on J*(c, log σ) per joint from `basis` (J* per joint J, its w* W); the trials
    numbered on from `done`. A joint whose step fails restarts from steepest descent, and ends
    after two failures in a row, a step that gains less than _PROGRESS, or near its bound."""
    trials = []
    x = _params(basis)
    active = (problem.scale != 0) & ~_close(J, basis, dmp, problem, lo)
    grad = _gradient(dmp, problem, x, W, L, active)
    inv_h = _steepest(grad)
    fails = np.zeros(len(x), dtype=int)
    for step in range(done + 1, done + STEPS + 1):
        if not active.any():
            break
        direction = _feasible(-np.einsum("dpq,dq->dp", inv_h, grad), x, floor)
        x_new, J_new, W_new, L_new, moved = _line_search(
            dmp, problem, x, J, direction, active, floor
        )
        failed = active & ~moved
        active &= ~(failed & (fails > 0))
        fails = np.where(failed, fails + 1, 0)
        inv_h = np.where(failed[:, None, None], _steepest(grad), inv_h)
        if not moved.any():
            continue
        small = moved & (J - J_new < _PROGRESS * J)  # converged: this step is its last
        before, J, W, x_old, x = J.sum(), J_new, W_new, x, x_new
        L = np.where(moved[:, None], L_new, L)
        g_new = _gradient(dmp, problem, x, W, L, moved)
        inv_h = _bfgs(inv_h, x - x_old, g_new - grad, moved)
        grad = np.where(moved[:, None], g_new, grad)
        basis = _basis(x)
        trials.append(BasisTrial(step, basis, float(before), float(J.sum()), True))
        active &= ~small & ~_close(J, basis, dmp, problem, lo)
    return basis, trials


def _phi(dmp: DMP, basis: Basis, opt: Optimum) -> np.ndarray:
    """φ (1, D, N+1) of the optimum's weights: the 'elites' whose forcing Algorithm 2 fits."""
    return policy_phi(Space.of(dmp, basis, dual=False), opt.w)


def _close(J: np.ndarray, basis: Basis, dmp: DMP, problem, lo: np.ndarray) -> np.ndarray:
    """Joints whose J* (J, per joint) without the basis term is within GAP_TOL of their bound."""
    rows_sq = Space.of(dmp, basis, dual=False).rows_sq[:, : dmp.n_steps]
    basis_term = problem.cost.weight("basis") * rows_sq.sum(axis=-1)  # as `optimum` prices it
    return J - basis_term <= (1 + GAP_TOL) * lo


def _line_search(dmp, problem, x, J, direction, active, floor):
    """Each active joint tries x + α·direction for α in _SHRINK until its J* decreases (the
    joints still trying solved together per α). Returns x, J*, w*, the constraints' multipliers
    and which joints moved."""
    moved = np.zeros(len(x), dtype=bool)
    x, J, W, L = x.copy(), J.copy(), None, None
    for alpha in _SHRINK:
        trying = active & ~moved
        if not trying.any():
            break
        cand = _clip(x[trying] + alpha * direction[trying], floor)
        opt = optimum(dmp, _basis(cand), _joints(problem, trying))
        ok = opt.per_joint < J[trying]
        idx = np.flatnonzero(trying)[ok]
        x[idx], J[idx] = cand[ok], opt.per_joint[ok]
        if W is None:
            W = np.zeros((len(x), opt.w.shape[1]))
            L = np.zeros((len(x), _lam(opt).shape[1]))
        W[idx], L[idx] = opt.w[ok], _lam(opt)[ok]
        moved[idx] = True
    return x, J, W, L, moved


def _gradient(dmp, problem, x, w: np.ndarray, lam: np.ndarray, which) -> np.ndarray:
    """∂J*/∂x (D, 2Γ) of the joints `which` (0 elsewhere) by central differences of J(x, w*)
    (+ λ*ᵀ times the constraints' residuals where the cost has constraints: the envelope
    theorem on the Lagrangian): the bases x ± δ e_j, stacked as 2 × 2Γ copies of those joints,
    one rollout each.

    Central, not forward: at fixed w the via term makes J(x, w) strongly curved in x (a forward
    difference of step 1e-6 was off by a factor of 3 on SCARA's two vias).
    """
    grad = np.zeros_like(x)
    if not which.any():
        return grad
    n_par = x.shape[1]
    step = _FD * np.eye(n_par)[:, None, :]  # (2Γ, 1, 2Γ): parameter j moved in row j
    xs = x[which][None]
    held = lam[which] if lam.shape[1] else None
    stack = np.concatenate([xs + step, xs - step])
    costs = _costs_at(dmp, _joints(problem, which), stack, w[which], held)
    grad[which] = ((costs[:n_par] - costs[n_par:]) / (2 * _FD)).T
    return grad


def _costs_at(dmp, problem, stack: np.ndarray, w: np.ndarray, lam) -> np.ndarray:
    """The cost per joint of the weights w (D, P) on each basis of `stack` (C, D, 2Γ), (C, D),
    with λ (D, R) times the constraints' residuals (the Lagrangian, whose derivative in the basis
    is J*'s where the cost has constraints: the envelope theorem)."""
    c, d, _ = stack.shape
    basis, wide = _basis(stack.reshape(c * d, -1)), _wide(problem, c)
    space = Space.of(dmp, basis, dual=False)
    # evaluate's rollout, priced here per joint (evaluate sums over the joints)
    phi = policy_phi(space, np.tile(w, (c, 1)))
    sig = alts.integrated(dmp, space, wide, phi)
    terms = wide.cost.step_costs(sig, wide.targets)
    out = sum(v[0].sum(axis=-1) for v in terms.values())
    if lam is not None:
        held = wide.cost.constraint_rows(dmp.n_steps, wide.targets)
        t = sig.trajectories
        rollout = Rollouts(phi, t["q"], t["qd"], t["qdd"], t["f"], None, {})
        r = np.concatenate(
            [_held(affine_of(rollout, [h], dmp.dt), h) for h in held], axis=1
        )  # (C·D, R)
        out = out + np.einsum("dr,dr->d", np.tile(lam, (c, 1)), r)
    return out.reshape(c, d)


def _held(affine: dict, h) -> np.ndarray:
    """The constraint residual h of one rollout (affine signals of K = 1), (D, S)."""
    (x,) = affine.values()
    target = 0.0 if h.target is None else np.asarray(h.target).T
    return h.scale * (x[..., 0] - target)


def _each(dmp, problem, bases: list[Basis]):
    """J* per joint (C, D), w* (C, D, P) and the multipliers (C, D, R) of each of C bases, in
    one stacked solve."""
    c, d = len(bases), len(problem.x0)
    stacked = Basis(
        np.concatenate([b.centers for b in bases]), np.concatenate([b.widths for b in bases])
    )
    opt = optimum(dmp, stacked, _wide(problem, c))
    lam = _lam(opt)
    return opt.per_joint.reshape(c, d), opt.w.reshape(c, d, -1), lam.reshape(c, d, -1)


def _lam(opt: Optimum) -> np.ndarray:
    """The constraints' multipliers (D, R) of an optimum; (D, 0) without constraints."""
    if opt.multipliers is None:
        return np.zeros((len(opt.w), 0))
    return opt.multipliers


def _wide(problem: Problem, c: int) -> Problem:
    """The problem with its joints repeated c times (for c bases stacked along the joints)."""
    tg = problem.targets
    return Problem(
        np.tile(problem.x0, c),
        Targets(
            np.tile(tg.goal, c),
            tg.via_index,
            np.tile(tg.via_q, (1, c)),
            None if tg.limits is None else tg.limits.tiled(c),
        ),
        np.tile(problem.scale, c),
        problem.cost,
        None if problem.drive is None else np.tile(problem.drive, (c, 1)),
    )


def _joints(problem: Problem, keep: np.ndarray) -> Problem:
    """The problem of the joints `keep` (a mask) alone: joints do not interact."""
    tg = problem.targets
    return Problem(
        problem.x0[keep],
        Targets(
            tg.goal[keep],
            tg.via_index,
            tg.via_q[:, keep],
            None if tg.limits is None else tg.limits.of(keep),
        ),
        problem.scale[keep],
        problem.cost,
        None if problem.drive is None else problem.drive[keep],
    )


def _compressed(shape: tuple[int, int], end: float) -> Basis:
    """Uniform kernels on [0, end]: Γ centres evenly spaced, widths half their spacing."""
    n_joints, n_k = shape
    c = np.linspace(0.0, end, n_k)
    return Basis(np.tile(c, (n_joints, 1)), np.full(shape, end * uniform_width(n_k)))


def _pick(bases: list[Basis], which: np.ndarray) -> Basis:
    """Per joint d, the kernels of bases[which[d]]."""
    rows = np.arange(len(which))
    return Basis(
        np.stack([b.centers for b in bases])[which, rows],
        np.stack([b.widths for b in bases])[which, rows],
    )


def _mix(a: Basis, b: Basis, take_b: np.ndarray) -> Basis:
    """Per joint, b's kernels where take_b, else a's."""
    pick = take_b[:, None]
    return Basis(np.where(pick, b.centers, a.centers), np.where(pick, b.widths, a.widths))


def _steepest(grad: np.ndarray) -> np.ndarray:
    """Inverse Hessians (D, P, P) that make −H g a step of length _FIRST."""
    size = _FIRST / np.maximum(np.linalg.norm(grad, axis=1), 1e-300)
    return np.eye(grad.shape[1]) * size[:, None, None]


def _bfgs(inv_h: np.ndarray, s: np.ndarray, y: np.ndarray, moved: np.ndarray) -> np.ndarray:
    """The BFGS update of each moved joint's inverse Hessian, skipped where sᵀy ≤ 0."""
    sy = np.einsum("dp,dp->d", s, y)
    ok = moved & (sy > 1e-12 * np.linalg.norm(s, axis=1) * np.linalg.norm(y, axis=1))
    rho = np.where(ok, 1.0 / np.where(ok, sy, 1.0), 0.0)
    v = np.eye(s.shape[1]) - rho[:, None, None] * np.einsum("dp,dq->dpq", s, y)
    new = np.einsum("dpq,dqr,dsr->dps", v, inv_h, v)
    new = new + rho[:, None, None] * np.einsum("dp,dq->dpq", s, s)
    return np.where(ok[:, None, None], new, inv_h)


def _feasible(direction: np.ndarray, x: np.ndarray, floor: float) -> np.ndarray:
    """The direction without its components that leave the bounds where x sits on one."""
    lower, upper = _limits(x.shape[1], floor)
    out = (x <= lower + 1e-12) & (direction < 0) | (x >= upper - 1e-12) & (direction > 0)
    return np.where(out, 0.0, direction)


def _limits(n_par: int, floor: float) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of (c, log σ): centres in [0, 1], widths in [floor, 1] (Algorithm 2's)."""
    n_k = n_par // 2
    lower = np.concatenate([np.zeros(n_k), np.full(n_k, np.log(floor))])
    return lower, np.concatenate([np.ones(n_k), np.zeros(n_k)])


def _clip(x: np.ndarray, floor: float) -> np.ndarray:
    lower, upper = _limits(x.shape[1], floor)
    return np.clip(x, lower, upper)


def _params(basis: Basis) -> np.ndarray:
    """x = (c, log σ) per joint, (D, 2Γ): the search's coordinates."""
    return np.concatenate([basis.centers, np.log(basis.widths)], axis=1)


def _basis(x: np.ndarray) -> Basis:
    n_k = x.shape[1] // 2
    return Basis(x[:, :n_k].copy(), np.exp(x[:, n_k:]))


def _sorted(basis: Basis) -> Basis:
    """The kernels of each joint in the order of their centres."""
    order = np.argsort(basis.centers, axis=1, kind="stable")
    return Basis(
        np.take_along_axis(basis.centers, order, 1), np.take_along_axis(basis.widths, order, 1)
    )
