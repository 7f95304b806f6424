import numpy as np

from alts_pin.core import pi2
from alts_pin.core.basis import Basis, dominant_kernel
from alts_pin.core.dmp import DMP

RNG = np.random.default_rng(7)
DMP_ = DMP("ilwr", 5.0, 0.01, 5.0, 1.25)
BASIS = Basis(np.sort(RNG.uniform(0, 1, (2, 6)), axis=1), RNG.uniform(0.05, 0.2, (2, 6)))
ROWS = DMP_.rows(BASIS)
DOM = dominant_kernel(DMP_.s, BASIS)


def test_dual_perturbation_moves_exactly_the_dominant_kernels_a_and_b_by_one_eps():
    eps = pi2.sample(np.random.default_rng(0), 3, np.array([1.0, 2.0]), 6)
    got = pi2.perturbation(ROWS, eps, DOM)
    n_k = 6
    for k in range(3):
        for d in range(2):
            for t in range(0, 501, 7):
                i = DOM[d, t]
                delta = np.zeros(2 * n_k)
                delta[i] = delta[i + n_k] = eps[k, d, i]  # A_i and B_i, the same ε
                assert np.isclose(got[k, d, t], ROWS[d, t] @ delta, rtol=1e-12, atol=1e-14)


def test_plain_perturbation_is_constant_weight_noise():
    eps = np.random.default_rng(1).normal(size=(4, 2, 12))
    got = pi2.perturbation(ROWS, eps)
    np.testing.assert_allclose(got[2, 1], ROWS[1] @ eps[2, 1])


def test_noise_sigma_gives_the_requested_rms_forcing_for_both_explorations():
    window = DMP_.transient()
    scale = np.array([0.7, -1.2])
    rng = np.random.default_rng(2)
    for dom, n in ((DOM, 6), (None, 12)):
        sigma = pi2.noise_sigma(pi2.exploration_gain(ROWS, dom), scale, window, 10.0)
        eps = pi2.sample(rng, 4000, sigma, n)
        df = pi2.perturbation(ROWS, eps, dom) * scale[None, :, None]
        rms = np.sqrt((df[:, :, window] ** 2).mean(axis=(0, 2)))
        np.testing.assert_allclose(rms, 10.0, rtol=0.05)
    gain2 = pi2.exploration_gain(ROWS, DOM)
    assert pi2.noise_sigma(gain2, np.array([0.0, 1.0]), window, 10.0)[0] == 0.0


def test_probabilities_are_a_softmax_that_favours_low_cost():
    S = np.array([[1.0, 5.0], [3.0, 5.0], [2.0, 9.0]])
    P = pi2.probabilities(S, 10.0)
    np.testing.assert_allclose(P.sum(axis=0), 1.0)
    assert P[0, 0] > P[2, 0] > P[1, 0]
    np.testing.assert_allclose(P, pi2.probabilities(3 * S + 100, 10.0))  # affine invariant
    np.testing.assert_allclose(
        P[:, 0], np.exp(-10 * np.array([0, 1, 0.5])) / np.exp(-10 * np.array([0, 1, 0.5])).sum()
    )


def test_cost_to_go_sums_the_future():
    c = np.array([[1.0, 2.0, 3.0]])
    np.testing.assert_array_equal(pi2.cost_to_go(c), [[6.0, 5.0, 3.0]])


def test_update_equals_eqs_16_to_20_written_with_explicit_projections():
    rng = np.random.default_rng(3)
    n = 40  # a short horizon keeps the loops below quick
    rows = ROWS[:, : n + 1] + 0.01  # strictly positive rows
    w = rng.normal(size=(2, 12))
    theta = w[None, :, None, :] + rng.normal(size=(5, 2, n + 1, 12))  # time-varying θ_k,t
    phi = np.einsum("dtp,kdtp->kdt", rows, theta)
    P = rng.dirichlet(np.ones(5), size=n).T
    got = pi2.update(rows, phi, w, P)
    want = np.zeros_like(w)
    for d in range(2):
        num, den = np.zeros(12), np.zeros(12)
        for t in range(n):
            b = rows[d, t]
            M = np.outer(b, b) / (b @ b)  # R = I
            dw_t = sum(P[k, t] * M @ (theta[k, d, t] - w[d]) for k in range(5))
            num += (n - t) * b * dw_t
            den += (n - t) * b
        want[d] = num / den
    np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-12)
