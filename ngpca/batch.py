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

from concurrent.futures import ThreadPoolExecutor

import numpy as np

from .potentials import log_volume_terms, sigma2_from_residual


def fit_batch(model, P: np.ndarray, state, rng: np.random.Generator, callback, floor: float,
              publish):
    """Train ``state`` on ``P`` for ``model.n_epochs`` epochs of batch NGPCA, in place.

    ``rho`` decays exponentially from ``model.rho[0]`` to ``model.rho[1]`` over the epochs.
    After each epoch the state is published to the model and ``callback(epoch, model)`` is
    called; returning ``True`` stops training (the model is then usable). Each epoch's sums
    (:func:`epoch_moments`) run on ``NUMBA_NUM_THREADS`` threads (numba's setting: the
    cores, unless set) for more than ``_CHUNK`` patterns; the result does not depend on it.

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
    from numba import config  # numba is imported on first use: importing ngpca stays light

    centers, W, lam, v_res = state
    offset = P.mean(axis=0)
    XT = np.ascontiguousarray((P - offset).T)  # centred: the sums lose less to cancellation
    history = []
    with ThreadPoolExecutor(config.NUMBA_NUM_THREADS) as pool:
        chunks = pool.map if len(P) > _CHUNK else map
        for epoch, rho in enumerate(np.geomspace(*model.rho, model.n_epochs), start=1):
            moments, error = epoch_moments(XT, centers - offset, W, lam, v_res, model.ranking,
                                           rho, chunks)
            _update_units(moments, offset, state, floor)
            history.append((epoch, error))
            publish(state, epoch, history)
            if callback is not None and callback(epoch, model) is True:
                break
    return history


def rank_weights(X, centers, W, lam, v_res, ranking: str, rho: float):
    """Rank weights ``h_ij = exp(-r_ij / rho)`` of every pattern for every unit.

    The rank ``r_ij`` orders the units by the online trainer's distance, eq. 6 or eq. 2,
    0 for the closest, ties broken by unit index (compiled:
    :func:`ngpca._kernels.batch.rank_weights`).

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

    Returns
    -------
    h : ndarray, shape (N, m)
    error : float
        Mean winner (rank 0) reconstruction error ``max(xi^T xi - y^T y, 0)``.
    """
    from ._kernels.batch import rank_weights as compiled  # compiled on first use

    XT = np.ascontiguousarray(np.asarray(X, dtype=float).T)
    return compiled(XT, *_ranking_arguments(centers, W, lam, v_res, ranking),
                    np.exp(-np.arange(W.shape[0]) / rho))


_NEGLIGIBLE = 2.0**-60  # weights dropped from a unit's sums add at most this much of its total
_CHUNK = 8192  # patterns per task of epoch_moments; fixed, so the order of its sums is too


def epoch_moments(XT, centers, W, lam, v_res, ranking: str, rho: float, map=map):
    """The weighted sums of one epoch, ``sum_i h_ij (1, x_i, x_i x_i^T)`` for every unit
    ``j``, without the weights (compiled: :func:`ngpca._kernels.batch.chunk_moments`).

    The result of :func:`rank_weights` followed by :func:`reference_moments`, to rounding.
    The sums run in another order: over chunks of ``_CHUNK`` patterns, each in order, then
    the chunks in order, whatever ``map`` runs them on. And weights too small to matter are
    skipped: rank ``r`` is dropped only where ``N exp(-r / rho)`` is at most ``_NEGLIGIBLE``
    times ``exp(-b_j / rho)`` for every unit ``j``, ``b_j`` its best rank over the patterns.
    A unit's total weight is at least ``exp(-b_j / rho)`` and it loses at most ``N`` dropped
    weights, so it loses at most ``_NEGLIGIBLE`` of its total weight, and each moment at most
    ``_NEGLIGIBLE`` times the total weight times the largest ``|x_a x_b|``. Late in training,
    when ``rho`` is small, a pattern then adds to one unit or a few instead of all. The
    ranks are first cut for ``b_j = 0`` (every unit wins a pattern); where some unit wins
    none and needs more ranks, the epoch is summed again with them.

    Parameters
    ----------
    XT : ndarray, shape (d, N)
        The patterns (``N >= 1``), transposed and C-contiguous.
    centers, W, lam, v_res, ranking, rho
        As :func:`rank_weights`.
    map : callable
        ``map(function, starts)`` runs the chunks, in order of the result: the builtin, or
        a thread pool's (the compiled chunk releases the GIL).

    Returns
    -------
    moments : ndarray, shape (m, 1 + d + d (d + 1) / 2)
        Per unit: the total weight, the first moments, and the second moments ``x_a x_b``
        for ``a <= b`` in :func:`numpy.triu_indices` order.
    error : float
        As :func:`rank_weights`.
    """
    from ._kernels.batch import chunk_moments  # compiled on first use

    arguments = _ranking_arguments(centers, W, lam, v_res, ranking)
    table = np.exp(-np.arange(W.shape[0]) / rho)
    n = XT.shape[1]

    def summed(kept: int):
        """The chunks' sums in order, with the first ``kept`` ranks of ``table``."""
        truncated = table * (np.arange(len(table)) < kept)
        chunks = list(map(lambda start: chunk_moments(XT, start, min(start + _CHUNK, n),
                                                      *arguments, truncated),
                          range(0, n, _CHUNK)))
        moments, best, error = chunks[0]
        for more, more_best, more_error in chunks[1:]:
            moments = moments + more
            best = np.minimum(best, more_best)
            error += more_error
        return moments, best, error / n

    kept = _kept_ranks(table, n, table[0])
    moments, best, error = summed(kept)
    best_weights = table[best]
    needed = _kept_ranks(table, n, best_weights[best_weights > 0.0].min(initial=table[0]))
    if needed > kept:
        moments, _, error = summed(needed)
    return moments, error


