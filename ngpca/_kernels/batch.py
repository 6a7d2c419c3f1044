"""Compiled (numba) ranking step of batch NGPCA (:mod:`ngpca.batch`): distances, ranks and
rank weights of every pattern for every unit, blocks of patterns at a time.

Within a block the pattern index is innermost, so every loop (the distances of eq. 6 or
eq. 2, the stable ranks by pairwise comparison, the weights) is vectorised over patterns.
:func:`rank_weights` returns the weights (N, m); :func:`chunk_moments` goes on to the
weighted sums the unit update needs, so that nothing of size (N, m) is made, for a chunk
of patterns without the GIL (:func:`ngpca.batch.epoch_moments` runs the chunks on
threads). Compiles on first use.
"""

from __future__ import annotations

import numpy as np
from numba import njit

_BLOCK = 128  # patterns per block


@njit(cache=True)
def _block_ranks(XT, start, nb, centers, W, inverse_lam, sigma2, factor, offset, work, dist,
                 residual, rank):
    """Ranking distances, winner residuals and stable ranks of patterns ``start`` to
    ``start + nb`` for every unit, into ``dist``, ``residual`` and ``rank`` (m, _BLOCK).

    ``work`` (d + 4, _BLOCK) is scratch space. The distance is ``quadratic * factor +
    offset`` (eq. 6 or eq. 2, see :func:`rank_weights`); ranks are stable (ties to the lower
    unit index), as :func:`ngpca._kernels.reference.ranks`.
    """
    d = XT.shape[0]
    m, _, q = W.shape
    xi = work[:d]
    xx, yy, y, quadratic = work[d], work[d + 1], work[d + 2], work[d + 3]
    for j in range(m):  # contiguous one-dimensional views and scalars: the loops vectorise
        xx[:nb] = 0.0
        yy[:nb] = 0.0
        quadratic[:nb] = 0.0
        for i in range(d):
            c = centers[j, i]
            x = XT[i, start : start + nb]
            row = xi[i]
            for b in range(nb):
                row[b] = x[b] - c
                xx[b] += row[b] * row[b]
        for l in range(q):
            y[:nb] = 0.0
            for i in range(d):
                w = W[j, i, l]
                row = xi[i]
                for b in range(nb):
                    y[b] += row[b] * w
            inverse = inverse_lam[j, l]
            for b in range(nb):
                yy[b] += y[b] * y[b]
                quadratic[b] += y[b] * y[b] * inverse
        s2, f, o = sigma2[j], factor[j], offset[j]
        dist_j, residual_j = dist[j], residual[j]
        for b in range(nb):
            res = max(xx[b] - yy[b], 0.0)
            residual_j[b] = res
            dist_j[b] = (quadratic[b] + res / s2) * f + o
    for j in range(m):  # units before j rank higher on ties, units after lower
        rank_j, dist_j = rank[j], dist[j]
        rank_j[:nb] = 0
        for i in range(j):
            dist_i = dist[i]
            for b in range(nb):
                rank_j[b] += dist_i[b] <= dist_j[b]
        for i in range(j + 1, m):
            dist_i = dist[i]
            for b in range(nb):
                rank_j[b] += dist_i[b] < dist_j[b]


