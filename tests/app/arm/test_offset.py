"""Reproducing the learned motion elsewhere: the offset P_d of eq. 13."""

from __future__ import annotations

import numpy as np
import pytest

from app.arm.kinematics import Arm
from app.arm.plant import ReachAwarePlant
from app.cli import main
from ngpca.io import load_demo
from ngpca.sequence import carried_paths, distance_to_path, rollout


@pytest.fixture(scope="module")
def square(trained_square):
    return trained_square, carried_paths(trained_square)[0]


@pytest.mark.parametrize("reverse", [False, True])
def test_a_moved_reproduction_is_the_unmoved_one_plus_the_offset(square, reverse):
    model, path = square
    offset = np.array([-0.04, 0.07, 0.03])
    x0 = path[0] + np.array([0.01, -0.02, 0.015])  # off the path: the memory gate works too
    here = rollout(model, x0, 150, reverse=reverse)
    there = rollout(model, x0 + offset, 150, reverse=reverse, offset=offset)
    np.testing.assert_allclose(there.positions, here.positions + offset, atol=1e-9)
    np.testing.assert_allclose(there.targets, here.targets + offset, atol=1e-9)
    np.testing.assert_array_equal(there.winners, here.winners)


def test_a_moved_path_within_reach_is_followed_through_the_arm_within_1_mm(square):
    model, path = square
    offset = np.array([0.0, 0.05, 0.03])
    arm = Arm.load()
    moved = path + offset
    plant = ReachAwarePlant(arm)
    plant.arm_plant.reset(arm.ik(moved[0], arm.home).q)
    result = rollout(model, moved[0], 300, plant=plant, offset=offset)
    assert not plant.outside_reach
    # the positions fed back are where the arm's tip went (FK of the measured joints)
    assert distance_to_path(result.positions[20:], moved).max() < 1e-3
    assert distance_to_path(arm.fk(plant.arm_plant.q)[None], moved)[0] < 1e-3
    # and it went round: the moved path's far corner was visited
    far = moved[np.argmax(np.linalg.norm(moved - moved[0], axis=1))]
    assert np.linalg.norm(result.positions - far, axis=1).min() < 5e-3


def test_a_bad_offset_is_refused(square):
    model, path = square
    with pytest.raises(ValueError, match="offset P_d must be 3 finite numbers"):
        rollout(model, path[0], 5, offset=[0.1, np.nan, 0.0])


@pytest.mark.parametrize("style", ["joined", "separate"])
def test_the_command_line_takes_a_negative_offset(tmp_path, style, square):
    model_path = tmp_path / "square.npz"
    square[0].save(model_path)
    start = square[1][0] + np.array([-0.1, 0.0, 0.0])
    offset = ["--offset=-0.1,0,0"] if style == "joined" else ["--offset", "-0.1,0,0"]
    out = tmp_path / "moved.csv"
    assert main(["reproduce", str(model_path), "--steps", "120",
                 "--start", ",".join(f"{v:.6f}" for v in start), *offset,
                 "-o", str(out)]) == 0
    _, X = load_demo(out)
    moved = square[1] + np.array([-0.1, 0.0, 0.0])
    assert distance_to_path(X, moved).max() < 2e-3
