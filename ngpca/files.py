"""Reading and writing files safely, for every file the library and the app touch.

Reading: only regular files, opened without blocking and checked on the descriptor (a FIFO
would block, a device never end), and never more than a stated limit. Writing: to a temporary
file in the target folder, then renamed into place, so a crash or a full disk never leaves a
half-written file; a replaced file keeps its mode, a directory or device is never replaced,
a symlink is written through, and temporaries of writes that died are cleaned up.
"""

from __future__ import annotations

import os
import re
import stat
import tempfile
import time
from pathlib import Path


def read_regular_file(path, what: str, limit: int) -> bytes:
    """The bytes of the regular file ``path``, at most ``limit`` of them.

    The file is opened without blocking and checked on its descriptor (no race with a
    swapped path): a directory, FIFO, socket or device is refused without reading.

    Raises
    ------
    ValueError
        Naming ``what`` it should be and ``path``: missing, unreadable, not a regular file,
        or larger than ``limit`` bytes.
    """
    path = Path(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as exc:
        raise ValueError(f"cannot read {what} {path}: {exc.strerror}") from None
    info = os.fstat(fd)
    if not stat.S_ISREG(info.st_mode) or info.st_size > limit:
        os.close(fd)
        if not stat.S_ISREG(info.st_mode):
            raise ValueError(f"{what} {path} is not a regular file ({_file_kind(info.st_mode)})")
        raise ValueError(f"{what} {path} is {info.st_size / 2**20:.1f} MiB; the limit is "
                         f"{limit / 2**20:.0f} MiB")
    with os.fdopen(fd, "rb") as f:
        try:
            data = f.read(limit + 1)
        except OSError as exc:
            raise ValueError(f"cannot read {what} {path}: {exc.strerror}") from None
    if len(data) > limit:
        raise ValueError(f"{what} {path} grew beyond the limit of {limit / 2**20:.0f} MiB")
    return data


def _file_kind(mode: int) -> str:
    kinds = ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO"),
             (stat.S_ISSOCK, "a socket"), (stat.S_ISCHR, "a character device"),
             (stat.S_ISBLK, "a block device"))
    return next((name for test, name in kinds if test(mode)), "a special file")


#: A temporary file of an interrupted write (``.NAME.xxxxxxxx.tmp``) older than this,
#: seconds, is removed by the next write into its directory; a write in progress is younger.
STALE_TEMPORARY_SECONDS = 600
_TEMPORARY = re.compile(r"\..+\.[a-z0-9_]{8}\.tmp")


def output_target(path) -> Path:
    """The file a write to ``path`` replaces: ``path`` itself, or a symlink's target (the
    link is kept and written through).

    Raises
    ------
    ValueError
        If the target is a directory, a device, FIFO or socket (never replaced).
    """
    target = Path(os.path.realpath(path))
    try:
        mode = os.stat(target).st_mode
    except FileNotFoundError:
        return target
    except OSError as exc:
        raise ValueError(f"cannot write {path}: {exc.strerror}") from None
    if not stat.S_ISREG(mode):
        raise ValueError(f"cannot write {path}: it is {_file_kind(mode)}; give a file name")
    return target


def check_output(path, inputs=()) -> Path:
    """Check before any work that ``path`` can be written: call it before a long job.

    Parameters
    ----------
    path : path-like
        The output file.
    inputs : iterable of path-like
        Files the job reads; the output must be none of them.

    Returns
    -------
    Path
        The file that will be written (:func:`output_target`).

    Raises
    ------
    ValueError
        If the output is a directory or special file, is one of ``inputs``, its directory
        does not exist, or a file cannot be created there (permissions, read-only disk).
    """
    target = output_target(path)
    for source in inputs:
        if target.exists() and Path(source).exists() and os.path.samefile(target, source):
            raise ValueError(f"the output {path} is the input {source}; writing it would "
                             "destroy the input: choose another output name")
    if not target.parent.is_dir():
        raise ValueError(f"cannot write {path}: the directory {target.parent} does not exist")
    try:
        fd, probe = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp",
                                     dir=target.parent)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise ValueError(f"cannot write {path}: {exc.strerror} in {target.parent}") from None
    return target


def atomic_write_bytes(path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temporary file in the same folder, then rename).

    A replaced file keeps its permission bits; a new file gets ``0o666 & ~umask`` like any
    other. A symlink is written through (:func:`output_target`); stale temporary files of
    interrupted writes in the folder are removed first.

    Raises
    ------
    ValueError
        If ``path`` is a directory or special file, or writing fails (no space, no
        permission); the message names ``path`` and the reason, and no file is changed.
    """
    target = output_target(path)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        _remove_stale_temporaries(target.parent)
        mode = stat.S_IMODE(os.stat(target).st_mode) if target.exists() else _default_mode()
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    except OSError as exc:
        raise ValueError(f"cannot write {path}: {exc.strerror or exc}") from None
    try:
        with os.fdopen(fd, "wb") as f:
            os.fchmod(f.fileno(), mode)
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, target)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise ValueError(f"cannot write {path}: {exc.strerror or exc}; the previous file, if "
                         "any, is unchanged") from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _default_mode() -> int:
    """``0o666 & ~umask``: the mode ``open()`` gives a new file."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def _remove_stale_temporaries(folder: Path) -> None:
    """Delete ``.NAME.xxxxxxxx.tmp`` files of writes that died more than
    :data:`STALE_TEMPORARY_SECONDS` ago."""
    limit = time.time() - STALE_TEMPORARY_SECONDS
    for entry in os.scandir(folder):
        if _TEMPORARY.fullmatch(entry.name) and entry.is_file(follow_symlinks=False):
            try:
                if entry.stat(follow_symlinks=False).st_mtime < limit:
                    os.unlink(entry.path)
            except OSError:
                continue  # another process removed or is using it
