"""Where a prepared demonstration closes its loops, their mean, and the arc length and total
turning along a path.

A hand demonstration of a closed motion goes round several times; an open one goes from its
start to its end once. The first loop (or the whole open path) is what a model must learn
once: it sets the capacity (:func:`~ngpca.sequence.fitting.capacity`) and is the reference
the verification tracks a reproduction along (:mod:`~ngpca.sequence.verify`).
"""

from __future__ import annotations

import numpy as np

#: The path closes where it comes back within this many spacings of its start...
RETURN_RADIUS = 3.0
#: ... heading the way it started (cosine of the angle between the two headings at least
#: this): a figure eight passing its start at the crossing, or an out-and-back motion coming
#: back along its line, has not closed its loop yet.
RETURN_HEADING = 0.9


def arc_length(path: np.ndarray) -> np.ndarray:
    """Cumulative arc length at every point of the polyline ``path`` (N, D), from 0."""
    return np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))]


#: Points between the two ends of a chord along which :func:`total_turning` takes the heading.
#: The hand's noise turns the heading at every single step of a noisy path; over 4 points of
#: the mean loop of planted 10 cm shapes (20 seeds each) the total turning of the smooth ones
#: (circle, figure eights, trefoils) comes out within 8 % of the noiseless path's at 4 mm of
#: hand noise, but up to 27 % over along straight stretches (a square's sides, an
#: out-and-back's legs), where each wiggle of the hand adds to it.
TURNING_CHORD = 4


def total_turning(path: np.ndarray, closed: bool, chord: int = TURNING_CHORD) -> float:
    """The angle through which the heading of ``path`` (N, D) turns in all, radians.

    The heading at point ``i`` is the chord to point ``i + chord``; the angles between
    the headings ``chord`` points apart, summed over every point and divided by ``chord``,
    add up to the total turning of a smooth path (2 pi round a circle or a square, about
    3 pi round a figure eight). A closed path (its last point its first) wraps round; an
    open one loses what it turns within ``chord`` points of either end.
    """
    path = np.asarray(path, dtype=float)
    if closed:
        path = np.r_[path[:-1], path[: 2 * chord]]
    heading = path[chord:] - path[:-chord]
    heading /= np.maximum(np.linalg.norm(heading, axis=1, keepdims=True), 1e-300)
    cosine = np.clip(np.sum(heading[chord:] * heading[:-chord], axis=1), -1.0, 1.0)
    return float(np.arccos(cosine).sum() / chord)


#: The start is judged this many points in: the smoothing is one-sided at a path's ends.
START_OFFSET = 3


def headings(path: np.ndarray, reach: int = 2) -> np.ndarray:
    """Unit direction of travel at every point, over ``reach`` points either side."""
    index = np.arange(len(path))
    step = path[np.minimum(index + reach, len(path) - 1)] - path[np.maximum(index - reach, 0)]
    return step / np.maximum(np.linalg.norm(step, axis=1, keepdims=True), 1e-300)


def true_runs(flags: np.ndarray, closed: bool) -> list[tuple[int, int]]:
    """Maximal runs of True in ``flags`` (one per point or segment of a path) as
    ``(start, stop)`` index pairs (``stop`` exclusive); on a closed path a run may wrap from
    the end to the start (then ``stop <= start``)."""
    n = len(flags)
    if flags.all():
        return [(0, n)]
    edges = np.diff(np.r_[0, flags.astype(np.int8), 0])
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    runs = list(zip(starts.tolist(), stops.tolist(), strict=True))
    if closed and len(runs) > 1 and runs[0][0] == 0 and runs[-1][1] == n:
        runs = [(runs[-1][0], runs[0][1])] + runs[1:-1]
    return runs


