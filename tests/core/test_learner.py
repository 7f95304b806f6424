"""The learner of the default profile: adapted exploration (PI²-CMA), episodic per-joint PI^BB
updates, the best policy as the answer, the ALTS basis race, the rollout budget."""

import numpy as np
import pytest
from test_alts import _setup

from alts_pin.core import alts, explore, learner, optimum, pi2
from alts_pin.core.basis import Basis
from alts_pin.core.config import LEGACY, PROFILES, Config
from alts_pin.core.learner import Space, policy_phi
from alts_pin.core.problem import Signals
from alts_pin.errors import ConfigError


def _run(learning="none", seed=0, **opts):
    dmp, problem, basis, w = _setup()
    cfg = Config.from_options("eq31", **{"updates": 200, **opts})  # issue 11's learner
    return alts.learn(dmp, problem, basis, w, cfg, np.random.default_rng(seed), True, learning)


# ---- exploration ----------------------------------------------------------------------------
def test_isotropic_samples_have_the_asked_covariance_and_still_joints_never_move():
    sigma = np.array([2.0, 0.5, 0.0])
    ex = explore.Exploration.isotropic(sigma, 4)
    eps = ex.sample(np.random.default_rng(0), 40_000)
    assert eps.shape == (40_000, 3, 4)
    cov = np.einsum("kdm,kdn->dmn", eps, eps) / len(eps)
    np.testing.assert_allclose(cov[:2], sigma[:2, None, None] ** 2 * np.eye(4), atol=0.05 * 4)
    assert not eps[:, 2].any()


def test_adaptation_is_the_pi2_cma_mix_and_keeps_its_covariance_in_the_samples():
    rng = np.random.default_rng(1)
    ex = explore.Exploration.isotropic(np.array([1.0, 3.0]), 3)
    eps = rng.normal(size=(10, 2, 3)) * [[[2.0, 0.1, 1.0]]]
    P = pi2.probabilities(rng.random((10, 2)), 10.0)
    new = ex.adapted(eps, P, 0.2, 1e-6, 10.0)
    for d in range(2):  # Σ ← 0.8 Σ + 0.2 Σ_k P_k ε_k ε_kᵀ, written out per rollout
        target = sum(P[k, d] * np.outer(eps[k, d], eps[k, d]) for k in range(10))
        np.testing.assert_allclose(new.cov[d], 0.8 * ex.cov[d] + 0.2 * target, rtol=1e-12)
    np.testing.assert_allclose(new.factor @ new.factor.transpose(0, 2, 1), new.cov, rtol=1e-12)
    draws = new.sample(rng, 60_000)
    emp = np.einsum("kdm,kdn->dmn", draws, draws) / len(draws)
    np.testing.assert_allclose(emp, new.cov, rtol=0.05, atol=0.05 * new.cov.max())


def test_eigenvalues_are_clipped_to_the_floor_and_the_cap():
    ex = explore.Exploration.isotropic(np.array([1.0]), 2)
    huge = np.array([[[100.0, 0.0]]])  # one rollout far out along the first axis
    P = np.ones((1, 1))
    for _ in range(explore.CLIP_EVERY):
        ex = ex.adapted(huge, P, 0.5, 1e-3, 10.0)
    vals = np.linalg.eigvalsh(ex.cov[0])
    assert ex.age == 0 and vals.max() == pytest.approx(10.0) and vals.min() == pytest.approx(1e-3)


def test_a_new_basis_explores_at_the_level_the_old_one_reached():
    ex = explore.Exploration.isotropic(np.array([2.0]), 4)
    shrunk = explore.Exploration(ex.cov / 9, ex.factor / 3, ex.base)
    other = shrunk.rescaled(np.array([5.0]), 6)
    np.testing.assert_allclose(other.cov[0], (5.0 / 3) ** 2 * np.eye(6))


