"""Demonstration preprocessing against planted trajectories and brute force."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.ndimage import gaussian_filter1d

from ngpca.datasets import make_demonstration, true_path
from ngpca.preprocess import (
    END_WIDENING,
    NOISE_SPACING,
    Preprocessing,
    extent,
    prepare,
    resample,
    sample_noise,
    smooth,
    smooth_twiced,
    smoothing_gain,
)
from ngpca.sequence import distance_to_path


@settings(max_examples=40, deadline=None)
@given(X=arrays(np.float64, st.tuples(st.integers(1, 40), st.integers(1, 3)),
                elements=st.floats(-5, 5, allow_nan=False)))
def test_extent_is_the_largest_pairwise_distance(X):
    brute = np.sqrt(((X[:, None] - X[None]) ** 2).sum(-1).max())
    assert extent(X) == pytest.approx(brute, rel=1e-9, abs=1e-9)


@settings(max_examples=40, deadline=None)
@given(U=arrays(np.float64, st.tuples(st.integers(3, 60), st.just(2)),
                elements=st.floats(-5, 5, allow_nan=False)), seed=st.integers(0, 1000))
def test_extent_of_a_planar_path_in_space_is_the_largest_pairwise_distance(U, seed):
    basis = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 2)))[0]
    X = U @ basis.T + [0.25, 0.0, 0.2]
    brute = np.sqrt(((X[:, None] - X[None]) ** 2).sum(-1).max())
    assert extent(X) == pytest.approx(brute, rel=1e-9, abs=1e-9)


def test_resampled_points_are_evenly_spaced_on_the_path():
    a = np.linspace(0, 1.5 * np.pi, 50) ** 1.5  # uneven speed along an arc
    X = np.c_[np.cos(a), np.sin(a)]
    Y = resample(X, 0.05)
    length = np.linalg.norm(np.diff(X, axis=0), axis=1).sum()
    steps = np.linalg.norm(np.diff(Y, axis=0), axis=1)
    n = round(length / 0.05)  # a whole number of steps: both ends kept
    assert len(Y) == n + 1 and abs(length / n - 0.05) <= 0.05 / (2 * n)
    assert np.all(steps <= length / n + 1e-12) and np.median(steps) > 0.98 * length / n
    assert distance_to_path(Y, X).max() < 1e-12
    np.testing.assert_allclose(Y[[0, -1]], X[[0, -1]], atol=1e-12)


def test_smoothing_brings_a_noisy_demonstration_close_to_the_planted_path():
    t, X, clean = make_demonstration("circle", noise=0.002, seed=4)
    raw_error = np.linalg.norm(X - clean, axis=1).mean()
    smooth_error = np.linalg.norm(smooth(X, 4.0) - clean, axis=1).mean()
    assert smooth_error < raw_error / 3


@settings(max_examples=40, deadline=None)
@given(X=arrays(np.float64, st.tuples(st.integers(3, 80), st.integers(1, 3)),
                elements=st.floats(-1, 1, allow_nan=False)),
       sigma=st.floats(0.3, 6.0))
def test_smoothing_is_the_gaussian_filter_inside_and_a_weighted_line_fit_at_the_ends(X, sigma):
    Y = smooth(X, sigma)
    head = int(np.ceil(4 * sigma))
    inside = slice(head, len(X) - head)
    np.testing.assert_allclose(Y[inside], gaussian_filter1d(X, sigma, axis=0)[inside],
                               atol=1e-12)
    np.testing.assert_allclose(smooth(X[::-1], sigma)[::-1], Y, atol=1e-12)  # either end
    for i in {0, 1, head - 1} & set(range(min(head, len(X) - head))):  # the first end
        width = sigma * (1 + (END_WIDENING - 1) * (1 - i / (4 * sigma)))  # at the head
        u = np.arange(len(X)) - i
        near = np.abs(u) <= np.floor(4 * width + 0.5)
        weights = np.exp(-0.5 * (u[near] / width) ** 2)
        for k in range(X.shape[1]):  # numpy's weighted least-squares line, at u = 0
            if np.ptp(u[near]) > 0 and weights[u[near] != 0].max() > 1e-4:
                slope, at_i = np.polyfit(u[near], X[near, k], 1, w=np.sqrt(weights))
                assert Y[i, k] == pytest.approx(at_i, abs=1e-9)


def test_smoothing_keeps_a_straight_path_and_a_standing_one_exactly_to_its_ends():
    t = np.linspace(0.0, 1.0, 60)[:, None]
    line = [0.25, 0.0, 0.2] + t * [0.1, -0.05, 0.02]
    np.testing.assert_allclose(smooth(line, 4.0), line, atol=1e-15)
    # padding with the last sample (the Gaussian filter's "nearest") pulls the ends inwards
    assert np.abs(gaussian_filter1d(line, 4.0, axis=0, mode="nearest") - line).max() > 1e-3
    standing = np.tile([0.25, 0.0, 0.2], (30, 1))
    assert (smooth(standing, 4.0) == standing).all()


def test_an_open_paths_smoothed_ends_lie_closer_to_the_planted_path():
    # 40 noisy arcs at 4 mm: with the last sample padded, the ends of about half lie more
    # than 4 mm off the planted path (one noisy sample weighs about half the end point)
    path = true_path("arc")
    off = []
    for seed in range(40):
        _, X, _ = make_demonstration("arc", n_samples=300, noise=0.004, seed=500 + seed)
        ends = np.r_[0:8, len(X) - 8 : len(X)]
        off.append([distance_to_path(Y[ends], path).max() for Y in (
            smooth(X, 4.0), gaussian_filter1d(X, 4.0, axis=0, mode="nearest"))])
    widened, padded = np.array(off).T
    assert np.median(widened) < 0.75 * np.median(padded)
    assert np.mean(widened > 0.004) < 0.2 < np.mean(padded > 0.004)


def test_prepare_default_spacing_follows_the_extent_and_raw_keeps_samples():
    t, X, clean = make_demonstration("square", seed=0)
    Y, spacing = prepare(X)
    assert spacing == pytest.approx(extent(smooth(X, 4.0)) / 30)
    raw, raw_spacing = prepare(X, None)
    np.testing.assert_array_equal(raw, X)
    assert raw_spacing == pytest.approx(np.median(np.linalg.norm(np.diff(X, axis=0), axis=1)))


@pytest.mark.parametrize("kwargs, message", [
    ({"smoothing": -1}, "smoothing"), ({"spacing": 0.0}, "spacing"),
    ({"points_per_extent": 1}, "points_per_extent"),
])
def test_bad_settings_are_rejected(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Preprocessing(**kwargs)


def test_a_path_that_does_not_move_is_rejected():
    with pytest.raises(ValueError, match="does not move"):
        prepare(np.ones((20, 3)))
    with pytest.raises(ValueError, match="at least two steps"):
        prepare(np.c_[np.linspace(0, 1e-4, 20), np.zeros((20, 2))], Preprocessing(spacing=0.01))


@pytest.mark.parametrize("sigma", [3.0, 6.0])
def test_twicing_shrinks_a_circle_by_the_square_of_what_the_smoothing_does(sigma):
    # round a circle sampled a radians apart the Gaussian scales the radius by
    # g = exp(-(sigma a)^2 / 2) (its characteristic function); twicing by 2 g - g^2
    step = 2 * np.pi / 100
    angle = np.arange(1000) * step
    circle = np.c_[np.cos(angle), np.sin(angle)]
    inside = slice(200, 800)  # away from the ends' local line fits
    g = np.exp(-0.5 * (sigma * step) ** 2)
    plain = np.linalg.norm(smooth(circle, sigma)[inside], axis=1)
    twiced = np.linalg.norm(smooth_twiced(circle, sigma)[inside], axis=1)
    np.testing.assert_allclose(plain, g, rtol=1e-4)
    np.testing.assert_allclose(twiced, 2 * g - g * g, rtol=1e-4)


def test_twicing_keeps_1_44_times_the_noise_variance():
    # the kernel 2 G - G*G: sum of squares 0.7206 / (sigma sqrt(pi)) against G's 0.5 / ...
    noise = np.random.default_rng(7).normal(size=(400_000, 1))
    inside = slice(1000, -1000)
    ratio = smooth_twiced(noise, 4.0)[inside].var() / smooth(noise, 4.0)[inside].var()
    assert ratio == pytest.approx((2 - 4 / np.sqrt(6) + 1 / (2 * np.sqrt(2))) / 0.5, rel=0.02)


@pytest.mark.parametrize("shape", ["circle", "figure_eight", "arc"])
@pytest.mark.parametrize("noise", [0.001, 0.004])
def test_the_sample_noise_is_the_planted_hand_noise(shape, noise):
    t, X, clean = make_demonstration(shape, n_samples=1000, size=0.06, noise=noise, seed=3)
    assert sample_noise(X) == pytest.approx(noise, rel=0.1)
    assert sample_noise(clean) < 0.02 * noise


@pytest.mark.parametrize("sigma", [2.0, 5.6])
@pytest.mark.parametrize("twicing", [False, True])
def test_the_smoothing_gain_is_what_the_smoothing_leaves_of_white_noise(sigma, twicing):
    noise = np.random.default_rng(11).normal(size=(400_000, 1))
    smoothed = (smooth_twiced if twicing else smooth)(noise, sigma)[1000:-1000]
    assert smoothing_gain(sigma, twicing) == pytest.approx(smoothed.std(), rel=0.01)
    assert smoothing_gain(0.0) == 1.0


def test_a_noisy_small_path_is_resampled_at_a_spacing_above_its_noise():
    # a 6 cm circle at 4 mm: 1/30 of its extent is 2 mm, about twice the smoothed noise
    t, X, clean = make_demonstration("circle", size=0.06, noise=0.004, seed=5)
    Y, spacing = prepare(X)
    assert spacing == pytest.approx(NOISE_SPACING * 0.004 * smoothing_gain(4.0), rel=0.1)
    assert spacing > 1.4 * extent(smooth(X, 4.0)) / 30
    # the same circle drawn cleanly keeps its 1/30
    assert prepare(clean)[1] == pytest.approx(extent(smooth(clean, 4.0)) / 30)
