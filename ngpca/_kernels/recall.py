"""Compiled (numba) recall of eq. 8-11, 15; the training kernel is :mod:`ngpca._kernels.generic`.

:func:`complete_one` and :func:`complete_batch` evaluate a
:class:`ngpca.recall.ConstrainedRecall` for one offset or many, :func:`pull_in` moves a
completion to the edge of its unit's support; a reproduction's steps and its closed loop
are :mod:`ngpca._kernels.rollout`. All kernels are
``@njit(cache=True)`` in float64 and compile lazily on their first call (importing this
module compiles nothing); the compiled code is cached on disk beside this file.

``G_j M = 0`` (the potential at the minimiser does not change when ``p`` moves along the
free directions), so with an orthonormal basis ``N`` (d, r), ``r = d - s``, of the
directions orthogonal to ``M``: ``pi^T G_j pi = v^T H_j v`` with ``v = N^T p - N^T c_j`` and
``H_j = N^T G_j N``. Every kernel evaluates the energies so, in ``r (r + 1) / 2`` products
per unit, with the same arithmetic for one offset and for many.

Shapes: ``m`` units, ``d`` dimensions, ``q`` principal components, ``s`` free parameters,
``r = d - s`` known directions.
"""

from __future__ import annotations

import numpy as np
from numba import njit


def pack(centers, A, log_terms, M, G) -> np.ndarray:
    """One contiguous buffer of a recall's arrays, the layout :func:`unpack` reads.

    Besides ``centers`` (m, d), ``A`` (m, s, d), ``log_terms`` (m,) and ``M`` (d, s) it holds
    the known subspace made from ``G`` (m, d, d): ``N`` (d, r), ``H = N^T G_j N`` (r, r, m)
    and ``Uc = N^T c_j`` (r, m), unit index last. A compiled call's cost is mostly checking
    its arguments' types, so the per-step kernels take this one buffer, not seven arrays.
    """
    N = np.linalg.svd(M)[0][:, M.shape[1] :]
    H = (N.T @ G @ N).transpose(1, 2, 0)  # unit-last: the energy loops run over the units
    return np.concatenate([np.ascontiguousarray(a).ravel()
                           for a in (centers, A, log_terms, M, N, H, (centers @ N).T)])


@njit(cache=True)
def unpack(packed, m, d, s):
    """Views ``centers``, ``A``, ``log_terms``, ``M``, ``N``, ``H``, ``Uc`` of a buffer made
    by :func:`pack`."""
    r = d - s
    _, e0, e1, e2, e3, e4, e5 = _offsets(m, d, s)
    return (packed[:e0].reshape((m, d)), packed[e0:e1].reshape((m, s, d)), packed[e1:e2],
            packed[e2:e3].reshape((d, s)), packed[e3:e4].reshape((d, r)),
            packed[e4:e5].reshape((r, r, m)), packed[e5 : e5 + m * r].reshape((r, m)))


@njit(cache=True)
def _units(packed, d, s):
    """The number of units of a buffer made by :func:`pack`."""
    r = d - s
    return (packed.shape[0] - d * s - d * r) // (d + s * d + 1 + r * r + r)


@njit(cache=True)
def _offsets(m, d, s):
    """Where ``centers``, ``A``, ``log_terms``, ``M``, ``N``, ``H``, ``Uc`` start in a
    buffer made by :func:`pack` (the layout of :func:`unpack`)."""
    r = d - s
    e0 = m * d
    e1 = e0 + m * s * d
    e2 = e1 + m
    e3 = e2 + d * s
    e4 = e3 + d * r
    return 0, e0, e1, e2, e3, e4, e4 + m * r * r


@njit(cache=True)
def _winner(p, packed, d, s):
    """Unit with the smallest eq. 8 at its own minimiser and that smallest potential
    (:func:`_winner_into` with its scratch space made here)."""
    m = _units(packed, d, s)
    return _winner_into(p, packed, d, s, np.empty(m), np.empty((d - s, m)))


