"""Demonstration files: CSV with the header ``t,x,y,z`` (seconds, metres).

Files are read through :mod:`ngpca.files` (regular files only, size limits) and written
atomically; the model file is :mod:`ngpca.model_file`.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ._validation import as_patterns
from .files import atomic_write_bytes, read_regular_file
from .limits import MAX_DEMO_BYTES, MAX_DEMO_POINTS
from .messages import plural

DEMO_COLUMNS = ("t", "x", "y", "z")


# -- demonstrations ---------------------------------------------------------------------
def demo_to_csv(t, X) -> str:
    """CSV text with header ``t,x,y,z`` for times ``t`` (N,) and positions ``X`` (N, 3)."""
    t = np.asarray(t, dtype=float).reshape(-1)
    X = as_patterns(X, "X")
    if X.shape[1] != 3 or len(t) != len(X):
        raise ValueError(f"need times (N,) and positions (N, 3); got {t.shape} and {X.shape}")
    rows = "\n".join(",".join(f"{v:.9g}" for v in (ti, *xi)) for ti, xi in zip(t, X, strict=True))
    return ",".join(DEMO_COLUMNS) + "\n" + rows + "\n"


def save_demo(path, t, X) -> None:
    """Write a demonstration CSV (``t,x,y,z``, seconds and metres) atomically."""
    atomic_write_bytes(path, demo_to_csv(t, X).encode())


_DECIMAL = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")


def demo_from_csv(text: str, source: str = "demonstration", min_points: int = 3):
    """Parse demonstration CSV text.

    The header must name the columns ``t, x, y, z`` (any order, extra columns allowed);
    every row must have one cell per header column, every used cell a plain decimal number
    (no ``nan``, ``inf``, ``1_0``, complex or hex), and ``t`` strictly increasing.

    Returns
    -------
    t : ndarray, shape (N,)
    X : ndarray, shape (N, 3)

    Raises
    ------
    ValueError
        Naming the line and what is wrong: not CSV text, missing columns, a row with too
        many or too few cells, non-numbers, values too large for float64, too few or too
        many points (:data:`~ngpca.limits.MAX_DEMO_POINTS`), times not increasing.
    """
    lines = [line.strip() for line in text.strip().splitlines() if line.strip()]
    if not lines:
        raise ValueError(f"{source} is empty; expected CSV with header t,x,y,z")
    header = [_cell(h).lower() for h in lines[0].split(",")]
    missing = [c for c in DEMO_COLUMNS if c not in header]
    if missing:
        raise ValueError(f"{source} lacks the column(s) {', '.join(missing)}; expected a "
                         f"header t,x,y,z (got {lines[0][:80]!r})")
    if len(lines) - 1 > MAX_DEMO_POINTS:
        raise ValueError(f"{source} has {len(lines) - 1} rows; a demonstration is limited to "
                         f"{MAX_DEMO_POINTS} points")
    index = [header.index(c) for c in DEMO_COLUMNS]
    values = []
    for number, line in enumerate(lines[1:], start=2):
        cells = [_cell(cell) for cell in line.split(",")]
        if len(cells) != len(header):
            raise ValueError(f"{source}, line {number}: expected {len(header)} values (one per "
                             f"header column), got {len(cells)} in {line[:80]!r}")
        row = [cells[i] for i in index]
        bad = [cell for cell in row if not _DECIMAL.fullmatch(cell)]
        if bad:
            raise ValueError(f"{source}, line {number}: {bad[0][:40]!r} is not a number in plain "
                             "decimal notation (NaN, inf, 1_0, complex and hex are refused)")
        values.append([float(cell) for cell in row])
    data = np.array(values, dtype=float).reshape(-1, 4)
    if not np.isfinite(data).all():
        row = int(np.argwhere(~np.isfinite(data))[0][0]) + 2
        raise ValueError(f"{source}, line {row}: a value is too large for a 64-bit float")
    if len(data) < min_points:
        raise ValueError(f"{source} has {plural(len(data), 'point')}; at least {min_points} are "
                         "needed")
    if np.any(np.diff(data[:, 0]) <= 0):
        row = int(np.argmax(np.diff(data[:, 0]) <= 0)) + 3
        raise ValueError(f"{source}, line {row}: times t must be strictly increasing")
    return data[:, 0], data[:, 1:]


def _cell(text: str) -> str:
    """A CSV cell without surrounding blanks and the double quotes spreadsheets may add."""
    text = text.strip()
    return text[1:-1].strip() if len(text) >= 2 and text[0] == text[-1] == '"' else text


def demo_from_bytes(raw: bytes, source: str, min_points: int = 3):
    """Parse the bytes of a demonstration CSV (UTF-8, with or without a byte-order mark).

    The one reader of demonstration bytes: files (:func:`load_demo`) and the studio's
    uploads both go through it. See :func:`demo_from_csv`.

    Raises
    ------
    ValueError
        If ``raw`` is larger than :data:`~ngpca.limits.MAX_DEMO_BYTES`, not UTF-8 text,
        binary, or as :func:`demo_from_csv`.
    """
    if len(raw) > MAX_DEMO_BYTES:
        raise ValueError(f"{source} is {len(raw) / 2**20:.0f} MiB; demonstration files are "
                         f"limited to {MAX_DEMO_BYTES // 2**20} MiB")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise ValueError(f"{source} is not a text file; expected a CSV with the header t,x,y,z "
                         "(seconds, metres)") from None
    if "\x00" in text:
        raise ValueError(f"{source} is a binary file; expected a CSV with the header t,x,y,z")
    return demo_from_csv(text, source=source, min_points=min_points)


def load_demo(path, min_points: int = 3):
    """Read a demonstration CSV file; see :func:`demo_from_bytes`.

    Only a regular file is read: a directory, FIFO or device is refused before reading (a
    FIFO would block, a device never end), as is a file above the size limit.
    """
    path = Path(path)
    return demo_from_bytes(read_regular_file(path, "demonstration", MAX_DEMO_BYTES),
                           str(path), min_points)
