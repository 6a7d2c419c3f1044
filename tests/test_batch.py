"""Batch NGPCA (ngpca.batch): planted clusters are found, the ranking is the online one, the
callback protocol is the online loop's."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from ngpca import NGPCA, online
from ngpca.batch import fit_batch, rank_weights
from ngpca.potentials import potential, volume_normalised_distance

D = 4
MEANS = np.array([[0.0, 0.0, 0.0, 0.0], [10.0, 0.0, 0.0, 0.0], [0.0, 10.0, 0.0, 0.0]])
VARIANCES = np.array([4.0, 1.0, 0.05, 0.02])  # two principal, two minor directions


def planted_clusters(seed: int = 1, n: int = 2000):
    """Three well-separated Gaussian clusters in 4-D with random orientations.

    Returns
    -------
    X : ndarray, shape (3 n, 4)
    samples : list of three (n, 4) arrays, one per cluster
    """
    rng = np.random.default_rng(seed)
    samples = []
    for mean in MEANS:
        rotation = np.linalg.qr(rng.standard_normal((D, D)))[0]
        covariance = rotation @ np.diag(VARIANCES) @ rotation.T
        samples.append(rng.multivariate_normal(mean, covariance, n))
    return np.vstack(samples), samples


@pytest.mark.parametrize("ranking", ["volume", "potential"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_each_planted_cluster_is_found_by_one_unit(ranking, seed):
    X, samples = planted_clusters()
    model = NGPCA(n_units=3, n_components=2, solver="batch", ranking=ranking,
                  seed=seed).fit(X)
    unit_of = [int(np.argmin(np.linalg.norm(model.centers_ - mean, axis=1))) for mean in MEANS]
    assert sorted(unit_of) == [0, 1, 2]
    for cluster, j in zip(samples, unit_of, strict=True):
        values, vectors = np.linalg.eigh(np.cov(cluster.T, bias=True))
        assert_allclose(model.centers_[j], cluster.mean(axis=0), atol=1e-6)
        cosines = np.abs(np.sum(vectors[:, ::-1][:, :2] * model.components_[j], axis=0))
        assert (cosines > 0.99).all()
        assert_allclose(model.eigenvalues_[j], values[::-1][:2], rtol=1e-6)
        assert model.sigma2_[j] == pytest.approx(values[:2].mean(), rel=1e-6)


def test_training_is_deterministic_and_the_error_falls():
    X, _ = planted_clusters(n=500)
    a = NGPCA(n_units=6, solver="batch", seed=3).fit(X)
    b = NGPCA(n_units=6, solver="batch", seed=3).fit(X)
    assert_array_equal(a.centers_, b.centers_)
    assert_array_equal(a.history_[:, 0], np.arange(1, a.n_epochs + 1))
    assert a.history_[-1, 1] < 0.1 * a.history_[0, 1]


def test_callback_stops_early_leaving_a_usable_model():
    X, _ = planted_clusters(n=300)
    seen = []

    def stop_at_three(epoch, model):
        seen.append((epoch, model.n_iter_, model.centers_.copy()))
        return epoch == 3

    model = NGPCA(n_units=5, n_components=2, solver="batch", n_epochs=30).fit(
        X, callback=stop_at_three)
    assert [e for e, _, _ in seen] == [1, 2, 3]
    assert [n for _, n, _ in seen] == [1, 2, 3]
    assert model.n_iter_ == 3 and model.history_.shape == (3, 2)
    assert_array_equal(model.centers_, seen[-1][2])
    W = model.components_
    assert_allclose(np.einsum("mdq,mdr->mqr", W, W), np.broadcast_to(np.eye(2), (5, 2, 2)),
                    atol=1e-12)
    z, unit = model.complete_masked(X[0], known=np.array([True, True, False, False]))
    assert np.isfinite(z).all() and 0 <= unit < 5


def test_a_unit_without_weight_keeps_its_state():
    """rho = 0.01 and a unit far from all data: its weights exp(-r / rho) underflow to 0."""
    X, _ = planted_clusters(n=200)
    model = NGPCA(n_units=10, n_components=2, solver="batch", n_epochs=3, rho=(0.01, 0.01))
    state = online.initial_units(X, 10, 2, np.random.default_rng(0))
    state[0][9] = 1e6
    before = [a[9].copy() for a in state]
    fit_batch(model, X, state, np.random.default_rng(0), None, floor=1e-9,
              publish=lambda state, epoch, history: None)
    for a, old in zip(state, before, strict=True):
        assert_array_equal(a[9], old)
    assert np.isfinite(state[0]).all()


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), m=st.integers(1, 12), d=st.integers(2, 7),
       q=st.integers(1, 4), n=st.integers(1, 300), rho=st.floats(0.05, 5.0))
def test_rank_weights_follow_the_online_trainers_ranking(seed, m, d, q, n, rho):
    q = min(q, d - 1)
    rng = np.random.default_rng(seed)
    X = rng.standard_normal((n, d))
    centers = rng.standard_normal((m, d))
    W = np.linalg.qr(rng.standard_normal((m, d, q)))[0]
    lam = rng.uniform(0.2, 3.0, (m, q))
    v_res = rng.uniform(0.05, 1.0, m) * (d - q)
    sigma2 = v_res / (d - q)
    xi = X[:, None, :] - centers[None]
    y = np.einsum("nmd,mdq->nmq", xi, W)
    residual = np.maximum((xi * xi).sum(2) - (y * y).sum(2), 0.0)
    for ranking, dist in (("volume", volume_normalised_distance(xi, W, lam, sigma2)),
                          ("potential", potential(X, centers, W, lam, sigma2))):
        h, error = rank_weights(X, centers, W, lam, v_res, ranking, rho)
        expected = np.exp(-np.array([online.ranks(row) for row in dist]) / rho)
        assert_allclose(h, expected, rtol=1e-12)
        winner = dist.argmin(axis=1)
        assert error == pytest.approx(residual[np.arange(n), winner].mean(), rel=1e-8,
                                      abs=1e-12)


def test_rank_weights_break_ties_by_unit_index():
    X = np.zeros((3, 2))
    centers = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, 2.0]])  # 0, 1, 2 tie
    W = np.broadcast_to(np.array([[1.0], [0.0]]), (4, 2, 1)).copy()
    lam, v_res = np.ones((4, 1)), np.ones(4)
    h, _ = rank_weights(X, centers, W, lam, v_res, "potential", 1.0)
    assert_allclose(h, np.exp(-np.array([[0, 1, 2, 3]] * 3)))
