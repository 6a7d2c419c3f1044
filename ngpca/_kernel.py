"""Compiled (numba) kernels: the online training steps and the recall of eq. 8-11, 15.

:func:`online_steps` runs the steps of the numpy reference :func:`ngpca.online.online_steps`
(eq. 1-7, RRLSA with interlocked Gram-Schmidt) with each unit's arithmetic in the same order,
so the two agree to rounding; the loops run over the units, which numba vectorises.
:func:`complete_one` and :func:`complete_batch` evaluate a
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
_ALPHA_FLUSH = 1e-250  # smaller learning rates are set to 0 (see _alphas)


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
    """The loop of :func:`online_steps`; ``ranking`` is the index of its name in RANKINGS.

    The state is copied into unit-last layouts (``C`` (d, m), ``Wt`` (q, d, m), ``L``
    (q, m)) so that the inner loops run over the units, contiguous and vectorisable; each
    unit's arithmetic is the reference's, in the same order. Written back at the end.
    """
    m, d, q = W.shape
    C, Wt, L = _to_unit_last(centers, W, lam)
    xi = np.empty((d, m))
    y = np.empty((q, m))
    residual = np.empty(m)
    dist = np.empty(m)
    alpha = np.empty(m)
    sorted_units = np.empty(m, np.int64)
    scratch = np.empty((3 * d + 2, m))
    W_new = np.empty((q, d, m))
    volume = ranking == _VOLUME
    total = 0.0
    for k in range(order.shape[0]):
        _deviations(P[order[k]], C, Wt, L, v_res, volume, xi, y, residual, dist, scratch)
        _ranks(dist, sorted_units)
        total += residual[sorted_units[0]]
        _alphas(sorted_units, eps_t[k], rho_t[k], alpha)
        for i in range(d):
            for j in range(m):
                C[i, j] += alpha[j] * xi[i, j]  # eq. 1
        _rrlsa(Wt, L, xi, y, alpha, floor, W_new, scratch)
        for j in range(m):
            v_res[j] += alpha[j] * (residual[j] - v_res[j])  # eq. 4
            v_res[j] = max(v_res[j], floor * (d - q))
    _from_unit_last(C, Wt, L, centers, W, lam)
    return total / max(order.shape[0], 1)


@njit(cache=True)
def _to_unit_last(centers, W, lam):
    """Copies of the state with the unit index last: C (d, m), Wt (q, d, m), L (q, m)."""
    m, d, q = W.shape
    C = np.empty((d, m))
    Wt = np.empty((q, d, m))
    L = np.empty((q, m))
    for j in range(m):
        for i in range(d):
            C[i, j] = centers[j, i]
            for l in range(q):
                Wt[l, i, j] = W[j, i, l]
        for l in range(q):
            L[l, j] = lam[j, l]
    return C, Wt, L


@njit(cache=True)
def _from_unit_last(C, Wt, L, centers, W, lam):
    """Write the unit-last copies back into ``centers`` (m, d), ``W`` (m, d, q), ``lam``."""
    m, d, q = W.shape
    for j in range(m):
        for i in range(d):
            centers[j, i] = C[i, j]
            for l in range(q):
                W[j, i, l] = Wt[l, i, j]
        for l in range(q):
            lam[j, l] = L[l, j]


@njit(cache=True)
def _deviations(x, C, Wt, L, v_res, volume, xi, y, residual, dist, scratch):
    """Per unit: ``xi = x - c``, ``y = W^T xi``, reconstruction error and ranking distance.

    ``x`` (d,); writes ``xi`` (d, m), ``y`` (q, m), ``residual`` (m,)
    ``max(xi^T xi - y^T y, 0)`` and ``dist`` (m,): eq. 6 if ``volume`` else eq. 2, with
    ``sigma^2 = v_res / (d - q)`` (eq. 3). Uses three rows of ``scratch``.
    """
    q, d, m = Wt.shape
    xx, yy, mahalanobis = scratch[0], scratch[1], scratch[2]
    xx[:] = 0.0
    yy[:] = 0.0
    mahalanobis[:] = 0.0
    for i in range(d):
        for j in range(m):
            xi[i, j] = x[i] - C[i, j]
            xx[j] += xi[i, j] * xi[i, j]
    for l in range(q):
        y[l, :] = 0.0
        for i in range(d):
            for j in range(m):
                y[l, j] += xi[i, j] * Wt[l, i, j]
        for j in range(m):
            yy[j] += y[l, j] * y[l, j]
            mahalanobis[j] += y[l, j] * y[l, j] * (1.0 / L[l, j])
    for j in range(m):
        sigma2 = v_res[j] / (d - q)
        residual[j] = max(xx[j] - yy[j], 0.0)
        log_volume = 0.0
        for l in range(q):
            log_volume += np.log(L[l, j])
        log_volume += (d - q) * np.log(sigma2)
        quadratic = mahalanobis[j] + residual[j] / sigma2
        if volume:
            dist[j] = quadratic * np.exp(log_volume / d)  # eq. 6-7
        else:
            dist[j] = quadratic + log_volume  # eq. 2


@njit(cache=True)
def _ranks(dist, sorted_units):
    """The units in increasing order of ``dist`` (m,), ties broken by index (stable).

    ``sorted_units[r]`` is the unit of rank ``r`` (insertion sort, in place).
    """
    m = dist.shape[0]
    for j in range(m):
        k = j
        while k > 0 and dist[sorted_units[k - 1]] > dist[j]:
            sorted_units[k] = sorted_units[k - 1]
            k -= 1
        sorted_units[k] = j


@njit(cache=True)
def _alphas(sorted_units, eps, rho, alpha):
    """``alpha_j = eps exp(-r_j / rho)`` of eq. 1 from the units in rank order.

    An ``alpha`` below ``_ALPHA_FLUSH`` is set to 0: what it adds is far below the rounding
    of any state entry, but its products are subnormal numbers, which cost the CPU about
    a hundred times a normal operation. Once one rank is flushed, the higher ranks are too.
    """
    m = sorted_units.shape[0]
    a = eps
    for r in range(m):
        if a > 0.0:
            a = eps * np.exp(-r / rho)
            if a < _ALPHA_FLUSH:
                a = 0.0
        alpha[sorted_units[r]] = a


@njit(cache=True)
def _rrlsa(Wt, L, xi, y, alpha, floor, W_new, scratch):
    """One RRLSA step (eq. 5) with interlocked Gram-Schmidt on every unit, in place.

    The arithmetic of :func:`ngpca.online.rrlsa_step` in unit-last layout: ``Wt``
    (q, d, m), ``L`` (q, m), ``xi`` (d, m) the deviations from the old centres, ``y`` (q, m)
    ``= W^T xi``, ``alpha`` (m,). ``W_new`` (q, d, m) and ``scratch`` (3d + 2, m) are
    workspace: the deflated patterns ``x^(l)``, the candidates ``w~_l`` and their norms.
    """
    q, d, m = Wt.shape
    x = scratch[:d]
    w = scratch[d : 2 * d]
    column = scratch[2 * d : 3 * d]
    norm = scratch[3 * d]
    dot = scratch[3 * d + 1]
    x[:] = xi
    for l in range(q):
        for i in range(d):
            for j in range(m):
                w[i, j] = (1.0 - alpha[j]) * L[l, j] * Wt[l, i, j] + alpha[j] * y[l, j] * x[i, j]
        _column_norms(w, norm)
        for j in range(m):
            L[l, j] = max(norm[j], floor)
        for i in range(d):
            for j in range(m):
                x[i, j] = x[i, j] - y[l, j] * Wt[l, i, j]
        if l > 0:
            _orthogonalise(w, W_new, l, dot)
            _column_norms(w, norm)
        for j in range(m):
            if norm[j] < 1e-12 * max(L[l, j], 1e-300):
                norm[j] = _keep_old_direction(Wt, W_new, l, j, w)
        for i in range(d):
            for j in range(m):
                W_new[l, i, j] = w[i, j] / norm[j]
    for j in range(m):
        _sort_eigenpairs(L, W_new, j, column)
    Wt[:] = W_new


@njit(cache=True)
def _column_norms(w, norm):
    """Euclidean norm of every column of ``w`` (d, m) into ``norm`` (m,)."""
    d, m = w.shape
    norm[:] = 0.0
    for i in range(d):
        for j in range(m):
            norm[j] += w[i, j] * w[i, j]
    for j in range(m):
        norm[j] = np.sqrt(norm[j])


@njit(cache=True)
def _orthogonalise(w, W_new, l, dot):
    """Gram-Schmidt: remove from each column of ``w`` (d, m) its parts along
    ``W_new[:l]`` (l, d, m), one vector after the other; ``dot`` (m,) is scratch."""
    d, m = w.shape
    for k in range(l):
        dot[:] = 0.0
        for i in range(d):
            for j in range(m):
                dot[j] += W_new[k, i, j] * w[i, j]
        for i in range(d):
            for j in range(m):
                w[i, j] = w[i, j] - dot[j] * W_new[k, i, j]


@njit(cache=True)
def _keep_old_direction(Wt, W_new, l, j, w):
    """Unit ``j``'s candidate vanished: use its old ``w_l`` orthogonalised instead.

    Overwrites column ``j`` of ``w`` (d, m) and returns its norm.
    """
    d = w.shape[0]
    for i in range(d):
        w[i, j] = Wt[l, i, j]
    for k in range(l):
        s = 0.0
        for i in range(d):
            s += W_new[k, i, j] * w[i, j]
        for i in range(d):
            w[i, j] = w[i, j] - s * W_new[k, i, j]
    s = 0.0
    for i in range(d):
        s += w[i, j] * w[i, j]
    return np.sqrt(s)


@njit(cache=True)
def _sort_eigenpairs(L, W, j, column):
    """Stable insertion sort of unit ``j``'s eigenpairs by decreasing ``L[:, j]``.

    ``L`` (q, m); the vectors ``W[:, :, j]`` (q, d, m) move with their eigenvalues;
    ``column`` (d, m) is scratch (its column ``j`` is used).
    """
    q, d, m = W.shape
    for l in range(1, q):
        key = L[l, j]
        if not L[l - 1, j] < key:
            continue
        for i in range(d):
            column[i, j] = W[l, i, j]
        k = l
        while k > 0 and L[k - 1, j] < key:
            L[k, j] = L[k - 1, j]
            for i in range(d):
                W[k, i, j] = W[k - 1, i, j]
            k -= 1
        L[k, j] = key
        for i in range(d):
            W[k, i, j] = column[i, j]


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