def loop_ends(path: np.ndarray, spacing: float) -> list[int]:
    """Indices at which ``path`` (N, D) closes each of its loops, in order; empty for an
    open path.

    A loop closes at the point nearest the start (``START_OFFSET`` points in) of each
    stretch of points within ``RETURN_RADIUS`` spacings of it that head the start's way
    (``RETURN_HEADING``), after the path has first left that neighbourhood.
    """
    path = np.asarray(path, dtype=float)
    start = min(START_OFFSET, len(path) - 1)
    near = np.linalg.norm(path - path[start], axis=1) < RETURN_RADIUS * spacing
    left = np.flatnonzero(~near & (np.arange(len(path)) > start))
    if len(left) == 0:
        return []
    heading = headings(path)
    aligned = heading @ heading[start] >= RETURN_HEADING
    candidates = np.flatnonzero(near & aligned & (np.arange(len(path)) > left[0]))
    stretches = np.split(candidates, np.flatnonzero(np.diff(candidates) > 1) + 1)
    return [int(s[np.argmin(np.linalg.norm(path[s] - path[start], axis=1))])
            for s in stretches if len(s)]


def loop_end(path: np.ndarray, spacing: float) -> int | None:
    """Index at which ``path`` (N, D) first closes its loop (:func:`loop_ends`), or None for
    an open path."""
    ends = loop_ends(path, spacing)
    return ends[0] if ends else None


def first_loop(path: np.ndarray, spacing: float) -> tuple[np.ndarray, bool]:
    """The first loop of ``path`` (from ``START_OFFSET`` points in to :func:`loop_end`), or
    the whole path if it is open; with whether it is closed."""
    end = loop_end(path, spacing)
    if end is None:
        return np.asarray(path), False
    return np.asarray(path[min(START_OFFSET, len(path) - 1) : end + 1]), True


#: A later loop joins the mean loop if its length is within this fraction of the first's.
LAP_LENGTH_TOLERANCE = 0.2


def mean_loop(path: np.ndarray, spacing: float, times: np.ndarray | None = None
              ) -> tuple[np.ndarray, bool, np.ndarray | None]:
    """The demonstrated loop averaged over the laps: :func:`first_loop` with each of its
    points the mean of the point at the same fraction of the arc length on every whole lap.

    Each lap is noisy on its own; the model learns from all of them, so their mean is the
    motion it should reproduce. A lap whose length differs from the first's by more than
    ``LAP_LENGTH_TOLERANCE`` (a different motion) is left out. An open path is returned
    as it is.

    Parameters
    ----------
    path : ndarray, shape (N, D)
    spacing : float
    times : ndarray, shape (N,), optional
        When each point of ``path`` was passed, seconds.

    Returns
    -------
    loop : ndarray, shape (n, D)
    closed : bool
    loop_times : ndarray, shape (n,) or None
        With ``times``: from the first lap's start, the mean over the same laps of the time
        since the lap's start at each point (an open path: ``times``).
    """
    path = np.asarray(path, dtype=float)
    timed = times is not None
    ends = loop_ends(path, spacing)
    if not ends:
        return path, False, np.asarray(times, dtype=float) if timed else None
    columns = np.column_stack([path, times if timed else np.zeros(len(path))])
    bounds = [min(START_OFFSET, len(path) - 1)] + ends
    s_first = arc_length(path[bounds[0] : bounds[1] + 1])
    where = s_first / s_first[-1]
    laps = []
    for begin, end in zip(bounds[:-1], bounds[1:], strict=True):
        lap = columns[begin : end + 1] - np.r_[np.zeros(path.shape[1]), columns[begin, -1]]
        s = arc_length(lap[:, :-1])
        if abs(s[-1] - s_first[-1]) > LAP_LENGTH_TOLERANCE * s_first[-1]:
            continue
        laps.append(np.column_stack([np.interp(where, s / s[-1], lap[:, i])
                                     for i in range(lap.shape[1])]))
    mean = np.mean(laps, axis=0)
    loop_times = mean[:, -1] + columns[bounds[0], -1] if timed else None
    return mean[:, :-1], True, loop_times
