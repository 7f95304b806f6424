"""The exact optimum of eq. (31) on a fixed basis: the project's own cost, optimality, PI²,
the any-trajectory bound and closed forms."""

import numpy as np
import pytest

from alts_pin.core import alts
from alts_pin.core.basis import Basis
from alts_pin.core.config import Config
from alts_pin.core.cost import eq31
from alts_pin.core.dmp import DMP, demo_derivatives, fit_weights, minimum_jerk, target_forcing
from alts_pin.core.learner import Space, policy_phi
from alts_pin.core.optimum import optimum
from alts_pin.core.problem import Problem, Rollouts, Signals, Targets
from alts_pin.paper import reference as ref

TERMS = ("acceleration", "forcing", "via", "terminal", "basis")  # eq. (31)
EQ31 = Config.from_options("eq31")  # the paper's formulation and cost

X0 = np.array([0.0, 0.2, 0.0])
G = np.array([0.7068, 1.17964, 0.0])  # joint 3 starts where it ends: scale 0, no forcing
ONE_VIA = (np.array([150]), np.array([[0.3, 0.6435, 0.0]]))
TWO_VIAS = (np.array([115, 160]), np.array([[0.25, 0.6, 0.0], [0.45, 0.8, 0.0]]))
CASES = [("ilwr", ONE_VIA), ("lwr", ONE_VIA), ("ilwr", TWO_VIAS), ("lwr", TWO_VIAS)]
IDS = ["ilwr-1via", "lwr-1via", "ilwr-2vias", "lwr-2vias"]


def _case(kind, vias, n_kernels=6, x0=X0, g=G):
    dmp = DMP(kind, 5.0, 0.01, 5.0, 1.25)
    problem = Problem(x0, Targets(g, *vias), g - x0)
    return dmp, dmp.initial_basis(len(x0), n_kernels), problem


def _rollouts(dmp, basis, problem, ws):
    """The project's rollouts (cost included) of a batch of weights (K, D, P)."""
    space = Space.of(dmp, basis, dual=False)
    phi = np.concatenate([policy_phi(space, w) for w in ws])
    return alts.evaluate(dmp, space, problem, phi)


def _lfd(dmp, basis, problem):
    demo = minimum_jerk(problem.x0, problem.goal, dmp.t, dmp.duration)
    f = target_forcing(dmp, demo, *demo_derivatives(demo, dmp.dt), problem.goal)
    return fit_weights(dmp.rows(basis), f, problem.scale, 1e-8)


@pytest.mark.parametrize(("kind", "vias"), CASES, ids=IDS)
def test_total_is_the_projects_own_cost_at_w_star(kind, vias):
    dmp, basis, problem = _case(kind, vias)
    opt = optimum(dmp, basis, problem)
    ev = _rollouts(dmp, basis, problem, opt.w[None])
    assert opt.w.shape == (3, 12 if kind == "ilwr" else 6)
    assert opt.total == pytest.approx(float(ev.total[0]), rel=1e-9)
    assert set(opt.terms) == set(TERMS)
    for k in TERMS:
        assert opt.terms[k] == pytest.approx(float(ev.terms[k][0]), rel=1e-9, abs=1e-9 * opt.total)
    assert opt.per_joint.sum() == pytest.approx(opt.total, rel=1e-12)
    want_err = np.abs(ev.q[0][:, vias[0]] - vias[1].T).max()
    assert opt.via_error == pytest.approx(want_err, rel=1e-6, abs=1e-12)


@pytest.mark.parametrize(("kind", "vias"), CASES, ids=IDS)
def test_no_perturbation_of_w_star_lowers_the_cost(kind, vias):
    dmp, basis, problem = _case(kind, vias)
    opt = optimum(dmp, basis, problem)
    rng = np.random.default_rng(1)
    size = np.abs(opt.w).max(axis=-1, keepdims=True)  # per joint
    for rel in (1e-6, 1e-4, 1e-2, 1.0):
        ws = opt.w + rel * size * rng.standard_normal((15, *opt.w.shape))
        J = _rollouts(dmp, basis, problem, ws).total
        # even the smallest raises J by ~1e-10 of itself, far above rounding (~1e-15)
        assert np.all(J > opt.total), (rel, (J - opt.total).min())


