"""Online Neural Gas with local PCA, the paper's learning phase (section 2.1-2.2, Fig. 1).

This is the plain numpy reference: one training pattern at a time, every unit updated by
eq. 1 (centres), eq. 5 (one RRLSA step with interlocked Gram-Schmidt, Moeller 2002) and
eq. 4 (residual variance), ranked by eq. 6 (or eq. 2). The compiled kernel in
:mod:`ngpca._kernels.generic` runs the same steps and is tested against this module step by
step.

The unit state is four arrays, updated in place:

``centers`` (m, d), ``W`` (m, d, q) orthonormal columns, ``lam`` (m, q) eigenvalues sorted
in decreasing order, ``v_res`` (m,) total residual variance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..potentials import quadratic_terms, sigma2_from_residual, volume_normalised_distance

RANKINGS = ("volume", "potential")


@dataclass
class Schedule:
    """Exponential decay from ``start`` to ``end`` over ``n_iter`` steps.

    ``value(t) = start * (end / start) ** (t / n_iter)``, as used for the learning rate
    epsilon and the neighbourhood range rho of eq. 1.
    """

    start: float
    end: float
    n_iter: int

    def __call__(self, t: np.ndarray) -> np.ndarray:
        return self.start * (self.end / self.start) ** (np.asarray(t, dtype=float) / self.n_iter)


def initial_units(P: np.ndarray, n_units: int, n_components: int, rng: np.random.Generator):
    """Start state: centres at distinct random patterns, random orthonormal W, spherical units.

    Every eigenvalue and ``sigma^2`` start at the data's mean per-dimension variance, so a
    new unit is a sphere of the data's spread and the first rankings are plain Neural Gas.

    Parameters
    ----------
    P : ndarray, shape (N, d)
        Training patterns; must hold at least ``n_units`` distinct rows.

    Returns
    -------
    centers : ndarray, shape (m, d)
    W : ndarray, shape (m, d, q)
    lam : ndarray, shape (m, q)
    v_res : ndarray, shape (m,)
    """
    d = P.shape[1]
    distinct = distinct_rows(P)
    if len(distinct) < n_units:
        raise ValueError(
            f"need at least n_units={n_units} distinct training patterns; got {len(distinct)}"
        )
    centers = distinct[rng.choice(len(distinct), n_units, replace=False)].copy()
    W = np.linalg.qr(rng.standard_normal((n_units, d, n_components)))[0]
    variance = float(P.var(axis=0).mean())
    lam = np.full((n_units, n_components), variance)
    v_res = np.full(n_units, variance * (d - n_components))
    return centers, np.ascontiguousarray(W), lam, v_res


def distinct_rows(P: np.ndarray) -> np.ndarray:
    """``np.unique(P, axis=0)``: the distinct rows of ``P`` (N, d), sorted lexicographically.

    Where the first column has no ties its order is the lexicographic one and every row is
    distinct, so one sort of that column gives numpy's result at a tenth of its cost (it
    sorts the rows as records); any tie there, or a negative zero anywhere (numpy keeps
    one of ``0.0`` and ``-0.0`` as it sorts), goes to numpy. ``P`` must be finite.
    """
    if len(P) < 2 or (np.signbit(P) & (P == 0.0)).any():
        return np.unique(P, axis=0)
    order = np.argsort(P[:, 0], kind="stable")
    first = P[order, 0]
    if (first[1:] == first[:-1]).any():
        return np.unique(P, axis=0)
    return P[order]


def ranks(distances: np.ndarray) -> np.ndarray:
    """Rank of every unit, 0 for the closest (ties broken by index)."""
    order = np.argsort(distances, kind="stable")
    r = np.empty_like(order)
    r[order] = np.arange(len(order))
    return r


def rrlsa_step(W: np.ndarray, lam: np.ndarray, xi: np.ndarray, alpha: np.ndarray, floor: float):
    """One RRLSA step on every unit, eq. 5, with interlocked Gram-Schmidt (Moeller 2002).

    For l = 1..q, with the old ``W``: ``y_l = w_l^T xi``,
    ``w~_l = (1 - alpha) lam_l w_l + alpha y_l x^(l)``, ``lam_l <- ||w~_l||`` (before
    orthogonalisation), ``x^(l+1) = x^(l) - y_l w_l``; then ``w~_l`` is orthogonalised against
    the already-updated ``w_1..w_{l-1}`` and normalised. Eigenpairs are re-sorted by
    decreasing eigenvalue, eigenvectors permuted with them.

    Parameters
    ----------
    W : ndarray, shape (m, d, q), updated in place
    lam : ndarray, shape (m, q), updated in place
    xi : ndarray, shape (m, d)
        Deviation of the pattern from each unit's (old) centre.
    alpha : ndarray, shape (m,)
        Each unit's learning rate.
    floor : float
        Smallest eigenvalue allowed; a vector that vanishes under Gram-Schmidt is replaced by
        the old one orthogonalised, so W stays orthonormal.
    """
    m, d, q = W.shape
    y = np.einsum("md,mdq->mq", xi, W)
    x = xi.copy()
    W_new = np.empty_like(W)
    a = alpha[:, None]
    for l in range(q):
        w_old = W[:, :, l]
        w_tilde = (1.0 - a) * lam[:, l : l + 1] * w_old + a * y[:, l : l + 1] * x
        lam[:, l] = np.maximum(np.linalg.norm(w_tilde, axis=1), floor)
        x = x - y[:, l : l + 1] * w_old
        for k in range(l):
            w_k = W_new[:, :, k]
            w_tilde = w_tilde - np.einsum("md,md->m", w_k, w_tilde)[:, None] * w_k
        norm = np.linalg.norm(w_tilde, axis=1)
        lost = norm < 1e-12 * np.maximum(lam[:, l], 1e-300)
        if lost.any():  # degenerate step: keep the old direction, re-orthogonalised
            w_tilde[lost] = w_old[lost]
            for k in range(l):
                w_k = W_new[lost, :, k]
                w_tilde[lost] -= np.einsum("md,md->m", w_k, w_tilde[lost])[:, None] * w_k
            norm = np.linalg.norm(w_tilde, axis=1)
        W_new[:, :, l] = w_tilde / norm[:, None]
    order = np.argsort(-lam, axis=1, kind="stable")
    lam[:] = np.take_along_axis(lam, order, axis=1)
    W[:] = np.take_along_axis(W_new, order[:, None, :], axis=2)


def online_step(x, centers, W, lam, v_res, eps: float, rho: float, floor: float, ranking: str,
                rank_floor: float = 0.0):
    """One training step of NGPCA on pattern ``x`` of shape (d,); the state is updated in place.

    Ranking by eq. 6 (``ranking="volume"``) or eq. 2 (``"potential"``), weights
    ``alpha_j = eps exp(-r_j / rho)`` (eq. 1), then for every unit: centre (eq. 1), RRLSA
    (eq. 5) and residual variance ``v_res += alpha (xi^T xi - y^T y - v_res)`` (eq. 4 as
    corrected: the reconstruction error), all from the same ``xi = x - c_j(t)``. With a
    ``rank_floor`` above 0, the units of rank ``r >= 1`` whose ``exp(-r / rho)`` is at most it
    are left as they are (a truncated neighbourhood, :class:`~ngpca.NGPCA`'s ``rank_floor``).

    Returns
    -------
    float
        The winner's reconstruction error ``xi^T xi - y^T y`` before the update (a
        training-progress measure).
    """
    m, d, q = W.shape
    xi = x[None, :] - centers
    sigma2 = sigma2_from_residual(v_res, d, q)
    if ranking == "volume":
        dist = volume_normalised_distance(xi, W, lam, sigma2)
    else:
        dist = quadratic_terms(xi, W, lam, sigma2) + np.log(lam).sum(1) + (d - q) * np.log(sigma2)
    r = ranks(dist)
    alpha = eps * np.exp(-r / rho)
    y = np.einsum("md,mdq->mq", xi, W)
    residual = np.maximum(np.einsum("md,md->m", xi, xi) - np.einsum("mq,mq->m", y, y), 0.0)
    if rank_floor > 0:
        keep = (r == 0) | (np.exp(-r / rho) > rank_floor)
        parts = [a[keep] for a in (centers, W, lam, v_res)]
        _update(*parts, xi[keep], alpha[keep], residual[keep], floor)
        centers[keep], W[keep], lam[keep], v_res[keep] = parts
    else:
        _update(centers, W, lam, v_res, xi, alpha, residual, floor)
    return float(residual[r == 0][0])


def _update(centers, W, lam, v_res, xi, alpha, residual, floor: float) -> None:
    """Eq. 1, 5 and 4 of :func:`online_step` on the units given, in place."""
    d, q = W.shape[1:]
    centers += alpha[:, None] * xi
    rrlsa_step(W, lam, xi, alpha, floor)
    v_res += alpha * (residual - v_res)
    np.maximum(v_res, floor * (d - q), out=v_res)


def online_steps(P, order, eps_t, rho_t, centers, W, lam, v_res, floor: float, ranking: str,
                 rank_floor: float = 0.0):
    """Run ``online_step`` for the patterns ``P[order]`` with per-step ``eps_t`` and ``rho_t``.

    Returns
    -------
    float
        Mean winner reconstruction error over these steps.
    """
    total = 0.0
    for k, i in enumerate(order):
        total += online_step(P[i], centers, W, lam, v_res, eps_t[k], rho_t[k], floor, ranking,
                             rank_floor)
    return total / max(len(order), 1)


def fitted_arrays(state, floor: float):
    """Copies of a training state as fitted attributes, for :meth:`ngpca.NGPCA.set_fitted`.

    Parameters
    ----------
    state : (centers (m, d), W (m, d, q), lam (m, q), v_res (m,))
    floor : float
        Least residual variance per minor dimension.

    Returns
    -------
    centers, W, lam, sigma2
        ``sigma2 = max(v_res / (d - q), floor)`` (eq. 3).
    """
    centers, W, lam, v_res = state
    d, q = W.shape[1], W.shape[2]
    return (centers.copy(), W.copy(), lam.copy(),
            np.maximum(sigma2_from_residual(v_res, d, q), floor))
