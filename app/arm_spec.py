"""Which robot a command works with: ``--urdf``, ``--ee-link``, ``--home``, ``--package-path``.

Without ``--urdf`` it is the MiniARM. The options are shared by ``ngpca-studio serve`` and
``ngpca-studio experiment``; :func:`normalise_vector_options` lets a vector value start with
a minus sign (``--home -0.1,0.2,...``), which argparse would otherwise take for an option.
"""

from __future__ import annotations

import argparse
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .kinematics import URDF_PATH, Arm

#: Options whose value is a comma-separated vector that may start with a minus sign.
VECTOR_OPTIONS = ("--home", "--start")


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
    """

    urdf: Path | None = None
    ee_link: str | None = None
    home: tuple[float, ...] | None = None
    package_paths: tuple[Path, ...] = ()

    def load(self) -> Arm:
        """The :class:`~app.kinematics.Arm`; ValueError naming the file and the problem."""
        return Arm.load(self.urdf or URDF_PATH, ee_link=self.ee_link, home=self.home,
                        package_paths=self.package_paths)


def arm_data_dir(data_dir: Path, arm: Arm) -> Path:
    """Where the studio keeps work for ``arm``: ``data_dir`` for the MiniARM, else
    ``data_dir/arms/<file stem>`` (demonstrations of one arm rarely suit another)."""
    if arm.path is None or arm.path.resolve() == URDF_PATH:
        return data_dir
    return data_dir / "arms" / (re.sub(r"[^A-Za-z0-9_.-]+", "_", arm.path.stem) or "robot")


def _vector(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers q1,...,qn; "
                                         f"got {text!r}") from None
    if not np.isfinite(values).all():
        raise argparse.ArgumentTypeError(f"expected finite numbers; got {text!r}")
    return values


def add_arm_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--urdf``, ``--ee-link``, ``--home`` and ``--package-path`` to ``parser``."""
    group = parser.add_argument_group("robot")
    group.add_argument("--urdf", type=Path, default=None,
                       help="the robot's URDF (default: the MiniARM)")
    group.add_argument("--ee-link", default=None,
                       help="end-effector link (default: the tip of the longest actuated "
                            "chain, named in the log)")
    group.add_argument("--home", type=_vector, default=None, metavar="Q1,...,QN",
                       help="home posture, radians (metres for prismatic joints); default the "
                            "middle of each joint's range")
    group.add_argument("--package-path", type=Path, action="append", default=[],
                       metavar="DIR", help="folder searched for package:// meshes "
                                           "(repeatable; ROS_PACKAGE_PATH is searched too)")


def arm_spec(args: argparse.Namespace) -> ArmSpec:
    """The :class:`ArmSpec` of parsed options from :func:`add_arm_options`."""
    return ArmSpec(urdf=args.urdf, ee_link=args.ee_link, home=args.home,
                   package_paths=tuple(args.package_path))


def normalise_vector_options(argv: list[str]) -> list[str]:
    """``["--home", "-0.1,0.2"]`` -> ``["--home=-0.1,0.2"]`` for :data:`VECTOR_OPTIONS`, so
    that a value starting with a minus sign is not read as an option."""
    out, i = [], 0
    while i < len(argv):
        if argv[i] in VECTOR_OPTIONS and i + 1 < len(argv) and re.match(r"^-[\d.]",
                                                                         argv[i + 1]):
            out.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out