def _kept_ranks(table: np.ndarray, n: int, weight: float) -> int:
    """The number of leading ranks of ``table`` (``exp(-r / rho)``, decreasing) to keep so
    that ``n`` times any dropped weight is at most ``_NEGLIGIBLE * weight``."""
    return int(np.count_nonzero(n * table > _NEGLIGIBLE * weight))


def _ranking_arguments(centers, W, lam, v_res, ranking: str):
    """``centers``, ``W``, ``1 / lambda``, ``sigma^2``, ``factor`` and ``offset`` of the
    compiled ranking (:func:`ngpca._kernels.batch.rank_weights`): the distance is
    ``quadratic * factor + offset``, eq. 6-7 or eq. 2."""
    m, d, q = W.shape
    sigma2 = sigma2_from_residual(v_res, d, q)
    log_volume = log_volume_terms(lam, sigma2, d)
    if ranking == "volume":  # eq. 6-7: the quadratic terms times V^(2/d)
        factor, shift = np.exp(log_volume / d), np.zeros(m)
    else:  # eq. 2
        factor, shift = np.ones(m), log_volume
    return np.ascontiguousarray(centers), W, 1.0 / lam, sigma2, factor, shift


def _update_units(moments, offset, state, floor: float) -> None:
    """Weighted means and weighted local PCA of every unit; the state is updated in place.

    Parameters
    ----------
    moments : ndarray, shape (m, 1 + d + d (d + 1) / 2)
        :func:`epoch_moments` (or :func:`reference_moments`) of the centred patterns.
    offset : ndarray, shape (d,)
        The centre the patterns were taken from.
    state : (centers, W, lam, v_res)
    floor : float
        Smallest eigenvalue and ``sigma^2``.

    Units whose weights all underflowed to 0 keep their state.
    """
    centers, W, lam, v_res = state
    m, d, q = W.shape
    alive = moments[:, 0] > np.finfo(float).tiny
    total = moments[alive, 0]
    mean = moments[alive, 1 : 1 + d] / total[:, None]
    upper = np.triu_indices(d)
    covariance = np.empty((len(total), d, d))
    covariance[:, upper[0], upper[1]] = moments[alive, 1 + d :]
    covariance[:, upper[1], upper[0]] = covariance[:, upper[0], upper[1]]
    covariance /= total[:, None, None]
    covariance -= np.einsum("md,me->mde", mean, mean)
    values, vectors = np.linalg.eigh(covariance)  # ascending
    centers[alive] = mean + offset
    W[alive] = vectors[:, :, ::-1][:, :, :q]
    lam[alive] = np.maximum(values[:, ::-1][:, :q], floor)
    sigma2 = np.maximum(values[:, : d - q].mean(axis=1), floor)  # eq. 3
    v_res[alive] = sigma2 * (d - q)


def reference_moments(X: np.ndarray, h: np.ndarray) -> np.ndarray:
    """:func:`epoch_moments` from the weights of :func:`rank_weights`, in numpy (the
    reference the compiled sums are tested against).

    Parameters
    ----------
    X : ndarray, shape (N, d)
    h : ndarray, shape (N, m)

    Returns
    -------
    ndarray, shape (m, 1 + d + d (d + 1) / 2)
    """
    upper = np.triu_indices(X.shape[1])
    return np.c_[h.sum(axis=0), h.T @ X, h.T @ (X[:, upper[0]] * X[:, upper[1]])]
