"""Pattern completion in a constrained space, the paper's recall (section 2.3, eq. 8-11, 15).

The input is an offset ``p`` and a matrix ``M`` (eq. 9): the candidate patterns are
``z(eta) = M eta + p``. For every unit the potential of eq. 8 along that space is a convex
quadratic in ``eta`` whose minimiser is ``eta_j = A_j (p - c_j)`` (eq. 10) with
``A_j = -(M^T D_j M)^-1 M^T D_j`` and ``D_j = W Lambda^-1 W^T + (I - W W^T) / sigma^2``
(eq. 11). The winner ``j*`` has the smallest potential at its own minimiser, log terms
included, and the completed pattern is ``z* = M eta_j* + p`` (eq. 15).

For one unit this is the conditional mean of the Gaussian with covariance
``C = W Lambda W^T + sigma^2 (I - W W^T)``, so ``D = C^-1``.
"""

from __future__ import annotations

import numpy as np

from .potentials import log_volume_terms


def precision_matrices(W: np.ndarray, lam: np.ndarray, sigma2: np.ndarray) -> np.ndarray:
    """``D_j = W Lambda^-1 W^T + (I - W W^T) / sigma^2`` of eq. 11.

    Parameters
    ----------
    W : ndarray, shape (m, d, q)
    lam : ndarray, shape (m, q)
    sigma2 : ndarray, shape (m,)

    Returns
    -------
    ndarray, shape (m, d, d)
    """
    d = W.shape[1]
    inside = (W / lam[:, None, :]) @ W.transpose(0, 2, 1)
    projector = np.eye(d)[None] - W @ W.transpose(0, 2, 1)
    return inside + projector / sigma2[:, None, None]


