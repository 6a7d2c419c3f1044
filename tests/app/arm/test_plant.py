"""The closed loop of Fig. 2 (app.arm.plant): IK, feedback noise of eq. 18, FK (eq. 13)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import array_shapes, arrays
from numpy.testing import assert_allclose
from scipy import stats

from app.arm.kinematics import Arm
from app.arm.plant import ArmPlant, perturb_feedback

ARM = Arm.load()
CENTRE = np.array([0.25, 0.0, 0.20])


def circle_path(n: int = 40) -> np.ndarray:
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    return CENTRE + 0.05 * np.stack([np.cos(t), np.zeros(n), np.sin(t)], axis=1)


# -- eq. 18 ----------------------------------------------------------------------------------


def test_relative_feedback_error_is_uniform_on_half_e():
    rng = np.random.default_rng(0)
    theta_hat = rng.uniform(0.2, 2.0, size=(5000, 7)) * rng.choice([-1, 1], size=(5000, 7))
    ratio = perturb_feedback(theta_hat, 0.1, rng) / theta_hat - 1.0
    assert ratio.min() >= -0.05 and ratio.max() < 0.05
    result = stats.kstest(ratio.ravel(), stats.uniform(loc=-0.05, scale=0.1).cdf)
    assert result.pvalue > 1e-3
    # each joint is perturbed independently
    assert abs(np.corrcoef(ratio[:, 0], ratio[:, 1])[0, 1]) < 0.05


def test_zero_error_returns_theta_hat_exactly():
    theta_hat = np.array([0.3, -1.2, 0.0, 2.0, -0.1, 1e-12, 3.0])
    out = perturb_feedback(theta_hat, 0.0, np.random.default_rng(1))
    assert np.array_equal(out, theta_hat) and out is not theta_hat
    assert np.array_equal(perturb_feedback(theta_hat, 0, None), theta_hat)


@pytest.mark.parametrize("e", [-0.01, 1.01, np.nan, np.inf, "0.1", None])
def test_error_amplitude_outside_zero_one_is_rejected(e):
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        perturb_feedback(np.ones(7), e, np.random.default_rng(0))


@settings(max_examples=40, deadline=None)
@given(
    theta_hat=arrays(np.float64, array_shapes(max_dims=3), elements=st.floats(-3.2, 3.2)),
    e=st.floats(0.0, 1.0),
    seed=st.integers(0, 2**32 - 1),
)
def test_perturbation_keeps_shape_and_bound(theta_hat, e, seed):
    out = perturb_feedback(theta_hat, e, np.random.default_rng(seed))
    assert out.shape == theta_hat.shape
    assert np.all(np.abs(out - theta_hat) <= e / 2 * np.abs(theta_hat) + 1e-15)


def test_perturbation_is_reproducible_from_the_generator():
    a = perturb_feedback(np.ones(7), 0.15, np.random.default_rng(42))
    b = perturb_feedback(np.ones(7), 0.15, np.random.default_rng(42))
    assert np.array_equal(a, b) and not np.array_equal(a, np.ones(7))


# -- the plant --------------------------------------------------------------------------------


def test_noiseless_plant_puts_the_tip_on_reachable_targets():
    plant = ArmPlant(ARM)
    assert plant.last_ik is None and np.array_equal(plant.q, ARM.home)
    for target in circle_path():
        measured = plant(target, 0.0, np.random.default_rng(0))
        assert measured.shape == (3,)
        assert np.linalg.norm(measured - target) <= 1e-4
        assert plant.last_ik.reached and np.array_equal(plant.q, plant.last_ik.q)


def test_plant_warm_starts_from_the_previous_command():
    plant = ArmPlant(ARM)
    plant(CENTRE + [0.0, 0.0, 0.03])
    q_before = plant.q.copy()
    plant(CENTRE + [0.0, 0.0, 0.031])
    assert np.abs(plant.q - q_before).max() < 0.02
    assert_allclose(plant.q, ARM.ik(CENTRE + [0.0, 0.0, 0.031], q_before).q)


def test_noise_perturbs_the_measurement_but_not_the_command():
    clean, noisy = ArmPlant(ARM), ArmPlant(ARM)
    rng = np.random.default_rng(5)
    offsets = []
    for target in circle_path():
        clean(target)
        measured = noisy(target, 0.1, rng)
        assert np.array_equal(noisy.q, clean.q)  # theta_hat is independent of the noise
        offsets.append(np.linalg.norm(measured - target))
    assert 1e-4 < np.mean(offsets) < 0.05  # visible, but at most a few centimetres


def test_noisy_plant_is_reproducible_with_a_seeded_generator():
    runs = []
    for _ in range(2):
        plant, rng = ArmPlant(ARM), np.random.default_rng(9)
        runs.append([plant(t, 0.15, rng) for t in circle_path(10)])
    assert_allclose(runs[0], runs[1], rtol=0, atol=0)


def test_reset_returns_to_the_start_and_forgets_the_solve():
    q0 = ARM.home + 0.1
    plant = ArmPlant(ARM, q0=q0)
    assert_allclose(plant.q, q0)
    plant(CENTRE + [0.04, 0.03, 0.0])
    plant.reset()
    assert_allclose(plant.q, q0) and plant.last_ik is None
    plant.reset(ARM.home)
    assert_allclose(plant.q, ARM.home)
    with pytest.raises(ValueError):
        plant.reset(np.zeros(3))


def test_unreachable_target_gives_a_finite_measurement():
    plant = ArmPlant(ARM)
    measured = plant([3.0, 0.0, 0.2], 0.1, np.random.default_rng(0))
    assert np.isfinite(measured).all() and not plant.last_ik.reached
    assert np.linalg.norm(measured - [3.0, 0.0, 0.2]) > 2.0