@pytest.mark.parametrize(
    ("kind", "dual"), [("ilwr", True), ("ilwr", False), ("lwr", False)], ids=str
)
def test_no_pi2_run_beats_the_optimum_of_its_basis(kind, dual):
    dmp, basis, problem = _case(kind, ONE_VIA)
    w0 = _lfd(dmp, basis, problem)
    out = alts.learn(dmp, problem, basis, w0, Config(updates=30), np.random.default_rng(0), dual)
    opt = optimum(dmp, basis, problem)
    assert out.final.total[0] < out.initial.total[0]  # PI² did learn something
    assert opt.total <= float(out.final.total[0])
    assert opt.total <= float(out.initial.total[0])


@pytest.mark.parametrize(("kind", "vias"), CASES, ids=IDS)
def test_the_optimum_is_above_the_any_trajectory_bound(kind, vias):
    dmp, basis, problem = _case(kind, vias)
    opt = optimum(dmp, basis, problem)
    bound = ref.soft_optimum(X0, G, vias[0], vias[1], dmp.n_steps, dmp.dt, forcing=dmp)
    assert opt.total - opt.terms["basis"] >= bound.cost * (1 - 1e-9)


def _quadratic(J, n_par, t=1.0):
    """Coefficients of J(w) = wᵀA w + bᵀw + c from evaluations at 0, ±t e_i, t (e_i + e_j)."""
    c = J(np.zeros(n_par))
    e = np.eye(n_par) * t
    plus, minus = np.array([J(v) for v in e]), np.array([J(-v) for v in e])
    diag = (plus + minus - 2 * c) / (2 * t * t)
    b = (plus - minus) / (2 * t)
    A = np.diag(diag)
    for i in range(n_par):
        for j in range(i + 1, n_par):
            A[i, j] = A[j, i] = (J(e[i] + e[j]) - c - plus[i] - plus[j] + 2 * c) / (2 * t * t)
    return A, b, c


@pytest.mark.parametrize("kind", ["lwr", "ilwr"])
def test_one_kernel_equals_the_closed_form(kind):
    # one joint, one kernel: γ ≡ 1, so the row is s (LWR, P = 1) or h·[s, 1] (iLWR, P = 2)
    x0, g = np.array([0.1]), np.array([0.9])
    dmp, basis, problem = _case(kind, (np.array([150]), np.array([[0.7]])), 1, x0, g)
    opt = optimum(dmp, basis, problem)

    def J(w):
        return float(_rollouts(dmp, basis, problem, w[None, None]).total[0])

    A, b, c = _quadratic(J, opt.w.shape[1], t=100.0)
    w_star = -0.5 * np.linalg.solve(A, b)  # ∇J = 2 A w + b = 0
    J_star = c - 0.25 * b @ np.linalg.solve(A, b)
    np.testing.assert_allclose(opt.w[0], w_star, rtol=1e-9)
    assert opt.total == pytest.approx(J_star, rel=1e-9)


def test_a_joint_with_scale_zero_gets_no_weights_and_only_its_basis_term():
    dmp, basis, problem = _case("ilwr", ONE_VIA)
    opt = optimum(dmp, basis, problem)
    assert np.all(opt.w[2] == 0.0) and np.all(opt.w[:2] != 0.0)
    space = Space.of(dmp, basis, dual=False)
    basis_term = 0.1 * space.rows_sq[2, : dmp.n_steps].sum()
    assert opt.per_joint[2] == pytest.approx(basis_term, rel=1e-12)


def test_the_map_follows_the_forcing_form_of_evaluate(monkeypatch):
    # another forcing form (one h factor more, as before the fix of issue 10 item 4) in
    # alts.evaluate: the optimum is that one's
    def double_h(dmp, space, problem, phi):
        f = dmp.h * phi * problem.scale[:, None]
        q, qd, qdd = dmp.integrate(problem.x0, problem.goal, f)
        sig = Signals(dmp.n_steps, dmp.dt, trajectories=dict(q=q, qd=qd, qdd=qdd, f=f))
        sig.rows_sq = space.rows_sq
        terms = eq31().step_costs(sig, problem.targets)
        return Rollouts(
            phi,
            q,
            qd,
            qdd,
            f,
            sum(v.sum(-2) for v in terms.values()),
            {k: v.sum(axis=(-2, -1)) for k, v in terms.items()},
        )

    dmp, basis, problem = _case("ilwr", ONE_VIA)
    before = optimum(dmp, basis, problem)
    monkeypatch.setattr(alts, "evaluate", double_h)
    after = optimum(dmp, basis, problem)
    assert after.total != pytest.approx(before.total, rel=1e-6)
    assert after.total == pytest.approx(
        float(_rollouts(dmp, basis, problem, after.w[None]).total[0]), rel=1e-9
    )