# ---- the episodic update ---------------------------------------------------------------------
def test_the_pibb_update_is_the_probability_weighted_mean_of_the_samples_per_joint():
    dmp, problem, basis, w = _setup()
    cfg = Config.from_options("eq31")
    space = learner.Space.of(dmp, basis, dual=False)
    resp = alts.Response.of(dmp, space, problem, dmp.transient())
    b = learner.Branch.start(space, resp, w, cfg)
    after, n_new = learner.step(b, cfg, np.random.default_rng(3), 1.0)
    eps = b.explore.sample(np.random.default_rng(3), cfg.rollouts)  # the same draws
    phi = policy_phi(space, w) + pi2.perturbation(space.rows, eps, explore_t=space.explore_t)
    full = alts.evaluate(dmp, space, problem, phi)
    # each joint's whole-rollout cost, from full rollouts, gives that joint's probabilities
    P = pi2.probabilities(_joint_costs(full, space, problem), cfg.eliteness)
    assert n_new == cfg.rollouts
    np.testing.assert_allclose(after.w, w + np.einsum("kd,kdp->dp", P, eps), rtol=1e-9, atol=1e-9)
    assert not np.allclose(after.explore.cov, b.explore.cov)  # adapted


def _joint_costs(full, space, problem) -> np.ndarray:
    """Each rollout's cost per joint (K, D), from full rollouts."""
    sig = Signals(
        full.q.shape[-1] - 1, 0.01, rows_sq=space.rows_sq,
        trajectories={"q": full.q, "qd": full.qd, "qdd": full.qdd, "f": full.f},
    )  # fmt: skip
    terms = problem.cost.step_costs(sig, problem.targets)
    return sum(v.sum(axis=-1) for v in terms.values())


def test_the_learner_never_asks_for_the_optimum(monkeypatch):
    def forbidden(*a, **k):
        raise AssertionError("a PI² method must stay model-free")

    monkeypatch.setattr(optimum, "optimum", forbidden)
    monkeypatch.setattr(optimum, "unit_rollouts", forbidden)
    out = _run("gmm", updates=80, patience=5)
    assert out.final.total[0] < out.initial.total[0]


# ---- the answer and the budget ---------------------------------------------------------------
def test_the_answer_is_the_best_noiseless_policy_seen():
    out = _run()
    costs = [h.cost for h in out.history]
    assert costs == sorted(costs, reverse=True)  # the answer's cost never rises
    assert float(out.final.total[0]) == pytest.approx(costs[-1], rel=1e-9)
    assert 0 < out.best_update <= len(out.history)
    last = _run(best=False)  # the last policy instead: never better than the best seen
    assert float(last.final.total[0]) >= float(out.final.total[0]) * (1 - 1e-9)
    assert last.best_update is None


@pytest.mark.parametrize("learning", ["none", "restart", "gmm"])
def test_no_method_spends_more_than_the_rollout_budget(learning):
    cfg = Config.from_options("eq31", updates=200)
    out = _run(learning, patience=5)
    budget = cfg.rollouts + (cfg.updates - 1) * (cfg.rollouts - cfg.reuse)
    assert out.rollouts <= budget and out.history[-1].rollouts == out.rollouts
    if learning == "none":
        assert out.rollouts == budget and len(out.history) == cfg.updates
    else:  # every race ran: a fresh branch's first update draws all K rollouts
        assert out.bases and out.rollouts > budget - 10 * len(out.bases)


def test_a_useless_basis_loses_its_race_and_the_learning_goes_on(monkeypatch):
    useless = lambda dmp, problem, basis, phi, config, rng: Basis(  # noqa: E731
        np.zeros_like(basis.centers), np.full_like(basis.widths, 0.01)
    )
    monkeypatch.setattr(alts, "learn_basis", useless)
    tried, plain = _run("gmm", 5, patience=5), _run("none", 5)
    assert tried.bases and not any(b.kept for b in tried.bases)
    assert all(b.cost_after > b.cost_before for b in tried.bases)  # after the race, not the refit
    np.testing.assert_array_equal(tried.basis.centers, plain.basis.centers)
    assert float(tried.final.total[0]) < 1.1 * float(plain.final.total[0])


def test_the_default_learner_comes_close_to_the_optimum_where_the_paper_protocol_does_not():
    dmp, problem, basis, _ = _setup()
    j_star = optimum.optimum(dmp, basis, problem).total
    ours = float(_run(updates=500).final.total[0]) / j_star - 1
    paper = float(_run(updates=500, **PROFILES["paper"]).final.total[0]) / j_star - 1
    assert ours < 0.1 and paper > 2 * ours, (ours, paper)


