import numpy as np
import pytest

from alts_pin.core.basis import Basis
from alts_pin.core.dmp import (
    DMP,
    demo_derivatives,
    fit_weights,
    minimum_jerk,
    target_forcing,
)

X0 = np.array([0.0, 0.2, -0.3])
G = np.array([0.7068, 1.17964, 0.4])


def _dmp(kind="ilwr"):
    return DMP(kind, duration=5.0, dt=0.01, tau=5.0, tau_x=1.25)


def _reference(dmp, x0, g, f):
    """Semi-implicit Euler written out step by step."""
    q, qd, qdd = (np.zeros(f.shape) for _ in range(3))
    x, v = np.broadcast_to(x0, f.shape[:-1]).astype(float), np.zeros(f.shape[:-1])
    q[..., 0] = x
    for i in range(f.shape[-1]):
        a = (dmp.alpha_x * (dmp.beta_x * (g - x) - dmp.tau_x * v) + f[..., i]) / dmp.tau_x**2
        qdd[..., i] = a
        if i + 1 < f.shape[-1]:
            v = v + dmp.dt * a
            x = x + dmp.dt * v
            q[..., i + 1], qd[..., i + 1] = x, v
    return q, qd, qdd


def test_filter_integration_equals_the_step_by_step_euler():
    dmp = _dmp()
    f = np.random.default_rng(0).normal(0, 80, (4, 3, 501))
    for got, want in zip(dmp.integrate(X0, G, f), _reference(dmp, X0, G, f), strict=True):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9 * max(1, np.abs(want).max()))


@pytest.mark.parametrize("kind", ["ilwr", "lwr"])
def test_zero_weights_converge_to_the_goal(kind):
    dmp = _dmp(kind)
    rows = dmp.rows(dmp.initial_basis(3, 10))
    phi = np.einsum("dtp,dp->dt", rows, np.zeros((3, rows.shape[-1])))
    q, qd, _ = dmp.integrate(X0, G, dmp.h * phi * (G - X0)[:, None])
    assert q[:, 0].tolist() == X0.tolist()
    assert np.abs(q[:, -1] - G).max() <= 1e-3 and np.abs(qd[:, -1]).max() <= 1e-2


def test_target_forcing_inverts_the_integrator():
    dmp = _dmp()
    f = np.random.default_rng(3).normal(0, 50, (3, 501))
    q, qd, qdd = dmp.integrate(X0, G, f)
    np.testing.assert_allclose(target_forcing(dmp, q, qd, qdd, G)[:, :-1], f[:, :-1], atol=1e-7)
    v, a = demo_derivatives(q, dmp.dt)
    np.testing.assert_allclose(v, qd, atol=1e-12)
    np.testing.assert_allclose(a[:, :-1], qdd[:, :-1], atol=1e-9)


@pytest.mark.parametrize("kind", ["ilwr", "lwr"])
def test_lfd_reproduces_a_representable_demonstration(kind):
    dmp = _dmp(kind)
    rng = np.random.default_rng(4)
    basis = dmp.initial_basis(3, 8)
    if kind == "ilwr":  # a non-uniform basis, as after basis learning
        basis = Basis(np.sort(rng.uniform(0, 1, (3, 8)), axis=1), rng.uniform(0.04, 0.15, (3, 8)))
    rows = dmp.rows(basis)
    w_true = rng.normal(0, 60, (3, rows.shape[-1]))
    scale = G - X0
    demo, _, _ = dmp.integrate(X0, G, np.einsum("dtp,dp->dt", rows, w_true) * scale[:, None])
    v, a = demo_derivatives(demo, dmp.dt)
    w = fit_weights(rows, target_forcing(dmp, demo, v, a, G), scale, ridge=1e-10)
    q, _, _ = dmp.integrate(X0, G, np.einsum("dtp,dp->dt", rows, w) * scale[:, None])
    assert np.abs(q - demo).max() < 1e-3
    assert np.abs(demo - minimum_jerk(X0, G, dmp.t, 5.0)).max() > 0.05  # not a trivial demo


def test_joint_without_motion_gets_zero_weights():
    dmp = _dmp()
    rows = dmp.rows(dmp.initial_basis(2, 5))
    w = fit_weights(rows, np.ones((2, 501)), np.array([0.0, 1.0]), 1e-8)
    assert np.all(w[0] == 0) and np.abs(w[1]).max() > 0


def test_minimum_jerk_starts_and_ends_at_rest():
    t = np.linspace(0, 5, 501)
    q = minimum_jerk(X0, G, t, 5.0)
    np.testing.assert_allclose(q[:, 0], X0)
    np.testing.assert_allclose(q[:, -1], G)
    v, _ = demo_derivatives(q, 0.01)
    assert np.abs(v[:, 1]).max() < 1e-4 and np.abs(v[:, -1]).max() < 1e-4
