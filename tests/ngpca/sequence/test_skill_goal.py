"""Where a skill's goal lies: a demonstration's end fitted with the variance of an
ordinary least-squares line (the textbook formula, not the code's), and a noisy planar
motion's goal in its plane."""

import numpy as np
import pytest

from ngpca.sequence.skill import demonstration_end, fit_skill
from tests.helpers.skills import GOAL, demonstrations

SIGMA = 0.002


def intercept_variance(k: int) -> float:
    """The variance, per coordinate, of a least-squares line through k equally spaced
    samples with independent noise of ``SIGMA``, evaluated at the last sample."""
    s = np.arange(k)
    return SIGMA**2 * (1.0 / k + (s[-1] - s.mean()) ** 2 / ((s - s.mean()) ** 2).sum())


@pytest.mark.parametrize("noisy, k", [(False, 20), (True, 40)])
def test_a_noisy_end_is_found_with_the_variance_of_a_least_squares_line(noisy, k):
    rng = np.random.default_rng(0)
    n = 1000
    line = np.c_[np.linspace(0.1, 0.0, n), np.linspace(-0.05, 0.02, n)]
    errors = np.array([demonstration_end(line + rng.normal(0.0, SIGMA, line.shape), noisy)
                       - line[-1] for _ in range(2000)])
    assert np.abs(errors.mean(axis=0)).max() < 4 * np.sqrt(intercept_variance(k) / 2000)
    # the sample variance of 2000 draws lies within 10 % of the true one (6 standard errors)
    np.testing.assert_allclose(errors.var(axis=0), intercept_variance(k), rtol=0.1)


def tilted(X: np.ndarray) -> np.ndarray:
    """2-D points (n, 2) in a plane through the origin tilted by 35 degrees about x."""
    c, s = np.cos(np.deg2rad(35.0)), np.sin(np.deg2rad(35.0))
    return np.c_[X[:, 0], c * X[:, 1], s * X[:, 1]]


def test_a_noisy_planar_motions_goal_lies_in_its_plane():
    """The ends' noise off the plane is not the goal's: with 2 mm of noise, the mean of 7
    ends lies about 0.3 mm off the plane (0.86 mm per end / sqrt(7))."""
    normal = np.cross(tilted(np.eye(2))[0], tilted(np.eye(2))[1])
    goal = tilted(GOAL[None])[0]
    for seed in range(5):
        demos, times = demonstrations(seed=seed, samples=1000)
        rng = np.random.default_rng(100 + seed)
        noisy = [tilted(X) + rng.normal(0.0, SIGMA, (len(X), 3)) for X in demos]
        skill = fit_skill(noisy, times)
        assert abs((skill.goal - goal) @ normal) < 1e-4
        assert np.linalg.norm(skill.goal - goal) < 1e-3
