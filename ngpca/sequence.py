"""Sequences with NGPCA: learn a motion from patterns of consecutive points and reproduce it
forward or reversed from the same model (paper sections 3 and 5).

A pattern is a window of ``k`` consecutive points, ``(x_i, ..., x_{i+k-1})``; the paper's
pairs ``p_i = (x_i, x_{i+1})`` (eq. 12, 14) are ``k = 2``. Forward, the first ``k - 1``
points are known and the last is completed (eq. 16-17: ``p = (x_i, 0)``, ``M = [0; I]``);
reversed, the last ``k - 1`` are known and the first is completed (eq. 21:
``p = (0, x_i)``, ``M = [I; 0]``). A window longer than a pair gives the state some memory,
which tells the branches of a self-crossing path apart (section 3's longer-term
prediction).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from ._validation import as_patterns, positive_int
from .model import NGPCA
from .preprocess import Preprocessing, extent, prepare

Plant = Callable[[np.ndarray, float, np.random.Generator], np.ndarray]
E_TH = 1e-3  # the paper's threshold E_th = 0.1 cm (eq. 19), in metres


def windows(X, window: int = 2) -> np.ndarray:
    """Patterns of ``window`` consecutive points (eq. 12, 14 for ``window=2``).

    Parameters
    ----------
    X : array-like, shape (N, D)
    window : int

    Returns
    -------
    ndarray, shape (N - window + 1, window * D)
        Row ``i`` is ``(x_i, ..., x_{i+window-1})``.
    """
    X = as_patterns(X, "X")
    window = positive_int(window, "window", minimum=2)
    if len(X) < window:
        raise ValueError(f"need at least {window} points for windows of {window}; got {len(X)}")
    n = len(X) - window + 1
    return np.hstack([X[k : k + n] for k in range(window)])


def pairs(X) -> np.ndarray:
    """The paper's patterns ``p_i = (x_i, x_{i+1})``, eq. 12 and 14; shape (N - 1, 2 D)."""
    return windows(X, 2)


def window_of(model: NGPCA) -> int:
    """Points per pattern of a sequence model (2 unless it was trained on longer windows)."""
    return int(model.metadata_.get("window", 2))


def point_dim(model: NGPCA) -> int:
    """Dimension ``D`` of one point of a sequence model's patterns."""
    model._check_fitted()
    k = window_of(model)
    if model.n_features_in_ % k:
        raise ValueError(f"model of dimension {model.n_features_in_} is not made of {k} points")
    return model.n_features_in_ // k


