"""A skill trained on a planted motion shown several times: it flows along the motion from
starts it was not shown, comes to rest at the goal, keeps the demonstrated pace, runs back
to the starts reversed, and brings far starts back; bad input gets a clear error."""

import numpy as np
import pytest

from ngpca.sequence.metrics import distance_to_path
from ngpca.sequence.skill import fit_skill
from tests.helpers.skills import GOAL, demonstrations, planted_curve, share_of_way

PLANTED = planted_curve(np.linspace(0, 1, 2000))


@pytest.fixture(scope="module")
def skill():
    demos, times = demonstrations(seed=3)
    return fit_skill(demos, times), demos, times


def fastest(demos, times):
    return max((np.linalg.norm(np.diff(X, axis=0), axis=1) / np.diff(t)).max()
               for X, t in zip(demos, times, strict=True))


def test_new_starts_inside_and_near_the_tube_flow_to_the_goal_without_a_jump(skill):
    model, demos, times = skill
    top = fastest(demos, times)
    rng = np.random.default_rng(11)
    starts = planted_curve(np.zeros(1)) + rng.uniform(-0.012, 0.012, (8, 2))
    # the demonstrations keep (1 - s)^2 of their start's offset: over the second quarter of
    # their way they lie up to this far from the planted curve (7.9 mm at seed 3)
    spread = max(distance_to_path(share_of_way(X, 0.25, 0.5), PLANTED).max() for X in demos)
    for start in starts:
        Y, T = model.reproduce(start)
        assert np.linalg.norm(Y[-1] - GOAL) < 1e-3
        speeds = np.linalg.norm(np.diff(Y, axis=0), axis=1) / np.diff(T)
        assert speeds.max() <= 2.0 * top
        # along the motion: over the same share of its way the run lies within the
        # demonstrations' spread about the planted curve (plus 3 mm: the starts reach up to
        # 1.4 mm farther out than any demonstration's)
        assert distance_to_path(share_of_way(Y, 0.25, 0.5), PLANTED).max() < spread + 3e-3


def test_timing_follows_the_demonstrations(skill):
    model, demos, times = skill
    Y, T = model.reproduce(demos[0][0])
    arrived = T[np.flatnonzero(np.linalg.norm(Y - GOAL, axis=1) <= 1e-3)[0]]
    shown = [t[np.flatnonzero(np.linalg.norm(X - GOAL, axis=1) <= 1e-3)[0]]
             for X, t in zip(demos, times, strict=True)]
    assert min(shown) * 0.8 <= arrived <= max(shown) * 1.25


def test_the_reversed_run_goes_back_to_the_starts(skill):
    model, demos, _ = skill
    starts = np.array([X[0] for X in demos])
    Y, _ = model.reproduce(demos[2][len(demos[2]) * 3 // 4], reverse=True)
    closest = np.linalg.norm(Y[:, None, :] - starts[None], axis=2).min()
    assert closest < 0.01  # within the starts' spread (1 cm)


@pytest.mark.parametrize("ddr", [2.0, 10.0, 100.0])
def test_far_starts_come_back(skill, ddr):
    model, demos, _ = skill
    center = np.vstack(demos).mean(axis=0)
    for direction in ([1, 0], [0, -1], [-0.6, 0.8]):
        Y, _ = model.reproduce(center + ddr * model.extent * np.array(direction))
        assert np.linalg.norm(Y[-1] - GOAL) < 1e-3


def test_the_tube_spans_the_demonstrations(skill):
    """Every unit's centre lies among the demonstrations (within their spread)."""
    model, demos, _ = skill
    D = 2
    centers = model.model.centers_[:, :D] + model.goal
    assert distance_to_path(centers, PLANTED).max() < 0.012


def test_bad_input_is_refused():
    demos, times = demonstrations(k=3)
    with pytest.raises(ValueError, match="at least 2 demonstrations"):
        fit_skill(demos[:1], times[:1])
    with pytest.raises(ValueError, match="share one dimension"):
        fit_skill([demos[0], np.c_[demos[1], np.zeros(len(demos[1]))]], times[:2])
    far, _ = demonstrations(k=3, goal_offsets=[(0, 0), (0, 0), (0.0, 0.05)])
    with pytest.raises(ValueError, match="no common goal"):
        fit_skill(far, times)


def test_near_the_goal_no_forward_step_leads_away_from_it(skill):
    """Within ``APPROACH`` capture radii of the goal (outside the capture radius), from
    points on and off the demonstrations, a forward step ends nearer the goal."""
    from ngpca.sequence.skill import APPROACH

    model = skill[0]
    rng = np.random.default_rng(5)
    directions = rng.normal(size=(300, 2))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    radii = model.capture * rng.uniform(1.01, APPROACH, 300)
    for y in directions * radii[:, None]:
        after, _ = model.step(y, previous=y - 0.5 * model.spacing * directions[0])
        assert np.linalg.norm(after) < np.linalg.norm(y)
