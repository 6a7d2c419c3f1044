"""Which points of a path the arm can reach: IK chained along the path."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from app.arm.kinematics import Arm, IKResult

REACH_TOL = 1e-3  # metres: a point counts as reached if the IK comes this close


def chained_ik(arm: Arm, X, tol: float = REACH_TOL, checks: int = 120
               ) -> Iterator[tuple[int, IKResult]]:
    """IK at up to ``checks`` points spread evenly along the path ``X`` (N, 3), each
    warm-started from the previous pose (as the arm would follow the path), from ``home``.

    Yields
    ------
    (int, IKResult)
        The index of the point in ``X`` and the solve.
    """
    checked = np.unique(np.linspace(0, len(X) - 1, min(len(X), max(checks, 1))).astype(int))
    q = arm.home
    for i in checked:
        result = arm.ik(X[i], q, tol=tol)
        yield int(i), result
        q = result.q


def reach_mask(arm: Arm, X, tol: float = REACH_TOL, checks: int = 120) -> np.ndarray:
    """Whether the arm can reach each point of the path ``X`` (N, 3).

    IK is solved along the path as :func:`chained_ik` does; every other point takes the
    answer of the nearest checked one.

    Returns
    -------
    ndarray of bool, shape (N,)
    """
    X = np.asarray(X, dtype=float).reshape(-1, 3)
    if len(X) == 0:
        return np.zeros(0, dtype=bool)
    solves = list(chained_ik(arm, X, tol, checks))
    checked = np.array([i for i, _ in solves])
    reached = np.array([result.reached for _, result in solves], dtype=bool)
    nearest = np.abs(np.arange(len(X))[:, None] - checked[None, :]).argmin(axis=1)
    return reached[nearest]
