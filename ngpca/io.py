"""Files: models as ``.npz`` (no pickles, JSON metadata) and demonstrations as CSV.

Every write goes to a temporary file in the target directory and is renamed into place, so
a crash or a bad value never leaves a half-written file.
"""

from __future__ import annotations

import io
import json
import os
import tempfile
from pathlib import Path

import numpy as np

from ._validation import as_patterns

MODEL_FORMAT = "ngpca-model"
MODEL_VERSION = 1
DEMO_COLUMNS = ("t", "x", "y", "z")
_MODEL_ARRAYS = ("centers_", "components_", "eigenvalues_", "sigma2_", "history_")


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
def model_to_bytes(model) -> bytes:
    """Serialise a fitted :class:`~ngpca.NGPCA` to ``.npz`` bytes."""
    model._check_fitted()
    meta = {
        "format": MODEL_FORMAT,
        "version": MODEL_VERSION,
        "params": model.get_params(),
        "n_iter_": int(model.n_iter_),
        "variance_floor_": float(model.variance_floor_),
        "metadata": model.metadata_,
    }
    arrays = {name: np.asarray(getattr(model, name)) for name in _MODEL_ARRAYS}
    buffer = io.BytesIO()
    np.savez(buffer, meta=np.array(json.dumps(meta)), **arrays)
    return buffer.getvalue()


def save_model(model, path) -> None:
    """Write a fitted model to ``path`` (``.npz``, ``allow_pickle=False`` readable), atomically.

    The file holds the unit arrays and a JSON ``meta`` entry with the format name, version,
    training parameters and the model's ``metadata_``.
    """
    atomic_write_bytes(path, model_to_bytes(model))


def model_from_bytes(data: bytes, source: str = "model file"):
    """Read a model from ``.npz`` bytes written by :func:`model_to_bytes`."""
    from .model import NGPCA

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
    missing = [name for name in _MODEL_ARRAYS if name not in files]
    if missing:
        raise ValueError(f"{source} lacks the arrays {missing}")
    try:
        model = NGPCA(**meta["params"])
    except TypeError as exc:
        raise ValueError(f"{source} has unknown training parameters: {exc}") from None
    try:
        model.set_fitted(files["centers_"], files["components_"], files["eigenvalues_"],
                         files["sigma2_"],
                         variance_floor=float(meta.get("variance_floor_", 1e-300)),
                         n_iter=int(meta.get("n_iter_", 0)), history=files["history_"],
                         metadata=dict(meta.get("metadata") or {}))
    except ValueError as exc:
        raise ValueError(f"{source}: {exc}") from None
    return model


def load_model(path):
    """Read a model written by :func:`save_model`.

    Raises
    ------
    ValueError
        If the file is missing, not an ``.npz``, from another program, of another format
        version, or its arrays are inconsistent or not finite.
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ValueError(f"cannot read model file {path}: {exc.strerror}") from None
    return model_from_bytes(data, source=str(path))


# -- demonstrations ----------------------------------------------------------------------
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
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ValueError(f"cannot read demonstration {path}: {exc.strerror}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise ValueError(f"{path} is not a text CSV file") from None
    return demo_from_csv(text, source=str(path), min_points=min_points)
