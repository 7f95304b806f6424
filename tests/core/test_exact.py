"""Exact methods: w* without rollouts, and the basis search on J* (proposals, BFGS)."""

import numpy as np
import pytest

from alts_pin.core import exact
from alts_pin.core.basis import uniform_width
from alts_pin.core.bound import bound
from alts_pin.core.config import Config
from alts_pin.core.cost import of_weights
from alts_pin.core.dmp import DMP
from alts_pin.core.optimum import optimum
from alts_pin.core.problem import Problem, Targets

X0 = np.array([0.0, 0.2, 0.0])
G = np.array([0.7068, 1.17964, 0.0])  # joint 3 starts where it ends: scale 0, no forcing
TWO_VIAS = (np.array([115, 160]), np.array([[0.5, 0.2, 0.0], [0.2, 0.8, 0.0]]))


def _case(n_kernels=4, vias=TWO_VIAS):
    dmp = DMP("ilwr", 5.0, 0.01, 5.0, 1.25)
    return dmp, Problem(X0, Targets(G, *vias), G - X0), dmp.initial_basis(3, n_kernels)


def _smooth_case(n_kernels=4, vias=TWO_VIAS):
    """The default formulation: ramp gating, a minimum-jerk goal system, exact vias and rest."""
    dmp = DMP(
        "ilwr", 5.0, 0.01, 5.0, 1.25, rho=1.0, gating_kind="ramp", hold=0.02, ramp=0.03,
        goal_system="min-jerk",
    )  # fmt: skip
    cost = of_weights({"acceleration": 1e3, "basis": 0.1}, exact={"via", "terminal"})
    problem = Problem(X0, Targets(G, *vias), np.ones(3), cost, dmp.goal_forcing(X0, G))
    return dmp, problem, dmp.initial_basis(3, n_kernels)


def test_without_basis_learning_w_is_the_optimum_and_no_rollout_is_spent():
    dmp, problem, basis = _case(10)
    w0 = np.zeros((3, 20))
    out = exact.solve(dmp, problem, basis, w0, Config(), np.random.default_rng(0))
    opt = optimum(dmp, basis, problem)
    np.testing.assert_array_equal(out.w, opt.w)
    assert out.basis is basis and out.rollouts == 0 and out.history == [] and out.bases == []
    assert float(out.final.total[0]) == pytest.approx(opt.total, rel=1e-9)
    assert float(out.initial.total[0]) > opt.total  # the initial policy is w0's
    with pytest.raises(ValueError, match="restart"):
        exact.solve(dmp, problem, basis, w0, Config(), np.random.default_rng(0), "restart")


@pytest.mark.parametrize("case", [_case, _smooth_case], ids=["eq31", "constrained"])
def test_the_envelope_gradient_is_the_gradient_of_j_star(case):
    dmp, problem, basis = case(4)
    x = exact._params(basis)
    x[:, :4] = [0.05, 0.3, 0.5, 0.8]  # inside the bounds: central differences are fair
    opt = optimum(dmp, exact._basis(x), problem)
    w, lam = opt.w, exact._lam(opt)
    grad = exact._gradient(dmp, problem, x, w, lam, np.ones(3, dtype=bool))
    part = exact._gradient(dmp, problem, x, w, lam, np.array([False, True, False]))
    np.testing.assert_array_equal(part[1], grad[1])  # joints do not interact
    assert np.all(part[[0, 2]] == 0.0)
    h = 1e-5
    for j in (0, 2, 5, 7):
        e = np.zeros_like(x)
        e[:, j] = h
        up = optimum(dmp, exact._basis(x + e), problem).per_joint
        down = optimum(dmp, exact._basis(x - e), problem).per_joint
        # joint 3 carries no forcing: its J* is its basis term alone, whose slope this is too
        np.testing.assert_allclose(grad[:, j], (up - down) / (2 * h), rtol=1e-4)


def test_the_search_lowers_j_star_joint_by_joint_and_keeps_the_bounds():
    dmp, problem, basis = _case(4)
    config = Config()
    start = optimum(dmp, basis, problem)
    found, trials = exact.search_basis(dmp, problem, basis, config, np.random.default_rng(0))
    end = optimum(dmp, found, problem)
    assert np.all(end.per_joint[:2] < start.per_joint[:2])
    np.testing.assert_array_equal(found.centers[2], basis.centers[2])  # no forcing: untouched
    lo = bound(dmp, problem).total
    gap = lambda o: (o.total - o.terms["basis"]) / lo - 1  # noqa: E731
    assert gap(start) > 0.02 and gap(end) < 0.4 * gap(start), (gap(start), gap(end))
    floor = config.width_floor * uniform_width(4)
    assert np.all((found.centers >= 0) & (found.centers <= 1))
    assert np.all((found.widths >= floor * (1 - 1e-12)) & (found.widths <= 1))
    assert np.all(np.diff(found.centers, axis=1) >= 0)  # kernels sorted by centre
    # the trials: the GMM proposal, the compressed uniform ones, then every step that helped
    assert [t.update for t in trials] == list(range(1, len(trials) + 1))
    assert all(t.kept and t.cost_after < t.cost_before for t in trials[2:])
    costs = [t.cost_after for t in trials[2:]]
    assert costs == sorted(costs, reverse=True)
    assert end.total <= min(costs, default=np.inf) * (1 + 1e-9)


def test_the_search_is_seeded_and_never_worse_than_the_uniform_basis():
    for n_kernels, vias in ((10, TWO_VIAS), (6, (np.array([150]), np.array([[0.3, 0.64, 0.0]])))):
        dmp, problem, basis = _case(n_kernels, vias)
        a, _ = exact.search_basis(dmp, problem, basis, Config(), np.random.default_rng(3))
        b, _ = exact.search_basis(dmp, problem, basis, Config(), np.random.default_rng(3))
        np.testing.assert_array_equal(a.centers, b.centers)
        np.testing.assert_array_equal(a.widths, b.widths)
        ja, j0 = optimum(dmp, a, problem).per_joint, optimum(dmp, basis, problem).per_joint
        assert np.all(ja <= j0 * (1 + 1e-12))  # (a sorted basis rounds differently)


def test_near_the_bound_there_is_nothing_to_search():
    # Γ = 10 on one via: the uniform basis is within 0.1 % of any DMP trajectory, so the
    # search stops at the proposals
    dmp, problem, basis = _case(10, (np.array([150]), np.array([[0.3, 0.64, 0.0]])))
    lo = bound(dmp, problem).total
    start = optimum(dmp, basis, problem)
    assert (start.total - start.terms["basis"]) / lo - 1 < exact.GAP_TOL
    _, trials = exact.search_basis(dmp, problem, basis, Config(), np.random.default_rng(0))
    assert len(trials) == 2
