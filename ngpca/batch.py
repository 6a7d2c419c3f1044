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

_CHUNK_ELEMENTS = 1 << 20  # bound on the per-chunk temporaries (rows x m (q + 1), rows x d^2)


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
    for epoch, rho in enumerate(np.geomspace(*model.rho, model.n_epochs), start=1):
        dist, residual = ranking_distances(X, centers - offset, W, lam, v_res, model.ranking)
        winner = np.argmin(dist, axis=1)  # rank 0
        error = float(residual[np.arange(len(X)), winner].mean())
        h = np.exp(-ranks(dist) / rho)
        _update_units(X, h, offset, state, floor)
        history.append((epoch, error))
        publish(state, epoch, history)
        if callback is not None and callback(epoch, model) is True:
            break
    return history


def ranking_distances(X, centers, W, lam, v_res, ranking: str):
    """The online trainer's ranking distance of every pattern to every unit.

    Parameters
    ----------
    X : ndarray, shape (N, d)
    centers : ndarray, shape (m, d)
        In the same coordinates as ``X``.
    W : ndarray, shape (m, d, q)
    lam : ndarray, shape (m, q)
    v_res : ndarray, shape (m,)
    ranking : {"volume", "potential"}
        Eq. 6 (the quadratic terms of eq. 2 times ``V^(2/d)``, eq. 7) or eq. 2.

    Returns
    -------
    dist : ndarray, shape (N, m)
    residual : ndarray, shape (N, m)
        Reconstruction errors ``max(xi^T xi - y^T y, 0)``, ``xi = x - c_j``, ``y = W^T xi``.
    """
    m, d, q = W.shape
    sigma2 = sigma2_from_residual(v_res, d, q)
    log_volume = log_volume_terms(lam, sigma2, d)
    # one product gives W^T x for every unit and component (columns l m + j) and c^T x
    project = np.hstack([W.transpose(1, 2, 0).reshape(d, q * m), centers.T])
    cW = np.einsum("md,mdq->qm", centers, W)
    cc = np.einsum("md,md->m", centers, centers)
    inverse_lam = 1.0 / lam.T
    dist = np.empty((len(X), m))
    residual = np.empty((len(X), m))
    rows = max(1, _CHUNK_ELEMENTS // (m * (q + 1)))
    for start in range(0, len(X), rows):
        x = X[start : start + rows]
        products = x @ project
        y2 = np.square(products[:, : q * m].reshape(len(x), q, m) - cW)  # (W^T (x - c))^2
        xx = np.einsum("nd,nd->n", x, x)[:, None] - 2.0 * products[:, q * m :] + cc
        res = np.maximum(xx - y2.sum(axis=1), 0.0)
        quadratic = np.einsum("nqm,qm->nm", y2, inverse_lam) + res / sigma2
        if ranking == "volume":
            dist[start : start + rows] = quadratic * np.exp(log_volume / d)  # eq. 6-7
        else:
            dist[start : start + rows] = quadratic + log_volume  # eq. 2
        residual[start : start + rows] = res
    return dist, residual


def ranks(dist: np.ndarray) -> np.ndarray:
    """Rank of every unit for every pattern, 0 for the closest (ties broken by index).

    Parameters
    ----------
    dist : ndarray, shape (N, m)

    Returns
    -------
    ndarray of int, shape (N, m)
    """
    order = np.argsort(dist, axis=1, kind="stable")
    r = np.empty_like(order)
    np.put_along_axis(r, order, np.arange(dist.shape[1])[None, :], axis=1)
    return r


def _update_units(X, h, offset, state, floor: float) -> None:
    """Weighted means and weighted local PCA of every unit; the state is updated in place.

    Parameters
    ----------
    X : ndarray, shape (N, d)
        Centred patterns ``P - offset``.
    h : ndarray, shape (N, m)
        Rank weights ``exp(-r_ij / rho)``.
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
    h, total = h[:, alive], total[alive]
    mean = (h.T @ X) / total[:, None]
    covariance = weighted_second_moments(X, h) / total[:, None, None]
    covariance -= np.einsum("md,me->mde", mean, mean)
    values, vectors = np.linalg.eigh(covariance)  # ascending
    centers[alive] = mean + offset
    W[alive] = vectors[:, :, ::-1][:, :, :q]
    lam[alive] = np.maximum(values[:, ::-1][:, :q], floor)
    sigma2 = np.maximum(values[:, : d - q].mean(axis=1), floor)  # eq. 3
    v_res[alive] = sigma2 * (d - q)


def weighted_second_moments(X: np.ndarray, h: np.ndarray) -> np.ndarray:
    """``sum_i h_ij x_i x_i^T`` for every unit ``j``, in chunks of patterns.

    Parameters
    ----------
    X : ndarray, shape (N, d)
    h : ndarray, shape (N, m)

    Returns
    -------
    ndarray, shape (m, d, d)
    """
    d = X.shape[1]
    moments = np.zeros((h.shape[1], d * d))
    rows = max(1, _CHUNK_ELEMENTS // (d * d))
    for start in range(0, len(X), rows):
        x = X[start : start + rows]
        moments += h[start : start + rows].T @ (x[:, :, None] * x[:, None, :]).reshape(len(x), -1)
    return moments.reshape(-1, d, d)