def test_a_rank_deficient_basis_gives_the_minimum_norm_weights():
    # two identical kernels: γ = ½ each, so their weights only act through their mean, and the
    # minimum-norm split gives each the weight of the single kernel
    dmp, _, problem = _case("lwr", ONE_VIA)
    twin = Basis(np.full((3, 2), 0.5), np.full((3, 2), 0.3))
    one = Basis(np.full((3, 1), 0.5), np.full((3, 1), 0.3))
    a, b = optimum(dmp, twin, problem), optimum(dmp, one, problem)
    np.testing.assert_allclose(a.w[:, 0], a.w[:, 1], rtol=1e-8)
    np.testing.assert_allclose(a.w, b.w[:, [0, 0]], rtol=1e-8)
    assert a.total - a.terms["basis"] == pytest.approx(b.total - b.terms["basis"], rel=1e-9)


def test_the_scara_paper_task_through_the_library():
    from alts_pin import paper_task
    from alts_pin.planner import make_dmp

    task = paper_task("scara", via=1.5)
    config = EQ31
    dmp = make_dmp("ilwr", task, config)
    x0, g = np.asarray(task.start, float), np.asarray(task.goal, float)
    vq = np.array([v.q for v in task.vias]).reshape(-1, len(g))
    problem = Problem(x0, Targets(g, np.array(task.via_steps), vq), g - x0)
    basis = dmp.initial_basis(len(g), config.basis)
    opt = optimum(dmp, basis, problem)
    ev = _rollouts(dmp, basis, problem, opt.w[None])
    assert opt.total == pytest.approx(float(ev.total[0]), rel=1e-9)
    bound = ref.soft_for_task(task, forcing=dmp).cost
    assert bound * (1 - 1e-9) <= opt.total - opt.terms["basis"] <= 1.01 * bound
    assert opt.via_error < 1e-3
    lfd = _rollouts(dmp, basis, problem, _lfd(dmp, basis, problem)[None])
    assert opt.total < float(lfd.total[0])


# ---- an independent solver, from docs/algorithm.md's equations alone (§1–§5) --------------------
def _doc_rows(task, n_kernels: int = 10):
    """t, s, h and B̄ (N+1, 2Γ) of the uniform iLWR basis: §1's phase and gating, §3's rows."""
    n = round(task.duration / task.dt)
    t = np.arange(n + 1) * task.dt
    tau, rho, alpha_h = task.duration, 0.75, 20.0
    s = np.minimum(t / (rho * tau), 1.0)
    h = 1.0 / (1.0 + np.exp(alpha_h * (t - rho * tau)))
    c = np.linspace(0.0, 1.0, n_kernels)
    sigma = 0.5 / (n_kernels - 1)
    psi = np.exp(-((s[:, None] - c) ** 2) / (2 * sigma**2))
    gamma = psi / psi.sum(axis=1, keepdims=True)
    return t, s, h, np.concatenate([gamma * s[:, None], gamma], axis=1)


def _euler(x0, g, f, dt, tau_x, alpha_x=25.0):
    """§2's semi-implicit Euler from rest, for K forcings f (K, N+1) from x0 (K,) towards g (K,):
    x, ẋ, ẍ (K, N+1), ẍ_N evaluated at the last state."""
    beta_x = alpha_x / 4
    n = f.shape[-1] - 1
    x, v, a = np.zeros_like(f), np.zeros_like(f), np.zeros_like(f)
    x[:, 0] = x0
    for i in range(n + 1):
        a[:, i] = (alpha_x * (beta_x * (g - x[:, i]) - tau_x * v[:, i]) + f[:, i]) / tau_x**2
        if i < n:
            v[:, i + 1] = v[:, i] + dt * a[:, i]
            x[:, i + 1] = x[:, i] + dt * v[:, i + 1]
    return x, v, a


