import numpy as np

from alts_pin.core.basis import (
    Basis,
    dominant_kernel,
    ilwr_rows,
    lwr_rows,
    normalized_kernels,
    uniform,
)


def _random_basis(rng, d=3, k=7):
    return Basis(rng.uniform(-0.2, 1.2, (d, k)), rng.uniform(0.002, 0.3, (d, k)))


def test_normalized_kernels_sum_to_one_even_for_narrow_far_kernels():
    rng = np.random.default_rng(1)
    s = np.linspace(0, 1, 501)
    for _ in range(20):
        gamma = normalized_kernels(s, _random_basis(rng))
        assert np.isfinite(gamma).all() and gamma.min() >= 0
        np.testing.assert_allclose(gamma.sum(axis=-1), 1.0, atol=1e-12)


def test_ilwr_rows_are_gamma_s_then_gamma():
    s = np.linspace(0, 1, 11)
    b = uniform(2, 4)
    rows = ilwr_rows(s, b)
    gamma = normalized_kernels(s, b)
    assert rows.shape == (2, 11, 8)
    np.testing.assert_array_equal(rows[..., 4:], gamma)
    np.testing.assert_allclose(rows[..., :4], gamma * s[None, :, None])
    # an affine local model A s + B: rows @ [A, B] = Σ γ_i (A_i s + B_i), eq. (4)
    a, bb = np.arange(4.0), np.ones(4)
    np.testing.assert_allclose(rows[0] @ np.r_[a, bb], (gamma[0] * (s[:, None] * a + bb)).sum(-1))


def test_lwr_rows_vanish_with_the_phase():
    s = np.array([0.0, 0.5, 1.0])
    rows = lwr_rows(s, uniform(1, 5))
    np.testing.assert_allclose(rows[0].sum(-1), s)


def test_dominant_kernel_is_the_most_active():
    rng = np.random.default_rng(2)
    s = np.linspace(0, 1, 101)
    b = _random_basis(rng)
    np.testing.assert_array_equal(dominant_kernel(s, b), normalized_kernels(s, b).argmax(-1))


def test_uniform_basis_spreads_equal_kernels_over_the_phase():
    b = uniform(3, 5)
    np.testing.assert_allclose(b.centers[0], [0, 0.25, 0.5, 0.75, 1.0])
    assert np.all(b.widths == b.widths[0, 0]) and b.widths[0, 0] == 0.125