class ConstrainedRecall:
    """The per-unit matrices of eq. 10-11 for one constraint matrix ``M``, computed once.

    A reproduction step then costs a few small matrix products (``complete``).

    Parameters
    ----------
    centers : ndarray, shape (m, d)
    W : ndarray, shape (m, d, q)
    lam : ndarray, shape (m, q)
    sigma2 : ndarray, shape (m,)
    M : ndarray, shape (d, s)
        Full column rank; its columns span the free directions.

    Attributes
    ----------
    packed : ndarray
        ``centers``, ``A``, ``log_terms``, ``M`` and the known subspace of ``G`` in one buffer
        (:func:`ngpca._kernel.pack`); the first four attributes below are views of it.
    centers : ndarray, shape (m, d)
    M : ndarray, shape (d, s)
    A : ndarray, shape (m, s, d)
        ``A_j`` of eq. 11.
    G : ndarray, shape (m, d, d)
        ``(I + M A_j)^T D_j (I + M A_j)``: the quadratic part of eq. 8 at the minimiser as a
        function of ``p - c_j``.
    log_terms : ndarray, shape (m,)
        ``ln det Lambda_j + (d - q) ln sigma_j^2``.
    """

    def __init__(self, centers, W, lam, sigma2, M):
        M = np.asarray(M, dtype=float)
        d = centers.shape[1]
        if M.ndim != 2 or M.shape[0] != d or M.shape[1] < 1 or M.shape[1] > d:
            raise ValueError(f"M must have shape ({d}, s) with 1 <= s <= {d}; got {M.shape}")
        if not np.isfinite(M).all() or np.linalg.matrix_rank(M) < M.shape[1]:
            raise ValueError("M must be finite and have full column rank")
        D = precision_matrices(W, lam, sigma2)
        MtD = M.T @ D  # (m, s, d); explicit products: a three-operand einsum is O(d^4)
        MtDM = MtD @ M
        A = -np.linalg.solve(MtDM, MtD)  # eq. 11
        B = np.eye(d)[None] + M @ A
        G = B.transpose(0, 2, 1) @ D @ B
        from . import _kernel  # compiled on first use; importing ngpca stays light

        m, s = centers.shape[0], M.shape[1]
        self.G = np.ascontiguousarray(0.5 * (G + G.transpose(0, 2, 1)))
        self.packed = _kernel.pack(centers, A, log_volume_terms(lam, sigma2, d), M, self.G)
        self.centers, self.A, self.log_terms, self.M = _kernel.unpack(self.packed, m, d, s)[:4]
        self._complete_one = _kernel.complete_one
        self._complete_batch = _kernel.complete_batch

    def unit_potentials(self, p: np.ndarray) -> np.ndarray:
        """Eq. 8 at every unit's own minimiser, shape (n, m), for offsets ``p`` (n, d)."""
        pi = p[:, None, :] - self.centers[None]
        if len(p) == 1:  # one pattern (a step): planning the contraction costs more than it
            return np.einsum("mi,mij,mj->m", pi[0], self.G, pi[0])[None] + self.log_terms
        return np.einsum("nmi,mij,nmj->nm", pi, self.G, pi, optimize=True) + self.log_terms

    def complete_one(self, p: np.ndarray, name: str = "p"):
        """Completed pattern ``z*`` (d,) and winning unit (int) for one offset ``p`` (d,).

        The compiled :func:`ngpca._kernel.complete_one`, the same result as
        :meth:`complete_reference` on ``p[None, :]``. ``name`` names ``p`` in the error
        raised when it is not finite.
        """
        z, winner, _ = self.complete_one_with_energy(p, name)
        return z, winner

    def complete_one_with_energy(self, p: np.ndarray, name: str = "p"):
        """As :meth:`complete_one`, also returning the winner's potential (eq. 8), a float."""
        p = np.ascontiguousarray(p, dtype=np.float64)
        if p.shape != self.centers.shape[1:]:
            raise ValueError(f"{name} must have shape {self.centers.shape[1:]}; got {p.shape}")
        z, winner, energy = self._complete_one(p, self.packed, self.M.shape[1])
        if winner < 0:
            raise ValueError(f"{name} must be finite; it holds NaN or inf")
        return z, winner, energy

    def complete(self, p: np.ndarray):
        """Completed patterns ``z*`` (n, d) and winning units (n,) for offsets ``p`` (n, d).

        The compiled loop :func:`ngpca._kernel.complete_batch`, the same result as
        :meth:`complete_reference` without its (n, m, d) temporaries.
        """
        p = np.ascontiguousarray(p, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != self.centers.shape[1]:
            raise ValueError(f"p must have shape (n, {self.centers.shape[1]}); got {p.shape}")
        return self._complete_batch(p, self.packed, self.M.shape[1])

    def complete_reference(self, p: np.ndarray):
        """The numpy reference of :meth:`complete`: eq. 8 for every unit, argmin, eq. 10, 15."""
        energies = self.unit_potentials(p)
        winner = np.argmin(energies, axis=1)
        pi = p - self.centers[winner]
        eta = np.einsum("nsd,nd->ns", self.A[winner], pi)  # eq. 10
        return eta @ self.M.T + p, winner  # eq. 15


def mask_constraint(known: np.ndarray, x: np.ndarray):
    """``M`` and ``p`` of eq. 9 from a boolean mask of known dimensions.

    The free dimensions are the unknown ones: ``M`` holds the corresponding columns of the
    identity, ``p`` is ``x`` with the unknown entries set to zero (as in eq. 16 and 21).

    Parameters
    ----------
    known : ndarray of bool, shape (d,)
    x : ndarray, shape (n, d)

    Returns
    -------
    M : ndarray, shape (d, s)
    p : ndarray, shape (n, d)
    """
    known = np.asarray(known)
    if known.dtype != bool or known.ndim != 1 or known.shape[0] != x.shape[1]:
        raise ValueError(f"known must be a boolean mask of shape ({x.shape[1]},); got {known!r}")
    if known.all() or not known.any():
        raise ValueError("known must mark at least one known and one unknown dimension")
    M = np.eye(x.shape[1])[:, ~known]
    p = np.where(known[None, :], x, 0.0)
    return M, p
