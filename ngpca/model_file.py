"""The model file: an ``.npz`` container (no pickles) of a JSON metadata entry, the unit
arrays and optional named arrays.

The estimator reads and writes its own state through the container
(:meth:`ngpca.NGPCA.to_bytes`, :meth:`~ngpca.NGPCA.save`, :meth:`~ngpca.NGPCA.load`), and a
sequence model its metadata and optional arrays beside it
(:class:`ngpca.sequence.SequenceModel`). Files are read through :mod:`ngpca.files` (regular
files only, size limits) and written atomically.
"""

from __future__ import annotations

import io
import json
import math
import re

import numpy as np

from ._json import parse_json
from ._npz import Member, read_npz
from .files import read_regular_file
from .limits import MAX_ARRAY_ELEMENTS, MAX_METADATA_CHARS, MAX_MODEL_BYTES

MODEL_FORMAT = "ngpca-model"
MODEL_VERSION = 1
MODEL_ARRAYS = ("centers_", "components_", "eigenvalues_", "sigma2_", "history_")
#: Optional arrays travel in the container as ``extra.<name>`` entries (version 1 readers
#: that predate them ignore them); names and total size are bounded.
EXTRA_PREFIX = "extra."
EXTRA_NAME = re.compile(r"[a-z][a-z0-9_]{0,39}")
EXTRA_MAX_BYTES = 8_000_000
EXTRA_MEMBER_NAME = re.compile(re.escape(EXTRA_PREFIX) + EXTRA_NAME.pattern)
EXTRA_MEMBER = Member("fiu", None, EXTRA_MAX_BYTES, required=False)

_ARRAY_BYTES = 8 * MAX_ARRAY_ELEMENTS
#: Every member a model file may hold, with its dtype kinds, number of dimensions and size
#: limit; :func:`unpack_model` refuses any other member before reading anything. A new
#: optional array is one more entry here with ``required=False`` (and a shape check where
#: the estimator reads it).
MODEL_MEMBERS: dict[str, Member] = {
    "meta": Member("U", 0, 4 * MAX_METADATA_CHARS),
    "centers_": Member("fiu", 2, _ARRAY_BYTES),
    "components_": Member("fiu", 3, _ARRAY_BYTES),
    "eigenvalues_": Member("fiu", 2, _ARRAY_BYTES),
    "sigma2_": Member("fiu", 1, _ARRAY_BYTES),
    "history_": Member("fiu", 2, _ARRAY_BYTES),
}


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
    """An optional array to keep beside ``kept`` as float64 (any scale
    of length a model takes); ``ValueError`` if its name is
    not :data:`EXTRA_NAME`, it is not finite numbers, or all of them would exceed
    :data:`EXTRA_MAX_BYTES`."""
    if not isinstance(name, str) or not EXTRA_NAME.fullmatch(name):
        raise ValueError(f"extra array name {name!r} must be lower-case letters, digits and "
                         f"'_', starting with a letter, at most 40 characters")
    array = np.asarray(value)
    if array.dtype.kind not in "biuf":
        raise ValueError(f"extra array {name!r} must hold numbers; got {array.dtype}")
    array = array.astype(np.float64)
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

    The archive's members are checked against :data:`MODEL_MEMBERS` (names, dtypes, number
    of dimensions, sizes) before any is read, and the metadata against the container's
    schema (:func:`check_model_meta`).

    Returns
    -------
    meta : dict
        The JSON metadata (format, version, parameters, ...).
    arrays : dict of str to ndarray
        The unit arrays ``centers_``, ``components_``, ``eigenvalues_``, ``sigma2_``,
        ``history_`` as float64.
    extras : dict of str to ndarray
        The optional arrays, by name without :data:`EXTRA_PREFIX`, as float64 (checked,
        :func:`check_extra`).

    Raises
    ------
    ValueError
        If ``data`` is not an ``.npz``, holds an unknown or oversized member, lacks an array,
        has malformed metadata, or is from another program or format version.
    """
    files = read_npz(data, MODEL_MEMBERS, source, families=[(EXTRA_MEMBER_NAME, EXTRA_MEMBER)])
    meta = check_model_meta(parse_json(str(files.pop("meta")), f"{source} metadata"), source)
    extras: dict[str, np.ndarray] = {}
    for name in [name for name in files if name.startswith(EXTRA_PREFIX)]:
        short = name[len(EXTRA_PREFIX):]
        try:
            extras[short] = check_extra(short, files.pop(name), extras)
        except ValueError as exc:
            raise ValueError(f"{source}: {exc}") from None
    return meta, {name: value.astype(np.float64) for name, value in files.items()}, extras


def check_model_meta(meta, source: str) -> dict:
    """Check the container's metadata schema (types only; values are the estimator's job).

    Required: ``format`` and ``version`` of this container, ``params`` a dict; optional:
    ``n_iter_`` an integer >= 0, ``variance_floor_`` a positive finite number, ``metadata``
    a dict.

    Raises
    ------
    ValueError
        Naming ``source`` and the first field that is missing or of the wrong type.
    """
    if not isinstance(meta, dict):
        raise ValueError(f"{source} is not an NGPCA model: its metadata is a "
                         f"{type(meta).__name__}, not a JSON object")
    if meta.get("format") != MODEL_FORMAT:
        raise ValueError(f"{source} is not an NGPCA model (format {meta.get('format')!r})")
    if meta.get("version") != MODEL_VERSION:
        raise ValueError(f"{source} has model format version {meta.get('version')!r}; this "
                         f"ngpca reads version {MODEL_VERSION}")
    if not isinstance(meta.get("params"), dict):
        raise ValueError(f"{source} has no training parameters (metadata 'params' must be a "
                         "JSON object)")
    n_iter = meta.get("n_iter_", 0)
    if isinstance(n_iter, bool) or not isinstance(n_iter, int) or n_iter < 0:
        raise ValueError(f"{source}: metadata 'n_iter_' must be an integer >= 0; got {n_iter!r}")
    floor = meta.get("variance_floor_", 1e-300)
    if (isinstance(floor, bool) or not isinstance(floor, int | float)
            or not (math.isfinite(floor) and floor > 0)):
        raise ValueError(f"{source}: metadata 'variance_floor_' must be a positive number; "
                         f"got {floor!r}")
    if not isinstance(meta.get("metadata", {}), dict):
        raise ValueError(f"{source}: metadata 'metadata' must be a JSON object")
    return meta


def read_file_bytes(path, what: str) -> bytes:
    """The bytes of a model-sized regular file; see :func:`read_regular_file`."""
    return read_regular_file(path, what, MAX_MODEL_BYTES)
