"""Reading an ``.npz`` archive of untrusted origin: every member checked before it is read.

numpy's own loader reads each member it is asked for and trusts the archive's directory. Here
the zip directory and each member's ``.npy`` header (dtype, shape) are checked against a
registry of allowed members (:class:`Member`) first, so an unknown member, an object or
string array where numbers belong, or a member that claims gigabytes is refused without
reading its data. Nothing is ever unpickled.
"""

from __future__ import annotations

import io
import math
import re
import zipfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .limits import MAX_MODEL_BYTES

_NPY_HEADER_MAX = 65_536  # bytes of an .npy header numpy itself accepts by default


@dataclass(frozen=True)
class Member:
    """One allowed member of an archive.

    Attributes
    ----------
    kinds : str
        Allowed numpy dtype kinds (``"fiu"``: floats and integers; ``"U"``: text).
    ndim : int or None
        Number of dimensions the array must have (None: 1 to 4).
    max_bytes : int
        Largest size of its data, checked from the header before reading.
    required : bool
        Whether an archive without it is refused.
    """

    kinds: str
    ndim: int | None
    max_bytes: int
    required: bool = True


def read_npz(data: bytes, members: Mapping[str, Member], source: str,
             families: Sequence[tuple[re.Pattern, Member]] = ()) -> dict[str, np.ndarray]:
    """The arrays of an ``.npz`` archive, after checking it against ``members``.

    Parameters
    ----------
    data : bytes
        The archive.
    members : mapping of str to Member
        Every member the archive may hold (names without ``.npy``).
    families : sequence of (pattern, Member)
        Optional members by name pattern (``fullmatch``), e.g. ``extra.<name>``.
    source : str
        The file's name, for messages.

    Returns
    -------
    dict of str to ndarray
        The members present, each with the dtype of its header.

    Raises
    ------
    ValueError
        If ``data`` is not a zip archive, holds a member not in ``members`` or a duplicate,
        lacks a required member, or a member's header is not ``.npy``, has a forbidden
        dtype or shape, claims more than its ``max_bytes`` or more than the archive's total
        limit, or its data is damaged.
    """
    if not isinstance(data, bytes | bytearray | memoryview):
        raise ValueError(f"{source} must be given as bytes; got {type(data).__name__}")
    if len(data) > MAX_MODEL_BYTES:
        raise ValueError(f"{source} is {len(data) / 2**20:.0f} MiB; model files are limited "
                         f"to {MAX_MODEL_BYTES // 2**20} MiB")
    try:
        archive = zipfile.ZipFile(io.BytesIO(data))
        infos = archive.infolist()
    except (zipfile.BadZipFile, zipfile.LargeZipFile, OSError, ValueError, EOFError):
        raise ValueError(f"{source} is not a readable .npz model file: it is not a zip "
                         "archive") from None
    except NotImplementedError as exc:  # a zip feature Python does not read (a version)
        raise ValueError(f"{source} is not a readable .npz model file: its zip archive "
                         f"uses {exc}, which cannot be read") from None
    names = [info.filename for info in infos]

    def spec_of(filename: str) -> Member | None:
        name = filename[:-4] if filename.endswith(".npy") else None
        if name is None:
            return None
        if name in members:
            return members[name]
        return next((spec for pattern, spec in families if pattern.fullmatch(name)), None)

    unknown = [n for n in names if spec_of(n) is None]
    if unknown:
        raise ValueError(f"{source} holds entries an NGPCA model does not have: "
                         f"{', '.join(repr(n) for n in unknown[:5])}")
    if len(set(names)) != len(names):
        raise ValueError(f"{source} holds an entry twice")
    missing = [name for name, spec in members.items()
               if spec.required and f"{name}.npy" not in names]
    if missing:
        raise ValueError(f"{source} is not a complete NGPCA model: it lacks {', '.join(missing)}")
    total = sum(info.file_size for info in infos)
    if total > MAX_MODEL_BYTES:
        raise ValueError(f"{source} unpacks to {total / 2**20:.0f} MiB; model files are limited "
                         f"to {MAX_MODEL_BYTES // 2**20} MiB")
    out = {}
    for info in infos:
        name = info.filename[:-4]
        spec = spec_of(info.filename)
        if info.file_size > spec.max_bytes + _NPY_HEADER_MAX:
            raise ValueError(f"{source}: entry {name!r} is {info.file_size} bytes; at most "
                             f"{spec.max_bytes} are allowed")
        out[name] = _read_member(archive, info, name, spec, source)
    return out


def _read_member(archive: zipfile.ZipFile, info: zipfile.ZipInfo, name: str, spec: Member,
                 source: str) -> np.ndarray:
    """One member's array, its header checked before its data is read."""
    try:
        with archive.open(info) as f:
            shape, fortran, dtype = _read_header(f)
            _check_header(name, spec, shape, dtype, source)
            nbytes = math.prod(shape) * dtype.itemsize
            raw = f.read(nbytes)
            trailing = f.read(1)
    except _Refused:
        raise
    except Exception as exc:  # zlib, CRC, header and truncation errors of untrusted bytes
        raise ValueError(f"{source}: entry {name!r} is damaged ({exc})") from None
    if len(raw) != nbytes or trailing:
        raise ValueError(f"{source}: entry {name!r} is damaged: its data does not match its "
                         f"header (shape {shape}, {dtype})")
    order = "F" if fortran else "C"
    return np.frombuffer(raw, dtype=dtype).reshape(shape, order=order).copy()


def _read_header(f) -> tuple[tuple[int, ...], bool, np.dtype]:
    """Shape, Fortran order and dtype from an ``.npy`` header (numpy's own parser)."""
    version = np.lib.format.read_magic(f)
    if version == (1, 0):
        return np.lib.format.read_array_header_1_0(f)
    return np.lib.format.read_array_header_2_0(f)


class _Refused(ValueError):
    """A member whose header is readable but not allowed (its message is final)."""


def _check_header(name: str, spec: Member, shape, dtype: np.dtype, source: str) -> None:
    if dtype.hasobject or dtype.kind not in spec.kinds or dtype.fields is not None:
        wanted = "text" if spec.kinds == "U" else "numbers"
        raise _Refused(f"{source}: entry {name!r} holds {dtype} values; it must hold {wanted}")
    if (len(shape) != spec.ndim) if spec.ndim is not None else not 1 <= len(shape) <= 4:
        wanted = spec.ndim if spec.ndim is not None else "1 to 4"
        raise _Refused(f"{source}: entry {name!r} has {len(shape)} dimensions (shape "
                       f"{shape}); it must have {wanted}")
    nbytes = math.prod(shape) * dtype.itemsize
    if nbytes > spec.max_bytes:
        raise _Refused(f"{source}: entry {name!r} of shape {shape} would take {nbytes} bytes; "
                         f"at most {spec.max_bytes} are allowed")