def step_constraint(d: int, point: int, reverse: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Mask of known dimensions and ``M`` for one reproduction step.

    Forward the last point of the window is free (``M = [0; I]``, eq. 17); reversed the first
    (``M = [I; 0]``, eq. 21).

    Returns
    -------
    known : ndarray of bool, shape (d,)
    M : ndarray, shape (d, point)
    """
    known = np.ones(d, dtype=bool)
    free = slice(0, point) if reverse else slice(d - point, d)
    known[free] = False
    return known, np.eye(d)[:, ~known]


def identity_plant(target: np.ndarray, noise: float = 0.0, rng=None) -> np.ndarray:
    """A plant that goes exactly where it is told; feedback noise as eq. 18 on the position.

    ``x = x_hat (1 + e (rand - 0.5))`` per coordinate, with ``rand ~ U[0, 1)``.
    """
    if noise == 0.0:
        return np.array(target, dtype=float)
    rng = rng if rng is not None else np.random.default_rng()
    return target * (1.0 + noise * (rng.random(target.shape) - 0.5))


class Reproducer:
    """Step-by-step reproduction with a sequence model: predict, then observe.

    With windows longer than a pair, the state holds the last ``k - 1`` points. That
    memory tells the branches of a self-crossing path apart, but far from the path (a start
    at a large DDR) the remembered points describe a motion the model never saw. Each step
    therefore tests the memory: the potential with the memory known (eq. 8 at the winner)
    minus the potential from the current point alone is, for a memory that belongs to the
    learned motion, about chi-square distributed with ``(k - 2) D`` degrees of freedom. The
    memory is used when that excess is below ``memory_threshold``; otherwise the step
    completes the whole window from the current point alone (the same model, another
    ``M``, eq. 9).

    Parameters
    ----------
    model : NGPCA
        Trained on windows of consecutive points (:func:`fit_sequence` or :func:`windows`).
    x0 : array-like, shape (D,)
        Start point; the memory starts filled with it.
    reverse : bool
        Reproduce the sequence backwards (eq. 21).
    memory_threshold : float or None
        Largest accepted potential excess of the memory; ``None`` picks the 99.9 % quantile of
        chi-square with ``(k - 2) D`` degrees of freedom; ``inf`` always trusts the memory.
    """

    def __init__(self, model: NGPCA, x0, reverse: bool = False,
                 memory_threshold: float | None = None):
        self.model = model
        self.point = point_dim(model)
        self.window = window_of(model)
        self.reverse = bool(reverse)
        d = model.n_features_in_
        D = self.point
        _, M = step_constraint(d, D, self.reverse)
        self._recall = model.recall(M)
        self._p = np.zeros(d)
        self._known_slice = slice(D, d) if self.reverse else slice(0, d - D)
        self._free_slice = slice(0, D) if self.reverse else slice(d - D, d)
        if self.window > 2:
            current = slice(D, 2 * D) if self.reverse else slice(d - 2 * D, d - D)
            self._current_slice = current
            self._recall_current = model.recall(np.eye(d)[:, np.r_[0:current.start,
                                                                    current.stop:d]])
            if memory_threshold is None:
                from scipy.stats import chi2

                memory_threshold = float(chi2.ppf(0.999, (self.window - 2) * D))
        self.memory_threshold = memory_threshold
        from . import _kernel  # compiled on first use

        self._complete_gated = _kernel.complete_gated
        self.reset(x0)

    def reset(self, x0) -> None:
        """Start again from ``x0`` (D,), forgetting the memory."""
        x0 = np.asarray(x0, dtype=float).reshape(-1)
        if x0.shape != (self.point,) or not np.isfinite(x0).all():
            raise ValueError(f"start point must be {self.point} finite numbers; got {x0!r}")
        self.recent = deque([x0.copy()] * (self.window - 1), maxlen=self.window - 1)
        self._p[:] = 0.0
        self._p[self._known_slice] = np.tile(x0, self.window - 1)

    def predict(self) -> tuple[np.ndarray, int]:
        """The next point (D,) of the sequence and the winning unit (eq. 15).

        One compiled pass over the units computes both completions of the memory test
        (:func:`ngpca._kernel.complete_gated`); the result is :meth:`predict_reference`'s.
        """
        if self.window > 2:
            z, winner = self._complete_gated(
                self._p, self._recall.packed, self.point, self._recall_current.packed,
                self._p.shape[0] - self.point, self._current_slice.start,
                self._current_slice.stop, self.memory_threshold)
            if winner < 0:
                raise ValueError("the observed positions must be finite")
        else:
            z, winner = self._recall.complete_one(self._p)
        return z[self._free_slice].copy(), winner

    def predict_reference(self) -> tuple[np.ndarray, int]:
        """:meth:`predict` with two separate recalls, the memory test in Python."""
        memory = list(self.recent)
        if self.reverse:
            memory.reverse()  # newest first: they come later in the demonstrated order
        p = np.zeros_like(self._p)
        p[self._known_slice] = np.concatenate(memory)
        z, winner, energy = self._recall.complete_one_with_energy(p)
        if self.window > 2:
            p_current = np.zeros_like(p)
            p_current[self._current_slice] = p[self._current_slice]
            z_current, winner_current, energy_current = (
                self._recall_current.complete_one_with_energy(p_current))
            if not energy - energy_current <= self.memory_threshold:
                z, winner = z_current, winner_current
        return z[self._free_slice].copy(), winner

    def observe(self, x) -> None:
        """Feed back the measured position (D,) reached after the last prediction."""
        x = np.asarray(x, dtype=float).reshape(self.point)
        self.recent.append(x)
        D, known = self.point, self._known_slice
        if self.reverse:  # newest first: shift the memory towards the end
            self._p[known.start + D : known.stop] = self._p[known.start : known.stop - D]
            self._p[known.start : known.start + D] = x
        else:
            self._p[known.start : known.stop - D] = self._p[known.start + D : known.stop]
            self._p[known.stop - D : known.stop] = x


def next_point(model: NGPCA, x, reverse: bool = False) -> np.ndarray:
    """The point following (or, reversed, preceding) ``x`` in the learned sequence.

    Parameters
    ----------
    model : NGPCA
    x : array-like, shape (D,) or (k - 1, D)
        The current point, or the last ``k - 1`` points (oldest first) for a model trained on
        windows of ``k``.

    Returns
    -------
    ndarray, shape (D,)
    """
    x = np.asarray(x, dtype=float)
    history = x.reshape(-1, point_dim(model))
    reproducer = Reproducer(model, history[0], reverse)
    for point in history[1:]:
        reproducer.observe(point)
    return reproducer.predict()[0]


@dataclass
class Rollout:
    """A reproduced sequence.

    Attributes
    ----------
    positions : ndarray, shape (n_steps + 1, D)
        Measured positions, starting with ``x0``.
    targets : ndarray, shape (n_steps, D)
        What the model asked for at each step.
    winners : ndarray of int, shape (n_steps,)
        The winning unit of each step.
    """

    positions: np.ndarray
    targets: np.ndarray
    winners: np.ndarray


def rollout(model: NGPCA, x0, n_steps: int, reverse: bool = False, plant: Plant | None = None,
            noise: float = 0.0, rng=None) -> Rollout:
    """Reproduce the learned sequence in a closed loop (Fig. 2).

    At every step the model predicts the next point (eq. 15), the ``plant`` moves there and
    reports a measured position, which becomes the next input.

    Parameters
    ----------
    model : NGPCA
    x0 : array-like, shape (D,)
    n_steps : int
    reverse : bool
    plant : callable, optional
        ``plant(target, noise, rng) -> measured position``; the identity by default
        (:func:`identity_plant`), the arm's closed loop in the app.
    noise : float
        Feedback noise amplitude ``e`` of eq. 18, in [0, 1].
    rng : numpy Generator or int, optional

    Returns
    -------
    Rollout
    """
    n_steps = positive_int(n_steps, "n_steps", minimum=0)
    if not (0.0 <= noise <= 1.0):
        raise ValueError(f"noise e must lie in [0, 1] (eq. 18); got {noise!r}")
    rng = np.random.default_rng(rng)
    plant = plant or identity_plant
    reproducer = Reproducer(model, x0, reverse)
    D = reproducer.point
    positions = np.empty((n_steps + 1, D))
    targets = np.empty((n_steps, D))
    winners = np.empty(n_steps, dtype=int)
    positions[0] = reproducer.recent[-1]
    for i in range(n_steps):
        targets[i], winners[i] = reproducer.predict()
        positions[i + 1] = plant(targets[i], noise, rng)
        reproducer.observe(positions[i + 1])
    return Rollout(positions, targets, winners)


# -- the paper's measures ---------------------------------------------------------------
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


# -- learning ---------------------------------------------------------------------------
#: NGPCA parameters of :func:`fit_sequence` unless overridden; chosen by measurement on noisy
#: 10 cm squares, circles and figure eights (see the README's "Choosing the defaults").
SEQUENCE_DEFAULTS = {"n_units": 30, "n_components": 2, "n_iter": 20_000}


@dataclass(frozen=True)
class SequenceSettings:
    """How a demonstration becomes training patterns and recall floors.

    Parameters
    ----------
    preprocessing : Preprocessing or None
        Smoothing and resampling; ``None`` trains on the raw samples (the paper's path).
    window : int, default=4
        Points per pattern; 2 is the paper's pairs (eq. 12). Four points give the state a
        memory of three, enough to keep a figure eight going the demonstrated way round
        each lobe at its crossing.
    sigma_floor : float, default=0.6
        Floor on every unit's minor standard deviation, as a multiple of the resampled
        spacing (0: only the numerical floor). On a clean path the residual variance
        collapses, units become thin lines and recall slides off their ends; a floor near
        the spacing keeps every unit attracting (far starts come back in about
        ``log(distance)`` steps) while the step ``x_{i+1} - x_i`` stays large enough that
        the completion has no fixed point inside a unit. Measured with the other defaults
        (``benchmarks/reproduction.py``): at 0.4 some far starts no longer come back, at 1.4
        the reproduction starts losing its way at corners and the figure eight's crossing;
        0.6 sits between with far starts taking Table 2-like step counts.
    """

    preprocessing: Preprocessing | None = Preprocessing()
    window: int = 4
    sigma_floor: float = 0.6

    @classmethod
    def paper(cls) -> SequenceSettings:
        """The paper's path: raw pairs, no preprocessing, no floor beyond the numerical one."""
        return cls(preprocessing=None, window=2, sigma_floor=0.0)

    def to_dict(self) -> dict:
        return {
            "window": self.window,
            "sigma_floor": self.sigma_floor,
            "preprocessing": None if self.preprocessing is None
            else self.preprocessing.to_dict(),
        }


def fit_sequence(X, settings: SequenceSettings = SequenceSettings(), callback=None,
                 **params) -> NGPCA:
    """Learn a motion from a demonstration.

    Parameters
    ----------
    X : array-like, shape (N, D)
        The demonstrated positions, in order.
    settings : SequenceSettings
    callback : callable, optional
        Passed to :meth:`NGPCA.fit`.
    **params
        :class:`NGPCA` parameters; unset ones come from :data:`SEQUENCE_DEFAULTS`.

    Returns
    -------
    NGPCA
        Fitted; ``metadata_`` records the window, point dimension, spacing and settings.
    """
    Y, spacing = prepare(X, settings.preprocessing)
    return fit_patterns(windows(Y, settings.window), settings, spacing, Y.shape[1], callback,
                        **params)


def fit_patterns(P, settings: SequenceSettings, spacing: float, point: int, callback=None,
                 **params) -> NGPCA:
    """Fit a sequence model on ready-made windows ``P`` (e.g. of several demonstrations).

    Parameters
    ----------
    P : array-like, shape (n, settings.window * point)
    settings : SequenceSettings
    spacing : float
        Spacing of the points the windows were made of (sets the sigma floor).
    point : int
        Dimension of one point.
    callback, **params
        As :func:`fit_sequence`.
    """
    if settings.sigma_floor > 0:
        params.setdefault("min_variance", (settings.sigma_floor * spacing) ** 2)
    model = NGPCA(**{**SEQUENCE_DEFAULTS, **params})
    model.metadata_ = {"point_dim": point, "spacing": spacing, **settings.to_dict()}
    return model.fit(P, callback=callback)