@njit(cache=True)
def rank_weights(XT, centers, W, inverse_lam, sigma2, factor, offset, table):
    """Rank weights ``h_ij = table[r_ij]`` and the mean winner reconstruction error.

    Parameters
    ----------
    XT : ndarray, shape (d, N)
        The patterns, transposed (so that a block's coordinates are contiguous).
    centers : ndarray, shape (m, d)
    W : ndarray, shape (m, d, q)
    inverse_lam : ndarray, shape (m, q)
        ``1 / lambda``.
    sigma2 : ndarray, shape (m,)
    factor, offset : ndarray, shape (m,)
        The ranking distance is ``quadratic * factor + offset``: ``V^(2/d)`` and 0 for eq. 6,
        1 and the log volume for eq. 2.
    table : ndarray, shape (m,)
        ``exp(-r / rho)`` for every rank ``r``.

    Returns
    -------
    h : ndarray, shape (N, m)
    error : float
        Mean over patterns of the winner's ``max(xi^T xi - y^T y, 0)``; ranks are stable
        (ties to the lower unit index), as :func:`ngpca._kernels.reference.ranks`.
    """
    d, n = XT.shape
    m = W.shape[0]
    h = np.empty((n, m))
    work = np.empty((d + 4, _BLOCK))
    dist = np.empty((m, _BLOCK))
    residual = np.empty((m, _BLOCK))
    rank = np.empty((m, _BLOCK), np.int64)
    error = 0.0
    for start in range(0, n, _BLOCK):
        nb = min(_BLOCK, n - start)
        _block_ranks(XT, start, nb, centers, W, inverse_lam, sigma2, factor, offset, work,
                     dist, residual, rank)
        for b in range(nb):
            for j in range(m):
                r = rank[j, b]
                h[start + b, j] = table[r]
                if r == 0:
                    error += residual[j, b]
    return h, error / max(n, 1)


@njit(cache=True, nogil=True)
def chunk_moments(XT, start, stop, centers, W, inverse_lam, sigma2, factor, offset, table):
    """The weighted sums of one batch epoch over patterns ``start`` to ``stop``:
    :func:`rank_weights` and the moments of its weights in one pass, nothing of size
    (N, m) made. Releases the GIL, so chunks can run on threads.

    With ``f(x) = (1, x, x_a x_b for a <= b)`` (the pairs in :func:`numpy.triu_indices`
    order), unit ``j`` gets ``sum_i h_ij f(x_i)``: its total weight, first and second
    moments, the patterns added in order. Weights that are exactly 0 add nothing and are
    skipped.

    Parameters
    ----------
    XT, centers, W, inverse_lam, sigma2, factor, offset, table
        As :func:`rank_weights`.
    start, stop : int
        The patterns (columns of ``XT``).

    Returns
    -------
    moments : ndarray, shape (m, 1 + d + d (d + 1) / 2)
        ``sum_i h_ij f(x_i)``.
    best : ndarray of int64, shape (m,)
        Every unit's smallest rank over the patterns (``m`` if there are none).
    error : float
        The sum over the patterns of the winner's ``max(xi^T xi - y^T y, 0)``.
    """
    d = XT.shape[0]
    m = W.shape[0]
    n_features = 1 + d + d * (d + 1) // 2
    moments = np.zeros((m, n_features))
    best = np.full(m, m, np.int64)
    work = np.empty((d + 4, _BLOCK))
    dist = np.empty((m, _BLOCK))
    residual = np.empty((m, _BLOCK))
    rank = np.empty((m, _BLOCK), np.int64)
    weight = np.empty((m, _BLOCK))
    winner_residual = np.empty(_BLOCK)
    features = np.empty(n_features)
    error = 0.0
    for s0 in range(start, stop, _BLOCK):
        nb = min(_BLOCK, stop - s0)
        _block_ranks(XT, s0, nb, centers, W, inverse_lam, sigma2, factor, offset, work, dist,
                     residual, rank)
        winner_residual[:nb] = 0.0
        for j in range(m):
            rank_j, weight_j, residual_j = rank[j], weight[j], residual[j]
            lowest = best[j]
            for b in range(nb):
                r = rank_j[b]
                weight_j[b] = table[r]
                lowest = min(lowest, r)
                if r == 0:
                    winner_residual[b] = residual_j[b]
            best[j] = lowest
        for b in range(nb):
            error += winner_residual[b]
            features[0] = 1.0
            k = 1
            for a in range(d):
                features[k] = XT[a, s0 + b]
                k += 1
            for a in range(d):
                for c in range(a, d):
                    features[k] = XT[a, s0 + b] * XT[c, s0 + b]
                    k += 1
            for j in range(m):
                w = weight[j, b]
                if w != 0.0:
                    for k in range(n_features):
                        moments[j, k] += w * features[k]
    return moments, best, error
