"""Checks at the library's edges: every bad argument raises a ``ValueError`` that says what
was wrong and what is expected."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .limits import MAX_COORDINATE, MAX_SCHEDULE_RANGE


def as_patterns(P, name: str = "P", min_rows: int = 1) -> np.ndarray:
    """Return ``P`` as a finite float64 array of shape (n, d).

    Raises
    ------
    ValueError
        If ``P`` is not two-dimensional, has fewer than ``min_rows`` rows, no columns, or
        holds NaN or infinite values.
    """
    try:
        arr = np.asarray(P, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a numeric array of shape (n, d): {exc}") from None
    if arr.ndim != 2:
        raise ValueError(f"{name} must have shape (n, d); got an array of shape {arr.shape}")
    if arr.shape[1] == 0:
        raise ValueError(f"{name} must have at least one column; got shape {arr.shape}")
    if arr.shape[0] < min_rows:
        raise ValueError(f"{name} needs at least {min_rows} rows; got {arr.shape[0]}")
    bad = ~np.isfinite(arr)
    if bad.any():
        row = int(np.argwhere(bad)[0][0])
        raise ValueError(f"{name} must be finite; row {row} holds NaN or inf")
    return arr


def check_magnitude(arr: np.ndarray, name: str) -> float:
    """The largest magnitude in ``arr``; a ``ValueError`` if it exceeds
    :data:`~ngpca.limits.MAX_COORDINATE` (squares, i.e. variances, must stay finite)."""
    largest = float(np.max(np.abs(arr))) if arr.size else 0.0
    if largest > MAX_COORDINATE:
        raise ValueError(f"{name} holds values up to {largest:.3g}; magnitudes up to "
                         f"{MAX_COORDINATE:g} are accepted (their squares, variances, must be "
                         "representable in float64): use a larger unit of length")
    return largest


def as_points(x, d: int, name: str = "x") -> tuple[np.ndarray, bool]:
    """Return ``x`` as a finite (n, d) array and whether it was a single (d,) vector.

    Raises
    ------
    ValueError
        If ``x`` is not numeric, of the wrong shape, not finite, or beyond
        :data:`~ngpca.limits.MAX_COORDINATE`.
    """
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a numeric array of shape ({d},) or (n, {d}): "
                         f"{exc}") from None
    single = arr.ndim == 1
    if single:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != d:
        raise ValueError(f"{name} must have shape ({d},) or (n, {d}); got {np.shape(x)}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} must be finite; it holds NaN or inf")
    check_magnitude(arr, name)
    return arr, single


def positive_int(value, name: str, minimum: int = 1, maximum: int | None = None) -> int:
    """Return ``value`` as an int no smaller than ``minimum`` (and at most ``maximum``,
    one of the documented :mod:`ngpca.limits`)."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise ValueError(f"{name} must be an integer >= {minimum}; got {value!r}"[:200])
    if value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}; got {value}")
    if maximum is not None and value > maximum:
        raise ValueError(f"{name} must be at most {maximum} (see ngpca.limits for the reason); "
                         f"got {value}")
    return int(value)


def finite_float(value, name: str, expected: str = "a finite number") -> float:
    """Return ``value`` as a finite float; a string, bool, container or NaN is refused with
    a message saying ``name`` must be ``expected``."""
    if (isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating)
            or not np.isfinite(value)):
        raise ValueError(f"{name} must be {expected}; got {value!r}"[:200])
    return float(value)


def positive_float(value, name: str, alternative: str = "") -> float:
    """Return ``value`` as a positive finite float.

    ``alternative`` names what else is allowed, for the message (e.g. ``"or None"``).
    """
    expected = f"a positive finite number{' ' + alternative if alternative else ''}"
    if finite_float(value, name, expected) <= 0:
        raise ValueError(f"{name} must be {expected}; got {value!r}")
    return float(value)


def non_negative_float(value, name: str) -> float:
    """Return ``value`` as a finite float >= 0."""
    if finite_float(value, name, "a finite number >= 0") < 0:
        raise ValueError(f"{name} must be a finite number >= 0; got {value!r}")
    return float(value)


def decay_pair(value, name: str) -> tuple[float, float]:
    """Return a (start, end) schedule of two positive finite floats within
    :data:`~ngpca.limits.MAX_SCHEDULE_RANGE` of 1 and of each other."""
    if isinstance(value, str | bytes) or not isinstance(value, Sequence) or len(value) != 2:
        raise ValueError(f"{name} must be a pair (start, end); got {value!r}")
    start, end = (positive_float(v, f"each value of {name}") for v in value)
    bound = MAX_SCHEDULE_RANGE
    if not (1 / bound <= start <= bound and 1 / bound <= end <= bound
            and 1 / bound <= end / start <= bound):
        raise ValueError(f"{name} must hold two numbers within {1 / bound:g} .. {bound:g} whose "
                         f"ratio is within the same range (else the schedule under- or "
                         f"overflows); got {value!r}")
    return start, end


def choice(value, name: str, options: Sequence[str]) -> str:
    """Return ``value`` if it is one of ``options``."""
    if value not in options:
        raise ValueError(f"{name} must be one of {list(options)}; got {value!r}")
    return value
