"""Compiled (numba) recall of eq. 8-11, 15; the training kernel is :mod:`ngpca._online_kernel`.

:func:`complete_one` and :func:`complete_batch` evaluate a
:class:`ngpca.recall.ConstrainedRecall` for one offset or many. All kernels are
``@njit(cache=True)`` in float64 and compile lazily on their first call (importing this
module compiles nothing); the compiled code is cached on disk beside this file.

Shapes: ``m`` units, ``d`` dimensions, ``q`` principal components, ``s`` free parameters.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _winner(p, centers, G, log_terms, pi):
    """Unit with the smallest eq. 8 at its own minimiser, ``pi^T G_j pi + log_terms_j``, and
    that smallest potential.

    ``pi = p - c_j`` goes through the scratch ``pi`` (d,); the first unit wins ties, as
    :func:`numpy.argmin`.
    """
    m, d = centers.shape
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
    return best, best_energy


@njit(cache=True)
def complete_one(p, centers, A, G, log_terms, M):
    """Completed pattern and winner for one offset (``ConstrainedRecall.complete_reference``).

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
    energy : float
        The winner's potential (eq. 8 at its minimiser).
    """
    Z = np.empty((1, p.shape[0]))
    winner, energy = _winner(p, centers, G, log_terms, Z[0])
    _complete_row(p.reshape(1, p.shape[0]), 0, centers, A, M, winner, Z)
    return Z[0], winner, energy


def complete_batch(P, centers, A, G, log_terms, M):
    """:func:`complete_one` for every row of ``P`` (n, d), in the known subspace.

    ``G_j M = 0`` (the potential at the minimiser does not change when ``p`` moves along
    the free directions), so with an orthonormal basis ``N`` (d, r), ``r = d - s``, of the
    directions orthogonal to ``M``: ``pi^T G_j pi = v^T H_j v`` with ``v = N^T pi`` and
    ``H_j = N^T G_j N``. The energies then cost ``r (r + 1) / 2`` products per unit and
    pattern, evaluated for blocks of patterns at once.

    Parameters
    ----------
    P : ndarray, shape (n, d)
        Offsets of eq. 9.
    centers, A, G, log_terms, M
        As :func:`complete_one`.

    Returns
    -------
    Z : ndarray, shape (n, d)
    winner : ndarray of int64, shape (n,)
    """
    N = np.ascontiguousarray(np.linalg.svd(M)[0][:, M.shape[1] :])  # (d, r)
    H = np.ascontiguousarray(N.T @ G @ N)
    return _complete_rows(P, centers, A, log_terms, M, N, H, centers @ N)


_BLOCK = 64  # patterns whose energies are evaluated together (the vectorised loop)


@njit(cache=True)
def _complete_rows(P, centers, A, log_terms, M, N, H, Uc):
    """The loop of :func:`complete_batch`.

    ``N`` (d, r) spans the known directions, ``H`` (m, r, r) holds ``N^T G_j N``, ``Uc``
    (m, r) is ``N^T c_j``.
    """
    n, d = P.shape
    m, r = Uc.shape
    U = np.empty((r, _BLOCK))
    V = np.empty((r, _BLOCK))
    energy = np.empty(_BLOCK)
    best_energy = np.empty(_BLOCK)
    best = np.empty(_BLOCK, np.int64)
    Z = np.empty((n, d))
    winner = np.empty(n, np.int64)
    for start in range(0, n, _BLOCK):
        nb = min(_BLOCK, n - start)
        for a in range(r):
            for b in range(nb):
                U[a, b] = 0.0
            for i in range(d):
                for b in range(nb):
                    U[a, b] += N[i, a] * P[start + b, i]
        best_energy[:] = np.inf
        best[:] = 0
        for j in range(m):
            for a in range(r):
                for b in range(nb):
                    V[a, b] = U[a, b] - Uc[j, a]
            energy[:] = log_terms[j]
            for a in range(r):
                for c in range(a, r):
                    h = H[j, a, c] if c == a else H[j, a, c] + H[j, c, a]
                    for b in range(nb):
                        energy[b] += h * V[a, b] * V[c, b]
            for b in range(nb):
                if energy[b] < best_energy[b]:
                    best_energy[b] = energy[b]
                    best[b] = j
        for b in range(nb):
            winner[start + b] = best[b]
            _complete_row(P, start + b, centers, A, M, best[b], Z)
    return Z, winner


@njit(cache=True)
def _complete_row(P, row, centers, A, M, winner, Z):
    """``Z[row] = M A_j (P[row] - c_j) + P[row]`` (eq. 10, 15) for unit ``j = winner``."""
    s, d = A.shape[1], A.shape[2]
    for i in range(d):
        Z[row, i] = P[row, i]
    for a in range(s):
        eta = 0.0
        for i in range(d):
            eta += A[winner, a, i] * (P[row, i] - centers[winner, i])
        for i in range(d):
            Z[row, i] += M[i, a] * eta
