"""Recall (eq. 8-11, 15) against a brute-force minimisation and the Gaussian conditional."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize

from ngpca.potentials import potential
from tests.helpers.models import random_model, unit_covariance


def brute_force_completion(model, p, M):
    """Minimise eq. 8 over eta for every unit with scipy, then take the best unit."""
    best = (np.inf, None, None)
    for j in range(model.n_units):
        def energy(eta, j=j):
            z = M @ eta + p
            return potential(z[None], *_unit(model, j))[0, 0]

        result = minimize(energy, np.zeros(M.shape[1]), method="BFGS", options={"gtol": 1e-10})
        if result.fun < best[0]:
            best = (result.fun, j, M @ result.x + p)
    return best[2], best[1]


def _unit(model, j):
    c, W, lam, s2 = model.recall_parameters()
    return c[j : j + 1], W[j : j + 1], lam[j : j + 1], s2[j : j + 1]


@pytest.mark.parametrize("seed", range(6))
def test_complete_equals_brute_force_minimisation(seed):
    rng = np.random.default_rng(seed)
    d = int(rng.integers(3, 8))
    q = int(rng.integers(1, d))
    s = int(rng.integers(1, d))
    model = random_model(int(rng.integers(1, 6)), d, q, rng)
    M = rng.normal(size=(d, s))
    p = rng.normal(size=d) * 2
    z, winner = model.complete(p, M)
    z_ref, winner_ref = brute_force_completion(model, p, M)
    assert winner == winner_ref
    np.testing.assert_allclose(z, z_ref, atol=1e-5)


@pytest.mark.parametrize("seed", range(4))
def test_one_unit_completion_is_the_gaussian_conditional_mean(seed):
    rng = np.random.default_rng(100 + seed)
    d, q = 6, 2
    model = random_model(1, d, q, rng)
    known = rng.permutation(np.r_[np.ones(3, bool), np.zeros(3, bool)])
    x = rng.normal(size=d)
    z, _ = model.complete_masked(x, known)
    C = unit_covariance(model, 0)
    c = model.centers_[0]
    i, o = known, ~known
    expected = c[o] + C[np.ix_(o, i)] @ np.linalg.solve(C[np.ix_(i, i)], x[i] - c[i])
    np.testing.assert_allclose(z[o], expected, atol=1e-10)
    np.testing.assert_array_equal(z[i], x[i])


def test_potential_is_the_gaussian_negative_log_likelihood_up_to_a_constant():
    """Eq. 8 equals -2 log N(x; c, C) - d log(2 pi) for C = W Lambda W^T + sigma^2 (I - WW^T)."""
    from scipy.stats import multivariate_normal

    rng = np.random.default_rng(5)
    model = random_model(3, 5, 2, rng)
    X = rng.normal(size=(10, 5))
    E = model.potential(X)
    for j in range(3):
        logpdf = multivariate_normal(model.centers_[j], unit_covariance(model, j)).logpdf(X)
        np.testing.assert_allclose(E[:, j], -2 * logpdf - 5 * np.log(2 * np.pi), rtol=1e-9)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(1, 20), d=st.integers(2, 8))
def test_masked_completion_keeps_known_entries_and_matches_complete(seed, n, d):
    rng = np.random.default_rng(seed)
    model = random_model(int(rng.integers(1, 5)), d, int(rng.integers(1, d)), rng)
    known = rng.random(d) < 0.5
    known[rng.integers(d)] = True
    known[rng.integers(d)] = False
    if known.all() or not known.any():
        return
    x = rng.normal(size=(n, d))
    z, winners = model.complete_masked(x, known)
    assert z.shape == (n, d) and winners.shape == (n,)
    np.testing.assert_array_equal(z[:, known], x[:, known])
    M = np.eye(d)[:, ~known]
    z2, w2 = model.complete(np.where(known, x, 0.0), M)
    np.testing.assert_allclose(z, z2, atol=1e-12)
    np.testing.assert_array_equal(winners, w2)
    z1, w1 = model.complete_masked(x[0], known)
    np.testing.assert_allclose(z1, z[0], atol=1e-12)
    assert w1 == winners[0]


def test_recall_floors_eigenvalues_at_sigma2():
    rng = np.random.default_rng(0)
    model = random_model(2, 4, 2, rng)
    model.eigenvalues_[0, 1] = model.sigma2_[0] / 10
    _, _, lam, s2 = model.recall_parameters()
    assert lam[0, 1] == s2[0]


@pytest.mark.parametrize("known", [np.ones(4, bool), np.zeros(4, bool), np.ones(3, bool),
                                   np.array([1, 0, 1, 0])])
def test_bad_masks_are_rejected(known):
    model = random_model(2, 4, 2, np.random.default_rng(0))
    with pytest.raises(ValueError, match="known"):
        model.complete_masked(np.zeros(4), known)


def test_bad_constraints_are_rejected():
    model = random_model(2, 4, 2, np.random.default_rng(0))
    with pytest.raises(ValueError, match="shape"):
        model.complete(np.zeros(4), np.eye(3))
    with pytest.raises(ValueError, match="rank"):
        model.complete(np.zeros(4), np.ones((4, 2)))
    with pytest.raises(ValueError, match="finite"):
        model.complete(np.array([0, np.nan, 0, 0]), np.eye(4)[:, :2])
    with pytest.raises(ValueError, match="not fitted"):
        type(model)().complete(np.zeros(4), np.eye(4)[:, :2])


def test_single_completion_reports_the_winners_potential():
    rng = np.random.default_rng(9)
    model = random_model(5, 6, 2, rng)
    recall = model.recall(np.eye(6)[:, 3:])
    for p in rng.normal(size=(10, 6)):
        z, winner, energy = recall.complete_one_with_energy(p)
        energies = recall.unit_potentials(p[None])[0]
        assert winner == int(np.argmin(energies))
        assert energy == pytest.approx(energies.min(), rel=1e-10)
