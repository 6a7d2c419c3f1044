"""The files the project ships: the MiniARM's URDF and the sample demonstrations.

``robot/`` and ``static/`` stay at the top level of the repository; the build maps them to
the packages ``app.robot`` and ``app.static`` (``[tool.setuptools.package-dir]``), so they are
found through :mod:`importlib.resources` from a wheel and an editable install alike. Run from
a source tree that is not installed, they are the folders beside ``app/``.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import numpy as np

from ngpca.datasets import SHAPES
from ngpca.io import load_demo

SAMPLES: tuple[str, ...] = SHAPES
LABELS = {"square": "Square", "circle": "Circle", "figure_eight": "Figure eight"}


def _shipped(package: str, name: str) -> Path:
    try:
        folder = Path(str(resources.files(package)))
    except ModuleNotFoundError:  # a source tree on sys.path, not installed
        folder = Path(__file__).resolve().parents[1] / package.rpartition(".")[2]
    path = folder / name
    if not path.is_file():
        raise FileNotFoundError(f"the installation lacks {name} (package {package}): "
                                f"reinstall ngpca-studio")
    return path


def miniarm_urdf() -> Path:
    """Path of the shipped 7-DOF MiniARM URDF."""
    return _shipped("app.robot", "miniarm.urdf")


def sample_path(shape: str) -> Path:
    """Path of the shipped sample demonstration ``shape`` (``square``, ``circle``, ...)."""
    if shape not in SAMPLES:
        raise ValueError(f"no sample named {shape!r}; the samples are {', '.join(SAMPLES)}")
    return _shipped("app.static", f"{shape}.csv")


def is_sample(path) -> bool:
    """Whether ``path`` is one of the shipped sample demonstrations."""
    path = Path(path)
    return path.stem in SAMPLES and path.resolve() == sample_path(path.stem).resolve()


def load_sample(shape: str) -> tuple[np.ndarray, np.ndarray]:
    """Times (N,) and positions (N, 3) of the shipped sample ``shape``."""
    return load_demo(sample_path(shape))
