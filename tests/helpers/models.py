"""Models for tests: random fitted estimators built from their parameters, a unit's Gaussian,
and the old way of training several paths together."""

from __future__ import annotations

import numpy as np

from ngpca import NGPCA


def random_model(m: int, d: int, q: int, rng: np.random.Generator) -> NGPCA:
    """An NGPCA with random centres, orthonormal components, eigenvalues above sigma^2."""
    model = NGPCA(n_units=m, n_components=q)
    return model.set_fitted(
        rng.normal(size=(m, d)), np.linalg.qr(rng.normal(size=(m, d, q)))[0],
        -np.sort(-rng.uniform(0.5, 3.0, size=(m, q)), axis=1), rng.uniform(0.05, 0.3, size=m),
        variance_floor=1e-12)


def train_together(model, repeats: list[int]):
    """Replace the units of a sequence model of several paths with one fit on the windows of
    all the paths it carries, path ``k``'s repeated ``repeats[k]`` times: how several paths
    were trained before each was trained on its own. Returns a new model, metadata kept."""
    from ngpca.sequence import Motion, SequenceModel, carried_paths, windows

    window = model.metadata.window
    P = np.vstack([np.tile(windows(Y, window), (k, 1))
                   for Y, k in zip(carried_paths(model), repeats, strict=True)])
    together = NGPCA(**model.estimator.get_params()).fit(P)
    unowned = [Motion(m.name, m.kind, m.paths) for m in model.motions]  # units of no motion
    return SequenceModel(together, model.metadata, unowned)


def unit_covariance(model: NGPCA, j: int) -> np.ndarray:
    """``C_j = W Lambda W^T + sigma^2 (I - W W^T)``, the Gaussian a unit stands for."""
    W, lam, s2 = model.components_[j], model.eigenvalues_[j], model.sigma2_[j]
    d = W.shape[0]
    return W @ np.diag(lam) @ W.T + s2 * (np.eye(d) - W @ W.T)
