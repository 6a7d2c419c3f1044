"""The shipped sample demonstrations (``static/<shape>.csv``).

If a sample file is missing (a source checkout before the samples were made), the same
shape is synthesised with :func:`ngpca.datasets.make_demonstration`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ngpca.datasets import SHAPES, make_demonstration
from ngpca.io import load_demo

STATIC_DIR = Path(__file__).resolve().parents[1] / "static"
SAMPLES: tuple[str, ...] = SHAPES
LABELS = {"square": "Square", "circle": "Circle", "figure_eight": "Figure eight"}


def load_sample(shape: str, static_dir: Path = STATIC_DIR) -> tuple[np.ndarray, np.ndarray]:
    """Times (N,) and positions (N, 3) of the shipped sample ``shape``."""
    if shape not in SAMPLES:
        raise ValueError(f"no sample named {shape!r}; the samples are {', '.join(SAMPLES)}")
    path = Path(static_dir) / f"{shape}.csv"
    if path.exists():
        return load_demo(path)
    t, X, _ = make_demonstration(shape)
    return t, X
