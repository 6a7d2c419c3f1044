"""Reproducing a learned motion with the arm, one step at a time (Fig. 2).

Each step the model completes the next (or, reversed, the previous) point from the current
one (eq. 15, 16-17 or 21). While that point lies outside the arm's reach - a start far from
the learned path, large DDR (eq. 20) - it is fed back directly, open loop: the arm only
stretches toward it. From the first reachable point on, the loop is closed through the arm:
IK, the feedback error of eq. 18, and forward kinematics give the measured position that
becomes the next input.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ngpca import NGPCA
from ngpca.sequence import E_TH, Reproducer, distance_to_path

from .plant import ArmPlant

REACH_TOL = 1e-3  # metres: a target the IK misses by more is out of reach


@dataclass(frozen=True)
class StepResult:
    """One reproduction step.

    Attributes
    ----------
    target : ndarray, shape (3,)
        The point the model asked for (pattern space).
    position : ndarray, shape (3,)
        The position fed back as the next input: measured through the arm, or the target
        itself while the loop is open.
    winner : int
        The winning unit ``j*`` (eq. 15).
    out_of_reach : bool
        The arm could not reach ``target``.
    distance : float
        Distance of ``position`` to the nearest learned path, metres (``E_i`` of eq. 19).
    """

    target: np.ndarray
    position: np.ndarray
    winner: int
    out_of_reach: bool
    distance: float


class Player:
    """A reproduction in progress.

    Parameters
    ----------
    model : NGPCA
        A sequence model of 3-D points.
    paths : sequence of ndarray, shape (N_k, 3)
        The learned paths, for the distance of eq. 19.
    plant : ArmPlant
        The arm; its configuration is moved by the reproduction.
    start : array-like, shape (3,)
        Start point, metres.
    reverse : bool
        Reproduce backwards (eq. 21).
    noise : float
        Feedback error amplitude ``e`` of eq. 18.
    rng : numpy Generator or int, optional

    Attributes
    ----------
    positions : list of ndarray, shape (3,)
        The reproduced path so far, starting with ``start``.
    reached_at : int or None
        The first step whose distance to the path is below ``E_th`` (eq. 19).
    closed : bool
        Whether the loop runs through the arm yet.
    """

    def __init__(self, model: NGPCA, paths: Sequence[np.ndarray], plant: ArmPlant, start,
                 reverse: bool = False, noise: float = 0.0, rng=None):
        self.model = model
        self.paths = list(paths)
        self.plant = plant
        self.reverse = bool(reverse)
        self.noise = noise
        self.rng = np.random.default_rng(rng)
        start = np.asarray(start, dtype=float)
        self._reproducer = Reproducer(model, start, self.reverse)
        self.positions = [start.copy()]
        self.closed = self._move_toward(start)
        self.distance = self._distance(start)
        self.reached_at: int | None = 0 if self.distance < E_TH else None

    @property
    def steps(self) -> int:
        """Steps taken so far."""
        return len(self.positions) - 1

    def _move_toward(self, point: np.ndarray) -> bool:
        """Put the arm as close to ``point`` as it gets; whether it got there."""
        ik = self.plant.arm.ik(point, self.plant.q, tol=REACH_TOL)
        self.plant.reset(ik.q)
        return bool(ik.reached)

    def _distance(self, point: np.ndarray) -> float:
        return float(min(distance_to_path(point[None], path)[0] for path in self.paths))

    def step(self) -> StepResult:
        """Predict the next point, move the arm, feed the position back."""
        target, winner = self._reproducer.predict()
        if not self.closed:
            self.closed = self._move_toward(target)
        if self.closed:
            position = self.plant(target, self.noise, self.rng)
            out_of_reach = self.plant.last_ik.error > REACH_TOL
        else:
            position, out_of_reach = target.copy(), True
        self._reproducer.observe(position)
        self.positions.append(position)
        self.distance = self._distance(position)
        if self.reached_at is None and self.distance < E_TH:
            self.reached_at = self.steps
        return StepResult(target, position, int(winner), out_of_reach, self.distance)
