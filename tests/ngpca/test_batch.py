"""Batch NGPCA (ngpca.batch): planted clusters are found, the ranking is the online one, the
callback protocol is the online loop's, and the fused compiled sums of an epoch are the
numpy reference's to rounding."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from ngpca import NGPCA, batch
from ngpca._kernels import reference
from ngpca.batch import epoch_moments, fit_batch, rank_weights, reference_moments
from ngpca.model import normalised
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
    state = reference.initial_units(X, 10, 2, np.random.default_rng(0))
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
        expected = np.exp(-np.array([reference.ranks(row) for row in dist]) / rho)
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


def random_units(rng, m: int, d: int, q: int):
    """Random ``centers``, orthonormal ``W``, ``lam`` and ``v_res`` of ``m`` units."""
    centers = rng.standard_normal((m, d))
    W = np.linalg.qr(rng.standard_normal((m, d, q)))[0]
    lam = rng.uniform(0.2, 3.0, (m, q))
    v_res = rng.uniform(0.05, 1.0, m) * (d - q)
    return centers, W, lam, v_res


def assert_sums_close(fast, reference, X):
    """Equal to rounding: every moment within 1e-12 of its unit's total weight times the
    largest ``|x_a x_b|`` (the dropped weights add at most 2^-60 of that, the sums' order
    some n eps), and the same units alive (a total weight above the smallest normal
    double, which is as close as the sums of the others are compared)."""
    tiny = np.finfo(float).tiny
    scale = np.maximum(reference[:, :1], tiny) * max(1.0, float(np.max(X * X)))
    assert (np.abs(fast - reference) <= 1e-12 * scale).all()
    assert_array_equal(fast[:, 0] > tiny, reference[:, 0] > tiny)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), m=st.integers(1, 12), d=st.integers(2, 7),
       q=st.integers(1, 4), n=st.integers(1, 400), rho=st.floats(0.005, 5.0),
       ranking=st.sampled_from(["volume", "potential"]))
def test_epoch_moments_are_the_reference_sums_to_rounding(seed, m, d, q, n, rho, ranking):
    q = min(q, d - 1)
    rng = np.random.default_rng(seed)
    X = rng.standard_normal((n, d))
    units = random_units(rng, m, d, q)
    h, error = rank_weights(X, *units, ranking, rho)
    moments, fast_error = epoch_moments(np.ascontiguousarray(X.T), *units, ranking, rho)
    assert_sums_close(moments, reference_moments(X, h), X)
    assert fast_error == pytest.approx(error, rel=1e-12, abs=1e-300)


def test_epoch_moments_do_not_depend_on_the_threads():
    """Three chunks, summed on two threads or in this one: the same bits."""
    rng = np.random.default_rng(4)
    X = rng.standard_normal((2 * batch._CHUNK + 100, 6))
    units = random_units(rng, 20, 6, 2)
    XT = np.ascontiguousarray(X.T)
    serial = epoch_moments(XT, *units, "volume", 0.3)
    with ThreadPoolExecutor(2) as pool:
        threaded = epoch_moments(XT, *units, "volume", 0.3, pool.map)
    assert_array_equal(threaded[0], serial[0])
    assert threaded[1] == serial[1]
    h, _ = rank_weights(X, *units, "volume", 0.3)
    assert_sums_close(serial[0], reference_moments(X, h), X)


def test_a_unit_that_wins_nothing_keeps_its_small_weights():
    """Unit 1 is unit 0's twin: it ranks second for every pattern (ties go to the lower
    index), so at rho = 0.01 its weights exp(-1 / rho) are all it has, and the ranks kept
    for the winners alone would drop them: the epoch is summed again."""
    rng = np.random.default_rng(5)
    X = rng.standard_normal((500, 4))
    centers, W, lam, v_res = random_units(rng, 6, 4, 2)
    for a in (centers, W, lam, v_res):
        a[1] = a[0]
    rho = 0.01
    assert batch._kept_ranks(np.exp(-np.arange(6) / rho), len(X), 1.0) == 1
    moments, _ = epoch_moments(np.ascontiguousarray(X.T), centers, W, lam, v_res, "volume",
                               rho)
    h, _ = rank_weights(X, centers, W, lam, v_res, "volume", rho)
    reference = reference_moments(X, h)
    assert reference[1, 0] > 0.0
    assert_sums_close(moments, reference, X)


@pytest.mark.parametrize("ranking", ["volume", "potential"])
def test_batch_fit_is_the_reference_fit_to_rounding(ranking):
    """:func:`fit_batch` against the epochs made of the numpy reference's weights and sums."""
    X, _ = planted_clusters(n=400)
    model = NGPCA(n_units=8, n_components=2, solver="batch", ranking=ranking, seed=2)
    fitted = model.fit(X)
    P, unit = normalised(X)  # as NGPCA.fit: the same start, floor and centring
    state = reference.initial_units(P, 8, 2, np.random.default_rng(2))
    floor = 1e-9 * float(P.var(axis=0).mean())
    offset = P.mean(axis=0)
    for rho in np.geomspace(*model.rho, model.n_epochs):
        h, _ = rank_weights(P - offset, state[0] - offset, *state[1:], ranking, rho)
        batch._update_units(reference_moments(P - offset, h), offset, state, floor)
    centers, W, lam, sigma2 = reference.fitted_arrays(state, floor)
    assert_allclose(fitted.centers_, centers * unit, rtol=0, atol=1e-12 * unit)
    assert_allclose(fitted.eigenvalues_, lam * unit**2, rtol=1e-9)
    assert_allclose(fitted.sigma2_, sigma2 * unit**2, rtol=1e-9)
    assert_allclose(np.abs(np.einsum("mdq,mdq->mq", fitted.components_, W)), 1.0, atol=1e-9)
