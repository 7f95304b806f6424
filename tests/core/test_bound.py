"""The bounds over every trajectory: the banded solve is a dense least-squares solve, per joint,
nothing on the transformation system's trajectories goes below it, and the rest-to-rest
minimum-acceleration bound is the dense elimination solve of the same problem."""

import numpy as np
import pytest

from alts_pin.core.bound import bound, minimum, rest_to_rest, second_differences
from alts_pin.core.cost import Cost, eq31
from alts_pin.core.dmp import DMP, demo_derivatives, target_forcing
from alts_pin.core.learner import Space
from alts_pin.core.optimum import optimum
from alts_pin.core.problem import Problem, Targets
from alts_pin.core.terms import Acceleration, Jerk, Terminal, Via

X0 = np.array([0.0, 0.2, 0.0])
G = np.array([0.7068, 1.17964, 0.0])
TARGETS = Targets(G, np.array([115, 160]), np.array([[0.25, 0.6, 0.1], [0.45, 0.8, -0.1]]))


def _dmp(kind="ilwr"):
    return DMP(kind, 5.0, 0.01, 5.0, 1.25)


def _cost(dmp, q):
    """Eq. (31) without the basis term of positions q (D, N+1) from rest, written out here."""
    n = q.shape[1] - 1
    qd, qdd = demo_derivatives(q, dmp.dt)
    f = target_forcing(dmp, q, qd, qdd, TARGETS.goal)
    via = sum(
        ((q[:, m] - v) ** 2).sum() for m, v in zip(TARGETS.via_index, TARGETS.via_q, strict=True)
    )
    terminal = (qd[:, n] ** 2).sum() + ((q[:, n] - TARGETS.goal) ** 2).sum()
    return (
        0.5 * 1e3 * (qdd[:, :n] ** 2).sum()
        + 0.5 * (f[:, :n] ** 2).sum()
        + 1e10 * via
        + 1e3 * (terminal)
    )


def test_it_is_the_minimum_of_eq_31_over_trajectories():
    dmp = _dmp()
    b = minimum(X0, TARGETS, dmp.n_steps, dmp.dt, eq31(), dmp)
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


def _dense_rows(dmp, n):
    """Eq. (31)'s trajectory and forcing rows over x_0 … x_N, written out densely here."""
    dt = dmp.dt
    acc = second_differences(n, dt)
    vel = np.zeros((n, n + 1))
    for i in range(1, n):
        vel[i, i], vel[i, i - 1] = 1 / dt, -1 / dt
    pos = np.eye(n, n + 1)
    forcing = dmp.tau_x**2 * acc + dmp.alpha_x * dmp.tau_x * vel + dmp.alpha_x * dmp.beta_x * pos
    rows = [np.sqrt(500) * acc, np.sqrt(0.5) * forcing]
    rhs = [np.zeros((n, 3)), np.sqrt(0.5) * dmp.alpha_x * dmp.beta_x * np.tile(G, (n, 1))]
    for m, v in zip(TARGETS.via_index, TARGETS.via_q, strict=True):
        rows.append(1e5 * np.eye(1, n + 1, m))
        rhs.append(1e5 * v[None])
    end_v = np.zeros((1, n + 1))
    end_v[0, n - 1], end_v[0, n] = -1 / dt, 1 / dt
    rows += [np.sqrt(1e3) * end_v, np.sqrt(1e3) * np.eye(1, n + 1, n)]
    rhs += [np.zeros((1, 3)), np.sqrt(1e3) * G[None]]
    return np.vstack(rows), np.vstack(rhs)


def test_the_banded_solve_is_a_dense_lstsq():
    dmp = _dmp()
    b = minimum(X0, TARGETS, dmp.n_steps, dmp.dt, eq31(), dmp)
    a, rhs = _dense_rows(dmp, dmp.n_steps)
    rhs = rhs - a[:, :1] * X0[None]
    scale = np.linalg.norm(a[:, 1:], axis=0)
    x = np.linalg.lstsq(a[:, 1:] / scale, rhs, rcond=None)[0] / scale[:, None]
    np.testing.assert_allclose(b.q[:, 1:], x.T, rtol=0, atol=1e-10)
    dense = ((a[:, 1:] @ x - rhs) ** 2).sum()
    assert b.total == pytest.approx(dense, rel=1e-12)


