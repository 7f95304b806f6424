"""core.cluster reproduces scikit-learn's KMeans and GaussianMixture (the oracle) on the
basis-learning data of the paper's three robots: labels identical, centres, means and
covariances to 1e-10 — the condition for not calling scikit-learn at run time."""

import numpy as np
import pytest

from alts_pin.core import cluster

pytest.importorskip("sklearn")
ROBOTS = ("scara", "planar10", "ur5")


@pytest.fixture(scope="module")
def basis_steps():
    """(robot, z (J, n, 2), Γ, seeds) of every basis step of the paper's `alts` plans, via 1.5 s."""
    from alts_pin import paper_task, plan

    seen = []
    real = cluster.kmeans
    for robot in ROBOTS:

        def spy(z, n_k, seeds, robot=robot, **kw):
            seen.append((robot, z.copy(), n_k, list(seeds)))
            return real(z, n_k, seeds, **kw)

        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(cluster, "kmeans", spy)
            plan(paper_task(robot, via=1.5), "alts", seed=0, profile="paper")  # 10 steps each
    assert {r for r, *_ in seen} == set(ROBOTS)
    return seen


def _oracle(z: np.ndarray, n_k: int, seed: int):
    """The basis step as scikit-learn ran it before core.cluster (alts._project, 42fc80a)."""
    from sklearn.cluster import KMeans
    from sklearn.mixture import GaussianMixture

    km = KMeans(n_clusters=n_k, init="k-means++", n_init=1, random_state=seed).fit(z)
    gmm = GaussianMixture(
        n_components=n_k,
        covariance_type="full",
        means_init=km.cluster_centers_,
        random_state=seed,
        reg_covar=1e-6,
    )
    labels = gmm.fit_predict(z)
    return km, gmm, labels


def test_kmeans_and_em_reproduce_scikit_learn_on_the_three_robots(basis_steps):
    from threadpoolctl import threadpool_limits

    fits = 0
    with threadpool_limits(1):
        for robot, z, n_k, seeds in basis_steps:
            labels, centres = cluster.kmeans(z, n_k, seeds)
            mix = cluster.fit(z, labels, centres)
            predicted = cluster.predict(z, mix)
            for j, seed in enumerate(seeds):
                km, gmm, gmm_labels = _oracle(z[j], n_k, seed)
                where = f"{robot}, set {fits}"
                np.testing.assert_array_equal(labels[j], km.labels_, err_msg=where)
                np.testing.assert_allclose(centres[j], km.cluster_centers_, 0, 1e-10, where)
                np.testing.assert_array_equal(predicted[j], gmm_labels, err_msg=where)
                np.testing.assert_allclose(mix.means[j], gmm.means_, 0, 1e-10, where)
                np.testing.assert_allclose(mix.covariances[j], gmm.covariances_, 0, 1e-10, where)
                np.testing.assert_allclose(mix.weights[j], gmm.weights_, 0, 1e-10, where)
                assert mix.n_iter[j] == gmm.n_iter_ and mix.converged[j] == gmm.converged_
                fits += 1
    assert fits >= 100  # 10 basis steps × (2 + 10 + 6) joints with forcing


@pytest.mark.parametrize("far", [1, 2], ids=["one-empty", "two-empty"])
def test_an_empty_cluster_is_relocated_as_scikit_learn_does(far):
    # centres far from every point get no point in Lloyd's step: scikit-learn's Cython step
    # (the oracle) moves the farthest points into them
    from sklearn.cluster._k_means_lloyd import lloyd_iter_chunked_dense

    rng = np.random.default_rng(far)
    x = rng.normal(size=(60, 2))
    old = np.concatenate([rng.normal(size=(3, 2)), np.full((far, 2), 100.0)])
    labels = cluster._assign(x[None], old[None])
    got = cluster._centre_means(x[None], labels, old[None])[0]
    new, weight = np.zeros_like(old), np.zeros(len(old))
    want_labels, shift = np.zeros(len(x), dtype=np.int32), np.zeros(len(old))
    lloyd_iter_chunked_dense(x, np.ones(len(x)), old, new, weight, want_labels, shift, 1)
    np.testing.assert_array_equal(labels[0], want_labels)
    np.testing.assert_allclose(got, new, rtol=0, atol=1e-12)
    assert np.all(weight > 0)  # every cluster was given a point


def test_sets_that_converge_at_different_iterations_keep_their_own_fit():
    rng = np.random.default_rng(3)
    z = rng.normal(size=(3, 300, 2)) * [1.0, 0.3] + rng.normal(size=(3, 1, 2))
    labels, centres = cluster.kmeans(z, 5, [1, 2, 3])
    batch = cluster.fit(z, labels, centres)
    for j in range(3):
        one = cluster.fit(z[j : j + 1], labels[j : j + 1], centres[j : j + 1])
        assert one.n_iter[0] == batch.n_iter[j]
        np.testing.assert_array_equal(one.covariances[0], batch.covariances[j])
    assert len(set(batch.n_iter.tolist())) > 1  # the batch did hold different stopping points


def test_basis_learning_does_not_import_scikit_learn():
    import subprocess
    import sys

    code = (
        "import sys, numpy as np; from alts_pin.core import alts, cluster;"
        "z = np.random.default_rng(0).normal(size=(2, 200, 2));"
        "l, c = cluster.kmeans(z, 4, [0, 1]); cluster.fit(z, l, c);"
        "print('sklearn' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
