"""Trajectory similarity measures against independent truths: shifts, hand-computed areas and
brute-force recursions."""

from functools import cache

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ngpca.sequence.similarity import (
    discrete_frechet,
    dtw_distance,
    dtw_profile,
    resample_by_arc_length,
    swept_error_area,
)


def brute_dtw(A, B):
    """Every monotone alignment's total and pair count, by plain recursion (small inputs)."""

    @cache
    def best(i, j):
        d = float(np.linalg.norm(A[i] - B[j]))
        if i == 0 and j == 0:
            return d, 1
        options = []
        if i > 0 and j > 0:
            options.append(best(i - 1, j - 1))
        if i > 0:
            options.append(best(i - 1, j))
        if j > 0:
            options.append(best(i, j - 1))
        total, count = min(options, key=lambda o: o[0])
        return total + d, count + 1

    total, count = best(len(A) - 1, len(B) - 1)
    return total / count


def brute_frechet(A, B):
    @cache
    def c(i, j):
        d = float(np.linalg.norm(A[i] - B[j]))
        if i == 0 and j == 0:
            return d
        if i == 0:
            return max(c(0, j - 1), d)
        if j == 0:
            return max(c(i - 1, 0), d)
        return max(min(c(i - 1, j), c(i - 1, j - 1), c(i, j - 1)), d)

    return c(len(A) - 1, len(B) - 1)


def test_resampling_spaces_points_equally_and_keeps_the_ends():
    X = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 3.0]])  # length 4
    Y = resample_by_arc_length(X, 5)
    np.testing.assert_allclose(Y, [[0, 0], [1, 0], [1, 1], [1, 2], [1, 3]], atol=1e-12)


def test_a_shifted_copy_is_as_far_as_the_shift_by_every_measure_but_the_area():
    t = np.linspace(0, 1, 300)
    A = np.c_[t, np.sin(3 * t)]
    shift = np.array([0.0, 0.002])
    assert dtw_distance(A, A + shift) == pytest.approx(0.002, rel=1e-9)
    assert discrete_frechet(A, A + shift) == pytest.approx(0.002, rel=1e-9)
    assert dtw_distance(A, A) == 0.0 and swept_error_area(A, A) == 0.0


def test_parallel_segments_sweep_length_times_distance():
    a = np.c_[np.linspace(0, 0.3, 7), np.zeros(7)]
    b = np.c_[np.linspace(0, 0.3, 11), np.full(11, 0.01)]
    assert swept_error_area(a, b) == pytest.approx(0.3 * 0.01, rel=1e-9)
    # the same in 3-D, in a plane that is not a coordinate plane
    R = np.linalg.qr(np.random.default_rng(0).normal(size=(3, 3)))[0]
    a3, b3 = np.c_[a, np.zeros(7)] @ R.T, np.c_[b, np.zeros(11)] @ R.T
    assert swept_error_area(a3, b3) == pytest.approx(0.3 * 0.01, rel=1e-9)


def test_a_triangle_between_a_segment_and_a_corner():
    """From (0,0)-(1,0) against (0,0)-(0.5,1)-(1,0) resampled alike: the area between them
    is the triangle's, 0.5 (each quadrilateral lies inside it, and they tile it)."""
    a = np.array([[0.0, 0.0], [1.0, 0.0]])
    b = np.array([[0.0, 0.0], [0.5, 1.0], [1.0, 0.0]])
    assert swept_error_area(a, b, n=401) == pytest.approx(0.5, rel=0.02)


@settings(max_examples=30, deadline=None)
@given(st.integers(2, 7), st.integers(2, 7), st.integers(0, 10_000))
def test_dtw_and_frechet_match_brute_force(n, m, seed):
    rng = np.random.default_rng(seed)
    A, B = rng.normal(size=(n, 2)), rng.normal(size=(m, 2))
    assert dtw_distance(A, B, n=None) == pytest.approx(brute_dtw(A, B), rel=1e-12)
    assert discrete_frechet(A, B, n=None) == pytest.approx(brute_frechet(A, B), rel=1e-12)


def test_bad_curves_are_refused():
    with pytest.raises(ValueError, match="share one dimension"):
        dtw_distance(np.zeros((3, 2)), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="finite"):
        discrete_frechet(np.array([[0.0, np.nan]]), np.zeros((2, 2)))


def test_the_dtw_profile_of_a_shifted_copy_is_the_shift_everywhere():
    t = np.linspace(0, 1, 300)
    A = np.c_[t, np.sin(3 * t)]
    np.testing.assert_allclose(dtw_profile(A + [0.0, 0.002], A), 0.002, rtol=1e-9)
    assert np.all(dtw_profile(A, A) == 0.0)


def test_the_dtw_profile_finds_where_a_curve_leaves_the_other():
    """A straight line 10 cm long and the same line with a bump 5 mm high over its middle
    fifth: away from the bump the profile is within about half the spacing of the 200
    points each is resampled to (0.5 mm; the bump's extra length shifts its points along
    the line), and it reaches nearly the bump's height at its top."""
    x = np.linspace(0.0, 0.1, 1001)
    line = np.c_[x, np.zeros_like(x)]
    bump = np.c_[x, 0.005 * np.clip(1 - np.abs(x - 0.05) / 0.01, 0, None)]
    profile = dtw_profile(bump, line)
    where = np.linspace(0.0, 1.0, len(profile))
    assert profile[(where < 0.35) | (where > 0.65)].max() < 0.3e-3
    assert 0.004 < profile.max() <= 0.005 and abs(where[profile.argmax()] - 0.5) < 0.03
