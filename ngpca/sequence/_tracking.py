"""The compiled loop of :meth:`ngpca.sequence.verify.PathTrack.follow` (numba).

:func:`follow` runs the same arithmetic as the numpy reference, :meth:`PathTrack.place` on
the segments near the last place, point by point: the same places and distances
(``tests/test_verify.py`` compares them). ``@njit(cache=True)``, compiled on first use.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def follow(a, ab, S, mid, length, closed, reach, points, s0):
    """Tracked places and distances of ``points`` (n, D) along the segments ``a + f ab``
    (N, D) of a path with arc lengths ``S`` (N + 1,), starting near ``s0``.

    Each point is placed on the nearest of the segments whose middle ``mid`` lies within
    ``reach`` of the last place (round the loop of ``length`` if ``closed``; on every
    segment if none does), the first of equally near ones.
    """
    n, D = points.shape
    N = a.shape[0]
    near = np.empty(N, np.bool_)
    places, distances = np.empty(n), np.empty(n)
    s = s0
    for p in range(n):
        found = False
        for k in range(N):
            ds = mid[k] - s
            if closed:
                ds = (ds + length / 2) % length - length / 2
            near[k] = abs(ds) <= reach
            found = found or near[k]
        best, best_k, best_f = np.inf, 0, 0.0
        for k in range(N):
            if found and not near[k]:
                continue
            along, norm2 = 0.0, 0.0
            for i in range(D):
                along += (points[p, i] - a[k, i]) * ab[k, i]
                norm2 += ab[k, i] * ab[k, i]
            f = min(max(along / max(norm2, 1e-300), 0.0), 1.0)
            d2 = 0.0
            for i in range(D):
                e = points[p, i] - (a[k, i] + f * ab[k, i])
                d2 += e * e
            d = np.sqrt(d2)
            if d < best:
                best, best_k, best_f = d, k, f
        s = S[best_k] + best_f * (S[best_k + 1] - S[best_k])
        places[p] = s
        distances[p] = best
    return places, distances
