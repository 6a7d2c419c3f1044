"""The shipped sample demonstrations (``static/<shape>.csv``), placed for the arm.

If a sample file is missing (a source checkout before the samples were made), the same
shape is synthesised with :func:`ngpca.datasets.make_demonstration`. The samples were drawn
for the MiniARM (:data:`app.workspace.SHIPPED`); another arm's placement
(:func:`app.workspace.sample_placement`) moves and scales them into its workspace.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ngpca.datasets import SHAPES, make_demonstration
from ngpca.io import load_demo

from .workspace import SHIPPED, Placement, place_path

STATIC_DIR = Path(__file__).resolve().parents[1] / "static"
SAMPLES: tuple[str, ...] = SHAPES
LABELS = {"square": "Square", "circle": "Circle", "figure_eight": "Figure eight"}


def load_sample(shape: str, static_dir: Path = STATIC_DIR,
                placement: Placement = SHIPPED) -> tuple[np.ndarray, np.ndarray]:
    """Times (N,) and positions (N, 3) of the shipped sample ``shape`` on ``placement``."""
    if shape not in SAMPLES:
        raise ValueError(f"no sample named {shape!r}; the samples are {', '.join(SAMPLES)}")
    path = Path(static_dir) / f"{shape}.csv"
    if path.exists():
        t, X = load_demo(path)
    else:
        t, X, _ = make_demonstration(shape)
    return t, place_path(X, placement)
