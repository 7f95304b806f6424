import dataclasses

import numpy as np
import pytest

from alts_pin.core import alts, learner, pi2
from alts_pin.core.basis import Basis, uniform_width
from alts_pin.core.config import Config
from alts_pin.core.cost import eq31
from alts_pin.core.dmp import DMP, demo_derivatives, fit_weights, minimum_jerk, target_forcing
from alts_pin.core.learner import Space, policy_phi
from alts_pin.core.problem import Problem, Signals, Targets
from alts_pin.errors import ConfigError

X0 = np.array([0.0, 0.0, 0.0])
G = np.array([0.7068, 1.17964, 0.0])  # the SCARA goal: q3 does not move


def _setup(n_kernels=8):
    dmp = DMP("ilwr", 5.0, 0.01, 5.0, 1.25)
    problem = Problem(X0, Targets(G, np.array([150]), np.array([[0.0, 0.6435, 0.0]])), G - X0)
    basis = dmp.initial_basis(3, n_kernels)
    demo = minimum_jerk(X0, G, dmp.t, 5.0)
    w = fit_weights(
        dmp.rows(basis),
        target_forcing(dmp, demo, *demo_derivatives(demo, 0.01), G),
        problem.scale,
        1e-8,
    )
    return dmp, problem, basis, w


def _learn(method_learning="none", seed=0, **opts):
    dmp, problem, basis, w = _setup()
    cfg = Config.from_options("paper", **{"updates": 60, **opts})  # Algorithm 1 as the paper
    return alts.learn(
        dmp, problem, basis, w, cfg, np.random.default_rng(seed), True, method_learning
    )


def test_pi2_lowers_the_cost_of_a_simple_task():
    out = _learn(updates=150)
    j0, j = float(out.initial.total[0]), float(out.final.total[0])
    assert j < 0.1 * j0
    assert np.abs(out.final.q[0][:, 150] - [0.0, 0.6435, 0.0]).max() < 0.02


def test_plain_pi2_lowers_the_cost_too():
    dmp, problem, basis, w = _setup()
    cfg = Config.from_options("eq31", updates=60)
    out = alts.learn(dmp, problem, basis, w, cfg, np.random.default_rng(0), False)
    assert float(out.final.total[0]) < 0.05 * float(out.initial.total[0])


def test_same_seed_same_result_other_seed_other_result():
    a, b, c = _learn("gmm", 3), _learn("gmm", 3), _learn("gmm", 4)
    np.testing.assert_array_equal(a.final.q, b.final.q)
    np.testing.assert_array_equal(a.w, b.w)
    assert a.history == b.history
    assert not np.array_equal(a.final.q, c.final.q)


def test_a_rejected_basis_leaves_the_policy_unchanged(monkeypatch):
    useless = lambda dmp, problem, basis, phi, config, rng: Basis(  # noqa: E731
        np.zeros_like(basis.centers), np.full_like(basis.widths, 0.01)
    )
    monkeypatch.setattr(alts, "learn_basis", useless)
    tried = _learn("gmm", 5, updates=120)
    plain = _learn("none", 5, updates=120)
    events = [h.basis_event for h in tried.history if h.basis_event]
    assert events and set(events) == {"reverted"}
    assert all(b.cost_after > b.cost_before for b in tried.bases)
    np.testing.assert_array_equal(tried.w, plain.w)  # every update after a revert is as if
    np.testing.assert_array_equal(tried.final.q, plain.final.q)  # no basis had been tried


def test_kept_bases_never_raise_the_cost_and_all_are_recorded():
    out = _learn("gmm", 1, updates=120)
    assert out.bases, "the stall trigger never fired"
    for b in out.bases:
        assert (b.cost_after <= b.cost_before) == b.kept
    kept = [b for b in out.bases if b.kept]
    if kept:
        np.testing.assert_allclose(out.basis.centers, kept[-1].basis.centers)


def test_restart_control_keeps_the_basis():
    _, _, basis, _ = _setup()
    out = _learn("restart", 2, updates=120)
    assert any(h.basis_event for h in out.history)
    np.testing.assert_array_equal(out.basis.centers, basis.centers)


