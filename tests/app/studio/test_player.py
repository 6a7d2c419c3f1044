"""Step-by-step reproduction through the arm (app.studio.player)."""

from __future__ import annotations

import numpy as np
import pytest

from app.arm.kinematics import Arm
from app.arm.plant import ReachAwarePlant
from app.studio.player import Player
from ngpca.datasets import make_demonstration
from ngpca.sequence import (
    E_TH,
    SequenceSettings,
    distance_to_path,
    fit_demonstrations,
    learned_paths,
    start_at_ddr,
)
from ngpca.sequence.loops import mean_loop

ARM = Arm.load()
_, SQUARE, _ = make_demonstration("square", seed=0)
# explicit settings: these tests are about the loop, not about the library defaults
MODEL = fit_demonstrations([SQUARE], SequenceSettings(sigma_floor=0.5))
PATHS = learned_paths(MODEL, [SQUARE])
PATH = PATHS[0]
# one lap of it: on the laps together the nearest point may jump from lap to lap
LOOP = mean_loop(PATH, MODEL.metadata.spacing)[0][:-1]


def progress_along(path: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """Signed index steps along a closed path (one lap) between consecutive nearest path
    points."""
    nearest = np.argmin(((positions[:, None] - path[None]) ** 2).sum(-1), axis=1)
    n = len(path)
    return (np.diff(nearest) + n // 2) % n - n // 2


def play(player: Player, n: int) -> np.ndarray:
    for _ in range(n):
        player.step()
    return np.array(player.positions)


def test_a_start_near_the_path_follows_it_in_the_demonstrated_direction():
    player = Player(MODEL, PATHS, ReachAwarePlant(ARM), PATH[10] + 0.002)
    positions = play(player, 120)
    assert not player.out_of_reach and player.reached_at is not None
    assert player.reached_at < 5
    assert distance_to_path(positions[20:], PATH).max() < 2 * E_TH
    assert np.median(progress_along(LOOP, positions[20:])) > 0


def test_reverse_runs_the_same_path_backwards():
    player = Player(MODEL, PATHS, ReachAwarePlant(ARM), PATH[10] + 0.002, reverse=True)
    positions = play(player, 120)
    assert distance_to_path(positions[20:], PATH).max() < 2 * E_TH
    assert np.median(progress_along(LOOP, positions[20:])) < 0


def test_the_arm_goes_where_the_model_says():
    plant = ReachAwarePlant(ARM)
    player = Player(MODEL, PATHS, plant, PATH[0], noise=0.1, rng=0)
    result = player.step()
    assert not result.out_of_reach
    np.testing.assert_allclose(ARM.fk(plant.arm_plant.q), result.target, atol=2e-4)
    assert np.linalg.norm(result.measured - result.target) > 1e-4  # eq. 18 on the feedback
    np.testing.assert_array_equal(player.positions[-1], result.target)


def test_a_far_start_runs_open_loop_until_reachable_then_through_the_arm():
    """The paper's completion everywhere: the far start comes back over many steps, out of
    the arm's reach (the point itself fed back) until it is in reach."""
    start = start_at_ddr(PATH, 100.0, (1.0, 0.0, 1.0))
    player = Player(MODEL, PATHS, ReachAwarePlant(ARM), start, support=None)
    assert player.out_of_reach
    first = player.step()
    assert first.out_of_reach and np.array_equal(first.measured, first.target)
    play(player, 60)
    assert not player.out_of_reach and player.reached_at is not None
    assert player.reached_at > 5 and player.distance < E_TH


def test_a_far_start_comes_straight_back_into_the_arms_reach():
    """With the support (the default) the first step from DDR 100 lands by the path, in
    the arm's reach, and the arm then follows the path."""
    start = start_at_ddr(PATH, 100.0, (1.0, 0.0, 1.0))
    player = Player(MODEL, PATHS, ReachAwarePlant(ARM), start)
    assert player.out_of_reach
    first = player.step()
    assert not first.out_of_reach and first.distance < 0.01
    positions = play(player, 60)
    assert player.reached_at is not None and player.reached_at <= 3
    assert distance_to_path(positions[10:], PATH).max() < 2 * E_TH


def test_feedback_noise_perturbs_but_keeps_the_motion_near_the_path():
    quiet = play(Player(MODEL, PATHS, ReachAwarePlant(ARM), PATH[0], rng=1), 80)
    noisy = play(Player(MODEL, PATHS, ReachAwarePlant(ARM), PATH[0], noise=0.1, rng=1), 80)
    d_quiet = distance_to_path(quiet[10:], PATH).mean()
    d_noisy = distance_to_path(noisy[10:], PATH).mean()
    assert np.abs(noisy - quiet).max() > 1e-3
    assert d_quiet < d_noisy < 0.005


def test_the_distance_is_to_the_nearest_learned_path():
    other = PATH + np.array([0.0, 0.0, 0.15])
    player = Player(MODEL, [PATH, other], ReachAwarePlant(ARM), other[0])
    assert player.distance == pytest.approx(0.0, abs=1e-12) and player.reached_at == 0
    assert Player(MODEL, [], ReachAwarePlant(ARM), PATH[0]).distance == np.inf


def test_each_step_lasts_as_long_as_the_demonstration_took_there():
    # the model's seconds per metre, an independent record: each unit's over its windows;
    # a step lasts its length (from the measured point to the target, within 0.25 .. 2
    # spacings) times its winner's pace
    paces = np.asarray(MODEL.metadata.step_paces)
    spacing = MODEL.metadata.spacing
    player = Player(MODEL, PATHS, ReachAwarePlant(ARM), PATH[0])
    measured = PATH[0]
    for _ in range(20):
        result = player.step()
        length = np.clip(np.linalg.norm(result.target - measured), 0.25 * spacing, 2 * spacing)
        assert player.last_duration == pytest.approx(paces[result.winner] * length)
        measured = result.measured
