"""Which robot to work with: a URDF, its end-effector link, home and mesh package paths.

The command line fills an :class:`ArmSpec` from ``--urdf``, ``--ee-link``, ``--home`` and
``--package-path``; without ``--urdf`` it is the MiniARM.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from app.arm.kinematics import Arm
from app.arm.mesh_paths import check_mesh_references


@dataclass(frozen=True)
class ArmSpec:
    """The robot to load: a URDF, optionally its end-effector link, home and package paths.

    Attributes
    ----------
    urdf : Path or None
        None: the MiniARM.
    ee_link : str or None
        None: the tip of the longest actuated chain (logged).
    home : tuple of float or None
        None: the middle of each joint's range (the MiniARM's own home for the MiniARM).
    package_paths : tuple of Path
        Folders searched for ``package://`` meshes.
    mesh_folder : Path or None
        An uploaded robot's own folder: its meshes may come only from there.
    """

    urdf: Path | None = None
    ee_link: str | None = None
    home: tuple[float, ...] | None = None
    package_paths: tuple[Path, ...] = ()
    mesh_folder: Path | None = None

    def load(self) -> Arm:
        """The :class:`~app.arm.kinematics.Arm`; ValueError naming the file and the problem,
        or the mesh reference that points outside the robot's package folders."""
        arm = Arm.load(self.urdf, ee_link=self.ee_link, home=self.home,
                       package_paths=self.package_paths, mesh_folder=self.mesh_folder)
        if self.urdf is not None:
            try:
                check_mesh_references(arm.path, self.package_paths, self.mesh_folder)
            except ValueError as exc:
                raise ValueError(f"{arm.path}: {exc}") from None
        return arm


def arm_data_dir(data_dir: Path, arm: Arm) -> Path:
    """Where the studio keeps work for ``arm``: ``data_dir`` for the MiniARM, else
    ``data_dir/arms/<file stem>`` (demonstrations of one arm rarely suit another)."""
    if arm.path is None or arm.is_miniarm:
        return data_dir
    return data_dir / "arms" / (re.sub(r"[^A-Za-z0-9_.-]+", "_", arm.path.stem) or "robot")
