"""The smoothing of a skill's demonstrations (:func:`ngpca.sequence.skill.denoised`) against
the width that is best in hindsight, found with the clean path it never sees."""

import numpy as np
import pytest

from ngpca.preprocess import smooth
from ngpca.sequence.skill import denoised

#: A skill's spacing for these paths: a hundredth of their size.
SPACING = 1.5e-3


def planted(name: str, n: int) -> np.ndarray:
    """A clean path (n, D), about 0.1-0.2 m across."""
    s = np.linspace(0.0, 1.0, n)
    if name == "arc":
        return np.column_stack([0.1 * np.cos(2 * s), 0.1 * np.sin(2 * s)])
    if name == "corner":  # a right angle, and a ripple along its second leg
        return np.column_stack([0.2 * np.minimum(s, 0.5),
                                0.2 * np.maximum(s - 0.5, 0.0) + 0.002 * np.sin(40 * s)])
    if name == "zigzag":
        return np.column_stack([0.1 * s, 0.02 * np.abs((6 * s) % 2 - 1), 0.03 * s**2])
    return np.column_stack([0.1 * s * np.cos(12 * s), 0.1 * s * np.sin(12 * s)])  # spiral


def squared_error(Y: np.ndarray, clean: np.ndarray) -> float:
    return float(np.mean(np.sum((Y - clean) ** 2, axis=1)))


@pytest.mark.parametrize("name", ["arc", "corner", "zigzag", "spiral"])
@pytest.mark.parametrize("n", [300, 1000])
@pytest.mark.parametrize("sigma", [5e-4, 2e-3])
def test_the_chosen_width_is_near_the_best_in_hindsight(name, n, sigma):
    """Within 1.5 times the least squared error of any width (measured over 5 seeds: at most
    1.20 times), and far below the noise. Smoothing to a fixed share of noise, as before,
    took the widest width allowed and rounded corners (LASA in 3-D: 0.76 mm from the clean
    demonstrations against 0.39)."""
    clean = planted(name, n)
    for seed in range(5):
        X = clean + np.random.default_rng(seed).normal(0.0, sigma, clean.shape)
        best = min(squared_error(smooth(X, w), clean) for w in np.geomspace(0.25, n / 5, 80))
        error = squared_error(denoised(X, SPACING), clean)
        assert error <= 1.5 * best
        assert error <= 0.3 * squared_error(X, clean)


@pytest.mark.parametrize("name", ["arc", "corner", "zigzag", "spiral"])
def test_a_clean_path_is_left_as_it_is(name):
    clean = planted(name, 1000)
    assert np.array_equal(denoised(clean, SPACING), clean)
    faint = clean + np.random.default_rng(0).normal(0.0, 0.02 * SPACING, clean.shape)
    assert np.array_equal(denoised(faint, SPACING), faint)
