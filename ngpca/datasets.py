"""Synthetic demonstrations: paths recorded the way the paper's were.

A person guides the arm round a square, a circle or a figure eight a few times while the
position is sampled every 0.08 s (section 4.1: N = 1000). The hand's speed wanders and every
sample carries noise in all three dimensions, as in the paper's Fig. 5.

Beyond the paper's three shapes (:data:`SHAPES`), :data:`HARD_SHAPES` are the classes of
motion the reproduction benchmark covers: a crossing at a sharp angle (``narrow_eight``,
28 degrees), three crossings (``trefoil``), a fully 3-D knot whose branches pass 1.5 cm
apart in depth (``trefoil_3d``), a motion out and back along nearly one line
(``out_and_back``, the two legs 6 mm apart) and open paths (:data:`OPEN_SHAPES`, shown
once from start to end).
"""

from __future__ import annotations

import numpy as np

from .sequence.patterns import SAMPLE_PERIOD

#: The paper's three closed shapes (its Fig. 3): the samples the studio ships.
SHAPES = ("square", "circle", "figure_eight")
#: Closed shapes that are harder to follow: crossings at a sharp angle, three crossings, a
#: knot in 3-D, two legs 6 mm apart.
HARD_SHAPES = ("narrow_eight", "trefoil", "trefoil_3d", "out_and_back")
#: Paths that do not close: shown once, from one end to the other.
OPEN_SHAPES = ("arc", "s_curve")
#: Every shape :func:`make_demonstration` draws.
ALL_SHAPES = SHAPES + HARD_SHAPES + OPEN_SHAPES
#: Depth of the 3-D trefoil over its size: its branches cross 1.45 x this apart in depth.
TREFOIL_DEPTH = 0.103
TREFOIL_WIDTH = 5.4716  # the planar trefoil's largest width (of sin t + 2 sin 2t)


def shape_curve(shape: str, phase: np.ndarray, size: float = 0.10) -> np.ndarray:
    """Points of a shape, shape (n, 2), or (n, 3) with a depth column for ``trefoil_3d``.

    Closed shapes take phases in laps (any real number); open shapes (:data:`OPEN_SHAPES`)
    run from phase 0 to 1 and clip beyond. The square has side ``size``, the circle diameter
    ``size``, the figure eight (a lemniscate of Gerono) width ``size``; all are centred at
    the origin.
    """
    phase = np.asarray(phase, dtype=float)
    if shape in OPEN_SHAPES:
        s = np.clip(phase, 0.0, 1.0)
        if shape == "arc":  # 216 degrees of a circle of diameter size
            a = np.pi * (0.2 + 1.2 * s)
            return 0.5 * size * np.c_[np.cos(a), np.sin(a)]
        return 0.5 * size * np.c_[2 * s - 1, np.sin(2 * np.pi * s)]  # s_curve
    s = np.mod(phase, 1.0)
    a = 2 * np.pi * s
    if shape == "circle":
        return 0.5 * size * np.c_[np.cos(a), np.sin(a)]
    if shape == "square":
        u = 4 * s
        side = np.floor(u).astype(int) % 4
        f = u - np.floor(u)
        corners = 0.5 * size * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [-1, -1]])
        return corners[side] + f[:, None] * (corners[side + 1] - corners[side])
    if shape == "figure_eight":
        return 0.5 * size * np.c_[np.sin(a), np.sin(a) * np.cos(a)]
    if shape == "narrow_eight":  # branches cross at 2 atan(0.25) = 28 degrees
        return 0.5 * size * np.c_[np.sin(a), 0.25 * np.sin(a) * np.cos(a)]
    if shape in ("trefoil", "trefoil_3d"):
        planar = size / TREFOIL_WIDTH * np.c_[np.sin(a) + 2 * np.sin(2 * a),
                                              np.cos(a) - 2 * np.cos(2 * a)]
        if shape == "trefoil":
            return planar
        return np.c_[planar, TREFOIL_DEPTH * size * np.sin(3 * a)]
    if shape == "out_and_back":  # out along one line and back 6 mm beside it
        return np.c_[0.5 * size * np.cos(a), 0.003 * np.sin(a)]
    raise ValueError(f"shape must be one of {list(ALL_SHAPES)}; got {shape!r}")


def plane_embedding(points2: np.ndarray, center, tilt: float = 0.0) -> np.ndarray:
    """Place 2-D points in the vertical plane in front of the arm (the y-z plane at x = cx).

    ``tilt`` (radians) leans the plane back about the y axis. A third column is a depth
    along the plane's normal (towards the arm's x). Returns shape (n, 3).
    """
    u, v = points2[:, 0], points2[:, 1]
    w = points2[:, 2] if points2.shape[1] > 2 else np.zeros_like(u)
    c, s = np.cos(tilt), np.sin(tilt)
    return np.asarray(center, dtype=float) + np.c_[-v * s + w * c, u, v * c + w * s]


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
    speed_cycles: int = 1,
):
    """A noisy hand-guided demonstration of a shape.

    Parameters
    ----------
    shape : str
        One of :data:`ALL_SHAPES`; an open shape is shown once (``laps`` is ignored).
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
        Fastest over slowest speed along the shape (1: a steady hand).
    speed_cycles : int
        Slow-fast cycles per lap; the hand is slowest at phases ``k / speed_cycles`` (with 4
        on the square: at its corners, like a person's hand) and fastest half-way between.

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
    if shape in OPEN_SHAPES:  # once from the start exactly to the end
        u = t / ((n_samples - 1) * dt)
        laps, wobble = 1.0, wobble * np.sin(np.pi * u)
    phase = varying_speed_phase(laps * u, speed_ratio, speed_cycles) + wobble
    clean = plane_embedding(shape_curve(shape, phase, size), center, tilt)
    X = clean + rng.normal(0.0, noise, clean.shape)
    return t, X, clean


def varying_speed_phase(steady, speed_ratio: float, cycles: int = 1) -> np.ndarray:
    """Phases (laps) reached at the times a steady hand would be at ``steady``, for a hand
    whose speed along the shape varies as ``1 - a cos(2 pi cycles phase)`` with
    ``(1 + a) / (1 - a) = speed_ratio``; every lap takes as long as the steady hand's."""
    if not (np.isfinite(speed_ratio) and speed_ratio >= 1):
        raise ValueError(f"speed_ratio must be a number >= 1; got {speed_ratio!r}")
    steady = np.asarray(steady, dtype=float)
    a = (speed_ratio - 1) / (speed_ratio + 1)
    grid = np.linspace(0.0, 1.0, 4001)
    slowness = 1.0 / (1.0 - a * np.cos(2 * np.pi * cycles * grid))
    elapsed = np.r_[0.0, np.cumsum((slowness[1:] + slowness[:-1]) / 2 * np.diff(grid))]
    elapsed /= elapsed[-1]  # fraction of a lap's time spent up to each phase
    lap = np.floor(steady)
    return lap + np.interp(steady - lap, elapsed, grid)


def true_path(shape: str, size: float = 0.10, center=(0.25, 0.0, 0.20), tilt: float = 0.0,
              n: int = 4000) -> np.ndarray:
    """The noiseless shape sampled densely once round (once along, if open), shape (n, 3)."""
    phase = np.linspace(0.0, 1.0, n) if shape in OPEN_SHAPES else np.arange(n) / n
    return plane_embedding(shape_curve(shape, phase, size), center, tilt)
