"""k-means and EM for Gaussian mixtures of 2-D points, batched over joints (Algorithm 2).

scikit-learn's `KMeans(init="k-means++", n_init=1)` and `GaussianMixture(covariance_type=
"full")` seeded by it, step for step in numpy, for J independent point sets at once.
scikit-learn loops in Python over components and calls LAPACK per 2×2 covariance: 25–30 ms
per joint on ≤ 800 points, 70 % of an ALTS plan. tests/core/test_cluster.py checks these
against scikit-learn (the oracle) on the basis-learning data of the paper's three robots:
labels identical, centres, means and covariances to 1e-10.
"""

import math
from dataclasses import dataclass

import numpy as np

_LOG_NORM = 2 * math.log(2 * math.pi)  # n_features · log 2π with n_features = 2
_EPS10 = 10 * np.finfo(float).eps  # scikit-learn adds this to every component's weight


def kmeans(
    z: np.ndarray, n_clusters: int, seeds: list[int], tol: float = 1e-4, max_iter: int = 300
) -> tuple[np.ndarray, np.ndarray]:
    """Per j, `KMeans(n_clusters, init="k-means++", n_init=1, random_state=seeds[j]).fit(z[j])`:
    its labels (J, n) and cluster centres (J, Γ, 2). z: (J, n, 2)."""
    tols = np.var(z, axis=1).mean(axis=-1) * tol  # scikit-learn's `_tolerance`, per set
    mean = z.mean(axis=1, keepdims=True)
    x = z - mean  # scikit-learn centres the data for accurate distances
    centres = _kmeans_plusplus(x, n_clusters, seeds)
    labels, centres = _lloyd(x, centres, tols, max_iter)
    return labels, centres + mean


def _kmeans_plusplus(x: np.ndarray, n_clusters: int, seeds: list[int]) -> np.ndarray:
    """scikit-learn's `_kmeans_plusplus` (greedy, 2 + ⌊ln Γ⌋ trials per centre), each set with
    its own `RandomState(seed)`: the initial centres (J, Γ, 2)."""
    n_sets, n = x.shape[:2]
    states = [np.random.RandomState(s) for s in seeds]
    trials = 2 + int(np.log(n_clusters))
    ones = np.ones(n)
    sq = np.einsum("jni,jni->jn", x, x)
    rows = np.arange(n_sets)
    first = np.array([r.choice(n, p=ones / ones.sum()) for r in states])
    centres = np.empty((n_sets, n_clusters, 2))
    centres[:, 0] = x[rows, first]
    closest = _sq_distances(centres[:, :1], x, sq)[:, 0]  # (J, n)
    pot = closest @ ones
    for c in range(1, n_clusters):
        draws = np.array([r.uniform(size=trials) for r in states]) * pot[:, None]
        cum = np.cumsum(ones * closest, axis=1)
        cand = np.array([np.searchsorted(cum[j], draws[j]) for j in range(n_sets)])
        np.clip(cand, None, n - 1, out=cand)  # rounding can put a draw past the last point
        d = _sq_distances(x[rows[:, None], cand], x, sq)  # (J, trials, n)
        np.minimum(closest[:, None, :], d, out=d)
        cand_pot = d @ ones
        best = np.argmin(cand_pot, axis=1)
        pot, closest = cand_pot[rows, best], d[rows, best]
        centres[:, c] = x[rows, cand[rows, best]]
    return centres


def _sq_distances(c: np.ndarray, x: np.ndarray, x_sq: np.ndarray) -> np.ndarray:
    """|c − x|² as scikit-learn's `_euclidean_distances` (−2 c·x + |c|² + |x|², ≥ 0), (J, m, n)."""
    d = -2 * (c @ x.transpose(0, 2, 1))
    d += np.einsum("jmi,jmi->jm", c, c)[..., None]
    d += x_sq[:, None, :]
    return np.maximum(d, 0.0, out=d)


def _lloyd(x, centres, tols, max_iter):
    """scikit-learn's `_kmeans_single_lloyd` per set: stop when the labels repeat (strict) or
    the centres move by ≤ tol; then, unless strict, label once more by the final centres."""
    n_sets, n = x.shape[:2]
    labels = np.full((n_sets, n), -1)
    done = np.zeros(n_sets, dtype=bool)
    strict = np.zeros(n_sets, dtype=bool)
    for _ in range(max_iter):
        live = np.flatnonzero(~done)
        new_labels = _assign(x[live], centres[live])
        new = _centre_means(x[live], new_labels, centres[live])
        shift = np.sqrt(((new - centres[live]) ** 2).sum(axis=-1))
        same = (new_labels == labels[live]).all(axis=-1)
        centres[live], labels[live] = new, new_labels
        strict[live] = same
        done[live] = same | ((shift**2).sum(axis=-1) <= tols[live])
        if done.all():
            break
    redo = np.flatnonzero(~strict)
    if redo.size:
        labels[redo] = _assign(x[redo], centres[redo])
    return labels, centres


