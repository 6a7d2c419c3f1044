"""Patterns of consecutive points and the constraints of one reproduction step.

A pattern is a window of ``k`` consecutive points, ``(x_i, ..., x_{i+k-1})``; the paper's
pairs ``p_i = (x_i, x_{i+1})`` (eq. 12, 14) are ``k = 2``. Forward, the first ``k - 1``
points are known and the last is completed (eq. 16-17: ``p = (x_i, 0)``, ``M = [0; I]``);
reversed, the last ``k - 1`` are known and the first is completed (eq. 21:
``p = (0, x_i)``, ``M = [I; 0]``).
"""

from __future__ import annotations

import numpy as np

from .._validation import as_patterns, positive_int
from ..model import NGPCA
from .sequence_model import SequenceModel, as_sequence_model

#: The paper's sampling period dt of a demonstration, seconds (section 4.1).
SAMPLE_PERIOD = 0.08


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


def window_of(model: SequenceModel | NGPCA) -> int:
    """Points per pattern of a sequence model (2 unless it was trained on longer windows; a
    plain estimator is one of pairs)."""
    return as_sequence_model(model).window


def point_dim(model: SequenceModel | NGPCA) -> int:
    """Dimension ``D`` of one point of a sequence model's patterns (a plain estimator: pairs)."""
    return as_sequence_model(model).point_dim


def sequence_point_dim(model: SequenceModel | NGPCA, source: str) -> int:
    """:func:`point_dim` of a model read from ``source``, with its metadata checked.

    Raises
    ------
    ValueError
        Starting with ``source``, if the model's metadata is not a sequence model's
        (:class:`~ngpca.sequence.SequenceMetadata`) or its dimension is not a whole number
        of points.
    """
    try:
        return point_dim(model)
    except ValueError as exc:
        raise ValueError(f"{source} is not a sequence model: {exc}") from None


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
