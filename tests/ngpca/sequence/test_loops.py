"""Where a demonstration closes its loops, and the loop averaged over its laps."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from ngpca.datasets import make_demonstration
from ngpca.preprocess import Preprocessing
from ngpca.sequence.fitting import timed_paths
from ngpca.sequence.loops import (
    LAP_LENGTH_TOLERANCE,
    first_loop,
    loop_end,
    loop_ends,
    mean_loop,
    total_turning,
)


def circle_laps(radii, n_per_lap=200, noise=0.0, seed=0):
    """Laps of circles about the origin, one radius per lap, each starting at angle 0."""
    angle = np.linspace(0, 2 * np.pi, n_per_lap, endpoint=False)
    laps = [r * np.c_[np.cos(angle), np.sin(angle)] for r in radii]
    path = np.vstack(laps + [laps[-1][:10]])
    return path + np.random.default_rng(seed).normal(0, noise, path.shape)


def test_every_return_heading_the_start_way_closes_a_loop():
    phase = np.linspace(0, 3.5, 1050, endpoint=False)
    eight = np.c_[np.sin(2 * np.pi * phase), np.sin(2 * np.pi * phase) * np.cos(2 * np.pi * phase)]
    # from the crossing: passing it the other way half a lap later closes nothing
    assert loop_ends(eight, 0.01) == pytest.approx([303, 603, 903], abs=3)
    assert loop_end(eight, 0.01) == loop_ends(eight, 0.01)[0]
    assert loop_ends(np.c_[np.linspace(0, 1, 50), np.zeros(50)], 0.02) == []


def test_the_mean_loop_averages_the_noise_of_the_laps_away():
    radius, noise = 0.05, 0.003
    path = circle_laps([radius] * 5, noise=noise, seed=4)
    spacing = 2 * np.pi * radius / 200
    loop, closed, _ = mean_loop(path, spacing)
    assert closed
    ends = loop_ends(path, spacing)
    first = path[3 : ends[0] + 1]
    assert len(loop) == len(first)

    def rms_off(points):  # distance from the planted circle
        return np.sqrt(np.mean((np.linalg.norm(points, axis=1) - radius) ** 2))

    # five independent laps: the radial noise of the mean is about 1 / sqrt(5) of one lap's
    assert rms_off(first) == pytest.approx(noise, rel=0.25)
    assert rms_off(loop) < 0.6 * rms_off(first)


def test_a_lap_of_another_length_is_left_out_of_the_mean():
    radius = 0.05
    spacing = 2 * np.pi * radius / 200
    kept = mean_loop(circle_laps([radius, radius, radius]), spacing)[0]
    wider = 1.0 + 2 * LAP_LENGTH_TOLERANCE
    mixed = mean_loop(circle_laps([radius, radius, wider * radius, radius]), spacing)[0]
    np.testing.assert_allclose(np.linalg.norm(kept, axis=1), radius, rtol=1e-3)
    np.testing.assert_allclose(np.linalg.norm(mixed, axis=1), radius, rtol=1e-3)


def test_an_open_path_is_its_own_mean():
    arc = np.c_[np.linspace(0, 1, 80), np.linspace(0, 1, 80) ** 2]
    times = np.arange(80) * 0.1
    loop, closed, loop_times = mean_loop(arc, 0.02, times)
    assert not closed and np.array_equal(loop, arc) and np.array_equal(loop_times, times)


def test_the_mean_loop_is_timed_like_the_mean_lap():
    radius, n_per_lap = 0.05, 200
    path = circle_laps([radius] * 4, n_per_lap)
    # laps of 10, 12, 14 and 16 s, each at a steady speed
    lap_seconds = np.repeat([10.0, 12.0, 14.0, 16.0], n_per_lap) / n_per_lap
    times = np.r_[0.0, np.cumsum(np.r_[lap_seconds, np.full(9, 16.0 / n_per_lap)])]
    loop, closed, loop_times = mean_loop(path, 2 * np.pi * radius / n_per_lap, times)
    assert closed and len(loop_times) == len(loop)
    # four whole laps (the path runs on into a fifth) from the first lap's start, 3 points in
    assert loop_times[0] == pytest.approx(times[3])
    assert loop_times[-1] - loop_times[0] == pytest.approx(13.0, rel=0.01)
    assert np.all(np.diff(loop_times) > 0)


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 5), st.integers(40, 200), st.floats(0.0, 0.004), st.integers(0, 10**6))
def test_the_mean_loop_has_the_first_loops_points_and_times_that_run_on(laps, per_lap, noise,
                                                                         seed):
    rng = np.random.default_rng(seed)
    radii = 0.05 * rng.uniform(0.9, 1.1, laps)
    path = circle_laps(radii, per_lap, noise, seed)
    times = np.cumsum(rng.uniform(0.05, 0.2, len(path)))
    spacing = 2 * np.pi * 0.05 / per_lap
    loop, closed, loop_times = mean_loop(path, spacing, times)
    first = first_loop(path, spacing)[0]
    assert closed == (loop_end(path, spacing) is not None)
    assert loop.shape == first.shape and loop_times.shape == (len(loop),)
    assert np.isfinite(loop).all() and np.all(np.diff(loop_times) > 0)
    assert np.all(loop >= path.min(axis=0) - 1e-12) and np.all(loop <= path.max(axis=0) + 1e-12)


def eight_turning() -> float:
    """Total absolute curvature of the figure eight (sin t, sin t cos t), by quadrature."""
    def curvature_speed(t):  # |x' y'' - y' x''| / |r'|^2 = |kappa| ds/dt
        dx, ddx = np.cos(t), -np.sin(t)
        dy, ddy = np.cos(2 * t), -2 * np.sin(2 * t)
        return abs(dx * ddy - dy * ddx) / (dx * dx + dy * dy)
    return quad(curvature_speed, 0, 2 * np.pi, points=[np.pi / 2, np.pi, 3 * np.pi / 2],
                limit=200)[0]


def test_total_turning_of_planted_curves():
    t = np.linspace(0, 2 * np.pi, 301)
    assert total_turning(np.c_[np.cos(t), np.sin(t)], closed=True) == pytest.approx(2 * np.pi)
    side = np.linspace(0, 1, 25, endpoint=False)
    square = np.vstack([np.c_[side, 0 * side], np.c_[1 + 0 * side, side],
                        np.c_[1 - side, 1 + 0 * side], np.c_[0 * side, 1 - side]])
    assert total_turning(np.r_[square, square[:1]], closed=True) == pytest.approx(2 * np.pi)
    eight = np.c_[np.sin(t), np.sin(t) * np.cos(t)]
    assert total_turning(eight, closed=True) == pytest.approx(eight_turning(), rel=0.01)
    # open: a half circle turns half a turn (but for its last chords); a line not at all
    half = np.linspace(0, np.pi, 601)
    assert total_turning(np.c_[np.cos(half), np.sin(half)], closed=False) == pytest.approx(
        np.pi, rel=0.02)
    assert total_turning(np.c_[side, 2 * side], closed=False) == pytest.approx(0.0, abs=1e-7)


@pytest.mark.parametrize("shape, truth", [("circle", 2 * np.pi), ("trefoil", 4 * np.pi),
                                          ("figure_eight", None)])
@pytest.mark.parametrize("noise", [0.002, 0.004])
def test_the_mean_loop_turns_as_much_as_the_planted_path_despite_the_noise(shape, truth, noise):
    truth = eight_turning() if truth is None else truth
    for seed in (101, 102, 103):
        _, X, _ = make_demonstration(shape, noise=noise, seed=seed)
        paths, _, spacing = timed_paths([X], Preprocessing())
        loop, closed, _ = mean_loop(paths[0], spacing)
        assert closed
        assert total_turning(loop, closed) == pytest.approx(truth, rel=0.08)
