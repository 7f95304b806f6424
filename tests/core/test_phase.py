import numpy as np

from alts_pin.core.phase import exponential_phase, gating, linear_phase, time_grid


def test_grid_has_n_plus_one_points():
    t = time_grid(5.0, 0.01)
    assert len(t) == 501 and t[-1] == 5.0 and np.allclose(np.diff(t), 0.01)


def test_linear_phase_is_proportional_to_time_then_holds_at_one():
    t = time_grid(5.0, 0.01)
    s = linear_phase(t, tau=5.0, rho=0.75)
    moving = t <= 3.75
    np.testing.assert_allclose(s[moving], t[moving] / 3.75, rtol=0, atol=1e-15)
    assert np.all(s[~moving] == 1.0)
    # the paper's Fig. 8 mapping: 1.15 s is phase 0.3067, 1.60 s is 0.4267
    assert abs(linear_phase(np.array([1.15]), 5.0, 0.75)[0] - 0.3067) < 1e-4
    assert abs(linear_phase(np.array([1.60]), 5.0, 0.75)[0] - 0.4267) < 1e-4


def test_gating_is_one_then_half_at_rho_tau_then_zero():
    t = time_grid(5.0, 0.01)
    h = gating(t, tau=5.0, rho=0.75, alpha_h=20.0)
    assert np.all(np.diff(h) <= 0) and np.all(np.diff(h[300:450]) < 0)
    assert h[0] >= 1 - 1e-12 and abs(h[375] - 0.5) < 1e-12 and h[-1] < 1e-10


def test_exponential_phase_solves_its_ode():
    t = time_grid(5.0, 0.001)
    s = exponential_phase(t, tau=5.0, alpha_s=25 / 3)
    assert s[0] == 1.0 and np.all(np.diff(s) < 0)
    ds = np.gradient(s, t)
    np.testing.assert_allclose(5.0 * ds[1:-1], -(25 / 3) * s[1:-1], rtol=1e-5)
