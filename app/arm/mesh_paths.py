"""Where a URDF's mesh reference points, and the rule that it stays inside the robot's place.

A URDF's ``<mesh filename=...>`` is resolved as follows:

* ``package://NAME/rest`` is looked up in a folder called ``NAME`` among the folders above
  the URDF file, then in each given package path (the folder itself if it is called ``NAME``,
  else ``NAME`` inside it or one level further down), then likewise in each folder of
  ``ROS_PACKAGE_PATH``;
* ``file:///abs/path`` and absolute paths are taken as they are;
* any other path is relative to the URDF's folder.

A mesh is read only inside the robot's place (a URDF names its files; a hostile one would
otherwise show any mesh-parseable file of the machine in the 3-D view):

* ``package://NAME/rest`` must stay inside the folder of ``NAME`` (no ``..`` out of it);
* every other reference, and every file after following symbolic links, must lie inside one
  of the *roots*: the robot's folder (the URDF's folder, or the one above it when that is
  called ``urdf`` as in a ROS package), the package folders found, the given package paths
  and ``ROS_PACKAGE_PATH``;
* an uploaded robot is *confined* to its own folder: then that folder is the only root and
  ``ROS_PACKAGE_PATH`` is not searched.

Anything else raises :class:`MeshOutsideError`, naming the reference and the file.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import yourdfpy

from app.arm.chain import check_tree

#: Meshes larger than this are not read (a 1 GiB sparse STL would cost GBs of memory);
#: published arms' largest meshes are a few tens of MB.
MAX_MESH_BYTES = 128 * 2**20


class MeshOutsideError(ValueError):
    """A mesh reference points outside the robot's package folders."""


def ros_package_path() -> list[Path]:
    """The folders of ``ROS_PACKAGE_PATH`` (``os.pathsep``-separated), in order."""
    return [Path(p) for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]


def _package_in(root: Path, name: str) -> Path | None:
    """The folder of package ``name`` in or at the search path ``root``, else None."""
    if root.name == name and root.is_dir():
        return root
    for candidate in (root / name, *sorted(root.glob(f"*/{name}"))):
        if candidate.is_dir():
            return candidate
    return None


def find_package(name: str, urdf_dir: Path, package_paths: Sequence[Path] = (),
                 confine: Path | None = None) -> Path | None:
    """The folder of ROS package ``name``: a folder of that name above ``urdf_dir``, else in
    ``package_paths``, else in ``ROS_PACKAGE_PATH``; None if none has it. With ``confine``,
    only folders inside it are looked at (and ``ROS_PACKAGE_PATH`` is not)."""
    for folder in (urdf_dir, *urdf_dir.parents):
        if confine is not None and not _lexically_inside(folder, confine):
            break
        if folder.name == name:
            return folder
    roots = (confine,) if confine is not None else (*package_paths, *ros_package_path())
    for root in roots:
        found = _package_in(Path(root), name)
        if found is not None:
            return found
    return None


def robot_folder(urdf_dir: Path) -> Path:
    """The folder a robot's files live in: the URDF's, or the one above a ``urdf`` folder."""
    return urdf_dir.parent if urdf_dir.name == "urdf" else urdf_dir


def _lexically_inside(path: Path, root: Path) -> bool:
    return Path(os.path.normpath(os.path.abspath(path))).is_relative_to(
        os.path.normpath(os.path.abspath(root)))


def _really_inside(path: Path, roots: Sequence[Path]) -> bool:
    """``path`` after following every link is inside one of ``roots`` (themselves followed)."""
    try:
        real = path.resolve()
        return any(real.is_relative_to(root.resolve()) for root in roots)
    except (OSError, RuntimeError):  # a link loop
        return False


