"""The arm's kinematics learned by NGPCA (app.arm.learned_kinematics): one model, FK and IK."""

from __future__ import annotations

import numpy as np
import pytest

from app.arm.kinematics import Arm
from app.arm.learned_kinematics import (
    JOINT_BOX,
    fit_kinematics,
    joint_box,
    kinematics_errors,
    kinematics_patterns,
)

ARM = Arm.load()
TRAIN_STEPS = 30_000  # a tenth of the default: the 160-unit model trains in under 1 s


@pytest.fixture(scope="module")
def held_out() -> np.ndarray:
    """1000 configurations the models never saw (another seed than training), (1000, 7)."""
    return kinematics_patterns(ARM, 1000, np.random.default_rng(99))[:, : ARM.n_joints]


@pytest.fixture(scope="module")
def errors(held_out) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """FK and IK errors (metres) of models with 10 and 160 units."""
    return {m: kinematics_errors(fit_kinematics(ARM, n_units=m, n_iter=TRAIN_STEPS), ARM,
                                 held_out) for m in (10, 160)}


def test_patterns_are_configurations_in_the_box_and_their_positions():
    P = kinematics_patterns(ARM, 500, 3)
    q, x = P[:, :7], P[:, 7:]
    low, high = joint_box(ARM)
    assert P.shape == (500, 10)
    assert np.all(q >= low) and np.all(q <= high)
    assert np.all(low >= ARM.lower) and np.all(high <= ARM.upper)
    assert np.allclose(high - low, 2 * JOINT_BOX)  # the box fits inside the limits at home
    np.testing.assert_array_equal(x, ARM.fk(q))
    np.testing.assert_array_equal(P, kinematics_patterns(ARM, 500, 3))


def test_workspace_covers_the_shipped_demonstrations():
    """The box of joint angles puts the EE all over the demos' region (a 10 cm square,
    circle and figure eight in the plane x = 0.25 m about (0.25, 0, 0.2) m)."""
    x = kinematics_patterns(ARM, 20_000, 0)[:, 7:]
    lo, hi = np.percentile(x, 2, axis=0), np.percentile(x, 98, axis=0)
    assert np.all(lo < [0.24, -0.06, 0.14]) and np.all(hi > [0.26, 0.06, 0.26])


def test_learned_kinematics_is_trained_in_the_unit_cube_and_answers_in_si():
    learned = fit_kinematics(ARM, n_units=5, n_samples=2000, n_iter=3000)
    centers = learned.model.centers_
    assert np.all(centers > -0.01) and np.all(centers < 1.01)
    q = kinematics_patterns(ARM, 4, 5)[:, :7]
    assert learned.forward(q).shape == (4, 3) and learned.forward(q[0]).shape == (3,)
    np.testing.assert_allclose(learned.forward(q)[0], learned.forward(q[0]))
    x = ARM.fk(q)
    assert learned.inverse(x).shape == (4, 7) and learned.inverse(x[0]).shape == (7,)
    far = learned.inverse(np.array([[5.0, 5.0, 5.0]]))
    assert np.all(far >= ARM.lower) and np.all(far <= ARM.upper)  # clipped to the limits


def test_learned_kinematics_errors_are_a_small_fraction_of_the_workspace(errors):
    """160 units, 30 000 steps, held-out configurations. Measured (seeds 0-2, the default
    100 000 patterns and rho start 0.5): FK mean 2.3 mm, p95 4.5-4.9 mm; IK mean 1.8-1.9 mm,
    p95 3.2-3.3 mm. The EE moves over about
    0.2 m and lies on average 75 mm from its mean (the error of a constant guess); one
    linear model (one unit) gives 11 mm. The bounds, FK mean 3 mm / p95 6 mm and IK mean
    2.5 mm / p95 4.5 mm (1.5 % of the workspace, a third above the measurement), say that
    the local linear pieces follow the arm to a few millimetres in both directions."""
    fk, ik = errors[160]
    assert fk.mean() < 3e-3 and np.percentile(fk, 95) < 6e-3
    assert ik.mean() < 2.5e-3 and np.percentile(ik, 95) < 4.5e-3


def test_errors_fall_with_the_number_of_units(errors):
    """Local linear models on a 7-D manifold: the error scales like the squared unit size,
    ``m^(-2/7)``, so 16 times the units give about 2.2 times less once converged. Measured at
    30 000 steps (seeds 0-2): FK 3.3-3.4 -> 2.3 mm (0.67-0.69), IK 2.9-3.0 -> 1.8-1.9 mm
    (0.62-0.64); 300 000 steps reach about 0.42 and 0.40. The bounds leave room for the seed."""
    (fk10, ik10), (fk160, ik160) = errors[10], errors[160]
    assert fk160.mean() < 0.78 * fk10.mean()
    assert ik160.mean() < 0.72 * ik10.mean()


def test_inverse_is_a_solution_within_the_limits_not_the_training_pose(held_out):
    """The redundant arm has many IK solutions; the learned one puts the EE on the target
    without being the configuration the target was made from."""
    learned = fit_kinematics(ARM, n_units=20, n_iter=10_000)
    x = ARM.fk(held_out[:200])
    q = learned.inverse(x)
    assert np.all(q >= ARM.lower) and np.all(q <= ARM.upper)
    assert np.median(np.linalg.norm(ARM.fk(q) - x, axis=1)) < 5e-3
    assert np.median(np.abs(q - held_out[:200]).max(axis=1)) > 0.05


@pytest.mark.slow
def test_the_rank_floor_leaves_the_accuracy_as_it_was(errors, held_out):
    """The default rank floor (1e-4) leaves out the updates of less than a ten-thousandth of
    the winner's step; trained without it, the same 160 units are as accurate. One-sided:
    only a floor that costs accuracy is wrong.

    A single seed cannot show it: at these 30 000 steps the ratio of mean errors with and
    without the floor spreads over 0.96-1.06 (FK) and 0.95-1.12 (IK) across seeds 0-5 (an
    AMD EPYC, AVX2), both sides of 1 (on one host, seed 0 gave IK 1.889 against 1.998 mm,
    on another 1.89 against 1.87). The mean over seeds 0-2 narrows it to 1.01 (FK) and
    1.04 (IK); its spread over seed sets is about 0.04, so the bound 1.10 is more than two of
    those above the measurement. Even a floor of 0.5, the winner alone from the first step,
    costs only 1.04 / 1.07 at 30 000 steps: the bound catches a floor that breaks training
    (updates lost or misapplied), the bit-level contract is in ``tests/test_cutoff.py``."""
    with_floor = [errors[160]] + [
        kinematics_errors(fit_kinematics(ARM, n_units=160, n_iter=TRAIN_STEPS, seed=s),
                          ARM, held_out) for s in (1, 2)]
    without = [kinematics_errors(fit_kinematics(ARM, n_units=160, n_iter=TRAIN_STEPS,
                                                seed=s, rank_floor=0.0), ARM, held_out)
               for s in (0, 1, 2)]
    for part, name in ((0, "FK"), (1, "IK")):
        ratio = (np.mean([e[part].mean() for e in with_floor])
                 / np.mean([e[part].mean() for e in without]))
        assert ratio < 1.10, f"{name} error with the rank floor is {ratio:.3f} times that without"
