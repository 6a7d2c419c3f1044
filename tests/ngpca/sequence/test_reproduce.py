"""Sequence reproduction on the shipped noisy demonstrations, checked against the planted
(noiseless) shapes they were drawn from: the goals of the paper's sections 5.1, 5.3, 5.4."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from app.resources import sample_path
from ngpca.datasets import SHAPES, true_path
from ngpca.io import load_demo
from ngpca.sequence import (
    SequenceSettings,
    ddr,
    distance_to_path,
    fit_sequence,
    next_point,
    pairs,
    rollout,
    start_at_ddr,
    step_constraint,
    steps_to_reach,
    windows,
)

DIRECTIONS = np.random.default_rng(2024).normal(size=(6, 3))


@pytest.fixture(scope="module", params=SHAPES)
def learned(request):
    shape = request.param
    _, X = load_demo(sample_path(shape))
    return shape, fit_sequence(X), true_path(shape)


def path_phase(points, path, reach=8):
    """Where each point lies along the closed path, in laps, followed point to point: the
    nearest path point within ``1 / reach`` of a lap of the last one (at a crossing the
    nearest point of all may lie on the other branch, half a lap on)."""
    n = len(path)
    index = int(np.argmin(((path - points[0]) ** 2).sum(-1)))
    phase = [float(index)]
    window = np.arange(-(n // reach), n // reach + 1)
    for point in points[1:]:
        candidates = (index + window) % n
        step = window[np.argmin(((path[candidates] - point) ** 2).sum(-1))]
        index = (index + step) % n
        phase.append(phase[-1] + step)
    return np.array(phase) / n


def coverage(trajectory, path, tolerance=0.005):
    """Fraction of the path that the trajectory passes within ``tolerance`` of."""
    return float((distance_to_path(path[::20], trajectory) < tolerance).mean())


@pytest.mark.parametrize("reverse", [False, True])
def test_reproduction_goes_round_the_whole_path_again_and_again(learned, reverse):
    shape, model, path = learned
    result = rollout(model, path[0], 600, reverse=reverse)
    assert distance_to_path(result.positions, path).max() < 0.004, shape
    for part in (result.positions[100:350], result.positions[350:600]):
        assert coverage(part, path) > 0.97, shape
    laps = path_phase(result.positions, path)
    assert abs(laps[-1] - laps[0]) > 3, shape
    demo_direction = np.sign(np.diff(path_phase(load_demo(sample_path(shape))[1], path))
                             .sum())
    assert np.sign(laps[-1] - laps[0]) == (-demo_direction if reverse else demo_direction)


@pytest.mark.parametrize("ratio", [2, 10, 100, 1000])
def test_far_starts_reach_the_path_within_1_mm_and_follow_it(learned, ratio):
    shape, model, path = learned
    for direction in DIRECTIONS:
        start = start_at_ddr(path, ratio, direction)
        result = rollout(model, start, 300)
        n = steps_to_reach(result.positions, path, threshold=1e-3)
        assert n is not None, (shape, ratio, direction)
        assert n < 120, (shape, ratio, n)
        after = result.positions[n + 10 :]
        assert distance_to_path(after, path).max() < 0.004, (shape, ratio)
        assert coverage(after, path) > 0.97, (shape, ratio)


def test_the_papers_far_starts_take_more_steps_the_farther_they_start(learned):
    """Table 2's trend with the paper's completion everywhere (``support=None``): steps
    grow with log(DDR) (the paper: 13, 18, 24, 36)."""
    _, model, path = learned
    mean_steps = []
    for ratio in (2, 1000):
        steps = [steps_to_reach(rollout(model, start_at_ddr(path, ratio, d), 300,
                                        support=None).positions, path)
                 for d in DIRECTIONS]
        mean_steps.append(np.mean(steps))
    assert mean_steps[1] > mean_steps[0] + 5


def test_far_starts_pulled_to_the_support_come_back_as_quickly_from_any_distance(learned):
    """With the default support a point beyond the winner's contour is completed from the
    contour, so from DDR 1000 (a thousand extents away) the path is reached about as soon
    as from DDR 2; the paper's completion takes five or more steps longer (above)."""
    _, model, path = learned
    for direction in DIRECTIONS:
        near, far = (steps_to_reach(rollout(model, start_at_ddr(path, ratio, direction),
                                            300).positions, path) for ratio in (2, 1000))
        assert far is not None and near is not None
        assert far <= near + 2 and far <= 6, (direction, near, far)


def test_reproduction_keeps_going_round_under_feedback_noise(learned):
    shape, model, path = learned
    result = rollout(model, path[0], 600, noise=0.05, rng=1)
    assert np.median(distance_to_path(result.positions, path)) < 0.006, shape
    assert coverage(result.positions[200:], path, tolerance=0.01) > 0.9, shape


def test_raw_pairs_of_a_noisy_demonstration_stand_still():
    """The paper's raw path on data with noise near the sample step: the completion has a
    fixed point inside a unit (why preprocessing is on by default)."""
    _, X = load_demo(sample_path("square"))
    path = true_path("square")
    model = fit_sequence(X, SequenceSettings.paper(), n_units=20)
    result = rollout(model, path[0], 400)
    assert coverage(result.positions, path) < 0.5


