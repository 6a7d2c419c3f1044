"""A skill played through the arm (app.studio.player): from a start off its demonstrations
it flows to the goal and rests there, no step faster than the demonstrations allow."""

from __future__ import annotations

import numpy as np
import pytest

from app.arm.kinematics import Arm
from app.arm.plant import ReachAwarePlant
from app.studio.player import Player
from ngpca.io import load_demo
from ngpca.sequence import fit_motions
from tests.helpers.files import skill_demonstrations

pytestmark = pytest.mark.slow  # 600 steps through the arm's IK, three times


@pytest.fixture(scope="module")
def arcs(tmp_path_factory):
    return [load_demo(path) for path in skill_demonstrations(tmp_path_factory.mktemp("arcs"))]


@pytest.fixture(scope="module")
def skill_model(arcs):
    return fit_motions([X for _, X in arcs], [t for t, _ in arcs])


@pytest.mark.parametrize("shift", [(0.0, 0.0, -0.02), (0.0, 0.015, -0.01), (0.01, 0.0, 0.0)])
def test_a_start_off_the_demonstrations_flows_to_the_goal(arcs, skill_model, shift):
    assert [m.kind for m in skill_model.motions] == ["skill"]
    goal = skill_model.motions[0].goal
    start = arcs[1][1][0] + np.array(shift)  # beside the second one's start
    player = Player(skill_model, skill_model.paths, ReachAwarePlant(Arm.load()), start)
    assert player.goal is not None
    for _ in range(600):
        player.step()
    assert player.goal_distance < 1e-3
    played, seconds = np.array(player.positions), np.diff(np.array(player.times))
    fastest = max(float(np.max(np.linalg.norm(np.diff(X, axis=0), axis=1) / np.diff(t)))
                  for t, X in arcs)
    assert (np.linalg.norm(np.diff(played, axis=0), axis=1) / seconds).max() <= 2.0 * fastest
    last = played[-20:]
    assert np.linalg.norm(last - goal, axis=1).max() < 1e-3  # at rest, not passing through