def resolve_mesh(filename: str, urdf_dir: Path, package_paths: Sequence[Path] = (),
                 confine: Path | None = None) -> Path | None:
    """The file a URDF mesh reference names (see the module docstring); None if it is not
    found. A package-relative or relative path that does not exist gives None as well.

    Parameters
    ----------
    filename : str
        The reference as written in the URDF.
    urdf_dir : Path
        The URDF's folder.
    package_paths : sequence of Path
        Folders searched for ``package://`` references (``--package-path``).
    confine : Path, optional
        An uploaded robot's own folder: the only place its meshes may come from.

    Raises
    ------
    MeshOutsideError
        If the reference, or the file it names after following links, lies outside the
        robot's package folders (the module docstring).
    """
    urdf_dir = Path(urdf_dir)
    package_paths = () if confine is not None else tuple(Path(p) for p in package_paths)
    roots = [confine] if confine is not None else [robot_folder(urdf_dir), *package_paths,
                                                   *ros_package_path()]
    if filename.startswith("package://"):
        name, _, rest = filename[len("package://"):].partition("/")
        if name in ("", ".", "..") or "\\" in name:
            raise MeshOutsideError(f"mesh {filename!r} names no package ({name!r} is not a "
                                   "package name); meshes are read only inside the robot's "
                                   "package folders")
        package = find_package(name, urdf_dir, package_paths, confine)
        if package is None:
            return None
        path, lexical_roots = package / rest, [package]
        if confine is None:
            roots.append(package)
    elif filename.startswith("file://"):
        path, lexical_roots = Path(filename[len("file://"):]), roots
    else:
        path = Path(filename) if os.path.isabs(filename) else urdf_dir / filename
        lexical_roots = roots if os.path.isabs(filename) else [robot_folder(urdf_dir)]
        if confine is not None:
            lexical_roots = [confine]
    if not any(_lexically_inside(path, root) for root in lexical_roots):
        raise _outside(filename, path, lexical_roots)
    if not path.is_file():
        return None
    if not _really_inside(path, roots):
        raise _outside(filename, path.resolve(), roots)
    return path


def _outside(filename: str, path: Path, roots: Sequence[Path]) -> MeshOutsideError:
    where = ", ".join(str(root) for root in dict.fromkeys(roots)) or "nowhere"
    return MeshOutsideError(f"mesh {filename!r} points to {os.path.abspath(path)}, outside "
                            f"the robot's package folders ({where}); meshes are read only "
                            "inside them")


def check_mesh_references(urdf_path: Path, package_paths: Sequence[Path] = (),
                          confine: Path | None = None) -> None:
    """Raise :class:`MeshOutsideError` if any visual or collision mesh of the URDF at
    ``urdf_path`` points outside the robot's package folders (no mesh is read)."""
    robot = yourdfpy.URDF.load(str(urdf_path), build_scene_graph=False,
                               load_meshes=False).robot
    for link in robot.links:
        for element in (*link.visuals, *link.collisions):
            mesh = element.geometry.mesh if element.geometry is not None else None
            if mesh is not None and mesh.filename:
                resolve_mesh(mesh.filename, Path(urdf_path).parent, package_paths, confine)


def robot_files(urdf_path: Path | None, package_paths: Sequence[Path] = ()) -> list[Path]:
    """The files a robot is read from: its URDF and every mesh file it names that exists
    inside its package folders (what a command's output must never overwrite). Empty for
    the MiniARM (``None``); only the URDF if it cannot be parsed (loading it refuses it)."""
    if urdf_path is None:
        return []
    files = [Path(urdf_path)]
    try:
        check_tree(Path(urdf_path))  # size-checked before yourdfpy reads it
        robot = yourdfpy.URDF.load(str(urdf_path), build_scene_graph=False,
                                   load_meshes=False).robot
    except Exception:  # yourdfpy raises many kinds on a malformed file
        return files
    for link in robot.links:
        for element in (*link.visuals, *link.collisions):
            mesh = element.geometry.mesh if element.geometry is not None else None
            if mesh is None or not mesh.filename:
                continue
            try:
                found = resolve_mesh(mesh.filename, Path(urdf_path).parent, package_paths)
            except MeshOutsideError:
                continue
            if found is not None:
                files.append(found)
    return files