def _assign(x: np.ndarray, centres: np.ndarray) -> np.ndarray:
    """The nearest centre of each point, (J, n): argmin of |c|² − 2 x·c, the first on ties."""
    d = -2.0 * (x @ centres.transpose(0, 2, 1))
    d += np.einsum("jki,jki->jk", centres, centres)[:, None, :]
    return d.argmin(axis=-1)


def _centre_means(x: np.ndarray, labels: np.ndarray, old: np.ndarray) -> np.ndarray:
    """The mean of each cluster (J, Γ, 2), summed in point order as scikit-learn does; an empty
    cluster takes the farthest point as scikit-learn's `_relocate_empty_clusters_dense`."""
    n_sets, n_k = old.shape[:2]
    flat = (labels + n_k * np.arange(n_sets)[:, None]).ravel()
    size = n_sets * n_k
    weight = np.bincount(flat, minlength=size).astype(float).reshape(n_sets, n_k)
    sums = np.stack(
        [np.bincount(flat, weights=x[..., i].ravel(), minlength=size) for i in (0, 1)], axis=-1
    ).reshape(n_sets, n_k, 2)
    for j in np.flatnonzero((weight == 0).any(axis=-1)):
        _relocate(x[j], old[j], labels[j], sums[j], weight[j])
    out = sums * (1.0 / np.where(weight > 0, weight, 1.0))[..., None]
    for j, k in zip(*np.nonzero(weight == 0), strict=True):  # still empty: all points coincide
        a = np.argmax(weight[j])  # as scikit-learn, in its loop order: a > k is not averaged yet
        out[j, k] = sums[j, a] if a > k else out[j, a]
    return out


def _relocate(x, old, labels, sums, weight) -> None:
    """scikit-learn's `_relocate_empty_clusters_dense` for one set, in place on sums, weight."""
    empty = np.flatnonzero(weight == 0)
    dist = ((x - old[labels]) ** 2).sum(axis=1)
    if np.max(dist) == 0:
        return
    far = np.argpartition(dist, -len(empty))[: -len(empty) - 1 : -1]
    for new_id, i in zip(empty, far, strict=True):
        sums[labels[i]] -= x[i]
        sums[new_id] = x[i]
        weight[new_id] = 1.0
        weight[labels[i]] -= 1.0


@dataclass(frozen=True)
class Mixture:
    """J fitted mixtures of Γ components: weights (J, Γ), means (J, Γ, 2), covariances
    (J, Γ, 2, 2), EM iterations run (J,) and whether each met the tolerance (J,)."""

    weights: np.ndarray
    means: np.ndarray
    covariances: np.ndarray
    n_iter: np.ndarray
    converged: np.ndarray


def fit(
    z: np.ndarray,
    labels: np.ndarray,
    means_init: np.ndarray,
    reg_covar: float = 1e-6,
    tol: float = 1e-3,
    max_iter: int = 100,
) -> Mixture:
    """Per j, `GaussianMixture(Γ, covariance_type="full", means_init=means_init[j],
    reg_covar=reg_covar, tol=tol, max_iter=max_iter).fit(z[j])` whose k-means gave `labels[j]`.

    z: (J, n, 2) points; labels: (J, n) k-means labels in 0..Γ−1; means_init: (J, Γ, 2).
    As scikit-learn: weights and covariances start from the labels' one-hot responsibilities,
    the means from `means_init`; EM stops when the mean log-likelihood changes by < tol.
    """
    n_k = means_init.shape[1]
    x = np.ascontiguousarray(z.transpose(0, 2, 1))  # (J, 2, n): points last, reductions fast
    work = np.empty((len(z), 4, n_k, z.shape[1]))  # 4 (J, Γ, n) buffers, reused every iteration
    resp = (labels[:, None, :] == np.arange(n_k)[None, :, None]).astype(float)  # (J, Γ, n)
    nk, _, cov = _gaussian_parameters(x, resp, reg_covar, work)
    weights = nk / z.shape[1]
    means = np.array(means_init, dtype=float)
    prec = _precision_cholesky(cov)
    lower = np.full(len(z), -np.inf)
    n_iter = np.zeros(len(z), dtype=int)
    done = np.zeros(len(z), dtype=bool)
    for it in range(1, max_iter + 1):
        # the sets still iterating (a slice while all are: no copies); the others keep their fit
        live = slice(None) if not done.any() else np.flatnonzero(~done)
        buf = work[: len(x[live])]
        log_norm, resp = _e_step(x[live], weights[live], means[live], prec[live], buf)
        nk, mu, c = _gaussian_parameters(x[live], resp, reg_covar, buf)
        weights[live], means[live], cov[live] = nk / nk.sum(axis=-1, keepdims=True), mu, c
        prec[live] = _precision_cholesky(c)
        change = log_norm - lower[live]
        lower[live], n_iter[live] = log_norm, it
        done[live] = np.abs(change) < tol
        if done.all():
            break
    return Mixture(weights, means, cov, n_iter, done)


