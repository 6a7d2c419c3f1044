"""Compiled (numba) ranking step of batch NGPCA (:mod:`ngpca.batch`): distances, ranks and
rank weights of every pattern for every unit in one pass, blocks of patterns at a time.

Within a block the pattern index is innermost, so every loop (the distances of eq. 6 or
eq. 2, the stable ranks by pairwise comparison, the weights) is vectorised over patterns;
nothing of size (N, m) is made but the weights themselves. Compiles on first use.
"""

from __future__ import annotations

import numpy as np
from numba import njit

_BLOCK = 128  # patterns per block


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
        (ties to the lower unit index), as :func:`ngpca.batch.ranks`.
    """
    d, n = XT.shape
    m, _, q = W.shape
    h = np.empty((n, m))
    dist = np.empty((m, _BLOCK))
    residual = np.empty((m, _BLOCK))
    rank = np.empty((m, _BLOCK), np.int64)
    xi = np.empty((d, _BLOCK))
    xx = np.empty(_BLOCK)
    yy = np.empty(_BLOCK)
    y = np.empty(_BLOCK)
    quadratic = np.empty(_BLOCK)
    error = 0.0
    for start in range(0, n, _BLOCK):
        nb = min(_BLOCK, n - start)
        for j in range(m):
            xx[:nb] = 0.0
            yy[:nb] = 0.0
            quadratic[:nb] = 0.0
            for i in range(d):
                for b in range(nb):
                    xi[i, b] = XT[i, start + b] - centers[j, i]
                    xx[b] += xi[i, b] * xi[i, b]
            for l in range(q):
                y[:nb] = 0.0
                for i in range(d):
                    for b in range(nb):
                        y[b] += xi[i, b] * W[j, i, l]
                for b in range(nb):
                    yy[b] += y[b] * y[b]
                    quadratic[b] += y[b] * y[b] * inverse_lam[j, l]
            for b in range(nb):
                res = max(xx[b] - yy[b], 0.0)
                residual[j, b] = res
                dist[j, b] = (quadratic[b] + res / sigma2[j]) * factor[j] + offset[j]
        for j in range(m):  # units before j rank higher on ties, units after lower
            for b in range(nb):
                rank[j, b] = 0
            for i in range(j):
                for b in range(nb):
                    rank[j, b] += dist[i, b] <= dist[j, b]
            for i in range(j + 1, m):
                for b in range(nb):
                    rank[j, b] += dist[i, b] < dist[j, b]
        for b in range(nb):
            for j in range(m):
                r = rank[j, b]
                h[start + b, j] = table[r]
                if r == 0:
                    error += residual[j, b]
    return h, error / max(n, 1)
