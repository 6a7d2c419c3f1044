"""Compiled (numba) kernels: the online training steps and the recall of eq. 8-11, 15.

:func:`online_steps` runs exactly the steps of the numpy reference
:func:`ngpca.online.online_steps` (eq. 1-7, RRLSA with interlocked Gram-Schmidt) one unit at
a time without temporary arrays; :func:`complete_one` and :func:`complete_batch` evaluate a
:class:`ngpca.recall.ConstrainedRecall` for one offset or many. All kernels are
``@njit(cache=True)`` in float64 and compile lazily on their first call (importing this
module compiles nothing); the compiled code is cached on disk beside this file.

Shapes: ``m`` units, ``d`` dimensions, ``q`` principal components, ``s`` free parameters.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .online import RANKINGS

_VOLUME = RANKINGS.index("volume")  # the int code of ``ranking`` seen by the compiled loop


def online_steps(P, order, eps_t, rho_t, centers, W, lam, v_res, floor: float, ranking: str):
    """Compiled :func:`ngpca.online.online_steps`: the same signature, semantics and result.

    Parameters
    ----------
    P : ndarray, shape (N, d)
        Training patterns.
    order : ndarray of int, shape (n,)
        Indices into ``P`` of the patterns to present, in order.
    eps_t, rho_t : ndarray, shape (n,)
        Learning rate and neighbourhood range of eq. 1 at each step.
    centers : ndarray, shape (m, d), updated in place
    W : ndarray, shape (m, d, q), updated in place
    lam : ndarray, shape (m, q), updated in place
    v_res : ndarray, shape (m,), updated in place
    floor : float
        Smallest eigenvalue and ``sigma^2`` allowed.
    ranking : {"volume", "potential"}
        Rank units by eq. 6 or by eq. 2.

    Returns
    -------
    float
        Mean winner reconstruction error over these steps.
    """
    if ranking not in RANKINGS:
        raise ValueError(f"ranking must be one of {list(RANKINGS)}; got {ranking!r}")
    for name, arr in (("centers", centers), ("W", W), ("lam", lam), ("v_res", v_res)):
        if arr.dtype != np.float64 or not arr.flags.c_contiguous:
            raise ValueError(f"{name} must be a C-contiguous float64 array (updated in place)")
    return _online_steps(
        np.ascontiguousarray(P, dtype=np.float64),
        np.ascontiguousarray(order, dtype=np.int64),
        np.ascontiguousarray(eps_t, dtype=np.float64),
        np.ascontiguousarray(rho_t, dtype=np.float64),
        centers, W, lam, v_res, float(floor), RANKINGS.index(ranking),
    )


@njit(cache=True)
def _online_steps(P, order, eps_t, rho_t, centers, W, lam, v_res, floor, ranking):
    """The loop of :func:`online_steps`; ``ranking`` is the index of its name in RANKINGS."""
    m, d, q = W.shape
    xi = np.empty((m, d))
    y = np.empty((m, q))
    residual = np.empty(m)
    dist = np.empty(m)
    rank = np.empty(m, np.int64)
    sorted_units = np.empty(m, np.int64)
    W_new = np.empty((d, q))
    x_deflated = np.empty(d)
    w = np.empty(d)
    total = 0.0
    for k in range(order.shape[0]):
        _deviations(P[order[k]], centers, W, lam, v_res, ranking == _VOLUME, xi, y, residual,
                    dist)
        _ranks(dist, sorted_units, rank)
        total += residual[sorted_units[0]]
        for j in range(m):
            alpha = eps_t[k] * np.exp(-rank[j] / rho_t[k])  # eq. 1
            for i in range(d):
                centers[j, i] += alpha * xi[j, i]
            _rrlsa_unit(W[j], lam[j], xi[j], y[j], alpha, floor, W_new, x_deflated, w)
            v_res[j] += alpha * (residual[j] - v_res[j])  # eq. 4
            v_res[j] = max(v_res[j], floor * (d - q))
    return total / max(order.shape[0], 1)


@njit(cache=True)
def _deviations(x, centers, W, lam, v_res, volume, xi, y, residual, dist):
    """Per unit: ``xi = x - c``, ``y = W^T xi``, reconstruction error and ranking distance.

    Writes ``xi`` (m, d), ``y`` (m, q), ``residual`` (m,) ``max(xi^T xi - y^T y, 0)`` and
    ``dist`` (m,): eq. 6 if ``volume`` else eq. 2, with ``sigma^2 = v_res / (d - q)`` (eq. 3).
    """
    m, d, q = W.shape
    for j in range(m):
        xx = 0.0
        for i in range(d):
            xi[j, i] = x[i] - centers[j, i]
            xx += xi[j, i] * xi[j, i]
        yy = 0.0
        mahalanobis = 0.0
        log_det = 0.0
        for l in range(q):
            s = 0.0
            for i in range(d):
                s += xi[j, i] * W[j, i, l]
            y[j, l] = s
            yy += s * s
            mahalanobis += s * s * (1.0 / lam[j, l])
            log_det += np.log(lam[j, l])
        sigma2 = v_res[j] / (d - q)
        residual[j] = max(xx - yy, 0.0)
        quadratic = mahalanobis + residual[j] / sigma2
        log_volume = log_det + (d - q) * np.log(sigma2)
        if volume:
            dist[j] = quadratic * np.exp(log_volume / d)  # eq. 6-7
        else:
            dist[j] = quadratic + log_volume  # eq. 2


@njit(cache=True)
def _ranks(dist, sorted_units, rank):
    """Rank of every unit, 0 for the smallest ``dist`` (stable: ties broken by index).

    ``sorted_units`` receives the units in increasing order of ``dist`` (insertion sort),
    ``rank`` its inverse permutation.
    """
    m = dist.shape[0]
    for j in range(m):
        k = j
        while k > 0 and dist[sorted_units[k - 1]] > dist[j]:
            sorted_units[k] = sorted_units[k - 1]
            k -= 1
        sorted_units[k] = j
    for r in range(m):
        rank[sorted_units[r]] = r


@njit(cache=True)
def _rrlsa_unit(W, lam, xi, y, alpha, floor, W_new, x, w):
    """One RRLSA step (eq. 5) with interlocked Gram-Schmidt on one unit, in place.

    The same arithmetic as :func:`ngpca.online.rrlsa_step` for a single unit: ``W`` (d, q),
    ``lam`` (q,), ``xi`` (d,) the deviation from the old centre, ``y`` (q,) ``= W^T xi``.
    ``W_new`` (d, q), ``x`` (d,) and ``w`` (d,) are scratch: the new vectors, the deflated
    pattern ``x^(l)`` and the candidate ``w~_l``.
    """
    d, q = W.shape
    x[:] = xi
    for l in range(q):
        for i in range(d):
            w[i] = (1.0 - alpha) * lam[l] * W[i, l] + alpha * y[l] * x[i]
        lam[l] = max(_norm(w), floor)
        for i in range(d):
            x[i] = x[i] - y[l] * W[i, l]
        _orthogonalise(w, W_new, l)
        norm = _norm(w)
        if norm < 1e-12 * max(lam[l], 1e-300):  # lost: keep the old direction
            for i in range(d):
                w[i] = W[i, l]
            _orthogonalise(w, W_new, l)
            norm = _norm(w)
        for i in range(d):
            W_new[i, l] = w[i] / norm
    _sort_eigenpairs(lam, W_new, w)
    W[:] = W_new


@njit(cache=True)
def _orthogonalise(w, W_new, l):
    """Gram-Schmidt: remove from ``w`` (d,) its parts along the columns ``W_new[:, :l]``."""
    d = w.shape[0]
    for k in range(l):
        s = 0.0
        for i in range(d):
            s += W_new[i, k] * w[i]
        for i in range(d):
            w[i] = w[i] - s * W_new[i, k]


@njit(cache=True)
def _norm(w):
    """Euclidean norm of ``w`` (d,)."""
    s = 0.0
    for i in range(w.shape[0]):
        s += w[i] * w[i]
    return np.sqrt(s)


@njit(cache=True)
def _sort_eigenpairs(lam, W, column):
    """Stable insertion sort of the eigenpairs by decreasing ``lam`` (q,), in place.

    The columns of ``W`` (d, q) move with their eigenvalues; ``column`` (d,) is scratch.
    """
    d, q = W.shape
    for l in range(1, q):
        key = lam[l]
        column[:] = W[:, l]
        k = l
        while k > 0 and lam[k - 1] < key:
            lam[k] = lam[k - 1]
            W[:, k] = W[:, k - 1]
            k -= 1
        lam[k] = key
        W[:, k] = column


@njit(cache=True)
def _winner(p, centers, G, log_terms):
    """Unit with the smallest eq. 8 at its own minimiser: ``pi^T G_j pi + log_terms_j``.

    ``pi = p - c_j``; the first unit wins ties, as :func:`numpy.argmin`.
    """
    m, d = centers.shape
    pi = np.empty(d)
    best = 0
    best_energy = np.inf
    for j in range(m):
        for i in range(d):
            pi[i] = p[i] - centers[j, i]
        energy = 0.0
        for i in range(d):
            row = 0.0
            for k in range(d):
                row += G[j, i, k] * pi[k]
            energy += pi[i] * row
        energy += log_terms[j]
        if energy < best_energy or j == 0:
            best = j
            best_energy = energy
    return best


@njit(cache=True)
def _complete_into(p, centers, A, M, winner, z):
    """``z = M A_j (p - c_j) + p`` (eq. 10, 15) for unit ``j = winner``, written into ``z``."""
    s, d = A.shape[1], A.shape[2]
    for i in range(d):
        z[i] = p[i]
    for a in range(s):
        eta = 0.0
        for i in range(d):
            eta += A[winner, a, i] * (p[i] - centers[winner, i])
        for i in range(d):
            z[i] += M[i, a] * eta


@njit(cache=True)
def complete_one(p, centers, A, G, log_terms, M):
    """Completed pattern and winner for one offset, as ``ConstrainedRecall.complete``.

    Parameters
    ----------
    p : ndarray, shape (d,)
        Offset of eq. 9.
    centers : ndarray, shape (m, d)
    A : ndarray, shape (m, s, d)
        ``A_j`` of eq. 11.
    G : ndarray, shape (m, d, d)
        Quadratic part of eq. 8 at each unit's minimiser.
    log_terms : ndarray, shape (m,)
        ``ln det Lambda_j + (d - q) ln sigma_j^2``.
    M : ndarray, shape (d, s)

    Returns
    -------
    z : ndarray, shape (d,)
        ``z* = M eta_j* + p`` (eq. 15).
    winner : int
    """
    winner = _winner(p, centers, G, log_terms)
    z = np.empty(p.shape[0])
    _complete_into(p, centers, A, M, winner, z)
    return z, winner


@njit(cache=True)
def complete_batch(P, centers, A, G, log_terms, M):
    """:func:`complete_one` for every row of ``P`` (n, d).

    Returns
    -------
    Z : ndarray, shape (n, d)
    winner : ndarray of int64, shape (n,)
    """
    n = P.shape[0]
    Z = np.empty(P.shape)
    winner = np.empty(n, np.int64)
    for k in range(n):
        winner[k] = _winner(P[k], centers, G, log_terms)
        _complete_into(P[k], centers, A, M, winner[k], Z[k])
    return Z, winner