def predict(z: np.ndarray, mix: Mixture) -> np.ndarray:
    """The most probable component of each point, (J, n): scikit-learn's `fit_predict`."""
    x = np.ascontiguousarray(z.transpose(0, 2, 1))
    prec = _precision_cholesky(mix.covariances)
    work = np.empty((len(z), 4, mix.weights.shape[1], z.shape[1]))
    return _e_step(x, mix.weights, mix.means, prec, work)[1].argmax(axis=1)


def _e_step(x, weights, means, prec, work):
    """Mean log-likelihood (J,) and responsibilities (J, Γ, n) of points x (J, 2, n), in
    work[:, 1]: scikit-learn's `_e_step`, in place in the (J, 4, Γ, n) buffers `work`."""
    n_sets, n_k = means.shape[:2]
    # y = X P − μ P per component, P upper triangular: both columns of all components by one
    # matmul per set, (J, 2Γ, n) = [P[:, 0]; P[:, 1]] x
    pt = np.concatenate([prec[..., 0], prec[..., 1]], axis=1)  # (J, 2Γ, 2): rows P[:, c]ᵀ
    y = np.matmul(pt, x, out=work[:, :2].reshape(n_sets, 2 * n_k, -1))
    mu_p = (means[:, :, None, :] @ prec)[:, :, 0, :]  # μ P per component, (J, Γ, 2)
    y -= mu_p.transpose(0, 2, 1).reshape(n_sets, 2 * n_k, 1)
    y *= y
    q = np.add(y[:, :n_k], y[:, n_k:], out=work[:, 2])  # |y|², the Mahalanobis distances
    log_det = np.log(prec[..., 0, 0]) + np.log(prec[..., 1, 1])
    q += _LOG_NORM
    q *= -0.5
    q += (log_det + np.log(weights))[..., None]  # the weighted log-probabilities
    # scikit-learn's `_logsumexp` over the components: the m maxima out, log1p of the rest
    top = q.max(axis=1)
    e = np.exp(np.subtract(q, top[:, None, :], out=work[:, 1]), out=work[:, 1])
    total = e.sum(axis=1)  # m + the rest: each maximum contributes exp(0) = 1 exactly
    m = np.ones_like(total)
    tie = np.nonzero(total >= 2.0)  # m ≥ 2 needs total ≥ 2: count the maxima only there
    if tie[0].size:
        m[tie] = (q[tie[0], :, tie[1]] == top[tie][:, None]).sum(axis=-1)
    norm = np.log1p(np.maximum(total - m, 0.0) / m) + np.log(m) + top
    e *= np.exp(top - norm)[:, None, :]  # exp(log p − norm), the responsibilities
    return norm.mean(axis=-1), e


def _gaussian_parameters(x, resp, reg_covar, work):
    """nk (J, Γ), means (J, Γ, 2), covariances (J, Γ, 2, 2) of points x (J, 2, n) with
    responsibilities (J, Γ, n) (scikit-learn's `_estimate_gaussian_parameters`); work: as
    `_e_step`'s, resp may be work[:, 1]."""
    nk = resp.sum(axis=-1) + _EPS10
    means = (resp @ x.transpose(0, 2, 1)) / nk[..., None]
    d0 = np.subtract(x[:, None, 0, :], means[..., 0, None], out=work[:, 0])  # (J, Γ, n)
    d1 = np.subtract(x[:, None, 1, :], means[..., 1, None], out=work[:, 2])
    cov = np.empty((*nk.shape, 2, 2))
    r = np.multiply(resp, d0, out=work[:, 3])
    cov[..., 0, 0] = np.einsum("jkn,jkn->jk", r, d0) / nk + reg_covar
    cov[..., 0, 1] = np.einsum("jkn,jkn->jk", r, d1) / nk
    r = np.multiply(resp, d1, out=work[:, 3])
    cov[..., 1, 0] = np.einsum("jkn,jkn->jk", r, d0) / nk
    cov[..., 1, 1] = np.einsum("jkn,jkn->jk", r, d1) / nk + reg_covar
    return nk, means, cov


def _precision_cholesky(cov: np.ndarray) -> np.ndarray:
    """inv(cholesky(Σ)).T per 2×2 covariance (lower triangle read, as LAPACK), (…, 2, 2)."""
    l00 = np.sqrt(cov[..., 0, 0])
    l10 = cov[..., 1, 0] / l00
    l11_sq = cov[..., 1, 1] - l10 * l10
    if np.any(l11_sq <= 0) or np.any(cov[..., 0, 0] <= 0):
        raise ValueError("a covariance of the mixture is not positive definite")
    l11 = np.sqrt(l11_sq)
    out = np.zeros_like(cov)
    out[..., 0, 0] = 1.0 / l00
    out[..., 1, 1] = 1.0 / l11
    out[..., 0, 1] = -(l10 * out[..., 0, 0]) / l11
    return out
