"""A learned motion as a joint trajectory for a robot driver (``reproduce --through-arm``).

The motion is played through the arm's closed loop as the studio plays it (Fig. 2, see
:mod:`app.studio.player`): each step the model completes the next point (eq. 15, 16-17 or
21), the arm is commanded there through inverse kinematics within the joint limits
(:class:`~app.arm.plant.ReachAwarePlant`), and the joint feedback, perturbed by eq. 18, goes back
through forward kinematics (eq. 13) as the next input. What is recorded is the command
``theta_hat``, the joint values a driver sends to the robot, with its forward kinematics.

A real arm cannot follow a motion out of its reach, so a step whose target lies out of reach
(the studio would run the loop open there) ends the reproduction with an error, as does a
joint jump larger than the IK's per-iteration step limit.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from app.arm.kinematics import MAX_JOINT_STEP, Arm
from app.arm.plant import ReachAwarePlant
from ngpca.files import atomic_write_bytes
from ngpca.messages import number
from ngpca.sequence import SUPPORT, Reproducer, SequenceModel


def reproduce_through_arm(model: SequenceModel, arm: Arm, x0, n_steps: int, reverse: bool = False,
                          noise: float = 0.0, rng=None, support: float | None = SUPPORT,
                          motion: int | str | None = None, offset=None):
    """Reproduce a motion through the arm and record the commanded joint values.

    Parameters
    ----------
    model : SequenceModel
        A sequence model of 3-D points (:func:`ngpca.sequence.fit_sequence`).
    arm : Arm
        The arm that plays the motion.
    x0 : array-like, shape (3,)
        Start point, metres; the arm starts at its closest pose to it (IK from ``home``).
    n_steps : int
        Reproduction steps.
    reverse : bool
        Reproduce backwards (eq. 21).
    noise : float
        Feedback error amplitude ``e`` of eq. 18 on the joint angles, in [0, 1].
    rng : numpy Generator or int, optional
        Source of the feedback error.
    support : float or None
        :class:`~ngpca.sequence.Reproducer`'s (None: the paper's completion everywhere).
    motion : int, str or None
        :class:`~ngpca.sequence.Reproducer`'s: the motion played (None: the one that best
        explains ``x0``; ``"any"``: all units).
    offset : array-like, shape (3,), optional
        ``P_d`` (eq. 13): the motion played moved by this translation, metres.

    Returns
    -------
    t : ndarray, shape (n_steps + 1,)
        Seconds in real time: each step moves at the speed the demonstration had there
        (:meth:`ngpca.sequence.Reproducer.duration`).
    X : ndarray, shape (n_steps + 1, 3)
        Forward kinematics of ``Q``, metres.
    Q : ndarray, shape (n_steps + 1, arm.n_joints)
        The commanded joint values, within the joint limits: the start pose, then one row
        per step.

    Raises
    ------
    ValueError
        If an argument is invalid, the start or a step's target is out of the arm's reach
        (the message names the first such point), or a step would move a joint by more than
        the IK's step limit.
    """
    if isinstance(n_steps, bool) or not isinstance(n_steps, int | np.integer) or n_steps < 0:
        raise ValueError(f"n_steps must be a non-negative integer; got {n_steps!r}")
    if not (isinstance(noise, int | float) and 0.0 <= noise <= 1.0):
        raise ValueError(f"noise e must be a number in [0, 1] (eq. 18); got {noise!r}")
    rng = np.random.default_rng(rng)
    reproducer = Reproducer(model, x0, reverse, support=support, motion=motion, offset=offset)
    plant = ReachAwarePlant(arm)
    start = reproducer.recent[-1] + reproducer.offset
    closest = arm.ik(start, arm.home, tol=plant.reach_tol)
    if closest.error > plant.reach_tol:
        raise _out_of_reach("the start point", start, closest.position)
    plant.arm_plant.reset(closest.q)
    Q = np.empty((n_steps + 1, arm.n_joints))
    t = np.zeros(n_steps + 1)
    Q[0] = plant.arm_plant.q
    for i in range(1, n_steps + 1):
        target, winner = reproducer.predict()
        t[i] = t[i - 1] + reproducer.duration(winner)
        measured = plant(target, noise, rng)
        if plant.outside_reach:
            raise _out_of_reach(f"step {i}'s target", target, arm.fk(plant.arm_plant.q))
        Q[i] = plant.arm_plant.q
        jump = float(np.abs(Q[i] - Q[i - 1]).max())
        if jump > MAX_JOINT_STEP:
            raise ValueError(f"step {i} moves a joint by {jump:.3f} rad, more than the IK's "
                             f"step limit of {MAX_JOINT_STEP} rad")
        reproducer.observe(measured)
    return t, arm.fk(Q), Q


def _out_of_reach(what: str, point: np.ndarray, closest: np.ndarray) -> ValueError:
    """The error for a point (3,) the arm cannot reach; ``closest`` is its nearest pose's tip."""
    x, y, z = point
    gap = float(np.linalg.norm(closest - point))
    return ValueError(f"{what} ({number(x)}, {number(y)}, {number(z)}) m is out of the arm's "
                      f"reach: the closest pose is {number(gap * 1000, 1)} mm away")


def joint_trajectory_csv(t, X, Q, joint_names: Sequence[str]) -> str:
    """CSV text ``t,x,y,z,<joint names>``: seconds, metres and radians, one row per step.

    Parameters
    ----------
    t : array-like, shape (n,)
    X : array-like, shape (n, 3)
    Q : array-like, shape (n, len(joint_names))
    joint_names : sequence of str
    """
    t = np.asarray(t, dtype=float).reshape(-1)
    X, Q = np.asarray(X, dtype=float), np.asarray(Q, dtype=float)
    if X.shape != (len(t), 3) or Q.shape != (len(t), len(joint_names)):
        raise ValueError(f"need t (n,), X (n, 3) and Q (n, {len(joint_names)}); got "
                         f"{t.shape}, {X.shape} and {Q.shape}")
    rows = np.column_stack([t, X, Q])
    header = ",".join(["t", "x", "y", "z", *joint_names])
    return header + "\n" + "\n".join(",".join(f"{v:.10g}" for v in row) for row in rows) + "\n"


def save_joint_trajectory(path, t, X, Q, joint_names: Sequence[str]) -> None:
    """Write :func:`joint_trajectory_csv` to ``path`` atomically."""
    atomic_write_bytes(path, joint_trajectory_csv(t, X, Q, joint_names).encode())