def _independent_optimum(task, gating: int) -> tuple[float, np.ndarray]:
    """min_w of eq. (31) without its basis term (§5), f = h^gating · B̄ w · (g − x0), by
    np.linalg.lstsq per joint on |b + M w|²; returns its total and w* (D, 2Γ)."""
    t, _, h, bar = _doc_rows(task)
    n, dt, tau_x = len(t) - 1, task.dt, task.duration / 4  # §1: τ_x = T/4
    vias = [(round(v.t / dt), np.asarray(v.q)) for v in task.vias]
    total, ws = 0.0, []
    for d in range(task.n_joints):
        x0, g = task.start[d], task.goal[d]
        if g == x0:  # (g − x0) scaling: no forcing, nothing to choose
            ws.append(np.zeros(bar.shape[1]))
            continue
        # column 0: the free response from x0 towards g; column p: the response to unit w_p
        # (the system is linear: x(x0, g, f) = x(x0, g, 0) + x(0, 0, f))
        f = np.vstack([np.zeros(len(t)), (h**gating)[None] * bar.T * (g - x0)])
        start, goal = np.zeros(len(f)), np.zeros(len(f))
        start[0], goal[0] = x0, g
        x, v, a = _euler(start, goal, f, dt, tau_x)
        target = np.zeros(len(f))  # a target subtracts from the free column only
        rows = [np.sqrt(0.5 * 1e3) * a[:, :n].T, np.sqrt(0.5) * f[:, :n].T]
        for m, q in vias:
            target[0] = q[d]
            rows.append(np.sqrt(1e10) * (x[:, m] - target)[None])
        target[0] = g
        rows += [np.sqrt(1e3) * v[:, n][None], np.sqrt(1e3) * (x[:, n] - target)[None]]
        A = np.vstack(rows)
        b, M = A[:, 0], A[:, 1:]
        norm = np.linalg.norm(M, axis=0)
        w = np.linalg.lstsq(M / norm, -b, rcond=None)[0] / norm
        total += float(((b + M @ w) ** 2).sum())
        ws.append(w)
    return total, np.array(ws)


def _gating_of_evaluate(task, dmp, basis, problem) -> int:
    """How many gating factors `alts.evaluate` applies: its f against h^k · B̄ w · (g − x0)."""
    _, _, h, bar = _doc_rows(task)
    w = np.random.default_rng(0).standard_normal((task.n_joints, bar.shape[1]))
    f = _rollouts(dmp, basis, problem, w[None]).f[0]
    scale = np.asarray(task.goal) - np.asarray(task.start)
    for k in (1, 2):
        if np.allclose(f, (h**k)[None] * (w @ bar.T) * scale[:, None], rtol=1e-9, atol=1e-12):
            return k
    raise AssertionError("alts.evaluate's forcing is neither h·B̄·w·(g−x0) nor h²·B̄·w·(g−x0)")


@pytest.mark.parametrize("robot", ["scara", "planar10", "ur5"])
def test_an_independent_solver_from_the_docs_agrees(robot):
    from alts_pin import paper_task
    from alts_pin.planner import make_dmp

    task = paper_task(robot, via=1.5)
    config = EQ31
    dmp = make_dmp("ilwr", task, config)
    x0, g = np.asarray(task.start, float), np.asarray(task.goal, float)
    vq = np.array([v.q for v in task.vias]).reshape(-1, len(g))
    problem = Problem(x0, Targets(g, np.array(task.via_steps), vq), g - x0)
    basis = dmp.initial_basis(len(g), config.basis)
    gating = _gating_of_evaluate(task, dmp, basis, problem)  # 2 before issue 10's fix, then 1
    want, w = _independent_optimum(task, gating)
    opt = optimum(dmp, basis, problem)
    assert opt.total - opt.terms["basis"] == pytest.approx(want, rel=1e-6)
    moving = g != x0
    np.testing.assert_allclose(opt.w[moving], w[moving], rtol=1e-4, atol=1e-4 * np.abs(w).max())
