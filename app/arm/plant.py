"""The closed loop of the paper's Fig. 2: the MiniARM block between recall steps.

The network proposes the next point of the sequence; the arm, controlled in the operating
space, turns it into joint angles with inverse kinematics (``theta_hat``), the joint sensors
report them with a random error (eq. 18) and the pattern constructor reads the measured
position back through forward kinematics, ``x_i = f(theta_i)`` (eq. 13), as the state of the
next recall step.
"""

from __future__ import annotations

import numpy as np

from app.arm.kinematics import Arm, IKResult
from ngpca.sequence import identity_plant


def perturb_feedback(theta_hat, e: float, rng: np.random.Generator | None) -> np.ndarray:
    """Simulated feedback error of eq. 18: ``theta = theta_hat (1 + e (rand - 0.5))``.

    ``rand`` is drawn uniformly on [0, 1) independently for every joint, so each measured
    angle is off by a relative error uniform on [-e/2, e/2).

    Parameters
    ----------
    theta_hat : array_like, shape (..., n)
        Commanded (true) joint angles, radians.
    e : float
        Maximum error amplitude, in [0, 1].
    rng : numpy.random.Generator or None
        Source of ``rand``; ``None`` draws from a fresh, unseeded generator. Not used when
        ``e == 0``.

    Returns
    -------
    ndarray, shape (..., n)
        The measured angles ``theta``; exactly ``theta_hat`` when ``e == 0``.

    Raises
    ------
    ValueError
        If ``e`` is not a number in [0, 1].
    """
    theta_hat = np.asarray(theta_hat, dtype=np.float64)
    if not isinstance(e, int | float | np.floating | np.integer) or not 0.0 <= e <= 1.0:
        raise ValueError(f"the feedback error amplitude e must be a number in [0, 1]; got {e!r}")
    if e == 0:
        return theta_hat.copy()
    rng = np.random.default_rng() if rng is None else rng
    return theta_hat * (1.0 + e * (rng.random(theta_hat.shape) - 0.5))


class ArmPlant:
    """The miniARM block of Fig. 2 as a ``plant`` for ``ngpca.sequence.rollout``.

    Calling it with a target point solves the IK warm-started from the previous command,
    perturbs the joint feedback (eq. 18) and returns the measured position (eq. 13).

    Parameters
    ----------
    arm : Arm
    q0 : array_like, shape (n,), optional
        Initial commanded configuration; default ``arm.home``.

    Attributes
    ----------
    arm : Arm
    q : ndarray, shape (n,)
        The current commanded configuration ``theta_hat``, the warm start of the next IK.
    last_ik : IKResult or None
        The last solve, ``None`` before the first call and after ``reset``.
    """

    def __init__(self, arm: Arm, q0=None) -> None:
        self.arm = arm
        self._q0 = self._config(q0)
        self.q: np.ndarray = self._q0.copy()
        self.last_ik: IKResult | None = None

    def _config(self, q) -> np.ndarray:
        """``q`` (default ``home``) as an (n,) configuration clamped to the joint limits."""
        if q is None:
            return self.arm.home.copy()
        q = np.asarray(q, dtype=np.float64)
        if q.shape != (self.arm.n_joints,) or not np.isfinite(q).all():
            raise ValueError(f"q must be a finite array of shape ({self.arm.n_joints},); got {q}")
        return np.clip(q, self.arm.lower, self.arm.upper)

    def reset(self, q=None) -> None:
        """Command ``q`` (default: the constructor's ``q0``) and forget the last solve."""
        self.q = self._q0.copy() if q is None else self._config(q)
        self.last_ik = None

    def __call__(
        self, target, noise: float = 0.0, rng: np.random.Generator | None = None
    ) -> np.ndarray:
        """Move toward ``target`` and report the measured end-effector position.

        Parameters
        ----------
        target : array_like, shape (3,)
            Desired EE position, metres. An unreachable one gives the closest reachable pose.
        noise : float
            Feedback error amplitude ``e`` of eq. 18, in [0, 1].
        rng : numpy.random.Generator, optional
            Source of the feedback error.

        Returns
        -------
        ndarray, shape (3,)
            ``fk(theta)`` with ``theta`` the perturbed feedback of ``theta_hat = ik(target)``.
        """
        self.last_ik = self.arm.ik(target, self.q)
        self.q = self.last_ik.q
        return self.arm.fk(perturb_feedback(self.q, noise, rng))


class ReachAwarePlant:
    """The closed loop of Fig. 2 that also works for starts far outside the arm's reach.

    The model works in pattern space: a start at a large DDR (eq. 20) asks for targets the
    arm cannot reach. While the target is beyond reach (the IK's closest pose stays farther
    than ``reach_tol`` from it), the loop is open: the target itself is fed back, with the
    eq. 18 error applied to the position as :func:`ngpca.sequence.identity_plant` does. Once
    the target is reachable, the loop closes through :class:`ArmPlant` (IK, eq. 18 on the
    joint feedback, FK, eq. 13).

    Parameters
    ----------
    arm : Arm
    q0 : array_like, shape (n,), optional
        Initial commanded configuration; default ``arm.home``.
    reach_tol : float
        Largest IK error, metres, at which a target counts as reachable.

    Attributes
    ----------
    arm_plant : ArmPlant
        The closed loop used inside the reach; its ``q`` follows the closest pose outside.
    outside_reach : bool
        Whether the last target was out of reach (False before the first call).
    reach_tol : float
    """

    def __init__(self, arm: Arm, q0=None, reach_tol: float = 1e-3) -> None:
        if not (np.isfinite(reach_tol) and reach_tol > 0):
            raise ValueError(f"reach_tol must be a positive distance in metres; got {reach_tol!r}")
        self.arm_plant = ArmPlant(arm, q0)
        self.reach_tol = float(reach_tol)
        self.outside_reach = False

    def __call__(
        self, target, noise: float = 0.0, rng: np.random.Generator | None = None
    ) -> np.ndarray:
        """Move toward ``target`` and report the measured position.

        Parameters
        ----------
        target : array_like, shape (3,)
            Desired position in pattern space, metres.
        noise : float
            Feedback error amplitude ``e`` of eq. 18, in [0, 1].
        rng : numpy.random.Generator, optional

        Returns
        -------
        ndarray, shape (3,)
            Out of reach ``target (1 + e (rand - 0.5))``; within reach what
            :class:`ArmPlant` measures.
        """
        plant = self.arm_plant
        closest = plant.arm.ik(target, plant.q)
        plant.q = closest.q  # warm start: the arm stretches toward a far target
        self.outside_reach = closest.error > self.reach_tol
        if self.outside_reach:
            return identity_plant(np.asarray(target, dtype=np.float64), noise, rng)
        return plant(target, noise, rng)