def test_without_a_dmp_it_bounds_the_trajectory_terms_alone():
    dmp = _dmp()
    soft = minimum(X0, TARGETS, dmp.n_steps, dmp.dt, eq31())
    assert set(soft.terms) == {"acceleration", "via", "terminal"}
    full = bound(dmp, Problem(X0, TARGETS, G - X0))
    traj = sum(full.terms[k] for k in ("acceleration", "via", "terminal"))
    assert soft.total <= traj and soft.total < full.total


def test_second_differences_are_the_integrators():
    a = second_differences(4, 0.5)
    x = np.array([1.0, 2.0, 4.0, 7.0, 11.0])
    _, qdd = demo_derivatives(x[None], 0.5)
    np.testing.assert_allclose(a @ x, qdd[0, :4], rtol=1e-12)


def _eliminated(n, dt, fixed: dict[int, np.ndarray], rows_of):
    """min Σ (rows x)² with x fixed at some steps, by elimination and a dense lstsq (per joint)."""
    a = rows_of(n, dt)
    idx = np.array(sorted(fixed))
    val = np.vstack([fixed[i] for i in idx])
    free = np.setdiff1d(np.arange(n + 1), idx)
    x = np.empty((n + 1, val.shape[1]))
    x[idx] = val
    x[free] = np.linalg.lstsq(a[:, free], -a[:, idx] @ val, rcond=None)[0]
    return x


def test_rest_to_rest_is_the_exact_vias_minimum_acceleration_trajectory():
    n, dt = 500, 0.01
    b = rest_to_rest(X0, TARGETS, n, dt)
    fixed = {0: X0, n - 1: G, n: G}
    fixed |= {int(m): v for m, v in zip(TARGETS.via_index, TARGETS.via_q, strict=True)}
    x = _eliminated(n, dt, fixed, lambda n, dt: second_differences(n, dt) * dt**2)
    np.testing.assert_allclose(b.q, x.T, rtol=0, atol=1e-9)
    qdd = second_differences(n, dt) @ x
    assert b.terms["acceleration"] == pytest.approx((qdd**2).sum(), rel=1e-10)
    assert np.abs(b.qd[:, -1]).max() < 1e-9 and np.abs(b.q[:, -1] - G).max() < 1e-12
    for m, v in zip(TARGETS.via_index, TARGETS.via_q, strict=True):
        np.testing.assert_allclose(b.q[:, m], v, atol=1e-12)


def test_a_jerk_term_and_exact_vias_bound_the_same_problem_solved_densely():
    n, dt = 200, 0.02
    tg = Targets(G, np.array([60]), TARGETS.via_q[:1])
    cost = Cost((Acceleration(2.0), Jerk(2e-3), Via(1.0, exact=True), Terminal(1.0, exact=True)))
    b = minimum(X0, tg, n, dt, cost)

    def rows(n, dt):
        acc = second_differences(n, dt)
        prev = np.vstack([np.zeros((1, n + 1)), acc[:-1]])
        return np.vstack([acc, np.sqrt(1e-3) * (acc - prev) / dt]) * dt**2

    x = _eliminated(n, dt, {0: X0, 60: tg.via_q[0], n - 1: G, n: G}, rows)
    np.testing.assert_allclose(b.q, x.T, rtol=0, atol=1e-8)


@pytest.mark.parametrize("kind", ["ilwr", "lwr"])
@pytest.mark.parametrize("n_kernels", [2, 6, 15])
def test_no_basis_beats_it(kind, n_kernels):
    dmp = _dmp(kind)
    problem = Problem(X0, TARGETS, G - X0)
    b = bound(dmp, problem)
    basis = dmp.initial_basis(3, n_kernels)
    opt = optimum(dmp, basis, problem)
    assert opt.total - opt.terms["basis"] >= b.total * (1 - 1e-12)
    # per joint too (the joints separate); joint 3 (g = x0) cannot be forced, its bound can
    rows_sq = Space.of(dmp, basis, dual=False).rows_sq[:, : dmp.n_steps]
    w_part = opt.per_joint - problem.cost.weight("basis") * rows_sq.sum(axis=-1)
    assert np.all(w_part >= b.per_joint * (1 - 1e-12))
