"""Preparing a hand-recorded demonstration for sequence learning.

Raw samples of a hand-guided path are noisy on the scale of the step between samples, and
the hand's speed varies. Pairs of raw samples then teach the model to stand still: the mean
step inside a unit is smaller than the spread, so the completion (eq. 15) has a fixed point
inside the unit. Smoothing along time and resampling at a steady spacing along the path
give pairs whose step is a constant, known fraction of the units' size.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.ndimage import gaussian_filter1d
from scipy.spatial import ConvexHull, QhullError

from ._validation import as_patterns, check_magnitude, finite_float, positive_float
from .limits import MAX_PATTERNS, MAX_SMOOTHING, MIN_SMOOTHING
from .messages import number

#: The spacing :class:`Preprocessing` picks is at least this many times the noise the
#: smoothing leaves in each prepared point (the hand's noise per sample,
#: :func:`sample_noise`, times the smoothing's :func:`smoothing_gain`). A step that is not
#: well above the noise of its points teaches the model to stand still (see above): 6 cm
#: squares, circles, figure eights and arcs at 4 mm of hand noise, resampled at 1/30 of their
#: extent (2.0-2.9 mm, 1.9-2.7 times that noise), verified on the first rung 10 times in 40
#: (seeds 201-210; most far starts did not come back), and after the whole ladder 35 times;
#: with the spacing at least 3 times the noise 29 and 40, at 3.5 times 35 and 40. At 10 cm
#: and 6 mm of noise (seeds 201-208) 9, 21 and 28 of 32 on the first rung. A 10 cm shape at
#: 4 mm keeps its 1/30 (3.3 mm against 3.2 mm at 3 times).
NOISE_SPACING = 3.0
#: How much wider than ``smoothing`` the Gaussian weights of :func:`smooth` are at a path's
#: two ends (growing linearly over the last ``4 sigma`` samples).
END_WIDENING = 3.0


@dataclass(frozen=True)
class Preprocessing:
    """How a demonstration is prepared before pairs are built.

    Parameters
    ----------
    smoothing : float
        Standard deviation of the Gaussian smoothing along time, in samples (0: none). A
        sequence model smooths a path that closes no loop (shown once) 1.5 times wider
        (:data:`ngpca.sequence.fitting.OPEN_SMOOTHING`) and a closed one by twicing
        (:func:`smooth_twiced`) 1.4 times wider
        (:data:`ngpca.sequence.fitting.CLOSED_SMOOTHING`).
    spacing : float or None
        Distance between resampled points along the path, metres; ``None`` picks
        ``extent / points_per_extent``, or :data:`NOISE_SPACING` times the noise the
        smoothing leaves in a point where that is larger (a noisy demonstration of a small
        shape).
    points_per_extent : float
        Used when ``spacing`` is None: resampled points per maximum dimension of the path.
    """

    smoothing: float = 4.0
    spacing: float | None = None
    points_per_extent: float = 30.0

    def __post_init__(self):
        smoothing = finite_float(self.smoothing, "smoothing")
        if not (smoothing == 0 or MIN_SMOOTHING <= smoothing <= MAX_SMOOTHING):
            raise ValueError(f"smoothing must be 0 (none) or lie in {MIN_SMOOTHING:g} .. "
                             f"{MAX_SMOOTHING:g} samples (a wider kernel flattens any motion, "
                             f"a narrower one smooths nothing); got {self.smoothing:.3g}")
        if self.spacing is not None:
            positive_float(self.spacing, "spacing", "(a distance in metres) or None")
        if finite_float(self.points_per_extent, "points_per_extent") < 2:
            raise ValueError(f"points_per_extent must be >= 2; got {self.points_per_extent!r}")

    def to_dict(self) -> dict:
        """The settings as a plain dictionary (for a model's JSON metadata)."""
        return asdict(self)


def extent(X: np.ndarray) -> float:
    """Maximum dimension of a path: the largest distance between two of its points (eq. 20).

    The two farthest points are vertices of the convex hull, so only those are compared; a
    flat path (a planar drawing) gets its hull in the plane it spans.
    """
    X = np.asarray(X, dtype=float)
    centred = X - X.mean(axis=0)
    _, singular, Vt = np.linalg.svd(centred, full_matrices=False)
    rank = int((singular > 1e-9 * max(singular[0], 1e-300)).sum())
    if rank == 0:
        return 0.0
    flat = centred @ Vt[:rank].T
    if rank == 1:
        return float(np.ptp(flat[:, 0]))
    try:
        vertices = flat[ConvexHull(flat).vertices]
    except QhullError:  # nearly degenerate: compare every point
        return _largest_distance(flat)
    return _polygon_diameter(vertices) if rank == 2 else _largest_distance(vertices)


def _polygon_diameter(V: np.ndarray) -> float:
    """Diameter of a convex polygon with counter-clockwise vertices ``V`` (h, 2), by rotating
    calipers: for each edge, advance to the vertex farthest from its line (plain floats: the
    loop is sequential)."""
    xs, ys = V[:, 0].tolist(), V[:, 1].tolist()
    h = len(xs)
    best = 0.0
    j = 1
    for i in range(h):
        k = (i + 1) % h
        ex, ey = xs[k] - xs[i], ys[k] - ys[i]
        while ex * (ys[(j + 1) % h] - ys[j]) - ey * (xs[(j + 1) % h] - xs[j]) > 0:
            j = (j + 1) % h
        best = max(best, (xs[j] - xs[i]) ** 2 + (ys[j] - ys[i]) ** 2,
                   (xs[j] - xs[k]) ** 2 + (ys[j] - ys[k]) ** 2)
    return best**0.5


def _largest_distance(V: np.ndarray) -> float:
    """Largest pairwise distance of the rows of ``V``, in blocks of rows via the Gram matrix."""
    norms = (V**2).sum(1)
    largest = 0.0
    for start in range(0, len(V), 512):
        block = V[start : start + 512]
        d2 = norms[start : start + 512, None] + norms[None, :] - 2.0 * block @ V.T
        largest = max(largest, float(d2.max()))
    return float(np.sqrt(max(largest, 0.0)))


def sample_noise(X: np.ndarray) -> float:
    """The hand's noise per sample and coordinate, metres: a robust standard deviation of the
    second differences ``x[i+1] - 2 x[i] + x[i-1]``, which for independent noise of standard
    deviation ``s`` have ``6 s^2`` variance and on a densely sampled smooth path hardly any
    of the motion (a 6 cm circle sampled 250 times a lap: 0.02 mm against 10 mm at 4 mm of
    noise). Noise that wanders slowly is not seen; a clean recording gives about 0."""
    second = np.diff(np.asarray(X, dtype=float), n=2, axis=0)
    if len(second) == 0:
        return 0.0
    return float(np.median(np.abs(second)) / (0.6745 * np.sqrt(6.0)))


def smoothing_weights(sigma: float, twicing: bool = False) -> np.ndarray:
    """The weights :func:`smooth` (or :func:`smooth_twiced`) gives the samples around a point
    away from the ends, the point's own in the middle; shape (2 h + 1,), ``h > 8 sigma``."""
    half = int(np.ceil(8.0 * sigma)) + 1
    impulse = np.zeros(2 * half + 1)
    impulse[half] = 1.0
    weights = gaussian_filter1d(impulse, sigma)
    if twicing:
        weights = 2.0 * weights - gaussian_filter1d(weights, sigma)
    return weights


def smoothing_gain(sigma: float, twicing: bool = False) -> float:
    """How much of independent per-sample noise :func:`smooth` (or :func:`smooth_twiced`)
    leaves away from the ends: the root of the sum of its squared weights."""
    if sigma <= 0:
        return 1.0
    return float(np.sqrt((smoothing_weights(sigma, twicing) ** 2).sum()))


def noise_spacing(X: np.ndarray, sigma: float, twicing: bool = False) -> float:
    """The least spacing :class:`Preprocessing` resamples the demonstration ``X`` at after a
    smoothing of ``sigma`` samples (twiced or not): :data:`NOISE_SPACING` times the noise the
    smoothing leaves in each point."""
    return NOISE_SPACING * sample_noise(X) * smoothing_gain(sigma, twicing)


def smooth(X: np.ndarray, sigma: float) -> np.ndarray:
    """Gaussian smoothing of a sampled path along time; ``sigma`` in samples, shape kept.

    Away from the ends this is the Gaussian filter (weights within ``4 sigma``). Within
    ``4 sigma`` of an end, where the window is one-sided, each point is a Gaussian-weighted
    local linear fit (:func:`_local_linear_head`) whose width grows to ``END_WIDENING`` times
    ``sigma`` at the end. Padding the path with its last sample instead (scipy's
    ``mode="nearest"``) gives that one noisy sample about half the weight of the end point:
    of 100 arcs and 100 s-curves at 4 mm of hand noise, 44-49 % then lay more than 4 mm
    off the planted path somewhere (mostly at an end), against 12-17 % with the widened
    local fit.
    A straight stretch at the ends is kept exactly, as the Gaussian filter keeps it
    inside.
    """
    if sigma <= 0:
        return X.copy()
    Y = gaussian_filter1d(X, sigma, axis=0, mode="nearest")
    head = min(int(np.ceil(4.0 * sigma)), (len(X) + 1) // 2)
    Y[:head] = _local_linear_head(X, sigma, head, Y[:head])
    Y[len(X) - head :] = _local_linear_head(X[::-1], sigma, head, Y[::-1][:head])[::-1]
    return Y


def smooth_twiced(X: np.ndarray, sigma: float) -> np.ndarray:
    """Tukey's twicing of :func:`smooth`: ``S(X) + S(X - S(X))``, the smoothing of what the
    smoothing left out added back.

    A smoothing draws every bend inwards: round a circle sampled ``a`` radians apart, the
    Gaussian of ``sigma`` samples scales the radius by ``g = exp(-(sigma a)^2 / 2)``, a
    shrinkage of order ``sigma^2``. Twicing's kernel ``2 S - S^2`` scales it by
    ``2 g - g^2 = 1 - (1 - g)^2``, of order ``sigma^4``, for 1.44 times the noise variance
    of ``S`` (the sum of its squared Gaussian weights, ``0.72 / (sigma sqrt(pi))`` against
    ``0.5 / (sigma sqrt(pi))``).
    """
    Y = smooth(X, sigma)
    return Y + smooth(X - Y, sigma)


def _local_linear_head(X: np.ndarray, sigma: float, head: int, fallback: np.ndarray
                       ) -> np.ndarray:
    """The first ``head`` points of :func:`smooth`: at sample ``i``, the value at ``i`` of
    the line fitted to ``X`` by least squares with Gaussian weights (within 4 widths) of
    width ``sigma (1 + (END_WIDENING - 1) (1 - i / (4 sigma)))``; ``fallback`` rows where
    the weights leave the slope undetermined (a width far below one sample)."""
    i = np.arange(head, dtype=float)[:, None]
    width = sigma * (1.0 + (END_WIDENING - 1.0) * np.clip(1.0 - i / (4.0 * sigma), 0.0, 1.0))
    columns = min(len(X), head + int(4.0 * width.max() + 0.5))
    u = np.arange(columns, dtype=float)[None, :] - i
    w = np.exp(-0.5 * (u / width) ** 2) * (np.abs(u) <= np.floor(4.0 * width + 0.5))
    s0, s1, s2 = w.sum(1, keepdims=True), (w * u).sum(1, keepdims=True), \
        (w * u * u).sum(1, keepdims=True)
    det = s0 * s2 - s1 * s1
    # relative to the first sample: a path that stands still stays exactly where it is
    fitted = X[0] + (w * (s2 - s1 * u) / np.where(det > 0, det, 1.0)) @ (X[:columns] - X[0])
    return np.where(det > 1e-9 * s0 * s2, fitted, fallback)


def resample(X: np.ndarray, spacing: float) -> np.ndarray:
    """Points at a constant arc-length spacing along the polyline ``X`` (N, D), from its
    start to its end (see :func:`resample_timed`)."""
    return resample_timed(X, np.arange(len(X), dtype=float), spacing)[0]


def resample_timed(X: np.ndarray, t: np.ndarray, spacing: float
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Points at a constant arc-length spacing along the polyline ``X`` (N, D), from its
    start to its end, each with the time the demonstration passed it (``t`` interpolated
    along the arc length).

    The spacing is ``spacing`` stretched or shrunk to a whole number of steps along the
    path: by at most half a step over the whole path (1 % at 50 steps).

    Returns
    -------
    Y : ndarray, shape (N', D)
    times : ndarray, shape (N',)
        Non-decreasing; ``diff(times)`` is how long the demonstration took per step.
    """
    seg = np.linalg.norm(np.diff(X, axis=0), axis=1)
    s = np.r_[0.0, np.cumsum(seg)]
    if s[-1] < 2 * spacing:
        raise ValueError(f"the path is {number(s[-1] * 1000, 1)} mm long; at least two steps "
                         f"of {number(spacing * 1000, 1)} mm are needed")
    if not np.isfinite(s[-1]):
        raise ValueError("the path's length overflows float64; use a larger unit of length")
    if s[-1] / spacing > MAX_PATTERNS:
        raise ValueError(f"a spacing of {spacing:.3g} along a path of length {s[-1]:.3g} gives "
                         f"{s[-1] / spacing:.3g} points; at most {MAX_PATTERNS} are allowed "
                         "(choose a larger spacing)")
    keep = np.r_[True, seg > 0]
    # a whole number of steps, so the last point is the path's end (an open path's
    # reproduction stops where the hand did, not up to a step short of it)
    targets = np.linspace(0.0, s[-1], max(2, round(s[-1] / spacing)) + 1)
    Y = np.column_stack([np.interp(targets, s[keep], X[keep, k]) for k in range(X.shape[1])])
    # a pause leaves several samples at one arc length: its time goes to the step after it
    return Y, np.interp(targets, s[keep], np.asarray(t, dtype=float)[keep])


def sample_times(t, n: int) -> np.ndarray:
    """Check a demonstration's sample times: ``n`` finite, strictly increasing seconds."""
    t = np.asarray(t, dtype=float)
    if t.shape != (n,):
        raise ValueError(f"the sample times must be {n} numbers, one per point; got shape "
                         f"{t.shape}")
    if not np.isfinite(t).all() or np.any(np.diff(t) <= 0):
        raise ValueError("the sample times must be finite and strictly increasing")
    return t


def prepare(X, settings: Preprocessing | None = Preprocessing(), twicing: bool = False
            ) -> tuple[np.ndarray, float]:
    """Smooth and resample a demonstration (see :func:`prepare_timed`).

    Returns
    -------
    Y : ndarray, shape (N', D)
        The prepared path.
    spacing : float
        The spacing used (for raw samples: their median step).
    """
    X = as_patterns(X, "demonstration", min_rows=3)
    Y, _, spacing = prepare_timed(X, np.arange(len(X), dtype=float), settings, twicing)
    return Y, spacing


def prepare_timed(X, t, settings: Preprocessing | None = Preprocessing(), twicing: bool = False
                  ) -> tuple[np.ndarray, np.ndarray, float]:
    """Smooth and resample a demonstration, keeping when each prepared point was passed.

    Parameters
    ----------
    X : array-like, shape (N, D)
    t : array-like, shape (N,)
        Sample times, seconds, strictly increasing.
    settings : Preprocessing or None
        ``None`` keeps the raw samples (the paper's path).
    twicing : bool, default=False
        Smooth by :func:`smooth_twiced` instead of :func:`smooth`.

    Returns
    -------
    Y : ndarray, shape (N', D)
        The prepared path.
    times : ndarray, shape (N',)
        The demonstration's time at each prepared point, seconds.
    spacing : float
        The spacing used (for raw samples: their median step).
    """
    X = as_patterns(X, "demonstration", min_rows=3)
    check_magnitude(X, "the demonstration")
    t = sample_times(t, len(X))
    if settings is None:
        spacing = float(np.median(np.linalg.norm(np.diff(X, axis=0), axis=1)))
        if spacing <= 0:
            raise ValueError("the demonstration does not move: most samples repeat the "
                             "previous one")
        return X.copy(), t.copy(), spacing
    if not np.ptp(X, axis=0).any():
        raise ValueError("the demonstration does not move: all samples are the same point")
    Y = (smooth_twiced if twicing else smooth)(X, settings.smoothing)
    spacing = settings.spacing or max(extent(Y) / settings.points_per_extent,
                                      noise_spacing(X, settings.smoothing, twicing))
    if not spacing > 0:
        raise ValueError("the demonstration hardly moves: its smoothed samples are all the "
                         "same point")
    Y, times = resample_timed(Y, t, spacing)
    return Y, times, float(spacing)
