"""Files: the ``.npz`` model container (no pickles, JSON metadata) and demonstrations as CSV.

The estimator reads and writes its own state through the container
(:meth:`ngpca.NGPCA.to_bytes`, :meth:`~ngpca.NGPCA.save`, :meth:`~ngpca.NGPCA.load`).

Every write goes to a temporary file in the target directory and is renamed into place, so
a crash or a bad value never leaves a half-written file.
"""

from __future__ import annotations

import io
import json
import os
import re
import tempfile
from pathlib import Path

import numpy as np

from ._validation import as_patterns

MODEL_FORMAT = "ngpca-model"
MODEL_VERSION = 1
DEMO_COLUMNS = ("t", "x", "y", "z")
MODEL_ARRAYS = ("centers_", "components_", "eigenvalues_", "sigma2_", "history_")
#: Optional arrays travel in the container as ``extra.<name>`` entries (version 1 readers
#: that predate them ignore them); names and total size are bounded.
EXTRA_PREFIX = "extra."
EXTRA_NAME = re.compile(r"[a-z][a-z0-9_]{0,39}")
EXTRA_MAX_BYTES = 8_000_000


def atomic_write_bytes(path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temporary file in the same folder, then rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


# -- models ------------------------------------------------------------------------------
def pack_model(meta: dict, arrays: dict[str, np.ndarray],
               extras: dict[str, np.ndarray] | None = None) -> bytes:
    """An ``.npz`` model container: ``meta`` as a JSON entry (with the format name and
    version added) beside the unit ``arrays`` and the optional ``extras``."""
    meta = {"format": MODEL_FORMAT, "version": MODEL_VERSION, **meta}
    extras = {f"{EXTRA_PREFIX}{name}": value for name, value in (extras or {}).items()}
    buffer = io.BytesIO()
    np.savez(buffer, meta=np.array(json.dumps(meta)), **arrays, **extras)
    return buffer.getvalue()


def check_extra(name: str, value, kept: dict[str, np.ndarray]) -> np.ndarray:
    """An optional array to keep beside ``kept`` as float32; ``ValueError`` if its name is
    not :data:`EXTRA_NAME`, it is not finite numbers, or all of them would exceed
    :data:`EXTRA_MAX_BYTES`."""
    if not isinstance(name, str) or not EXTRA_NAME.fullmatch(name):
        raise ValueError(f"extra array name {name!r} must be lower-case letters, digits and "
                         f"'_', starting with a letter, at most 40 characters")
    array = np.asarray(value)
    if array.dtype.kind not in "biuf":
        raise ValueError(f"extra array {name!r} must hold numbers; got {array.dtype}")
    array = array.astype(np.float32)
    if not np.isfinite(array).all():
        raise ValueError(f"extra array {name!r} holds NaN or inf")
    total = array.nbytes + sum(v.nbytes for k, v in kept.items() if k != name)
    if total > EXTRA_MAX_BYTES:
        raise ValueError(f"extra arrays would take {total:,} bytes; at most "
                         f"{EXTRA_MAX_BYTES:,} are kept with a model")
    return array


def unpack_model(data: bytes, source: str = "model file"
                 ) -> tuple[dict, dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Open a model container written by :func:`pack_model`; nothing in it is ever unpickled.

    Returns
    -------
    meta : dict
        The JSON metadata (format, version, parameters, ...).
    arrays : dict of str to ndarray
        The unit arrays ``centers_``, ``components_``, ``eigenvalues_``, ``sigma2_``,
        ``history_``.
    extras : dict of str to ndarray
        The optional arrays, by name without :data:`EXTRA_PREFIX` (checked when the model
        keeps them, :func:`check_extra`).

    Raises
    ------
    ValueError
        If ``data`` is not an ``.npz``, lacks an array, or is from another program or
        format version.
    """
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as npz:
            files = {name: npz[name] for name in npz.files}
    except Exception as exc:
        raise ValueError(f"{source} is not a readable .npz model: {exc}") from None
    if "meta" not in files:
        raise ValueError(f"{source} is not an NGPCA model: it has no 'meta' entry")
    try:
        meta = json.loads(str(files["meta"]))
    except json.JSONDecodeError as exc:
        raise ValueError(f"{source} has corrupted metadata: {exc}") from None
    if not isinstance(meta, dict) or meta.get("format") != MODEL_FORMAT:
        raise ValueError(f"{source} is not an NGPCA model (format {meta.get('format')!r})")
    if meta.get("version") != MODEL_VERSION:
        raise ValueError(f"{source} has model format version {meta.get('version')!r}; this "
                         f"ngpca reads version {MODEL_VERSION}")
    missing = [name for name in MODEL_ARRAYS if name not in files]
    if missing:
        raise ValueError(f"{source} lacks the arrays {missing}")
    extras = {name[len(EXTRA_PREFIX):]: value for name, value in files.items()
              if name.startswith(EXTRA_PREFIX)}
    return meta, {name: files[name] for name in MODEL_ARRAYS}, extras


def read_file_bytes(path, what: str) -> bytes:
    """The bytes of ``path``; a clear ``ValueError`` naming ``what`` it should be if unreadable."""
    path = Path(path)
    try:
        return path.read_bytes()
    except OSError as exc:
        raise ValueError(f"cannot read {what} {path}: {exc.strerror}") from None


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


def demo_from_csv(text: str, source: str = "demonstration", min_points: int = 3):
    """Parse demonstration CSV text.

    The header must name the columns ``t, x, y, z`` (any order, extra columns ignored);
    values must be finite numbers and ``t`` strictly increasing.

    Returns
    -------
    t : ndarray, shape (N,)
    X : ndarray, shape (N, 3)

    Raises
    ------
    ValueError
        Naming what is wrong: not CSV text, missing columns, non-numbers, NaN/inf, too few
        points, times not increasing.
    """
    lines = [line.strip() for line in text.strip().splitlines() if line.strip()]
    if not lines:
        raise ValueError(f"{source} is empty; expected CSV with header t,x,y,z")
    header = [h.strip().lower() for h in lines[0].split(",")]
    missing = [c for c in DEMO_COLUMNS if c not in header]
    if missing:
        raise ValueError(f"{source} lacks the column(s) {', '.join(missing)}; expected a "
                         f"header t,x,y,z (got {lines[0][:80]!r})")
    index = [header.index(c) for c in DEMO_COLUMNS]
    values = []
    for number, line in enumerate(lines[1:], start=2):
        cells = line.split(",")
        if len(cells) < len(header):
            raise ValueError(f"{source}, line {number}: expected {len(header)} values, got "
                             f"{len(cells)}")
        try:
            values.append([float(cells[i]) for i in index])
        except ValueError:
            raise ValueError(f"{source}, line {number}: not a number in {line[:80]!r}") from None
    data = np.array(values, dtype=float).reshape(-1, 4)
    if len(data) < min_points:
        raise ValueError(f"{source} has {len(data)} points; at least {min_points} are needed")
    if not np.isfinite(data).all():
        row = int(np.argwhere(~np.isfinite(data))[0][0]) + 2
        raise ValueError(f"{source}, line {row}: NaN or inf values are not allowed")
    if np.any(np.diff(data[:, 0]) <= 0):
        raise ValueError(f"{source}: times t must be strictly increasing")
    return data[:, 0], data[:, 1:]


def load_demo(path, min_points: int = 3):
    """Read a demonstration CSV; see :func:`demo_from_csv`."""
    path = Path(path)
    raw = read_file_bytes(path, "demonstration")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise ValueError(f"{path} is not a text CSV file") from None
    return demo_from_csv(text, source=str(path), min_points=min_points)
