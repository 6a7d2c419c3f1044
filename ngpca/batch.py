"""Batch Neural Gas with a rank-weighted local PCA per unit: a faster relative of NGPCA.

Batch Neural Gas (Cottrell, Hammer, Hasenfuss and Villmann 2006) replaces the online
update of eq. 1 by one pass over all patterns per epoch: every pattern ranks every unit,
the rank gives a weight ``h_ij = exp(-r_ij / rho)``, and each centre moves to the weighted
mean of the patterns. Here the units are the hyper-ellipsoids of section 2.1: the ranking
distance is the online trainer's (eq. 6, or eq. 2), and instead of one RRLSA step (eq. 5)
each unit takes the top ``q`` eigenpairs of its rank-weighted covariance, with ``sigma^2``
the mean of the remaining ``d - q`` eigenvalues (eq. 3). The result is a model of the same
form, so the recall (eq. 8-11, 15) is unchanged.

Shapes: ``N`` patterns, ``m`` units, ``d`` dimensions, ``q`` principal components.
"""

from __future__ import annotations

import numpy as np

from .potentials import log_volume_terms, sigma2_from_residual


def fit_batch(model, P: np.ndarray, state, rng: np.random.Generator, callback, floor: float,
              publish):
    """Train ``state`` on ``P`` for ``model.n_epochs`` epochs of batch NGPCA, in place.

    ``rho`` decays exponentially from ``model.rho[0]`` to ``model.rho[1]`` over the epochs.
    After each epoch the state is published to the model and ``callback(epoch, model)`` is
    called; returning ``True`` stops training (the model is then usable).

    Parameters
    ----------
    model : NGPCA
        Supplies ``n_epochs``, ``rho`` and ``ranking``; passed to ``callback``.
    P : ndarray, shape (N, d)
    state : (centers (m, d), W (m, d, q), lam (m, q), v_res (m,))
        Initial units, updated in place.
    rng : numpy Generator
        Unused: batch Neural Gas is deterministic given its start (kept for the common
        solver signature).
    callback : callable or None
    floor : float
        Least residual variance per minor dimension, in the units of ``P``.
    publish : callable
        ``publish(state, epoch, history)`` sets each epoch's state as the model's.

    Returns
    -------
    list of (int, float)
        ``(epoch, mean winner reconstruction error)`` for every epoch run; the error is
        measured with the units at the start of the epoch, as the online trainer does.
    """
    centers, W, lam, v_res = state
    offset = P.mean(axis=0)
    X = P - offset  # centred: the moment sums below lose less to cancellation
    history = []
    products = second_moment_products(X)
    XT = np.ascontiguousarray(X.T)
    for epoch, rho in enumerate(np.geomspace(*model.rho, model.n_epochs), start=1):
        h, error = rank_weights(X, centers - offset, W, lam, v_res, model.ranking, rho, XT)
        _update_units(X, h, products, offset, state, floor)
        history.append((epoch, error))
        publish(state, epoch, history)
        if callback is not None and callback(epoch, model) is True:
            break
    return history


def rank_weights(X, centers, W, lam, v_res, ranking: str, rho: float, XT=None):
    """Rank weights ``h_ij = exp(-r_ij / rho)`` of every pattern for every unit.

    The rank ``r_ij`` orders the units by the online trainer's distance, eq. 6 or eq. 2,
    0 for the closest, ties broken by unit index (compiled:
    :func:`ngpca._batch_kernel.rank_weights`).

    Parameters
    ----------
    X : ndarray, shape (N, d)
    centers : ndarray, shape (m, d)
        In the same coordinates as ``X``.
    W : ndarray, shape (m, d, q)
    lam : ndarray, shape (m, q)
    v_res : ndarray, shape (m,)
    ranking : {"volume", "potential"}
    rho : float
    XT : ndarray, shape (d, N), optional
        ``X.T`` C-contiguous, if already made.

    Returns
    -------
    h : ndarray, shape (N, m)
    error : float
        Mean winner (rank 0) reconstruction error ``max(xi^T xi - y^T y, 0)``.
    """
    from ._batch_kernel import rank_weights as compiled  # compiled on first use

    m, d, q = W.shape
    sigma2 = sigma2_from_residual(v_res, d, q)
    log_volume = log_volume_terms(lam, sigma2, d)
    if ranking == "volume":  # eq. 6-7: the quadratic terms times V^(2/d)
        factor, shift = np.exp(log_volume / d), np.zeros(m)
    else:  # eq. 2
        factor, shift = np.ones(m), log_volume
    if XT is None:
        XT = np.ascontiguousarray(np.asarray(X, dtype=float).T)
    return compiled(XT, np.ascontiguousarray(centers), W,
                    1.0 / lam, sigma2, factor, shift, np.exp(-np.arange(m) / rho))


def _update_units(X, h, products, offset, state, floor: float) -> None:
    """Weighted means and weighted local PCA of every unit; the state is updated in place.

    Parameters
    ----------
    X : ndarray, shape (N, d)
        Centred patterns ``P - offset``.
    h : ndarray, shape (N, m)
        Rank weights ``exp(-r_ij / rho)``.
    products : ndarray, shape (N, d (d + 1) / 2)
        :func:`second_moment_products` of ``X``.
    offset : ndarray, shape (d,)
    state : (centers, W, lam, v_res)
    floor : float
        Smallest eigenvalue and ``sigma^2``.

    Units whose weights all underflowed to 0 keep their state.
    """
    centers, W, lam, v_res = state
    m, d, q = W.shape
    total = h.sum(axis=0)
    alive = total > np.finfo(float).tiny
    if not alive.all():
        h = h[:, alive]
    total = total[alive]
    mean = (h.T @ X) / total[:, None]
    covariance = weighted_second_moments(products, h, d) / total[:, None, None]
    covariance -= np.einsum("md,me->mde", mean, mean)
    values, vectors = np.linalg.eigh(covariance)  # ascending
    centers[alive] = mean + offset
    W[alive] = vectors[:, :, ::-1][:, :, :q]
    lam[alive] = np.maximum(values[:, ::-1][:, :q], floor)
    sigma2 = np.maximum(values[:, : d - q].mean(axis=1), floor)  # eq. 3
    v_res[alive] = sigma2 * (d - q)


def second_moment_products(X: np.ndarray) -> np.ndarray:
    """``x_a x_b`` for ``a <= b`` of every pattern, shape (N, d (d + 1) / 2), made once per fit
    (the patterns do not change between epochs)."""
    upper = np.triu_indices(X.shape[1])
    return X[:, upper[0]] * X[:, upper[1]]


def weighted_second_moments(products: np.ndarray, h: np.ndarray, d: int) -> np.ndarray:
    """``sum_i h_ij x_i x_i^T`` for every unit ``j`` from :func:`second_moment_products`.

    Parameters
    ----------
    products : ndarray, shape (N, d (d + 1) / 2)
    h : ndarray, shape (N, m)
    d : int

    Returns
    -------
    ndarray, shape (m, d, d)
    """
    upper = np.triu_indices(d)
    moments = np.empty((h.shape[1], d, d))
    moments[:, upper[0], upper[1]] = h.T @ products
    moments[:, upper[1], upper[0]] = moments[:, upper[0], upper[1]]
    return moments
