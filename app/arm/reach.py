"""Which points of a path the arm can reach: IK chained along the path."""

from __future__ import annotations

import numpy as np

from app.arm.kinematics import Arm

REACH_TOL = 1e-3  # metres: a point counts as reached if the IK comes this close


def reach_mask(arm: Arm, X, tol: float = REACH_TOL, checks: int = 120) -> np.ndarray:
    """Whether the arm can reach each point of the path ``X`` (N, 3).

    IK is solved at up to ``checks`` points spread evenly along the path, each warm-started
    from the previous pose (as the arm would follow the path); every other point takes the
    answer of the nearest checked one.

    Returns
    -------
    ndarray of bool, shape (N,)
    """
    X = np.asarray(X, dtype=float).reshape(-1, 3)
    if len(X) == 0:
        return np.zeros(0, dtype=bool)
    checked = np.unique(np.linspace(0, len(X) - 1, min(len(X), max(checks, 1))).astype(int))
    reached, q = [], arm.home
    for i in checked:
        result = arm.ik(X[i], q, tol=tol)
        reached.append(result.reached)
        q = result.q
    nearest = np.abs(np.arange(len(X))[:, None] - checked[None, :]).argmin(axis=1)
    return np.asarray(reached, dtype=bool)[nearest]