def test_basis_learning_puts_kernels_where_the_forcing_bends():
    dmp, problem, basis, _ = _setup(n_kernels=6)
    rng = np.random.default_rng(0)
    s = dmp.s
    # forcing shape with a sharp bump around s = 0.4 on joint 1; flat elsewhere
    shape = 200 * np.exp(-0.5 * ((s - 0.4) / 0.03) ** 2)
    phi = np.broadcast_to(shape, (4, 3, len(s))) + rng.normal(0, 1, (4, 3, len(s)))
    new = alts.learn_basis(dmp, problem, basis, phi, Config(basis=6), rng)
    c, w = new.centers[1], new.widths[1]
    assert np.all(np.diff(c) >= 0) and c.min() >= 0 and c.max() <= 1
    assert np.all(w >= Config().width_floor * uniform_width(6))
    near = np.abs(c - 0.4) < 0.1
    assert near.sum() >= 2  # the bump attracts more than its share (6 kernels over [0, 1])
    np.testing.assert_array_equal(new.centers[2], basis.centers[2])  # q3: g = x0, unchanged


def test_config_rejects_unknown_and_bad_options():
    with pytest.raises(ConfigError, match="did you mean 'rollouts'"):
        Config.from_options(rolouts=5)
    with pytest.raises(ConfigError, match=r"updates must be in \[1, 100000\]"):
        Config(updates=0)
    with pytest.raises(ConfigError, match="whole number"):
        Config(basis=2.5)
    with pytest.raises(ConfigError, match="reuse"):
        Config(rollouts=4, reuse=4)
    with pytest.raises(ConfigError, match="finite"):
        Config(noise=float("nan"))


@pytest.mark.parametrize("learning", ["none", "restart", "gmm"])
def test_every_method_spends_the_same_rollout_budget(learning):
    out = _learn(learning, 0, updates=120)
    cfg = Config(updates=120)
    assert out.rollouts == cfg.rollouts + 119 * (cfg.rollouts - cfg.reuse)
    assert out.history[-1].rollouts == out.rollouts


def test_reused_rollouts_are_repriced_exactly_on_a_new_basis():
    dmp, problem, basis, w = _setup()
    # a basis weight other than eq. (31)'s: the re-pricing must use the problem's own weights
    problem = dataclasses.replace(problem, cost=eq31(basis=7.0))
    old = Space.of(dmp, basis, True)
    new_basis = Basis(basis.centers * 0.9, basis.widths * 0.7)
    new = Space.of(dmp, new_basis, True)
    phi = policy_phi(old, w) + np.random.default_rng(0).normal(0, 5, (4, 3, 501))
    pool = learner.Pool(phi, alts.evaluate(dmp, old, problem, phi).step)
    moved = pool.rebased(old, new, problem.cost.weight("basis"))
    fresh = alts.evaluate(dmp, new, problem, phi)
    np.testing.assert_allclose(moved.step, fresh.step, rtol=1e-12)
    np.testing.assert_allclose(moved.total, fresh.total, rtol=1e-12)


@pytest.mark.parametrize("dual", [True, False], ids=["pi2-dp", "pi2"])
def test_the_linear_response_prices_rollouts_as_a_full_rollout_does(dual):
    # the learner's rollouts are an affine map of w and ε: per step, what evaluate computes
    dmp, problem, basis, w = _setup()
    problem = dataclasses.replace(
        problem, targets=Targets(G, np.array([120, 150]), np.array([[0.1, 0.6, 0.0]] * 2))
    )
    space = Space.of(dmp, basis, dual)
    resp = alts.Response.of(dmp, space, problem, dmp.transient())
    gw, x, J = resp.policy(space, w)
    ref = alts.evaluate(dmp, space, problem, policy_phi(space, w))
    np.testing.assert_allclose(gw, policy_phi(space, w)[0], rtol=1e-13, atol=1e-12)
    assert J == pytest.approx(float(ref.total[0]), rel=1e-12)
    eps = np.random.default_rng(1).normal(0, 30, (4, 3, space.n_explore))
    phi = gw[None] + pi2.perturbation(space.rows, eps, space.dominant, space.coef)
    full = alts.evaluate(dmp, space, problem, phi)
    np.testing.assert_allclose(resp.noisy(phi, x, eps), full.step, rtol=1e-9, atol=1e-9)
    # per joint (the episodic learner's credit): each joint's own terms, summed over steps
    sig = Signals(
        dmp.n_steps, dmp.dt, rows_sq=space.rows_sq,
        trajectories={"q": full.q, "qd": full.qd, "qdd": full.qdd, "f": full.f},
    )  # fmt: skip
    per_joint = sum(v.sum(axis=-1) for v in problem.cost.step_costs(sig, problem.targets).values())
    np.testing.assert_allclose(resp.joints(phi, x, eps), per_joint, rtol=1e-9, atol=1e-9)


