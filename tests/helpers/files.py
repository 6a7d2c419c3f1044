"""Files for tests: the repository's root, the published arms, generated demonstrations."""

from __future__ import annotations

import importlib.metadata
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
"""The repository's root (the folder holding ``ngpca/``, ``app/`` and ``tests/``)."""


def robots_dir() -> Path:
    """The published arm descriptions (URDFs with meshes) of the example-robot-data wheel."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        pytest.fail("the published-arm tests need example-robot-data (a test extra): run "
                    "`bash scripts/test.sh`, which installs it")
    return Path(dist.locate_file("cmeel.prefix/share/example-robot-data/robots"))


def six_demonstrations(folder: Path) -> list[Path]:
    """The three samples at half size, twice over (the second row shown the other way
    round), on a 3 x 2 grid 6.5 cm apart in the arm's drawing plane: CSV files."""
    from app.arm.workspace import placed_sample  # the app's samples, only where needed

    centre = np.array([0.25, 0.0, 0.20])
    files = []
    for k, (shape, dy, dz) in enumerate(
            [("square", -0.065, 0.03), ("circle", 0.0, 0.03), ("figure_eight", 0.065, 0.03),
             ("circle", -0.065, -0.035), ("figure_eight", 0.0, -0.035),
             ("square", 0.065, -0.035)]):
        t, X = placed_sample(shape)
        Y = centre + 0.5 * (X - centre) + np.array([0.0, dy, dz])
        path = folder / f"small_{shape}_{k + 1}.csv"
        np.savetxt(path, np.c_[t, Y if k < 3 else Y[::-1]], delimiter=",",
                   header="t,x,y,z", comments="")
        files.append(path)
    return files


#: Where :func:`skill_demonstrations` puts the motion's goal: in the MiniARM's drawing plane.
SKILL_GOAL = np.array([0.25, 0.05, 0.22])


def skill_demonstrations(folder: Path, k: int = 3, seed: int = 0) -> list[Path]:
    """``k`` demonstrations of one LASA-like motion (:mod:`tests.helpers.skills`: an arc
    12 cm long, different starts, one goal, at rest at both ends) in the MiniARM's drawing
    plane x = 0.25 m, ending at :data:`SKILL_GOAL`: ``t,x,y,z`` CSV files."""
    from tests.helpers.skills import GOAL, demonstrations

    demos, times = demonstrations(k=k, seed=seed, samples=150)
    files = []
    for j, (X, t) in enumerate(zip(demos, times, strict=True)):
        Y = np.c_[np.full(len(X), SKILL_GOAL[0]), SKILL_GOAL[1:] + (X - GOAL)]
        path = folder / f"arc_{j + 1}.csv"
        np.savetxt(path, np.c_[t, Y], delimiter=",", header="t,x,y,z", comments="")
        files.append(path)
    return files
