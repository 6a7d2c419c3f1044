"""Demonstration preprocessing against planted trajectories and brute force."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from ngpca.datasets import make_demonstration
from ngpca.preprocess import Preprocessing, extent, prepare, resample, smooth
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
    steps = np.linalg.norm(np.diff(Y, axis=0), axis=1)
    assert np.all(steps <= 0.05 + 1e-12) and np.median(steps) > 0.049
    assert distance_to_path(Y, X).max() < 1e-12


def test_smoothing_brings_a_noisy_demonstration_close_to_the_planted_path():
    t, X, clean = make_demonstration("circle", noise=0.002, seed=4)
    raw_error = np.linalg.norm(X - clean, axis=1).mean()
    smooth_error = np.linalg.norm(smooth(X, 4.0) - clean, axis=1).mean()
    assert smooth_error < raw_error / 3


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
