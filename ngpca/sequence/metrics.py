"""The paper's measures of a reproduction: distance to the path, steps to reach it (eq. 19),
the distance-over-dimension ratio of a start point (eq. 20), and coverage of the path."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ..preprocess import extent

E_TH = 1e-3  # the paper's threshold E_th = 0.1 cm (eq. 19), in metres


def distance_to_path(points, path) -> np.ndarray:
    """Euclidean distance of every point to the polyline ``path`` (exact).

    A segment's distance is at least its midpoint's distance minus half its length, so only
    segments whose midpoints lie within ``upper bound + half the longest segment`` of a point
    are checked (a k-d tree finds them); the bound is the distance to the nearest midpoint's
    segment.

    Parameters
    ----------
    points : array-like, shape (n, D)
    path : array-like, shape (N, D)

    Returns
    -------
    ndarray, shape (n,)
    """
    points = np.atleast_2d(np.asarray(points, dtype=float))
    path = np.atleast_2d(np.asarray(path, dtype=float))
    if path.size == 0 or path.ndim != 2 or path.shape[1] != points.shape[1]:
        raise ValueError(f"path must hold at least one point of dimension {points.shape[1]}; "
                         f"got shape {path.shape}")
    if not (np.isfinite(path).all() and np.isfinite(points).all()):
        raise ValueError("points and path must be finite")
    if len(path) == 1:
        return np.linalg.norm(points - path[0], axis=1)
    a, ab = path[:-1], np.diff(path, axis=0)
    tree = cKDTree(a + ab / 2)
    _, nearest = tree.query(points)
    upper = _segment_distances(points, a[nearest], ab[nearest])
    half = np.linalg.norm(ab, axis=1).max() / 2
    radius = (upper + half) * (1 + 1e-9) + 1e-300  # slack for rounding at any magnitude
    candidates = tree.query_ball_point(points, radius)
    counts = np.fromiter(map(len, candidates), dtype=int, count=len(points))
    segment = np.concatenate(candidates).astype(int)
    row = np.repeat(np.arange(len(points)), counts)
    distances = _segment_distances(points[row], a[segment], ab[segment])
    return np.minimum.reduceat(distances, np.r_[0, np.cumsum(counts)[:-1]])


def _segment_distances(p, a, ab):
    """Distances of points ``p`` (n, 1, D) to segments ``a + f ab`` (n or 1, k, D)."""
    f = np.clip(((p - a) * ab).sum(-1) / np.maximum((ab**2).sum(-1), 1e-300), 0.0, 1.0)
    return np.linalg.norm(p - (a + f[..., None] * ab), axis=-1)


def steps_to_reach(positions, path, threshold: float = E_TH) -> int | None:
    """Steps until the reproduction is within ``threshold`` of the path (eq. 19).

    Returns the first index ``i`` with ``E_i < E_th``, or None if it never gets there.
    """
    close = np.flatnonzero(distance_to_path(positions, path) < threshold)
    return int(close[0]) if len(close) else None


def coverage(trajectory, path, tolerance: float) -> float:
    """Fraction of the points of ``path`` that the polyline ``trajectory`` passes within
    ``tolerance`` of: 1 when a reproduction went all the way round.

    Parameters
    ----------
    trajectory : array-like, shape (n, D)
    path : array-like, shape (N, D)
    tolerance : float
    """
    return float(np.mean(distance_to_path(path, trajectory) < tolerance))


def path_center(path) -> np.ndarray:
    """Centre of a path: the mean of its points."""
    return np.asarray(path, dtype=float).mean(axis=0)


def ddr(start, path) -> float:
    """Distance over dimension ratio of a start point, eq. 20: ``DDR = d / m_d``.

    ``d`` is the distance from the path's centre, ``m_d`` the path's maximum dimension.
    """
    return float(np.linalg.norm(np.asarray(start, float) - path_center(path)) / extent(path))


def start_at_ddr(path, ratio: float, direction) -> np.ndarray:
    """The start point at distance-over-dimension ratio ``ratio`` in ``direction`` (eq. 20)."""
    direction = np.asarray(direction, dtype=float)
    norm = np.linalg.norm(direction)
    if not np.isfinite(norm) or norm == 0:
        raise ValueError(f"direction must be a non-zero finite vector; got {direction!r}")
    if not (np.isfinite(ratio) and ratio >= 0):
        raise ValueError(f"DDR must be a non-negative number; got {ratio!r}")
    return path_center(path) + ratio * extent(path) * direction / norm
