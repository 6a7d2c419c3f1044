"""Shared test helpers: polling, and random fitted models built directly from their parameters."""

from __future__ import annotations

import importlib.metadata
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from ngpca import NGPCA


def wait_until(condition: Callable[[], object], timeout: float = 30.0,
               what: str = "condition") -> object:
    """Poll ``condition`` until it returns something truthy; fail after ``timeout`` s."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.02)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def random_model(m: int, d: int, q: int, rng: np.random.Generator) -> NGPCA:
    """An NGPCA with random centres, orthonormal components, eigenvalues above sigma^2."""
    model = NGPCA(n_units=m, n_components=q)
    return model.set_fitted(
        rng.normal(size=(m, d)), np.linalg.qr(rng.normal(size=(m, d, q)))[0],
        -np.sort(-rng.uniform(0.5, 3.0, size=(m, q)), axis=1), rng.uniform(0.05, 0.3, size=m),
        variance_floor=1e-12)


def train_together(model: NGPCA, repeats: list[int]) -> NGPCA:
    """Replace the units of a sequence model of several paths with one fit on the windows of
    all the paths it carries, path ``k``'s repeated ``repeats[k]`` times: how several paths
    were trained before each was trained on its own. Returns ``model``, metadata kept."""
    from ngpca.sequence import carried_paths, windows

    window = model.metadata_["window"]
    P = np.vstack([np.tile(windows(Y, window), (k, 1))
                   for Y, k in zip(carried_paths(model), repeats, strict=True)])
    together = NGPCA(**model.get_params()).fit(P)
    return model.set_fitted(together.centers_, together.components_, together.eigenvalues_,
                            together.sigma2_, variance_floor=together.variance_floor_,
                            n_iter=together.n_iter_, metadata=model.metadata_)


def unit_covariance(model: NGPCA, j: int) -> np.ndarray:
    """``C_j = W Lambda W^T + sigma^2 (I - W W^T)``, the Gaussian a unit stands for."""
    W, lam, s2 = model.components_[j], model.eigenvalues_[j], model.sigma2_[j]
    d = W.shape[0]
    return W @ np.diag(lam) @ W.T + s2 * (np.eye(d) - W @ W.T)


def robots_dir() -> Path:
    """The published arm descriptions (URDFs with meshes) of the example-robot-data wheel."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        pytest.fail("the published-arm tests need example-robot-data (a test extra): run "
                    "`bash scripts/test.sh`, which installs it")
    return Path(dist.locate_file("cmeel.prefix/share/example-robot-data/robots"))


def six_demonstrations(folder: Path) -> list[Path]:
    """The three samples at half size, twice over (the second row shown the other way
    round), on a 3 x 2 grid 6.5 cm apart in the arm's drawing plane: CSV files."""
    from app.arm.workspace import placed_sample  # the app's samples, only where needed

    centre = np.array([0.25, 0.0, 0.20])
    files = []
    for k, (shape, dy, dz) in enumerate(
            [("square", -0.065, 0.03), ("circle", 0.0, 0.03), ("figure_eight", 0.065, 0.03),
             ("circle", -0.065, -0.035), ("figure_eight", 0.0, -0.035),
             ("square", 0.065, -0.035)]):
        t, X = placed_sample(shape)
        Y = centre + 0.5 * (X - centre) + np.array([0.0, dy, dz])
        path = folder / f"small_{shape}_{k + 1}.csv"
        np.savetxt(path, np.c_[t, Y if k < 3 else Y[::-1]], delimiter=",",
                   header="t,x,y,z", comments="")
        files.append(path)
    return files

