"""Files: the ``.npz`` model container (no pickles, JSON metadata) and demonstrations as CSV.

The estimator reads and writes its own state through the container
(:meth:`ngpca.NGPCA.to_bytes`, :meth:`~ngpca.NGPCA.save`, :meth:`~ngpca.NGPCA.load`), and a
sequence model its metadata and optional arrays beside it
(:class:`ngpca.sequence.SequenceModel`).

Files are read and written through :mod:`ngpca.files` (regular files only, size limits,
atomic writes); its writing functions are re-exported here.
"""

from __future__ import annotations

import io
import json
import math
import re
from pathlib import Path

import numpy as np

from ._npz import Member, read_npz
from ._validation import as_patterns
from .files import (  # noqa: F401 - the writing functions are part of this module's API
    STALE_TEMPORARY_SECONDS,
    atomic_write_bytes,
    check_output,
    output_target,
    read_regular_file,
)
from .limits import (
    MAX_ARRAY_ELEMENTS,
    MAX_DEMO_BYTES,
    MAX_DEMO_POINTS,
    MAX_JSON_DEPTH,
    MAX_METADATA_CHARS,
    MAX_MODEL_BYTES,
)

MODEL_FORMAT = "ngpca-model"
MODEL_VERSION = 1
DEMO_COLUMNS = ("t", "x", "y", "z")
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


def parse_json(text: str, source: str):
    """``json.loads`` of untrusted text, refusing nesting deeper than :data:`MAX_JSON_DEPTH`.

    Raises
    ------
    ValueError
        If ``text`` is not JSON or nests too deep (before the parser would recurse).
    """
    depth = deepest = 0
    in_string = escaped = False
    for char in text:  # brackets outside strings; the parse below checks the rest
        if in_string:
            if escaped:
                escaped = False
            elif char == "\\":
                escaped = True
            elif char == '"':
                in_string = False
        elif char == '"':
            in_string = True
        elif char in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif char in "]}":
            depth -= 1
    if deepest > MAX_JSON_DEPTH:
        raise ValueError(f"{source} nests {deepest} levels deep; at most {MAX_JSON_DEPTH} are "
                         "allowed")
    try:
        return json.loads(text)
    except (json.JSONDecodeError, RecursionError) as exc:
        raise ValueError(f"{source} is not valid JSON: {exc}") from None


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


def plural(n: int, word: str) -> str:
    """A count for messages: ``1 point``, ``1,000 points``."""
    return f"{n:,} {word}{'' if n == 1 else 's'}"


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
