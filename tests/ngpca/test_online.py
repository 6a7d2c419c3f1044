"""Online NGPCA training (eq. 1-7) against independent truths."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from ngpca import NGPCA
from ngpca._kernels.reference import distinct_rows, initial_units, rrlsa_step

RNG = np.random.default_rng(42)
EIGVALS = np.array([4.0, 1.5, 0.12, 0.10, 0.08])
ROTATION = np.linalg.qr(RNG.normal(size=(5, 5)))[0]
GAUSSIAN = RNG.multivariate_normal(np.zeros(5), ROTATION @ np.diag(EIGVALS) @ ROTATION.T, 20000)


def test_one_unit_finds_the_sample_covariance_eigenpairs():
    """The compiled kernel is checked step by step against the numpy reference elsewhere."""
    model = NGPCA(n_units=1, n_components=2, n_iter=60_000, eps=(0.05, 2e-4), seed=1).fit(GAUSSIAN)
    evals, evecs = np.linalg.eigh(np.cov(GAUSSIAN.T))
    evals, evecs = evals[::-1], evecs[:, ::-1]
    W = model.components_[0]
    for k in range(2):
        assert abs(W[:, k] @ evecs[:, k]) > 0.99
    np.testing.assert_allclose(model.eigenvalues_[0], evals[:2], rtol=0.06)
    np.testing.assert_allclose(model.sigma2_[0], evals[2:].mean(), rtol=0.06)
    np.testing.assert_allclose(model.centers_[0], GAUSSIAN.mean(0), atol=0.05)


def test_components_stay_orthonormal_and_sorted_after_training():
    X = RNG.normal(size=(2000, 6)) * [3, 2, 1, 0.5, 0.2, 0.1]
    model = NGPCA(n_units=8, n_components=3, n_iter=5000, backend="numpy").fit(X)
    for W in model.components_:
        np.testing.assert_allclose(W.T @ W, np.eye(3), atol=1e-10)
    assert np.all(np.diff(model.eigenvalues_, axis=1) <= 0)


def test_same_seed_gives_the_same_model_and_another_seed_another():
    X = RNG.normal(size=(500, 4))
    a = NGPCA(n_units=5, n_components=2, n_iter=3000, seed=7).fit(X)
    b = NGPCA(n_units=5, n_components=2, n_iter=3000, seed=7).fit(X)
    c = NGPCA(n_units=5, n_components=2, n_iter=3000, seed=8).fit(X)
    np.testing.assert_array_equal(a.centers_, b.centers_)
    np.testing.assert_array_equal(a.components_, b.components_)
    assert not np.allclose(a.centers_, c.centers_)


def test_units_spread_over_separate_clusters():
    """Neural Gas with the volume-normalised ranking (eq. 6) leaves no cluster empty."""
    means = np.array([[0, 0, 0], [10, 0, 0], [0, 10, 0], [0, 0, 10]], dtype=float)
    X = np.concatenate([mu + RNG.normal(size=(300, 3)) * [1, 0.3, 0.1] for mu in means])
    model = NGPCA(n_units=4, n_components=1, n_iter=20_000, rho=(1.0, 0.01), seed=3).fit(X)
    nearest = np.linalg.norm(model.centers_[:, None] - means[None], axis=2).argmin(1)
    assert sorted(nearest) == [0, 1, 2, 3]


@pytest.mark.parametrize("ranking", ["volume", "potential"])
def test_degenerate_data_never_gives_nan(ranking):
    line = np.outer(np.linspace(0, 1, 200), [1.0, 2.0, 0.0, 0.0])
    duplicated = np.repeat(RNG.normal(size=(10, 4)), 30, axis=0)
    tiny = RNG.normal(size=(300, 4)) * 1e-9
    for X in (line, duplicated, tiny):
        model = NGPCA(n_units=5, n_components=2, n_iter=2000, ranking=ranking).fit(X)
        for value in (model.centers_, model.components_, model.eigenvalues_, model.sigma2_):
            assert np.isfinite(value).all()
        assert (model.eigenvalues_ >= model.variance_floor_).all()
        assert (model.sigma2_ >= model.variance_floor_).all()
        assert np.isfinite(model.complete_masked(X[:3], np.array([1, 1, 0, 0], bool))[0]).all()


def test_rrlsa_eigenvalue_follows_the_first_order_update():
    """lambda_l <- ||w~_l|| = (1 - a) lambda_l + a y_l^2 to first order in a (Moeller 2002)."""
    rng = np.random.default_rng(0)
    W = np.linalg.qr(rng.normal(size=(1, 5, 2)))[0]
    lam = np.array([[2.0, 1.0]])
    xi = rng.normal(size=(1, 5))
    y = xi[0] @ W[0]
    a = 1e-5
    rrlsa_step(W, lam, xi, np.array([a]), floor=1e-12)
    expected = (1 - a) * np.array([2.0, 1.0]) + a * y**2
    np.testing.assert_allclose(lam[0], expected, rtol=1e-8)


def test_initial_units_are_distinct_patterns_and_spherical():
    P = np.repeat(RNG.normal(size=(6, 3)), 5, axis=0)
    centers, W, lam, v_res = initial_units(P, 6, 2, np.random.default_rng(0))
    assert len(np.unique(centers, axis=0)) == 6
    assert np.allclose(lam, P.var(0).mean()) and np.allclose(v_res, P.var(0).mean())
    with pytest.raises(ValueError, match="distinct"):
        initial_units(P, 7, 2, np.random.default_rng(0))


def test_callback_sees_progress_and_can_stop_training():
    X = RNG.normal(size=(300, 4))
    seen = []

    def callback(step, model):
        seen.append((step, model.centers_.copy(), len(model.history_)))
        return step >= 300

    model = NGPCA(n_units=4, n_components=1, n_iter=5000, callback_every=100).fit(X, callback)
    assert [s for s, _, _ in seen] == [100, 200, 300]
    assert [n for _, _, n in seen] == [1, 2, 3]
    assert model.n_iter_ == 300
    z, _ = model.complete_masked(X[0], np.array([True, True, False, False]))
    assert np.isfinite(z).all()


@pytest.mark.parametrize("kind", ["continuous", "grid", "repeated", "signed zeros", "one"])
def test_distinct_rows_are_numpys_unique_rows(kind):
    rng = np.random.default_rng(7)
    P = {"continuous": rng.normal(size=(500, 4)),
         "grid": rng.integers(-2, 3, (400, 3)).astype(float),  # ties in every column
         "repeated": np.repeat(rng.normal(size=(50, 2)), 3, axis=0),
         "signed zeros": np.array([[0.0, 1.0], [-0.0, 1.0], [0.5, -0.0], [0.5, 0.0]]),
         "one": np.array([[1.0, -2.0]])}[kind]
    expected = np.unique(P, axis=0)
    got = distinct_rows(P)
    assert got.dtype == expected.dtype
    assert_array_equal(got, expected)
    assert_array_equal(np.signbit(got), np.signbit(expected))
