"""Robots kept in the data directory: an uploaded URDF, or a zip of a URDF with its meshes.

A robot package is unpacked into ``<data dir>/robots/<name>/`` and found there again on the
next start. A zip is checked before anything is written: member names must stay inside the
folder (no absolute paths, no ``..``, no links), and the count and the unpacked size are
bounded. It is unpacked into a hidden folder first and renamed into place, so a refused or
interrupted upload leaves nothing behind.
"""

from __future__ import annotations

import io
import os
import re
import shutil
import stat
import uuid
import zipfile
import zlib
from pathlib import Path, PurePosixPath

ROBOTS_FOLDER = "robots"
MAX_PACKAGE_FILES = 5_000  # a robot description with its meshes has tens to hundreds
MAX_PACKAGE_BYTES = 256 * 2**20  # unpacked; published arms with meshes are 1-60 MB
MAX_LISTED = 100  #: URDFs offered in the panel, at most


def robots_dir(data_dir: Path) -> Path:
    """Where uploaded robots are kept."""
    return Path(data_dir) / ROBOTS_FOLDER


def find_urdfs(data_dir: Path) -> list[Path]:
    """The URDF files kept under the data directory's robot folder, sorted (at most
    :data:`MAX_LISTED`).

    Symbolic links are not followed (a link to ``/`` would walk the whole disk) and hidden
    folders (partial uploads) are skipped; at most :data:`MAX_PACKAGE_FILES` entries per
    kept robot are looked at.
    """
    folder = robots_dir(data_dir)
    if folder.is_symlink() or not folder.is_dir():
        return []
    found = []
    for package in sorted(os.scandir(folder), key=lambda entry: entry.name):
        if package.name.startswith(".") or not package.is_dir(follow_symlinks=False):
            continue
        seen = 0
        for parent, folders, names in os.walk(package.path, followlinks=False):
            folders[:] = [name for name in folders if not name.startswith(".")]
            seen += len(folders) + len(names)
            found.extend(Path(parent, name) for name in names if name.endswith(".urdf")
                         and not os.path.islink(os.path.join(parent, name)))
            if seen > MAX_PACKAGE_FILES:
                break
    return sorted(found)[:MAX_LISTED]


def install_robot(data_dir: Path, name: str, content: bytes) -> Path:
    """Keep an uploaded robot and return the path of its URDF.

    Parameters
    ----------
    data_dir : Path
    name : str
        The uploaded file's name: ``*.urdf`` (a URDF alone, meshes then come from its
        collision geometry or proxies) or ``*.zip`` (a URDF with its mesh folders, laid out
        as on disk).
    content : bytes

    Raises
    ------
    ValueError
        If the file is neither, the zip is damaged, escapes its folder, is too large or
        holds no URDF.
    """
    stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", PurePosixPath(name).stem).strip("._") or "robot"
    suffix = PurePosixPath(name).suffix.lower()
    if suffix not in (".urdf", ".zip"):
        raise ValueError(f"{name} is neither a .urdf file nor a .zip of a URDF with its meshes")
    folder = robots_dir(data_dir)
    folder.mkdir(parents=True, exist_ok=True)
    partial = folder / f".{stem}.{uuid.uuid4().hex[:8]}.partial"
    partial.mkdir()
    try:
        if suffix == ".urdf":
            (partial / f"{stem}.urdf").write_bytes(content)
        else:
            _unzip(name, content, partial)
        urdfs = sorted(partial.rglob("*.urdf"))
        if not urdfs:
            raise ValueError(f"{name} holds no .urdf file")
        target = _free_name(folder, stem)
        partial.rename(target)
    except BaseException:
        shutil.rmtree(partial, ignore_errors=True)
        raise
    return target / urdfs[0].relative_to(partial)


def package_folder(urdf: Path, data_dir: Path) -> Path:
    """The folder an uploaded ``urdf`` was unpacked into (its meshes must stay inside)."""
    folder = robots_dir(data_dir)
    return folder / Path(urdf).relative_to(folder).parts[0]


def remove_robot(urdf: Path, data_dir: Path) -> None:
    """Delete the package folder an uploaded ``urdf`` was unpacked into."""
    shutil.rmtree(package_folder(urdf, data_dir), ignore_errors=True)


def _free_name(folder: Path, stem: str) -> Path:
    target, n = folder / stem, 2
    while target.exists():
        target, n = folder / f"{stem}-{n}", n + 1
    return target


def _unzip(name: str, content: bytes, into: Path) -> None:
    try:
        archive = zipfile.ZipFile(io.BytesIO(content))
        members = archive.infolist()
    except (zipfile.BadZipFile, OSError, ValueError, NotImplementedError) as exc:
        raise ValueError(f"{name} is not a readable zip file: {exc}") from None
    if len(members) > MAX_PACKAGE_FILES:
        raise ValueError(f"{name} holds {len(members):,} files; a robot package may hold "
                         f"{MAX_PACKAGE_FILES:,}")
    total = sum(m.file_size for m in members)
    if total > MAX_PACKAGE_BYTES:
        raise ValueError(f"{name} unpacks to {total / 2**20:.0f} MB; a robot package may be "
                         f"{MAX_PACKAGE_BYTES // 2**20} MB")
    for member in members:
        path = PurePosixPath(member.filename)
        mode = member.external_attr >> 16
        if path.is_absolute() or ".." in path.parts or "\\" in member.filename:
            raise ValueError(f"{name}: member {member.filename!r} would be written outside "
                             f"its folder")
        if stat.S_ISLNK(mode):
            raise ValueError(f"{name}: member {member.filename!r} is a link; links are refused")
    written = 0
    for member in members:
        target = into.joinpath(*PurePosixPath(member.filename).parts)
        if member.is_dir():
            target.mkdir(parents=True, exist_ok=True)
            continue
        target.parent.mkdir(parents=True, exist_ok=True)
        try:
            with archive.open(member) as source, open(target, "wb") as out:
                while chunk := source.read(1 << 20):
                    written += len(chunk)
                    if written > MAX_PACKAGE_BYTES:  # sizes in the directory can lie
                        raise ValueError(f"{name} unpacks to more than "
                                         f"{MAX_PACKAGE_BYTES // 2**20} MB")
                    out.write(chunk)
        except (zipfile.BadZipFile, OSError, EOFError, zlib.error) as exc:
            raise ValueError(f"{name} is damaged ({member.filename}): {exc}") from None
        except (NotImplementedError, RuntimeError) as exc:  # a method, or a password
            raise ValueError(f"{name} cannot be unpacked ({member.filename}): {exc}") from None
