"""How alike two trajectories are: the measures the learning-from-demonstration field reports
on the LASA handwriting benchmark.

* :func:`dtw_distance`: dynamic time warping, the mean distance of the matched points of the
  two curves resampled to the same number of points by arc length;
* :func:`discrete_frechet`: the discrete Fréchet distance (the leash a walker and a dog need);
* :func:`swept_error_area`: the area swept between the two curves, point ``i`` of one joined
  to point ``i`` of the other (Khansari-Zadeh and Billard's SEA), both resampled alike.

All take curves of shape (N, D), any D >= 1, in the same unit (metres here); the areas are in
that unit squared.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: Points each curve is resampled to by arc length before it is compared.
RESAMPLED = 200


def _curve(curve, name: str) -> np.ndarray:
    """``curve`` as a finite (N, D) float array with N >= 1; ``ValueError`` if not."""
    X = np.asarray(curve, dtype=float)
    if X.ndim != 2 or len(X) < 1 or X.shape[1] < 1:
        raise ValueError(f"{name} must be an (N, D) array of points; got shape {X.shape}")
    if not np.isfinite(X).all():
        raise ValueError(f"{name} must be finite; it holds NaN or inf")
    return X


def _pair(a, b) -> tuple[np.ndarray, np.ndarray]:
    A, B = _curve(a, "the first curve"), _curve(b, "the second curve")
    if A.shape[1] != B.shape[1]:
        raise ValueError(f"the two curves must share one dimension; got {A.shape[1]} and "
                         f"{B.shape[1]}")
    return A, B


def resample_by_arc_length(curve, n: int = RESAMPLED) -> np.ndarray:
    """``n`` points equally spaced along the polyline ``curve`` by arc length, both ends kept.

    A curve that does not move (zero length) gives its first point ``n`` times.

    Parameters
    ----------
    curve : array-like, shape (N, D)
    n : int

    Returns
    -------
    ndarray, shape (n, D)
    """
    X = _curve(curve, "the curve")
    if n < 2:
        raise ValueError(f"n must be at least 2; got {n}")
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(X, axis=0), axis=1))]
    if len(X) < 2 or s[-1] == 0.0:
        return np.repeat(X[:1], n, axis=0)
    keep = np.r_[True, np.diff(s) > 0]  # repeated points would make s non-increasing
    s, X = s[keep], X[keep]
    targets = np.linspace(0.0, s[-1], n)
    return np.column_stack([np.interp(targets, s, X[:, k]) for k in range(X.shape[1])])


@njit(cache=True)
def _dtw(A, B):
    """Accumulated cost and matched pairs of the cheapest monotone alignment of A and B."""
    n, m = A.shape[0], B.shape[0]
    cost = np.full((n + 1, m + 1), np.inf)
    count = np.zeros((n + 1, m + 1))
    cost[0, 0] = 0.0
    for i in range(1, n + 1):
        for j in range(1, m + 1):
            d = 0.0
            for k in range(A.shape[1]):
                d += (A[i - 1, k] - B[j - 1, k]) ** 2
            d = np.sqrt(d)
            best, pairs = cost[i - 1, j - 1], count[i - 1, j - 1]
            if cost[i - 1, j] < best:
                best, pairs = cost[i - 1, j], count[i - 1, j]
            if cost[i, j - 1] < best:
                best, pairs = cost[i, j - 1], count[i, j - 1]
            cost[i, j] = best + d
            count[i, j] = pairs + 1.0
    return cost[n, m], count[n, m]


def dtw_distance(a, b, n: int = RESAMPLED) -> float:
    """Dynamic time warping distance: both curves resampled to ``n`` points by arc length,
    aligned monotonically at the least total distance, and the mean distance of the matched
    pairs along that alignment.

    Parameters
    ----------
    a, b : array-like, shape (N_a, D), (N_b, D)
    n : int or None
        Points to resample to; ``None`` compares the points as given.

    Returns
    -------
    float
        In the curves' unit: two copies of one curve moved by a vector ``v`` are ``|v|``
        apart.
    """
    A, B = _pair(a, b)
    if n is not None:
        A, B = resample_by_arc_length(A, n), resample_by_arc_length(B, n)
    total, pairs = _dtw(A, B)
    return float(total / pairs)


@njit(cache=True)
def _dtw_profile(A, B):
    """For each point of B, the mean distance of the points of A matched to it along the
    cheapest monotone alignment (:func:`_dtw`'s, ties broken alike)."""
    n, m = A.shape[0], B.shape[0]
    dist = np.empty((n, m))
    for i in range(n):
        for j in range(m):
            d = 0.0
            for k in range(A.shape[1]):
                d += (A[i, k] - B[j, k]) ** 2
            dist[i, j] = np.sqrt(d)
    cost = np.full((n + 1, m + 1), np.inf)
    cost[0, 0] = 0.0
    for i in range(1, n + 1):
        for j in range(1, m + 1):
            cost[i, j] = (min(cost[i - 1, j - 1], cost[i - 1, j], cost[i, j - 1])
                          + dist[i - 1, j - 1])
    total = np.zeros(m)
    count = np.zeros(m)
    i, j = n, m
    while i > 0 and j > 0:
        total[j - 1] += dist[i - 1, j - 1]
        count[j - 1] += 1.0
        best = cost[i - 1, j - 1]
        step = 0
        if cost[i - 1, j] < best:
            best, step = cost[i - 1, j], 1
        if cost[i, j - 1] < best:
            step = 2
        if step == 0:
            i, j = i - 1, j - 1
        elif step == 1:
            i -= 1
        else:
            j -= 1
    return total / np.maximum(count, 1.0)


def dtw_profile(a, b, n: int = RESAMPLED) -> np.ndarray:
    """How far ``a`` runs from ``b`` along ``b``: both resampled to ``n`` points by arc
    length and aligned as :func:`dtw_distance` aligns them; for each point of ``b``, the mean
    distance of the points of ``a`` matched to it.

    Returns
    -------
    ndarray, shape (n,)
        In the curves' unit; point ``j`` is ``b`` at the share ``j / (n - 1)`` of its length.
    """
    A, B = _pair(a, b)
    return _dtw_profile(resample_by_arc_length(A, n), resample_by_arc_length(B, n))


@njit(cache=True)
def _frechet(A, B):
    n, m = A.shape[0], B.shape[0]
    ca = np.empty((n, m))
    for i in range(n):
        for j in range(m):
            d = 0.0
            for k in range(A.shape[1]):
                d += (A[i, k] - B[j, k]) ** 2
            d = np.sqrt(d)
            if i == 0 and j == 0:
                ca[i, j] = d
            elif i == 0:
                ca[i, j] = max(ca[i, j - 1], d)
            elif j == 0:
                ca[i, j] = max(ca[i - 1, j], d)
            else:
                ca[i, j] = max(min(ca[i - 1, j], ca[i - 1, j - 1], ca[i, j - 1]), d)
    return ca[n - 1, m - 1]


def discrete_frechet(a, b, n: int | None = RESAMPLED) -> float:
    """Discrete Fréchet distance (Eiter and Mannila 1994) of the two curves, each resampled
    to ``n`` points by arc length (``None``: as given).

    Returns
    -------
    float
        The least, over monotone walks through both point sequences, of the largest distance
        between the two walkers.
    """
    A, B = _pair(a, b)
    if n is not None:
        A, B = resample_by_arc_length(A, n), resample_by_arc_length(B, n)
    return float(_frechet(A, B))


def _triangle_areas(p, q, r) -> np.ndarray:
    """Areas of the triangles (p_i, q_i, r_i), any dimension."""
    u, v = q - p, r - p
    uu, vv, uv = (u * u).sum(axis=1), (v * v).sum(axis=1), (u * v).sum(axis=1)
    return 0.5 * np.sqrt(np.maximum(uu * vv - uv * uv, 0.0))


def swept_error_area(a, b, n: int = RESAMPLED) -> float:
    """Area swept between two curves: both resampled to ``n`` points by arc length, and the
    quadrilaterals ``(a_i, a_{i+1}, b_{i+1}, b_i)`` summed, each as two triangles split along
    ``a_i b_{i+1}``.

    Returns
    -------
    float
        In the curves' unit squared: two parallel segments of length ``L`` at distance ``h``
        sweep ``L h``.
    """
    A, B = _pair(a, b)
    A, B = resample_by_arc_length(A, n), resample_by_arc_length(B, n)
    return float(_triangle_areas(A[:-1], A[1:], B[1:]).sum()
                 + _triangle_areas(A[:-1], B[1:], B[:-1]).sum())
