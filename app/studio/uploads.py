"""Checking what users bring in: demonstration CSVs, recordings and model files.

Every check raises a ``ValueError`` whose message says what is wrong and what is expected;
the server shows it as a notification and keeps its current demonstration and model.
"""

from __future__ import annotations

import numpy as np

from app.arm.kinematics import Arm
from app.arm.reach import REACH_TOL, chained_ik
from ngpca.io import demo_from_bytes
from ngpca.messages import plural
from ngpca.preprocess import extent
from ngpca.sequence import SAMPLE_PERIOD, SequenceModel, sequence_point_dim

MIN_POINTS = 10
MIN_EXTENT = 0.005  # metres
REACH_CHECKS = 200  # at most this many points of a path go through the IK check


def demonstration_from_bytes(content: bytes, source: str,
                             arm: Arm) -> tuple[np.ndarray, np.ndarray]:
    """Parse and check an uploaded demonstration CSV.

    Parameters
    ----------
    content : bytes
        The file as uploaded.
    source : str
        Its name, for messages.
    arm : Arm
        The path must lie within this arm's reach.

    Returns
    -------
    t : ndarray, shape (N,)
    X : ndarray, shape (N, 3)
    """
    t, X = demo_from_bytes(content, source, min_points=MIN_POINTS)
    check_path(X, source, arm)
    return t, X


def check_path(X: np.ndarray, source: str, arm: Arm) -> None:
    """Refuse a path that barely moves or leaves the arm's reach.

    The reach is checked with IK chained along the path (warm-started), stopping at the first
    point the arm cannot reach.

    Parameters
    ----------
    X : ndarray, shape (N, 3)
        Metres.
    source : str
        Its name, for messages.
    arm : Arm
    """
    if len(X) < MIN_POINTS:
        raise ValueError(f"{source} has {plural(len(X), 'point')}; at least {MIN_POINTS} are "
                         f"needed (record for {MIN_POINTS * SAMPLE_PERIOD:.1f} s or more)")
    size = extent(X)
    if size < MIN_EXTENT:
        raise ValueError(f"{source} spans only {size * 1000:.1f} mm; a demonstration must "
                         f"move at least {MIN_EXTENT * 1000:.0f} mm")
    for i, result in chained_ik(arm, X, REACH_TOL, REACH_CHECKS):
        if not result.reached:
            x, y, z = X[i]
            raise ValueError(f"{source} leaves the arm's reach: point {i + 1} ({x:.3f}, "
                             f"{y:.3f}, {z:.3f}) m is {result.error * 100:.1f} cm beyond what "
                             "the arm can reach (metres in the arm's base frame, +z up)")


def model_from_upload(content: bytes, source: str) -> SequenceModel:
    """Read and check an uploaded model: an ``.npz`` sequence model of 3-D points."""
    model = SequenceModel.from_bytes(content, source=source)
    D = sequence_point_dim(model, source)
    if D != 3:
        raise ValueError(f"{source} is a sequence model of {D}-D points; the arm needs 3-D "
                         "points (x, y, z)")
    return model
