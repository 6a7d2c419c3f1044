"""Shared test helpers: random fitted models built directly from their parameters."""

from __future__ import annotations

import numpy as np

from ngpca import NGPCA


def random_model(m: int, d: int, q: int, rng: np.random.Generator) -> NGPCA:
    """An NGPCA with random centres, orthonormal components, eigenvalues above sigma^2."""
    model = NGPCA(n_units=m, n_components=q)
    model.centers_ = rng.normal(size=(m, d))
    model.components_ = np.linalg.qr(rng.normal(size=(m, d, q)))[0]
    model.sigma2_ = rng.uniform(0.05, 0.3, size=m)
    model.eigenvalues_ = -np.sort(-rng.uniform(0.5, 3.0, size=(m, q)), axis=1)
    model.variance_floor_ = 1e-12
    model.n_features_in_ = d
    model.n_iter_ = 0
    model.history_ = np.zeros((0, 2))
    return model


def unit_covariance(model: NGPCA, j: int) -> np.ndarray:
    """``C_j = W Lambda W^T + sigma^2 (I - W W^T)``, the Gaussian a unit stands for."""
    W, lam, s2 = model.components_[j], model.eigenvalues_[j], model.sigma2_[j]
    d = W.shape[0]
    return W @ np.diag(lam) @ W.T + s2 * (np.eye(d) - W @ W.T)
