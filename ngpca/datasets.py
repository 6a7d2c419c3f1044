"""Synthetic demonstrations: planar closed paths recorded the way the paper's were.

A person guides the arm round a square, a circle or a figure eight a few times while the
position is sampled every 0.08 s (section 4.1: N = 1000). The hand's speed wanders and every
sample carries noise in all three dimensions, as in the paper's Fig. 5.
"""

from __future__ import annotations

import numpy as np

from .sequence.patterns import SAMPLE_PERIOD

SHAPES = ("square", "circle", "figure_eight")


def shape_curve(shape: str, phase: np.ndarray, size: float = 0.10) -> np.ndarray:
    """Points of a unit-speed-ish planar closed curve, shape (n, 2), for phases in laps.

    The square has side ``size``, the circle diameter ``size``, the figure eight (a
    lemniscate of Gerono) width ``size``; all are centred at the origin.
    """
    s = np.mod(np.asarray(phase, dtype=float), 1.0)
    if shape == "circle":
        a = 2 * np.pi * s
        return 0.5 * size * np.c_[np.cos(a), np.sin(a)]
    if shape == "square":
        u = 4 * s
        side = np.floor(u).astype(int) % 4
        f = u - np.floor(u)
        corners = 0.5 * size * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [-1, -1]])
        return corners[side] + f[:, None] * (corners[side + 1] - corners[side])
    if shape == "figure_eight":
        a = 2 * np.pi * s
        return 0.5 * size * np.c_[np.sin(a), np.sin(a) * np.cos(a)]
    raise ValueError(f"shape must be one of {list(SHAPES)}; got {shape!r}")


def plane_embedding(points2: np.ndarray, center, tilt: float = 0.0) -> np.ndarray:
    """Place 2-D points in the vertical plane in front of the arm (the y-z plane at x = cx).

    ``tilt`` (radians) leans the plane back about the y axis. Returns shape (n, 3).
    """
    u, v = points2[:, 0], points2[:, 1]
    c, s = np.cos(tilt), np.sin(tilt)
    return np.asarray(center, dtype=float) + np.c_[-v * s, u, v * c]


def make_demonstration(
    shape: str = "square",
    n_samples: int = 1000,
    dt: float = SAMPLE_PERIOD,
    laps: float = 4.0,
    size: float = 0.10,
    noise: float = 0.002,
    center=(0.25, 0.0, 0.20),
    tilt: float = 0.0,
    seed: int | None = 0,
    speed_ratio: float = 1.0,
):
    """A noisy hand-guided demonstration of a closed planar shape.

    Parameters
    ----------
    shape : {"square", "circle", "figure_eight"}
    n_samples : int
        Samples ``N`` (the paper uses 1000).
    dt : float
        Sampling period in seconds (the paper: 0.08 s).
    laps : float
        Times round the shape.
    size : float
        Side, diameter or width in metres.
    noise : float
        Standard deviation of the per-sample noise in every coordinate, metres.
    center : (3,) array-like
        Centre of the shape in the arm's base frame, metres.
    tilt : float
        Lean of the drawing plane, radians.
    seed : int or None
    speed_ratio : float
        Fastest over slowest speed along the shape (1: a steady hand). The hand is slowest
        a quarter of the way round and fastest three quarters of the way round, every lap.

    Returns
    -------
    t : ndarray, shape (N,)
        Sample times, seconds.
    X : ndarray, shape (N, 3)
        Positions, metres.
    clean : ndarray, shape (N, 3)
        The same samples without noise (the planted trajectory).
    """
    rng = np.random.default_rng(seed)
    t = np.arange(n_samples) * dt
    u = t / (n_samples * dt)
    wobble = 0.015 * np.sin(2 * np.pi * 3.1 * u + rng.uniform(0, 2 * np.pi))
    phase = varying_speed_phase(laps * u, speed_ratio) + wobble
    clean = plane_embedding(shape_curve(shape, phase, size), center, tilt)
    X = clean + rng.normal(0.0, noise, clean.shape)
    return t, X, clean


def varying_speed_phase(steady, speed_ratio: float) -> np.ndarray:
    """Phases (laps) reached at the times a steady hand would be at ``steady``, for a hand
    whose speed along the shape varies as ``1 - a sin(2 pi phase)`` with
    ``(1 + a) / (1 - a) = speed_ratio``; every lap takes as long as the steady hand's."""
    if not (np.isfinite(speed_ratio) and speed_ratio >= 1):
        raise ValueError(f"speed_ratio must be a number >= 1; got {speed_ratio!r}")
    steady = np.asarray(steady, dtype=float)
    a = (speed_ratio - 1) / (speed_ratio + 1)
    grid = np.linspace(0.0, 1.0, 4001)
    slowness = 1.0 / (1.0 - a * np.sin(2 * np.pi * grid))
    elapsed = np.r_[0.0, np.cumsum((slowness[1:] + slowness[:-1]) / 2 * np.diff(grid))]
    elapsed /= elapsed[-1]  # fraction of a lap's time spent up to each phase
    lap = np.floor(steady)
    return lap + np.interp(steady - lap, elapsed, grid)


def true_path(shape: str, size: float = 0.10, center=(0.25, 0.0, 0.20), tilt: float = 0.0,
              n: int = 4000) -> np.ndarray:
    """The noiseless closed shape sampled densely once round, shape (n, 3)."""
    phase = np.arange(n) / n
    return plane_embedding(shape_curve(shape, phase, size), center, tilt)