# -- building blocks --------------------------------------------------------------------
@settings(max_examples=30, deadline=None)
@given(n=st.integers(4, 40), D=st.integers(1, 4), window=st.integers(2, 4))
def test_windows_stack_consecutive_points(n, D, window):
    X = np.arange(n * D, dtype=float).reshape(n, D)
    P = windows(X, window)
    assert P.shape == (n - window + 1, window * D)
    for k in range(window):
        np.testing.assert_array_equal(P[:, k * D : (k + 1) * D], X[k : k + len(P)])


def test_pairs_are_eq_14():
    X = np.arange(12.0).reshape(4, 3)
    np.testing.assert_array_equal(pairs(X)[1], [3, 4, 5, 6, 7, 8])
    with pytest.raises(ValueError, match="at least 2"):
        pairs(X[:1])


def test_step_constraints_are_eq_17_and_21():
    known, M = step_constraint(6, 3)
    np.testing.assert_array_equal(M, np.r_[np.zeros((3, 3)), np.eye(3)])
    np.testing.assert_array_equal(known, [1, 1, 1, 0, 0, 0])
    known, M = step_constraint(6, 3, reverse=True)
    np.testing.assert_array_equal(M, np.r_[np.eye(3), np.zeros((3, 3))])


def test_ddr_and_start_points_agree():
    path = true_path("square")
    assert ddr(path.mean(0), path) == pytest.approx(0.0)
    for ratio in (0.5, 2, 1000):
        assert ddr(start_at_ddr(path, ratio, [1, 2, 3]), path) == pytest.approx(ratio)
    with pytest.raises(ValueError, match="direction"):
        start_at_ddr(path, 2, [0, 0, 0])


def test_distance_to_path_matches_a_dense_sampling():
    rng = np.random.default_rng(3)
    path = rng.normal(size=(8, 3))
    dense = np.concatenate([a + np.linspace(0, 1, 2001)[:, None] * (b - a)
                            for a, b in zip(path[:-1], path[1:], strict=True)])
    points = rng.normal(size=(50, 3))
    brute = np.sqrt(((points[:, None] - dense[None]) ** 2).sum(-1)).min(1)
    np.testing.assert_allclose(distance_to_path(points, path), brute, atol=2e-3)
    assert np.all(distance_to_path(points, path) <= brute + 1e-12)


def test_distance_to_path_holds_for_points_very_far_away():
    path = true_path("circle")
    far = np.array([[-3.1e15, -4.6e15, 9.4e16], [1e100, 0.0, 0.0]])
    expected = [np.linalg.norm(far[0]), 1e100]
    np.testing.assert_allclose(distance_to_path(far, path), expected, rtol=1e-9)


def test_distance_to_an_empty_path_is_an_error():
    with pytest.raises(ValueError, match="at least one point"):
        distance_to_path(np.zeros((3, 3)), np.zeros((0, 3)))


def test_steps_to_reach_counts_to_the_first_point_under_the_threshold():
    path = np.array([[0.0, 0, 0], [1.0, 0, 0]])
    trajectory = np.array([[0.5, 0.1, 0], [0.5, 0.01, 0], [0.5, 0.0005, 0], [0.5, 0, 0]])
    assert steps_to_reach(trajectory, path) == 2
    assert steps_to_reach(trajectory[:2], path) is None


def test_next_point_forward_then_reverse_comes_back(learned):
    _, model, path = learned
    x = path[len(path) // 3]
    history = [x]
    for _ in range(3):
        history.append(next_point(model, np.array(history[-3:])))
    ahead = history[-1]
    assert np.linalg.norm(ahead - x) > 0.004
    back = [ahead]
    for _ in range(3):
        back.append(next_point(model, np.array(back[-3:]), reverse=True))
    assert np.linalg.norm(back[-1] - x) < 0.004


def test_rollout_rejects_bad_arguments(learned):
    _, model, path = learned
    with pytest.raises(ValueError, match="noise"):
        rollout(model, path[0], 10, noise=1.5)
    with pytest.raises(ValueError, match="start point"):
        rollout(model, [0.0, np.nan, 0.0], 10)
    with pytest.raises(ValueError, match="n_steps"):
        rollout(model, path[0], -1)


def test_an_open_path_plays_to_its_end_and_stops_there_both_ways():
    s = np.linspace(0, 1, 500)
    curve = np.c_[0.25 + 0 * s, -0.05 + 0.1 * s, 0.2 + 0.03 * np.sin(2 * np.pi * s)]
    X = curve + np.random.default_rng(0).normal(0, 0.002, curve.shape)
    model = fit_sequence(X)
    for reverse, start, end in ((False, 0, len(curve) - 1), (True, len(curve) - 1, 0)):
        positions = rollout(model, curve[start], 200, reverse=reverse).positions
        assert distance_to_path(positions, curve).max() < 0.003
        assert np.linalg.norm(positions[-1] - curve[end]) < 0.01
        assert np.linalg.norm(positions[-1] - positions[-2]) < 1e-4


def test_coverage_counts_the_part_of_the_path_passed():
    from ngpca.sequence import coverage

    path = true_path("circle")
    assert coverage(path, path, 1e-6) == 1.0
    assert coverage(path[: len(path) // 4], path, 1e-3) == pytest.approx(0.25, abs=0.01)
    assert coverage(path + [0.01, 0.0, 0.0], path, 0.005) == 0.0  # off the drawing plane
