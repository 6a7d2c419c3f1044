"""The arm's kinematics learned by NGPCA: one model, forward and inverse by the mask alone.

Hoffmann (2003), the paper's abstract and section 3: patterns ``p = (theta, x)`` of the
``n`` joint values and the end-effector position they give lie on an ``n``-dimensional
manifold of the ``(n + 3)``-dimensional pattern space (``x = f(theta)``, eq. 13; 7 in 10 for
the MiniARM). NGPCA approximates it with ``m`` local ``n``-dimensional hyper-ellipsoids
(eq. 1-7). Recall then completes whichever part of a pattern is missing (eq. 9-11, 15):
with ``theta`` known it gives the forward kinematics, with ``x`` known the inverse
kinematics, one of the many solutions of the redundant arm (the one nearest the winning
unit's centre along its null-space directions), without retraining.

Both parts are scaled into the unit cube before training, as Hoffmann did, so radians and
metres weigh alike in the potentials (eq. 2, 6, 8); the recalled parts are scaled back.

Choosing ``n_components`` (default: the number of joints ``n``): the MiniARM's patterns
have 7 degrees of freedom (the joints; the last one, the pen's roll about its own axis, does
not move the tip, yet it is still a direction of the data), so a unit's principal directions
must span a 7-dimensional tangent space or the completion cannot follow the joints. Measured
on 2000 held-out configurations (40 units, 60 000 steps; 20 000 patterns, rho from 2.0, the
defaults of then), mean FK / IK errors in mm:

=====  ====  ====  ====  ====  ====
q      3     5     6     7     8
=====  ====  ====  ====  ====  ====
FK     23.1  11.4  6.4   2.19  2.16
IK     14.4  6.2   4.0   1.83  1.81
=====  ====  ====  ====  ====  ====

``q = 7`` is the knee: an 8th component gains 1 % and costs a dimension of every unit.

Number of units (q = 7, 100 000 steps, the same old defaults;
:func:`app.experiments.sweeps.kinematics_sweep`): FK mean
10.9, 3.4, 2.1, 1.7 mm and IK mean 10.2, 3.0, 1.8, 1.4 mm for 1, 10, 40 and 160 units. Each
unit is a local linear model, so the error goes like the squared unit size, ``m^(-2/7)``
(about 1.5 times less per 4 times the units); 160 units need more steps to converge
(300 000 steps: FK 3.3, 2.1, 1.44 and IK 2.9, 1.8, 1.07 mm for 10, 40 and 160 units; with
the defaults below FK 3.27, 2.05, 1.37 and IK 2.89, 1.80, 1.09 mm).

Samples and schedule (:data:`KINEMATICS_DEFAULTS`; 300 000 steps, 160 units, seeds 0-2, the
same 2000 held-out configurations), FK mean / IK mean in mm:

==============================  ================  ================  =========
training patterns, rho start     FK                IK                time
==============================  ================  ================  =========
20 000, 2.0 (before)            1.43-1.46         1.06-1.35         5.7 s
100 000, 2.0                    1.33-1.34         1.02-1.07         6.2 s
100 000, 0.5 (the default)      1.37-1.38         1.09-1.18         3.9 s
100 000, 0.25                   1.37-1.40         1.09-1.21         3.6 s
==============================  ================  ================  =========

20 000 patterns are about 125 per unit of 160, too few for a unit's 10 x 10 covariance:
with them a smaller neighbourhood lets units fit their own few patterns (a rho start of 0.5
gave IK 4.6-7.8 mm). Five times the patterns cost 0.2 s to draw and no training time, and
then a rho start of 0.5 keeps the accuracy while the steps update far fewer units (the
exact cut-off updates about ``37 rho`` ranks). 10 and 40 units are as accurate as before
with them (FK 3.23-3.27 and 2.02-2.08 mm).

The rank floor (NGPCA's ``rank_floor``, a truncated neighbourhood): ranks whose weight
``exp(-r / rho)`` is at most it are not updated. The exact cut-off still updates a mean of 7.3
units a step (down to ``2^-54`` of the winner's weight); a unit's update costs 0.6-1.2 us, and
these steps move it by less than 1e-4 of the winner's step. Same seeds and configurations,
each row against the untruncated one in the same session (which took 4.2-4.3 s there):

==========  ================  ================  ===========
rank floor  FK                IK                time
==========  ================  ================  ===========
0           1.37-1.38         1.09-1.18         1
1e-6        1.34-1.38         1.10-1.21         0.68-0.74
1e-4        1.35-1.37         1.13-1.28         0.60-0.64
1e-3        1.36-1.41         1.15-1.20         0.58-0.61
==========  ================  ================  ===========

No floor can go below 0.55: training that updates the winner alone took 0.55 of the time,
the cost of ranking every unit and of the winner's update, which no floor changes. 1e-4
keeps the FK error 0.08 mm or more below the 1.45 mm target on every seed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.arm.kinematics import Arm
from ngpca import NGPCA

#: Half-width of the box of joint angles around ``home`` that training samples come from,
#: radians. 0.3 rad makes the end effector cover x 0.19-0.30 m, y +-0.11 m, z 0.11-0.31 m
#: (2nd-98th percentiles): the shipped demonstrations (a 10 cm square, circle and figure eight
#: about (0.25, 0, 0.20) m) with a margin.
JOINT_BOX = 0.3
#: NGPCA parameters of :func:`fit_kinematics` unless overridden; ``n_components`` defaults
#: to the arm's number of joints, the manifold's dimension (chosen by measurement, above).
#: 300 000 steps train 160 units to convergence; the rho schedule and the rank floor are
#: measured above.
KINEMATICS_DEFAULTS = {"n_iter": 300_000, "rho": (0.5, 0.01), "rank_floor": 1e-4}
#: Training patterns :func:`fit_kinematics` draws unless told (measured above).
KINEMATICS_SAMPLES = 100_000


def joint_box(arm: Arm, half_width: float = JOINT_BOX) -> tuple[np.ndarray, np.ndarray]:
    """The sampling box ``home +- half_width`` clipped to the joint limits; two (n,) arrays."""
    return (np.maximum(arm.home - half_width, arm.lower),
            np.minimum(arm.home + half_width, arm.upper))


def kinematics_patterns(arm: Arm, n: int, rng) -> np.ndarray:
    """Patterns ``(theta, x = fk(theta))`` from uniform configurations in :func:`joint_box`.

    Parameters
    ----------
    arm : Arm
    n : int
        Number of patterns.
    rng : numpy Generator or int

    Returns
    -------
    ndarray, shape (n, n_joints + 3)
        Radians, then metres.
    """
    rng = np.random.default_rng(rng)
    low, high = joint_box(arm)
    q = rng.uniform(low, high, size=(n, arm.n_joints))
    return np.hstack([q, arm.fk(q)])


@dataclass
class LearnedKinematics:
    """An NGPCA model of ``(theta, x)`` patterns with the scaling it was trained in.

    Attributes
    ----------
    model : NGPCA
        Fitted on scaled patterns ``u = (p - offset) / scale`` in the unit cube.
    offset, scale : ndarray, shape (n_joints + 3,)
        The per-dimension minimum and range of the training patterns.
    lower, upper : ndarray, shape (n_joints,)
        Joint limits; recalled angles are clipped to them, as the arm would be.
    """

    model: NGPCA
    offset: np.ndarray
    scale: np.ndarray
    lower: np.ndarray
    upper: np.ndarray

    @property
    def n_joints(self) -> int:
        """How many joint values a configuration has."""
        return len(self.lower)

    def _complete(self, values, given: slice, wanted: slice) -> np.ndarray:
        """Complete patterns from their ``given`` part (SI units); the ``wanted`` part.

        ``values`` is (k,) or (n, k); the scaled pattern goes through eq. 9-11, 15 with the
        mask of the given dimensions and comes back in SI units.
        """
        values = np.asarray(values, dtype=float)
        d = self.n_joints + 3
        p = np.zeros(values.shape[:-1] + (d,))
        p[..., given] = values
        known = np.zeros(d, dtype=bool)
        known[given] = True
        z, _ = self.model.complete_masked((p - self.offset) / self.scale, known)
        return (z * self.scale + self.offset)[..., wanted]

    def forward(self, q) -> np.ndarray:
        """Learned forward kinematics: ``x`` completed from ``theta`` (eq. 9-11, 15).

        Parameters
        ----------
        q : array_like, shape (n_joints,) or (n, n_joints)
            Radians.

        Returns
        -------
        ndarray, shape (3,) or (n, 3)
            Metres.
        """
        n = self.n_joints
        return self._complete(q, slice(0, n), slice(n, n + 3))

    def inverse(self, x) -> np.ndarray:
        """Learned inverse kinematics: ``theta`` completed from ``x`` (eq. 9-11, 15).

        Parameters
        ----------
        x : array_like, shape (3,) or (n, 3)
            Metres.

        Returns
        -------
        ndarray, shape (n_joints,) or (n, n_joints)
            Radians, clipped to the joint limits.
        """
        n = self.n_joints
        return np.clip(self._complete(x, slice(n, n + 3), slice(0, n)), self.lower, self.upper)


def fit_kinematics(arm: Arm, n_units: int = 40, n_samples: int = KINEMATICS_SAMPLES,
                   seed: int = 0, callback=None, **ngpca_params) -> LearnedKinematics:
    """Learn the arm's kinematics from random configurations (Hoffmann 2003).

    Parameters
    ----------
    arm : Arm
    n_units : int
        NGPCA units ``m``.
    n_samples : int
        Training patterns from :func:`kinematics_patterns`.
    seed : int
        Seeds the samples and the training.
    callback : callable, optional
        Passed to :meth:`NGPCA.fit` (``callback(step, model)``).
    **ngpca_params
        :class:`NGPCA` parameters; unset ones come from :data:`KINEMATICS_DEFAULTS`, and
        ``n_components`` is ``arm.n_joints`` unless given.

    Returns
    -------
    LearnedKinematics
    """
    U, offset, scale = training_patterns(arm, n_samples, seed)
    params = {"n_components": arm.n_joints, **KINEMATICS_DEFAULTS, "n_units": n_units,
              "seed": seed, **ngpca_params}
    model = NGPCA(**params).fit(U, callback=callback)
    return LearnedKinematics(model, offset, scale, arm.lower.copy(), arm.upper.copy())


def training_patterns(arm: Arm, n_samples: int = KINEMATICS_SAMPLES, seed: int = 0
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """What :func:`fit_kinematics` trains on: :func:`kinematics_patterns` of ``seed``, scaled
    into the unit cube.

    Returns
    -------
    U : ndarray, shape (n_samples, n_joints + 3)
        ``(p - offset) / scale``.
    offset, scale : ndarray, shape (n_joints + 3,)
    """
    P = kinematics_patterns(arm, n_samples, np.random.default_rng([seed, 0]))
    offset = P.min(axis=0)
    spread = P.max(axis=0) - offset
    scale = np.where(spread > 0, spread, 1.0)  # a joint held by equal limits does not vary
    return (P - offset) / scale, offset, scale


def kinematics_errors(learned: LearnedKinematics, arm: Arm, q) -> tuple[np.ndarray, np.ndarray]:
    """Position errors of the learned kinematics on configurations ``q``.

    Parameters
    ----------
    learned : LearnedKinematics
    arm : Arm
    q : array_like, shape (n, n_joints)
        Held-out configurations, radians.

    Returns
    -------
    fk_error : ndarray, shape (n,)
        ``|learned.forward(q) - arm.fk(q)|``, metres.
    ik_error : ndarray, shape (n,)
        ``|arm.fk(learned.inverse(x)) - x|`` with ``x = arm.fk(q)``, metres.
    """
    x = arm.fk(q)
    fk_error = np.linalg.norm(learned.forward(q) - x, axis=1)
    ik_error = np.linalg.norm(arm.fk(learned.inverse(x)) - x, axis=1)
    return fk_error, ik_error