def test_basis_learning_sees_at_most_the_documented_number_of_points(monkeypatch):
    dmp, problem, basis, w = _setup()
    seen = []
    real = alts._project
    monkeypatch.setattr(
        alts, "_project", lambda pts, n_k, rng: seen.append(pts.shape[:2]) or real(pts, n_k, rng)
    )
    phi = policy_phi(Space.of(dmp, basis, True), w).repeat(6, axis=0)
    alts.learn_basis(dmp, problem, basis, phi, Config(), np.random.default_rng(0))
    assert seen == [(2, seen[0][1])], seen  # one batch of the 2 joints with forcing
    assert alts._POINTS // 2 < seen[0][1] <= alts._POINTS, seen


# --- the forcing a rollout applies: docs/algorithm.md §2, gated once (issue 10, item 4) -------
def _documented_forcing(dmp, basis, w, scale):
    """f_t = h_t · B̄_t w · (g − x0), written from the phase, gating and kernels themselves."""
    from alts_pin.core.basis import ilwr_rows
    from alts_pin.core.phase import gating, linear_phase

    s = linear_phase(dmp.t, dmp.tau, dmp.rho)
    h = gating(dmp.t, dmp.tau, dmp.rho, dmp.alpha_h)
    bar = ilwr_rows(s, basis)  # B̄ = [γ s, γ], (D, N+1, 2Γ)
    return h[None, :] * np.einsum("dtp,dp->dt", bar, w) * scale[:, None]


def test_a_rollout_applies_the_documented_forcing():
    dmp, problem, _, _ = _setup()
    rng = np.random.default_rng(11)
    basis = Basis(np.sort(rng.uniform(0, 1, (3, 8)), axis=1), rng.uniform(0.04, 0.2, (3, 8)))
    w = rng.normal(0, 50, (3, 16))
    want = _documented_forcing(dmp, basis, w, problem.scale)
    space = Space.of(dmp, basis, True)
    got = alts.evaluate(dmp, space, problem, policy_phi(space, w))
    np.testing.assert_allclose(got.f[0], want, rtol=1e-12, atol=1e-12 * np.abs(want).max())
    q, _, _ = dmp.integrate(problem.x0, problem.goal, want)
    np.testing.assert_allclose(got.q[0], q, rtol=0, atol=1e-12)
    # the learner's own rollouts (`Response`) price that same forcing
    resp = alts.Response.of(dmp, space, problem, dmp.transient())
    gw, _, J = resp.policy(space, w)
    np.testing.assert_allclose(dmp.forcing(gw, problem.scale), want, rtol=1e-12, atol=1e-9)
    assert J == pytest.approx(float(got.total[0]), rel=1e-12)
    assert np.abs(want[:, 360:390]).max() > 1.0  # the check reaches where the gating acts


def test_lfd_then_a_rollout_reproduces_a_demonstration_that_moves_through_rho_tau():
    dmp, problem, _, _ = _setup()
    rng = np.random.default_rng(12)
    basis = Basis(np.sort(rng.uniform(0, 1, (3, 8)), axis=1), rng.uniform(0.05, 0.2, (3, 8)))
    # a representable demonstration: the documented forcing of some weights, from x0 to g
    w_true = rng.normal(0, 60, (3, 16))
    demo, demo_qd, _ = dmp.integrate(
        problem.x0, problem.goal, _documented_forcing(dmp, basis, w_true, problem.scale)
    )
    around = (dmp.t > 0.9 * dmp.rho * dmp.tau) & (dmp.t < 1.1 * dmp.rho * dmp.tau)
    assert np.abs(demo_qd[:2, around]).min() > 1e-2  # still moving through ϱτ, where h = ½
    v, a = demo_derivatives(demo, dmp.dt)
    w = fit_weights(dmp.rows(basis), target_forcing(dmp, demo, v, a, G), problem.scale, 1e-12)
    space = Space.of(dmp, basis, True)
    q = alts.evaluate(dmp, space, problem, policy_phi(space, w)).q[0]
    assert np.abs(q - demo).max() < 1e-6
    # the doubly gated forcing (h² B̄ w) misses it by far: the check tells the two apart
    f_twice = dmp.h * dmp.forcing(policy_phi(space, w)[0], problem.scale)
    q_twice = dmp.integrate(problem.x0, problem.goal, f_twice)[0]
    assert np.abs(q_twice - demo).max() > 1e-3
