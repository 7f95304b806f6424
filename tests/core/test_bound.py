"""The any-trajectory bound: the banded solve is a dense least-squares solve, per joint, and
nothing on the transformation system's trajectories goes below it."""

import numpy as np
import pytest

from alts_pin.core import alts
from alts_pin.core import bound as bound_mod
from alts_pin.core.bound import bound, second_differences, soft_minimum, trajectory_terms
from alts_pin.core.cost import CostWeights, Targets
from alts_pin.core.dmp import DMP, demo_derivatives, target_forcing
from alts_pin.core.optimum import optimum

X0 = np.array([0.0, 0.2, 0.0])
G = np.array([0.7068, 1.17964, 0.0])
TARGETS = Targets(G, np.array([115, 160]), np.array([[0.25, 0.6, 0.1], [0.45, 0.8, -0.1]]))


def _dmp(kind="ilwr"):
    return DMP(kind, 5.0, 0.01, 5.0, 1.25)


WEIGHTS = CostWeights()


def _cost(dmp, q, weights=WEIGHTS):
    """Eq. (31) without the basis term of positions q (D, N+1) from rest, written out here."""
    n = q.shape[1] - 1
    qd, qdd = demo_derivatives(q, dmp.dt)
    f = target_forcing(dmp, q, qd, qdd, TARGETS.goal)
    via = sum(
        ((q[:, m] - v) ** 2).sum() for m, v in zip(TARGETS.via_index, TARGETS.via_q, strict=True)
    )
    terminal = (qd[:, n] ** 2).sum() + ((q[:, n] - TARGETS.goal) ** 2).sum()
    return (
        0.5 * weights.acceleration * (qdd[:, :n] ** 2).sum()
        + 0.5 * (f[:, :n] ** 2).sum()
        + weights.via * via
        + weights.terminal * terminal
    )


def test_it_is_the_minimum_of_eq_31_over_trajectories():
    dmp = _dmp()
    b = soft_minimum(X0, TARGETS, dmp.n_steps, dmp.dt, WEIGHTS, dmp)
    assert b.total == pytest.approx(_cost(dmp, b.q), rel=1e-12)
    assert b.per_joint.sum() == pytest.approx(b.total, rel=1e-12)
    np.testing.assert_array_equal(b.q[:, 0], X0)
    rng = np.random.default_rng(0)
    n = dmp.n_steps
    for _ in range(3):
        e = np.zeros_like(b.q)
        e[:, 1:] = rng.standard_normal((3, n))
        plus, minus = _cost(dmp, b.q + 1e-4 * e), _cost(dmp, b.q - 1e-4 * e)
        assert plus > b.total and minus > b.total
        assert abs(plus - minus) <= 1e-9 * (plus + minus)  # no slope in any direction


def test_the_banded_solve_is_a_dense_lstsq():
    dmp = _dmp()
    b = soft_minimum(X0, TARGETS, dmp.n_steps, dmp.dt, WEIGHTS, dmp)
    a, rhs = bound_mod._rows(X0, TARGETS, dmp.n_steps, dmp.dt, WEIGHTS, dmp)
    a = a.toarray()
    rhs = rhs - a[:, :1] * X0[None]
    scale = np.linalg.norm(a[:, 1:], axis=0)
    x = np.linalg.lstsq(a[:, 1:] / scale, rhs, rcond=None)[0] / scale[:, None]
    np.testing.assert_allclose(b.q[:, 1:], x.T, rtol=0, atol=1e-10)
    dense = ((a[:, 1:] @ x - rhs) ** 2).sum()
    assert b.total == pytest.approx(dense, rel=1e-12)


def test_without_a_dmp_it_bounds_the_trajectory_terms_alone():
    dmp = _dmp()
    soft = soft_minimum(X0, TARGETS, dmp.n_steps, dmp.dt)
    assert set(soft.terms) == {"acceleration", "via", "terminal"}
    assert soft.terms == trajectory_terms(soft.q, dmp.dt, TARGETS, CostWeights())
    full = bound(dmp, alts.Problem(X0, TARGETS, G - X0))
    traj = sum(full.terms[k] for k in ("acceleration", "via", "terminal"))
    assert soft.total <= traj and soft.total < full.total


def test_second_differences_are_the_integrators():
    a = second_differences(4, 0.5)
    x = np.array([1.0, 2.0, 4.0, 7.0, 11.0])
    _, qdd = demo_derivatives(x[None], 0.5)
    np.testing.assert_allclose(a @ x, qdd[0, :4], rtol=1e-12)


@pytest.mark.parametrize("kind", ["ilwr", "lwr"])
@pytest.mark.parametrize("n_kernels", [2, 6, 15])
def test_no_basis_beats_it(kind, n_kernels):
    dmp = _dmp(kind)
    problem = alts.Problem(X0, TARGETS, G - X0)
    b = bound(dmp, problem)
    basis = dmp.initial_basis(3, n_kernels)
    opt = optimum(dmp, basis, problem)
    assert opt.total - opt.terms["basis"] >= b.total * (1 - 1e-12)
    # per joint too (the joints separate); joint 3 (g = x0) cannot be forced, its bound can
    rows_sq = alts.Space.of(dmp, basis, dual=False).rows_sq[:, : dmp.n_steps]
    w_part = opt.per_joint - problem.weights.basis * rows_sq.sum(axis=-1)
    assert np.all(w_part >= b.per_joint * (1 - 1e-12))
