"""The distance measures of the paper's section 2: the normalised Mahalanobis potential
(eq. 2, eq. 8), the residual variance (eq. 3) and the volume-normalised distance (eq. 6-7).

All functions work on every unit at once. Shapes: ``m`` units, ``d`` dimensions, ``q``
principal components, ``n`` points.
"""

from __future__ import annotations

import numpy as np


def sigma2_from_residual(v_res: np.ndarray, d: int, q: int) -> np.ndarray:
    """Residual variance per minor dimension, eq. 3: ``sigma^2 = v_res / (d - q)``."""
    return v_res / (d - q)


def quadratic_terms(xi: np.ndarray, W: np.ndarray, lam: np.ndarray, sigma2: np.ndarray):
    """The two quadratic terms of eq. 2 / eq. 8 for deviations from each centre.

    Parameters
    ----------
    xi : ndarray, shape (..., m, d)
        Deviations ``x - c_j`` of the points from every centre.
    W : ndarray, shape (m, d, q)
        Orthonormal principal components.
    lam : ndarray, shape (m, q)
        Eigenvalues.
    sigma2 : ndarray, shape (m,)
        Residual variance per minor dimension.

    Returns
    -------
    ndarray, shape (..., m)
        ``y^T Lambda^-1 y + (xi^T xi - y^T y) / sigma^2`` with ``y = W^T xi``.
    """
    y = np.einsum("...md,mdq->...mq", xi, W)
    yy = np.einsum("...mq,...mq->...m", y, y)
    xx = np.einsum("...md,...md->...m", xi, xi)
    mahalanobis = np.einsum("...mq,mq->...m", y * y, 1.0 / lam)
    reconstruction = np.maximum(xx - yy, 0.0)
    return mahalanobis + reconstruction / sigma2


def log_volume_terms(lam: np.ndarray, sigma2: np.ndarray, d: int) -> np.ndarray:
    """``ln det Lambda + (d - q) ln sigma^2``, the last two terms of eq. 2 and eq. 8."""
    q = lam.shape[-1]
    return np.log(lam).sum(axis=-1) + (d - q) * np.log(sigma2)


def potential(X: np.ndarray, centers, W, lam, sigma2) -> np.ndarray:
    """The potential ``E_j(x)`` of every point for every unit, eq. 8 (the same as eq. 2).

    Parameters
    ----------
    X : ndarray, shape (n, d)
    centers : ndarray, shape (m, d)
    W : ndarray, shape (m, d, q)
    lam : ndarray, shape (m, q)
    sigma2 : ndarray, shape (m,)

    Returns
    -------
    ndarray, shape (n, m)
    """
    d = centers.shape[1]
    xi = X[:, None, :] - centers[None, :, :]
    return quadratic_terms(xi, W, lam, sigma2) + log_volume_terms(lam, sigma2, d)


def volume_normalised_distance(xi: np.ndarray, W, lam, sigma2) -> np.ndarray:
    """The ranking distance of eq. 6: eq. 2's quadratic terms times ``V^(2/d)``.

    ``V = sigma^(d-q) sqrt(det Lambda)`` is the unit's volume (eq. 7). For a spherical unit
    the result is the squared Euclidean distance, i.e. plain Neural Gas.

    Parameters
    ----------
    xi : ndarray, shape (..., m, d)

    Returns
    -------
    ndarray, shape (..., m)
    """
    d = xi.shape[-1]
    volume_factor = np.exp(log_volume_terms(lam, sigma2, d) / d)  # V^(2/d), eq. 7
    return quadratic_terms(xi, W, lam, sigma2) * volume_factor