@pytest.mark.parametrize("dual", [True, False], ids=["pi2-dp", "pi2"])
def test_the_paper_learner_adapts_its_own_exploration_too(dual):
    dmp, problem, basis, w = _setup()
    cfg = Config.from_options("paper", updates=100, adapt=0.05, anneal=1.0)
    out = alts.learn(dmp, problem, basis, w, cfg, np.random.default_rng(0), dual)
    fixed = alts.learn(dmp, problem, basis, w, Config.from_options("paper", updates=100,
                       anneal=1.0), np.random.default_rng(0), dual)  # fmt: skip
    assert float(out.final.total[0]) < 0.2 * float(out.initial.total[0])
    assert not np.array_equal(out.w, fixed.w)


# ---- profiles -------------------------------------------------------------------------------
def test_profiles_set_options_that_explicit_options_override():
    paper = Config.from_options("paper")
    assert (paper.learner, paper.adapt, paper.anneal, paper.best, paper.race) == (
        "pi2",
        0.0,
        0.01,
        False,
        0,
    )
    assert Config.from_options("paper", anneal=0.5).anneal == 0.5
    assert Config.from_options("default") == Config()
    assert all(getattr(paper, k) == v for k, v in LEGACY.items())
    with pytest.raises(ConfigError, match="known: default, eq31, paper"):
        Config.from_options("nope")
    with pytest.raises(ConfigError, match="learner must be one of"):
        Config(learner="cma")
    assert Config.parse("learner", " pi2 ") == "pi2"


# ---- the default formulation: constraints held by every rollout, shaped exploration ----------
def _smooth():
    """The default formulation of _setup's task: ramp gating, goal system, exact via and rest."""
    from test_alts import X0, G

    from alts_pin.core.cost import of_weights
    from alts_pin.core.dmp import DMP
    from alts_pin.core.problem import Problem

    dmp = DMP(
        "ilwr", 5.0, 0.01, 5.0, 1.25, rho=1.0, gating_kind="ramp", hold=0.02, ramp=0.03,
        goal_system="min-jerk",
    )  # fmt: skip
    _, old, _, w = _setup()
    cost = of_weights({"acceleration": 1e3, "basis": 0.1}, exact={"via", "terminal"})
    problem = Problem(X0, old.targets, np.ones(3), cost, dmp.goal_forcing(X0, G))
    return dmp, problem, dmp.initial_basis(3, 8), w


def test_every_rollout_of_the_default_learner_meets_the_via_and_ends_at_rest():
    dmp, problem, basis, w = _smooth()
    space = Space.of(dmp, basis, dual=False)
    resp = alts.Response.of(dmp, space, problem, dmp.transient(), shaped=True)
    w = resp.project(w)
    eps = np.random.default_rng(0).normal(0, 50, (6, 3, resp.n_explore))
    theta = w[None] + resp.lift(eps)
    full = alts.evaluate(dmp, space, problem, np.einsum("dtp,kdp->kdt", space.rows, theta))
    tg = problem.targets
    assert np.abs(full.q[:, :, 150] - tg.via_q[0]).max() < 1e-9
    assert (
        np.abs(full.q[:, :, -1] - tg.goal).max() < 1e-9 and np.abs(full.qd[:, :, -1]).max() < 1e-9
    )
    assert np.abs(full.q[:, :, 150] - full.q[0, :, 150]).max() < 1e-9  # ε moved them, yet
    assert np.abs(full.q[:, :, 100] - full.q[0, :, 100]).max() > 1e-3  # ... elsewhere it did
    np.testing.assert_allclose(resp.coords(resp.lift(eps)), eps, rtol=1e-9, atol=1e-9)


def test_the_default_learner_reaches_the_optimum_of_the_smooth_cost():
    dmp, problem, basis, w = _smooth()
    out = alts.learn(dmp, problem, basis, w, Config(updates=300), np.random.default_rng(1), False)
    opt = optimum.optimum(dmp, basis, problem)
    assert float(out.final.total[0]) / opt.total - 1 < 1e-2  # 1.5e-3 measured
    unshaped = alts.learn(
        dmp, problem, basis, w, Config(updates=300, shape=False), np.random.default_rng(1), False
    )
    assert float(unshaped.final.total[0]) / opt.total - 1 > 0.1  # what the shape brings: 0.27
