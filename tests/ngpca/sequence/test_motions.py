"""fit_motions: demonstrations grouped into skills and paths in one verified model, its
file, and the errors a user meets.

Truths: the planted skill (tests/helpers/skills.py: one curve to a known goal), the
written-then-read model against the one in memory, and the reproduction against the goal.
"""

from __future__ import annotations

import numpy as np
import pytest

from ngpca.datasets import make_demonstration
from ngpca.sequence import SequenceModel, fit_motions, rollout
from ngpca.sequence.metrics import E_TH
from tests.helpers.skills import GOAL, demonstrations


def lifted(demos):
    """Planar demonstrations as 3-D points (z = 0.2)."""
    return [np.c_[X, np.full(len(X), 0.2)] for X in demos]


GOAL3 = np.r_[GOAL, 0.2]


@pytest.fixture(scope="module")
def skill_model() -> SequenceModel:
    demos, times = demonstrations(k=6, seed=5)
    return fit_motions(demos, times)


def test_demonstrations_of_one_motion_become_one_verified_skill(skill_model):
    (motion,) = skill_model.motions
    assert motion.kind == "skill" and len(motion.paths) == 6
    assert motion.units == (0, skill_model.estimator.n_units)
    np.testing.assert_allclose(motion.goal, GOAL, atol=1e-6)
    assert skill_model.verified, skill_model.report.summary()
    assert len(skill_model.report.reasons) == 1 and "one skill" in skill_model.report.reasons[0]
    assert len(skill_model.report.lines()) <= 15


def test_a_skill_flows_to_its_goal_from_starts_in_and_near_the_tube(skill_model):
    rng = np.random.default_rng(2)
    starts = [path[0] for path in skill_model.motions[0].paths]
    starts += [GOAL + np.r_[-0.1, 0.0] + rng.normal(0, 0.006, 2) for _ in range(4)]
    for start in starts:
        run = rollout(skill_model, start, 250)
        assert np.linalg.norm(run.positions[-1] - GOAL) <= E_TH
        assert np.all(np.diff(run.times) > 0)


def test_a_far_start_comes_back_to_the_goal(skill_model):
    run = rollout(skill_model, GOAL + np.r_[-0.8, 0.6], 400)
    assert np.linalg.norm(run.positions[-1] - GOAL) <= E_TH


def test_a_skill_file_round_trips_bit_for_bit(skill_model, tmp_path):
    skill_model.save(tmp_path / "skill.npz")
    back = SequenceModel.load(tmp_path / "skill.npz")
    assert back.verified is True
    (motion,) = back.motions
    assert (motion.kind, motion.name, motion.units) == (
        "skill", skill_model.motions[0].name, skill_model.motions[0].units)
    np.testing.assert_array_equal(motion.goal, skill_model.motions[0].goal)
    for start in (motion.paths[2][0], GOAL + 0.03, GOAL + np.r_[0.5, 0.5]):
        for reverse in (False, True):
            a = rollout(skill_model, start, 120, reverse=reverse)
            b = rollout(back, start, 120, reverse=reverse)
            for field in ("positions", "times", "winners"):
                np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    assert back.to_bytes() == skill_model.to_bytes()



def test_a_noisy_hands_skill_keeps_its_noise_in_the_file(tmp_path):
    """The hand's noise settles a start's offset (``Skill.noise``): written and read, the
    skill keeps it, and a guided run from a start off by about the noise is the same."""
    demos, times = demonstrations(k=5, seed=3, noise=0.002, samples=1000)
    model = fit_motions(demos, times)
    (motion,) = model.motions
    assert motion.skill.noise > 0.001
    model.save(tmp_path / "noisy.npz")
    back = SequenceModel.load(tmp_path / "noisy.npz")
    assert back.motions[0].skill.noise == motion.skill.noise
    start = motion.paths[1][0] + np.r_[0.002, -0.002]
    np.testing.assert_array_equal(rollout(model, start, 150).positions,
                                  rollout(back, start, 150).positions)

@pytest.mark.slow
def test_a_skill_beside_a_path_keeps_its_own_units_in_the_file(tmp_path):
    demos, times = demonstrations(k=3, seed=7)
    _, circle, _ = make_demonstration("circle", noise=0.001, seed=2)
    model = fit_motions(lifted(demos) + [circle], list(times) + [np.arange(len(circle)) * 0.08],
                        ["a", "b", "c", "circle"], groups=[[0, 1, 2]], n_iter=6000)
    kinds = [(m.name, m.kind) for m in model.motions]
    assert kinds == [("a ... c", "skill"), ("circle", "path")]
    skill, path = model.motions
    assert skill.units is None and path.units == (0, model.estimator.n_units)
    model.save(tmp_path / "mixed.npz")
    back = SequenceModel.load(tmp_path / "mixed.npz")
    for k, start in ((0, demos[1][0]), (1, circle[0])):
        start = np.r_[start[:2], 0.2] if k == 0 else start
        a, b = rollout(model, start, 100, motion=k), rollout(back, start, 100, motion=k)
        np.testing.assert_array_equal(a.positions, b.positions)
        np.testing.assert_array_equal(a.times, b.times)
    assert np.linalg.norm(rollout(back, np.r_[demos[1][0], 0.2], 250, motion=0).positions[-1]
                          - GOAL3) <= E_TH


def test_groups_of_the_user_are_refused_when_malformed():
    demos, times = demonstrations(k=3, seed=5)
    demos = lifted(demos)
    with pytest.raises(ValueError, match="more than one group"):
        fit_motions(demos, times, groups=[[0, 1], [1, 2]])
    with pytest.raises(ValueError, match="run from 0 to 2"):
        fit_motions(demos, times, groups=[[0, 3]])
    with pytest.raises(ValueError, match="non-empty list"):
        fit_motions(demos, times, groups=[[]])


def test_demonstrations_of_different_dimension_are_refused():
    demos, times = demonstrations(k=3, seed=5)
    with pytest.raises(ValueError, match="share one dimension"):
        fit_motions([demos[0], lifted(demos)[1]], times[:2])


def test_a_group_with_no_common_goal_is_refused_before_training():
    demos, times = demonstrations(k=3, seed=5, goal_offsets=[(0, 0), (0.05, 0), (0, 0.05)])
    with pytest.raises(ValueError, match="no common goal"):
        fit_motions(lifted(demos), times, groups=[[0, 1, 2]])


def test_the_model_plays_a_skill_as_the_skill_itself_does(skill_model):
    """The reproducer's skill step (one observed point at a time) follows the skill's own
    loop (:meth:`~ngpca.sequence.skill.Skill.reproduce`) step for step."""
    skill = skill_model.motions[0].skill
    for start in (skill.paths[1][0], GOAL + np.r_[-0.08, 0.01]):
        for reverse in (False, True):
            own, seconds = skill.reproduce(start, reverse, n_steps=150)
            played = rollout(skill_model, start, 150, reverse=reverse)
            np.testing.assert_allclose(played.positions, own, rtol=0, atol=1e-9)
            np.testing.assert_allclose(played.times, seconds, rtol=1e-9)
