"""Reproducing a learned motion with the arm, one step at a time (Fig. 2).

Each step the model completes the next (or, reversed, the previous) point from the current
one (eq. 15, 16-17 or 21) and the arm is commanded there through
:class:`~app.arm.plant.ReachAwarePlant`: while the point lies outside the arm's reach - a start far
from the learned path, large DDR (eq. 20) - the loop is open and the point itself is fed
back; inside the reach the loop closes through IK, the feedback error of eq. 18 and forward
kinematics. With the reproduction's support (the default) a far start's first step already
lands by the path; with the paper's completion everywhere it comes back over tens of steps.

Eq. 18 perturbs only the feedback: the arm goes to the commanded point. The reproduced path
(the trail) and its distance to the learned path (eq. 19) are therefore measured on the start
followed by the commanded points, as :mod:`app.experiments.sweeps` does.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from app.arm.plant import ReachAwarePlant
from ngpca.sequence import (
    E_TH,
    SAMPLE_PERIOD,
    SUPPORT,
    Reproducer,
    SequenceModel,
    distance_to_path,
)

KEEP = 5000  # positions of a reproduction kept for the trail


@dataclass(frozen=True)
class StepResult:
    """One reproduction step.

    Attributes
    ----------
    target : ndarray, shape (3,)
        The point the model asked for (pattern space); where the arm was sent.
    measured : ndarray, shape (3,)
        The position fed back as the next input.
    winner : int
        The winning unit ``j*`` (eq. 15).
    out_of_reach : bool
        The arm could not reach ``target`` (open loop).
    distance : float
        Distance of ``target`` to the nearest learned path, metres (``E_i`` of eq. 19).
    """

    target: np.ndarray
    measured: np.ndarray
    winner: int
    out_of_reach: bool
    distance: float


class Player:
    """A reproduction in progress.

    Parameters
    ----------
    model : SequenceModel
        A sequence model of 3-D points.
    paths : sequence of ndarray, shape (N_k, 3)
        The learned paths, for the distance of eq. 19.
    plant : ReachAwarePlant
        The arm; its configuration is moved by the reproduction.
    start : array-like, shape (3,)
        Start point, metres.
    reverse : bool
        Reproduce backwards (eq. 21).
    noise : float
        Feedback error amplitude ``e`` of eq. 18 (may be changed between steps).
    rng : numpy Generator or int, optional
    offset : array-like, shape (3,), optional
        ``P_d`` of eq. 13: the motion is reproduced moved by this translation (``paths`` and
        ``start`` are then the moved ones).
    support : float or None
        :class:`~ngpca.sequence.reproduce.Reproducer`'s: a point beyond the winner's
        chi-square contour is completed from the contour (a far start comes straight back);
        ``None`` for the paper's completion everywhere.

    Attributes
    ----------
    positions : deque of ndarray, shape (3,)
        The reproduced path: the start, then every commanded point (the last ``KEEP``).
    joints : deque of ndarray, shape (n,)
        The arm's commanded joint values at the same steps (the last ``KEEP``).
    times : deque of float
        Seconds from the start, in real time, at the same steps (the last ``KEEP``).
    steps : int
        Steps taken so far.
    distance : float
        Distance of the last position to the nearest learned path, metres.
    nearest : int or None
        Index in ``paths`` of that path (None without paths).
    reached_at : int or None
        The first step whose distance is below ``E_th`` (eq. 19).
    out_of_reach : bool
        Whether the last position lies outside the arm's reach.
    last_duration : float
        Seconds the last step takes in real time, as demonstrated
        (:meth:`~ngpca.sequence.reproduce.Reproducer.duration`).
    goal : ndarray, shape (3,), or None
        Where a skill's reproduction comes to rest (moved by ``offset``); None when the
        motion played is a path.
    """

    def __init__(self, model: SequenceModel, paths: Sequence[np.ndarray], plant: ReachAwarePlant,
                 start, reverse: bool = False, noise: float = 0.0, rng=None, offset=None,
                 support: float | None = SUPPORT):
        self.model = model
        self.paths = list(paths)
        self.plant = plant
        self.reverse = bool(reverse)
        self.noise = noise
        self.rng = np.random.default_rng(rng)
        start = np.asarray(start, dtype=float)
        self._reproducer = Reproducer(model, start, self.reverse, offset=offset,
                                      support=support)
        self.positions: deque[np.ndarray] = deque([start.copy()], maxlen=KEEP)
        self.steps = 0
        self.last_duration = SAMPLE_PERIOD
        arm = plant.arm_plant
        closest = arm.arm.ik(start, arm.q, tol=plant.reach_tol)
        arm.reset(closest.q)
        self.out_of_reach = closest.error > plant.reach_tol
        self.joints: deque[np.ndarray] = deque([arm.q.copy()], maxlen=KEEP)
        self.times: deque[float] = deque([0.0], maxlen=KEEP)
        self.distance, self.nearest = self._nearest(start)
        self.reached_at: int | None = 0 if self.distance < E_TH else None
        played = self._reproducer.motion
        motion = None if played is None else model.motions[played]
        self.goal = None if motion is None or motion.kind != "skill" else \
            motion.goal + self._reproducer.offset

    @property
    def goal_distance(self) -> float | None:
        """Distance of the last position to the skill's goal, metres (None: a path)."""
        return None if self.goal is None else float(np.linalg.norm(self.positions[-1] -
                                                                   self.goal))

    def _nearest(self, point: np.ndarray) -> tuple[float, int | None]:
        """Distance of ``point`` to the nearest learned path and that path's index."""
        if not self.paths:
            return float("inf"), None
        distances = [distance_to_path(point[None], path)[0] for path in self.paths]
        nearest = int(np.argmin(distances))
        return float(distances[nearest]), nearest

    def step(self) -> StepResult:
        """Predict the next point, send the arm there, feed the measured position back."""
        target, winner = self._reproducer.predict()
        measured = self.plant(target, self.noise, self.rng)
        self._reproducer.observe(measured)
        self.positions.append(target)
        self.joints.append(self.plant.arm_plant.q.copy())
        self.steps += 1
        self.last_duration = self._reproducer.duration(winner)
        self.times.append(self.times[-1] + self.last_duration)
        self.out_of_reach = self.plant.outside_reach
        self.distance, self.nearest = self._nearest(target)
        if self.reached_at is None and self.distance < E_TH:
            self.reached_at = self.steps
        return StepResult(target, measured, int(winner), self.out_of_reach, self.distance)
