"""Training patterns for the kernel tests: anisotropic random data and eq. 1's schedules."""

from __future__ import annotations

import numpy as np

from ngpca._kernels import reference


def anisotropic_patterns(rng, n: int, d: int) -> np.ndarray:
    """Random patterns with per-dimension scales from 1 down to 0.01, rotated."""
    rotation = np.linalg.qr(rng.standard_normal((d, d)))[0]
    return (rng.standard_normal((n, d)) * np.geomspace(1.0, 0.01, d)) @ rotation + 0.3


def schedules(n_steps: int, eps=(0.5, 0.001), rho=(2.0, 0.01)):
    """Per-step eps and rho of eq. 1, as the estimator builds them."""
    t = np.arange(n_steps)
    return reference.Schedule(*eps, n_steps)(t), reference.Schedule(*rho, n_steps)(t)
