"""A robot's meshes found the way ROS users expect, for the studio's 3-D view.

A URDF's ``<mesh filename=...>`` is resolved by :func:`app.arm.mesh_paths.resolve_mesh`,
inside the robot's package folders only (a reference pointing outside them refuses the
robot, naming it).

STL, OBJ and Collada (DAE, through pycollada) meshes are read with trimesh. A visual mesh
that cannot be found or read (or is larger than :data:`~app.arm.mesh_paths.MAX_MESH_BYTES`)
is replaced by the link's collision geometry (when that can be shown) or else by a small
sphere, and the replacements are logged as one warning.
"""

from __future__ import annotations

import copy
import logging
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import trimesh
import yourdfpy

from app.arm.mesh_paths import MAX_MESH_BYTES, resolve_mesh

_log = logging.getLogger(__name__)

PROXY_RADIUS = 0.02  # metres, the sphere shown for a link whose meshes cannot be shown


def _readable(path: Path) -> bool:
    """Whether trimesh reads ``path`` into a mesh with at least one face (a file larger
    than :data:`MAX_MESH_BYTES` is not read)."""
    try:
        if path.stat().st_size > MAX_MESH_BYTES:
            _log.warning("%s is %.0f MB; meshes larger than %d MB are not read", path,
                         path.stat().st_size / 2**20, MAX_MESH_BYTES // 2**20)
            return False
        mesh = trimesh.load(str(path), force="mesh")
    except Exception:  # trimesh raises many kinds on a broken or unsupported file
        return False
    return len(getattr(mesh, "faces", ())) > 0


@dataclass
class VisualRobot:
    """A robot ready for ``viser.extras.ViserUrdf``.

    Attributes
    ----------
    urdf : yourdfpy.URDF
        With its visual scene graph and meshes loaded (mesh file names made absolute).
    replaced : list of str
        ``"link: reference (what replaced it)"`` for every visual mesh that could not be
        found or read.
    """

    urdf: yourdfpy.URDF
    replaced: list[str]


class _Resolver:
    """Resolves and checks mesh references once each."""

    def __init__(self, urdf_dir: Path, package_paths: Sequence[Path],
                 confine: Path | None = None):
        self.urdf_dir, self.package_paths = urdf_dir, tuple(package_paths)
        self.confine = confine
        self._seen: dict[str, Path | None] = {}

    def __call__(self, filename: str) -> Path | None:
        """The readable file ``filename`` refers to, or None."""
        if filename not in self._seen:
            path = resolve_mesh(filename, self.urdf_dir, self.package_paths, self.confine)
            self._seen[filename] = path if path is not None and _readable(path) else None
        return self._seen[filename]

    def showable(self, geometry) -> yourdfpy.Geometry | None:
        """``geometry`` with its mesh file made absolute, or None if it cannot be shown."""
        if geometry is None:
            return None
        if geometry.mesh is None:
            return geometry
        path = self(geometry.mesh.filename)
        if path is None:
            return None
        shown = copy.copy(geometry)
        shown.mesh = copy.copy(geometry.mesh)
        shown.mesh.filename = str(path.resolve())
        return shown


def _replacement(link, visual, resolver: _Resolver) -> tuple[list, str]:
    """What to show instead of a visual whose mesh cannot be shown, and its description."""
    shown = []
    for collision in link.collisions:
        geometry = resolver.showable(collision.geometry)
        if geometry is not None:
            shown.append(yourdfpy.Visual(name=collision.name, origin=collision.origin,
                                         geometry=geometry, material=visual.material))
    if shown:
        return shown, "collision geometry"
    proxy = yourdfpy.Geometry(sphere=yourdfpy.Sphere(radius=PROXY_RADIUS))
    return [yourdfpy.Visual(name=visual.name, origin=visual.origin, geometry=proxy,
                            material=visual.material)], "a sphere"


def visual_robot(path: Path, package_paths: Iterable[Path] = (),
                 confine: Path | None = None) -> VisualRobot:
    """Load a URDF for display, resolving its meshes and replacing those that fail.

    Parameters
    ----------
    path : Path
        The URDF file.
    package_paths : iterable of Path
        Extra folders searched for ``package://`` references (``--package-path``).
    confine : Path, optional
        An uploaded robot's own folder: its meshes are read only from there.

    Returns
    -------
    VisualRobot

    Raises
    ------
    ValueError
        If the file does not parse, or a mesh reference points outside the robot's package
        folders (:class:`~app.arm.mesh_paths.MeshOutsideError`); meshes that are missing or
        cannot be read are replaced.
    """
    path = Path(path)
    try:
        robot = yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False).robot
    except Exception as exc:  # yourdfpy raises many kinds on a malformed file
        raise ValueError(f"could not parse URDF {path}: {exc}") from None
    resolver = _Resolver(path.parent, [Path(p) for p in package_paths], confine)
    replaced = []
    for link in robot.links:
        visuals = []
        for visual in link.visuals:
            geometry = resolver.showable(visual.geometry)
            if geometry is not None:
                visuals.append(_with_geometry(visual, geometry))
                continue
            substitute, what = _replacement(link, visual, resolver)
            visuals.extend(substitute)
            replaced.append(f"{link.name}: {visual.geometry.mesh.filename} ({what})")
        link.visuals = visuals
    if replaced:
        _log.warning("%s: %d mesh(es) could not be found or read and are shown as "
                     "replacements: %s", path, len(replaced), "; ".join(replaced))
    urdf = yourdfpy.URDF(robot=robot, build_scene_graph=True, load_meshes=True,
                         filename_handler=lambda fname: fname)
    return VisualRobot(urdf, replaced)


def _with_geometry(visual, geometry):
    """A copy of ``visual`` showing ``geometry``."""
    shown = copy.copy(visual)
    shown.geometry = geometry
    return shown