@njit(cache=True)
def _winner_into(p, packed, d, s, energy, V):
    """Unit with the smallest eq. 8 at its own minimiser and that smallest potential.

    ``v^T H_j v + log_terms_j`` with ``v = N^T p - Uc_j`` (the module docstring), each
    unit's sum in the order of :func:`complete_batch`, the loops over the units innermost
    (vectorised); the first unit wins ties, as :func:`numpy.argmin`. ``energy`` (m,) and
    ``V`` (at least r rows, m) are scratch space, so that a loop of steps allocates none.
    """
    m = _units(packed, d, s)
    _, _, o_log, _, o_N, o_H, o_Uc = _offsets(m, d, s)
    r = d - s
    for j in range(m):
        energy[j] = packed[o_log + j]
    for a in range(r):
        u = 0.0
        for i in range(d):
            u += packed[o_N + i * r + a] * p[i]
        for j in range(m):
            V[a, j] = u - packed[o_Uc + a * m + j]
    for a in range(r):
        for c in range(a, r):
            h0, h1 = o_H + (a * r + c) * m, o_H + (c * r + a) * m
            if c == a:
                for j in range(m):
                    energy[j] += packed[h0 + j] * V[a, j] * V[c, j]
            else:
                for j in range(m):
                    energy[j] += (packed[h0 + j] + packed[h1 + j]) * V[a, j] * V[c, j]
    best = 0
    for j in range(1, m):
        if energy[j] < energy[best]:
            best = j
    return best, energy[best]


@njit(cache=True)
def _complete_packed(p, packed, d, s, winner, z):
    """``z = M A_j (p - c_j) + p`` (eq. 10, 15) for unit ``j = winner`` of ``packed``; the
    arithmetic of :func:`_complete_row`."""
    _, o_A, _, o_M, _, _, _ = _offsets(_units(packed, d, s), d, s)
    for i in range(d):
        z[i] = p[i]
    for a in range(s):
        eta = 0.0
        row = o_A + (winner * s + a) * d
        for i in range(d):
            eta += packed[row + i] * (p[i] - packed[winner * d + i])
        for i in range(d):
            z[i] += packed[o_M + i * s + a] * eta


@njit(cache=True)
def _finite(p):
    """Whether every entry of ``p`` (d,) is finite."""
    for i in range(p.shape[0]):  # noqa: SIM110 (a generator would not compile)
        if not np.isfinite(p[i]):
            return False
    return True


@njit(cache=True)
def complete_one(p, packed, s):
    """Completed pattern and winner for one offset (``ConstrainedRecall.complete_reference``).

    Parameters
    ----------
    p : ndarray, shape (d,)
        Offset of eq. 9.
    packed : ndarray
        The recall's arrays (:func:`pack`): ``centers``, ``A_j`` of eq. 11, ``log_terms``
        ``ln det Lambda_j + (d - q) ln sigma_j^2``, ``M`` and the known subspace.
    s : int
        Free parameters (columns of ``M``).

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
    if not _finite(p):
        return Z[0], -1, np.nan
    winner, energy = _winner(p, packed, d, s)
    _complete_packed(p, packed, d, s, winner, Z[0])
    return Z[0], winner, energy


@njit(cache=True, inline="always")
def pull_in(z, packed, d, s, winner, energy, limit):
    """A completion ``z`` (d,) of unit ``winner`` of ``packed``, with the winner's potential
    ``energy``, moved in place to the edge of the unit's support: where the known part's
    squared Mahalanobis distance (``energy`` less the unit's log term) ``m2`` exceeds
    ``limit``, ``z = c + sqrt(limit / m2) (z - c)``.

    The completion is affine in the offset, ``z(p) - c = (I + M A)(p - c)``, so this is the
    completion of ``p`` pulled towards ``c`` onto the ``limit`` contour
    (:meth:`ngpca.sequence.Reproducer`'s ``support``). An infinite ``limit`` keeps ``z``.
    """
    m = _units(packed, d, s)
    _, _, o_log, _, _, _, _ = _offsets(m, d, s)
    m2 = energy - packed[o_log + winner]
    if m2 > limit:
        alpha = np.sqrt(limit / m2)
        for i in range(d):
            c = packed[winner * d + i]
            z[i] = c + alpha * (z[i] - c)


_BLOCK = 64  # patterns whose energies are evaluated together (the vectorised loop)


@njit(cache=True)
def complete_batch(P, packed, s):
    """:func:`complete_one` for every row of ``P`` (n, d), the same arithmetic, with the
    energies of ``_BLOCK`` patterns evaluated together (vectorised).

    Returns
    -------
    Z : ndarray, shape (n, d)
    winner : ndarray of int64, shape (n,)
    """
    n, d = P.shape
    m = _units(packed, d, s)
    centers, A, log_terms, M, N, H, Uc = unpack(packed, m, d, s)
    r = d - s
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
                    V[a, b] = U[a, b] - Uc[a, j]
            energy[:] = log_terms[j]
            for a in range(r):
                for c in range(a, r):
                    h = H[a, c, j] if c == a else H[a, c, j] + H[c, a, j]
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
