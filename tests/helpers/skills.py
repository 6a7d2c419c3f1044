"""Planted skills for the tests: one motion shown several times from different starts to
one goal, at LASA's pace (zero speed at both ends)."""

import numpy as np

GOAL = np.array([0.30, 0.05])


def planted_curve(s: np.ndarray) -> np.ndarray:
    """The planted motion, s in [0, 1]: an arc 12 cm long from (-0.1, 0) to the goal."""
    return GOAL + np.c_[-0.10 * (1 - s), 0.04 * np.sin(np.pi * s) * (1 - 0.3 * s)]


def demonstrations(k: int = 7, seed: int = 0, noise: float = 0.0, spread: float = 0.01,
                   goal_offsets=None, samples: int = 400, duration: float = 2.0):
    """``k`` demonstrations: the planted curve, each with its start moved by up to
    ``spread`` (metres) and the move fading out along the motion, timed by a minimum-jerk
    law (at rest at both ends), plus Gaussian hand noise.

    Returns
    -------
    demos : list of ndarray, shape (samples, 2)
    times : list of ndarray, shape (samples,)
    """
    rng = np.random.default_rng(seed)
    tau = np.linspace(0.0, 1.0, samples)
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    demos, times = [], []
    for j in range(k):
        offset = rng.uniform(-spread, spread, 2)
        X = planted_curve(s) + offset * (1 - s)[:, None] ** 2
        if goal_offsets is not None:
            X = X + np.asarray(goal_offsets[j]) * s[:, None]
        demos.append(X + rng.normal(0.0, noise, X.shape))
        times.append(tau * duration * rng.uniform(0.9, 1.1))
    return demos, times
