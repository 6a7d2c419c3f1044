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


def pack(centers, A, G, log_terms, M) -> np.ndarray:
    """One contiguous buffer of a recall's arrays, the layout :func:`unpack` reads.

    A compiled call's cost is mostly checking its arguments' types (about 0.2 us an array),
    so the per-step kernels take this one buffer instead of five arrays.
    """
    return np.concatenate([a.ravel() for a in (centers, A, G, log_terms, M)])


@njit(cache=True)
def unpack(packed, m, d, s):
    """Views ``centers`` (m, d), ``A`` (m, s, d), ``G`` (m, d, d), ``log_terms`` (m,) and
    ``M`` (d, s) of a buffer made by :func:`pack`."""
    sizes = np.array([m * d, m * s * d, m * d * d, m, d * s])
    ends = np.cumsum(sizes)
    return (packed[: ends[0]].reshape((m, d)),
            packed[ends[0] : ends[1]].reshape((m, s, d)),
            packed[ends[1] : ends[2]].reshape((m, d, d)),
            packed[ends[2] : ends[3]],
            packed[ends[3] : ends[4]].reshape((d, s)))


@njit(cache=True)
def complete_one(p, packed, m, s):
    """Completed pattern and winner for one offset (``ConstrainedRecall.complete_reference``).

    Parameters
    ----------
    p : ndarray, shape (d,)
        Offset of eq. 9.
    packed : ndarray
        The recall's ``centers`` (m, d), ``A_j`` of eq. 11 (m, s, d), ``G`` (m, d, d) the
        quadratic part of eq. 8 at each unit's minimiser, ``log_terms`` (m,)
        ``ln det Lambda_j + (d - q) ln sigma_j^2`` and ``M`` (d, s), as :func:`pack`.
    m, s : int
        Units and free parameters.

    Returns
    -------
    z : ndarray, shape (d,)
        ``z* = M eta_j* + p`` (eq. 15).
    winner : int
        -1 if ``p`` is not finite (then ``z`` is undefined).
    energy : float
        The winner's potential (eq. 8 at its minimiser).
    """
    d = p.shape[0]
    Z = np.empty((1, d))
    for i in range(d):
        if not np.isfinite(p[i]):
            return Z[0], -1, np.nan
    centers, A, G, log_terms, M = unpack(packed, m, d, s)
    winner, energy = _winner(p, centers, G, log_terms, Z[0])
    _complete_row(p.reshape(1, d), 0, centers, A, M, winner, Z)
    return Z[0], winner, energy


@njit(cache=True)
def complete_gated(p, packed, s, packed_current, s_current, start, stop, threshold):
    """Two completions of eq. 9-11, 15 in one pass over the units, and a test between them.

    The completion of ``p`` with the recall ``packed``, and the completion of
    ``p_current``, ``p`` with every entry outside ``start:stop`` set to 0, with the recall
    ``packed_current`` (both as :func:`pack`, ``m`` units each). Where the winners'
    potentials differ by more than ``threshold`` (``not E - E_current <= threshold``) the
    second is returned, else the first: :meth:`ngpca.sequence.Reproducer.predict`'s memory
    test. Each completion's arithmetic is that of :func:`complete_one`.

    Returns
    -------
    z : ndarray, shape (d,)
    winner : int
        -1 if ``p`` is not finite (then ``z`` is undefined).
    """
    d = p.shape[0]
    Z = np.empty((1, d))
    for i in range(d):
        if not np.isfinite(p[i]):
            return Z[0], -1
    m = (packed.shape[0] - d * s) // (d + s * d + d * d + 1)
    centers, A, G, log_terms, M = unpack(packed, m, d, s)
    _, A_current, G_current, log_current, M_current = unpack(packed_current, m, d, s_current)
    p_current = np.zeros((1, d))
    p_current[0, start:stop] = p[start:stop]
    pi = np.empty(d)
    pi_current = np.empty(d)
    best, best_current = 0, 0
    best_energy, best_energy_current = np.inf, np.inf
    for j in range(m):
        for i in range(d):
            pi[i] = p[i] - centers[j, i]
            pi_current[i] = p_current[0, i] - centers[j, i]
        energy, energy_current = 0.0, 0.0
        for i in range(d):
            row, row_current = 0.0, 0.0
            for k in range(d):
                row += G[j, i, k] * pi[k]
                row_current += G_current[j, i, k] * pi_current[k]
            energy += pi[i] * row
            energy_current += pi_current[i] * row_current
        energy += log_terms[j]
        energy_current += log_current[j]
        if energy < best_energy or j == 0:
            best, best_energy = j, energy
        if energy_current < best_energy_current or j == 0:
            best_current, best_energy_current = j, energy_current
    if not best_energy - best_energy_current <= threshold:
        _complete_row(p_current, 0, centers, A_current, M_current, best_current, Z)
        return Z[0], best_current
    _complete_row(p.reshape(1, d), 0, centers, A, M, best, Z)
    return Z[0], best


def known_subspace(M, G, centers):
    """What :func:`complete_batch` needs besides the recall's arrays, made once per ``M``.

    ``G_j M = 0`` (the potential at the minimiser does not change when ``p`` moves along
    the free directions), so with an orthonormal basis ``N`` (d, r), ``r = d - s``, of the
    directions orthogonal to ``M``: ``pi^T G_j pi = v^T H_j v`` with ``v = N^T pi`` and
    ``H_j = N^T G_j N``.

    Returns
    -------
    N : ndarray, shape (d, r)
    H : ndarray, shape (m, r, r)
    Uc : ndarray, shape (m, r)
        ``N^T c_j``.
    """
    N = np.ascontiguousarray(np.linalg.svd(M)[0][:, M.shape[1] :])  # (d, r)
    return N, np.ascontiguousarray(N.T @ G @ N), np.ascontiguousarray(centers @ N)


_BLOCK = 64  # patterns whose energies are evaluated together (the vectorised loop)


@njit(cache=True)
def complete_batch(P, centers, A, log_terms, M, N, H, Uc):
    """:func:`complete_one` for every row of ``P`` (n, d), in the known subspace.

    The energies cost ``r (r + 1) / 2`` products per unit and pattern in the known subspace
    of :func:`known_subspace`, evaluated for blocks of ``_BLOCK`` patterns at once.

    Parameters
    ----------
    P : ndarray, shape (n, d)
        Offsets of eq. 9.
    centers, A, log_terms, M
        As :func:`complete_one`.
    N, H, Uc
        From :func:`known_subspace`: ``N`` (d, r) spans the known directions, ``H``
        (m, r, r) holds ``N^T G_j N``, ``Uc`` (m, r) is ``N^T c_j``.

    Returns
    -------
    Z : ndarray, shape (n, d)
    winner : ndarray of int64, shape (n,)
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
