"""A skill's guided run (:meth:`~ngpca.sequence.skill.Skill.guide`): the regression of its
own runs on their starts against an independent least-squares solution, a held-out
demonstration of a planted family followed more closely than a copy of the nearest one, and
a skill of two motions to one goal whose plan keeps to the motion the start belongs to, and
a start off the plan by the hand's noise settled onto it at once, one off by more kept."""

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ngpca.sequence import skill as skill_module
from ngpca.sequence.metrics import distance_to_path
from ngpca.sequence.similarity import dtw_distance
from ngpca.sequence.skill import beyond_noise, fit_skill, regressed
from tests.helpers.skills import GOAL, demonstrations, planted_curve, share_of_way


def lstsq_regressed(points, starts, weights, y0, ridge):
    """The same fit written as one augmented least-squares problem: rows sqrt(w_k) [1, c_k]
    for the runs, rows [0, sqrt(damping) e_j] for the ridge on the slopes."""
    K, n, D = points.shape
    centre = weights @ starts
    c = starts - centre
    damping = ridge * np.trace((weights[:, None] * c).T @ c) / D + 1e-12
    rows = np.vstack([np.sqrt(weights)[:, None] * np.c_[np.ones(K), c],
                      np.c_[np.zeros(D), np.sqrt(damping) * np.eye(D)]])
    out = np.empty((n, D))
    for i in range(n):
        target = np.vstack([np.sqrt(weights)[:, None] * points[:, i], np.zeros((D, D))])
        coef = np.linalg.lstsq(rows, target, rcond=None)[0]
        out[i] = np.r_[1.0, y0 - centre] @ coef
    return out


@settings(max_examples=40, deadline=None)
@given(K=st.integers(5, 8), n=st.integers(2, 6), D=st.integers(2, 3),
       ridge=st.sampled_from([0.0, 0.1, 3.0]), seed=st.integers(0, 10_000))
def test_the_regression_is_the_weighted_ridged_least_squares_fit(K, n, D, ridge, seed):
    rng = np.random.default_rng(seed)
    points, starts = rng.normal(size=(K, n, D)), rng.normal(size=(K, D))
    weights = rng.uniform(0.1, 1.0, K)
    weights /= weights.sum()
    y0 = rng.normal(size=D)
    np.testing.assert_allclose(regressed(points, starts, weights, y0, ridge),
                               lstsq_regressed(points, starts, weights, y0, ridge),
                               atol=1e-8)
    np.testing.assert_allclose(regressed(points, starts, weights, y0, None),
                               np.einsum("k,knd->nd", weights, points), atol=1e-12)


def test_runs_linear_in_their_start_are_recovered_without_a_ridge():
    rng = np.random.default_rng(4)
    starts = rng.normal(size=(6, 2))
    base, slope = rng.normal(size=(5, 2)), rng.normal(size=(5, 2, 2))
    points = base + np.einsum("nde,ke->knd", slope, starts)
    y0 = np.array([3.0, -2.0])  # outside the starts: extrapolated
    np.testing.assert_allclose(regressed(points, starts, np.full(6, 1 / 6), y0, 0.0),
                               base + slope @ y0, atol=1e-8)


def held_out_runs(seed):
    """(DTW of the guided run, of the step alone, of the nearest other demonstration) to
    each held-out demonstration of a planted family, in metres."""
    demos, times = demonstrations(seed=seed, spread=0.015)
    out = []
    for k in range(len(demos)):
        keep = [i for i in range(len(demos)) if i != k]
        skill = fit_skill([demos[i] for i in keep], [times[i] for i in keep])
        guided = skill.reproduce(demos[k][0])[0]
        alone = skill.reproduce(demos[k][0], guide=False)[0]
        nearest = min(dtw_distance(demos[k], demos[i]) for i in keep)
        out.append((dtw_distance(guided, demos[k]), dtw_distance(alone, demos[k]), nearest))
    return np.array(out)


def test_a_held_out_demonstration_is_followed_not_copied():
    results = np.vstack([held_out_runs(seed) for seed in (1, 2, 5)])
    guided, alone, nearest = results.T
    assert np.median(guided) < 0.8 * np.median(nearest)
    assert np.median(guided) < 0.8 * np.median(alone)
    assert (guided < nearest).mean() >= 0.7



TURN = np.deg2rad(50.0)
ROTATION = np.array([[np.cos(TURN), -np.sin(TURN)], [np.sin(TURN), np.cos(TURN)]])


def other_motion(X):
    """The planted arc's mirror image about the line from its start to the goal, turned by
    50 degrees about the goal: another motion to the same goal from another side."""
    mirrored = X * [1, -1] + [0, 2 * GOAL[1]]
    return GOAL + (mirrored - GOAL) @ ROTATION.T


def two_motions(seed=0):
    """Four demonstrations of the planted arc and four of :func:`other_motion`."""
    demos, times = demonstrations(k=8, seed=seed, spread=0.008)
    return demos[:4] + [other_motion(X) for X in demos[4:]], times


def test_a_skill_of_two_motions_follows_the_one_its_start_belongs_to():
    arc = planted_curve(np.linspace(0, 1, 2000))
    other = other_motion(arc)
    for seed in (0, 3):
        demos, times = two_motions(seed)
        for k, own, not_own in ((0, arc, other), (2, arc, other), (5, other, arc),
                                (7, other, arc)):
            keep = [i for i in range(8) if i != k]
            skill = fit_skill([demos[i] for i in keep], [times[i] for i in keep])
            Y = skill.reproduce(demos[k][0])[0]
            assert np.linalg.norm(Y[-1] - GOAL) < 1e-3
            middle = share_of_way(Y, 0.1, 0.5)  # where the two motions lie apart
            assert distance_to_path(middle, own).max() < \
                0.25 * distance_to_path(middle, not_own).min()


def test_a_motion_shown_once_still_guides_a_start_beside_its_start():
    """Four demonstrations of one motion and one of another: the start of the other's
    second, left out, is guided (its branch has no spread of its own and takes the other
    branch's) and keeps to its motion."""
    arc = planted_curve(np.linspace(0, 1, 2000))
    other = other_motion(arc)
    for seed in (0, 3):
        demos, times = two_motions(seed)
        keep = [0, 1, 2, 3, 4]
        skill = fit_skill([demos[i] for i in keep], [times[i] for i in keep])
        start = demos[5][0]
        assert skill.guide(skill.inside(start[None])[0]) is not None
        Y = skill.reproduce(start)[0]
        assert np.linalg.norm(Y[-1] - GOAL) < 1e-3
        middle = share_of_way(Y, 0.1, 0.5)
        assert distance_to_path(middle, other).max() < \
            0.25 * distance_to_path(middle, arc).min()


@pytest.mark.slow
@pytest.mark.parametrize("name", ["Multi_Models_1", "Multi_Models_2", "Multi_Models_3",
                                  "Multi_Models_4"])
def test_every_held_out_start_of_lasas_multi_models_reaches_the_goal(name):
    """Two or three motions to one goal, each shown two to four times: with any one left
    out, the run from its start comes home at the demonstrated speed (with the branch
    chosen by the step alone, Multi_Models_3's first stopped 31 mm short)."""
    from benchmarks.lasa_data import load

    motion = load(name)
    for k in range(7):
        keep = [i for i in range(7) if i != k]
        skill = fit_skill([motion.demos[i] for i in keep], [motion.times[i] for i in keep])
        Y, T = skill.reproduce(motion.demos[k][0])
        assert np.linalg.norm(Y[-1] - motion.goal) < 1e-3, f"{name}, demonstration {k}"
        top = max((np.linalg.norm(np.diff(motion.demos[i], axis=0), axis=1)
                   / np.diff(motion.times[i])).max() for i in keep)
        moving = np.diff(T) > 0
        speeds = np.linalg.norm(np.diff(Y, axis=0), axis=1)[moving] / np.diff(T)[moving]
        assert speeds.max() <= 2.0 * top, f"{name}, demonstration {k}"


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=2, max_size=4),
       st.floats(0.0, 1.0), st.floats(1.0, 10.0))
def test_the_share_beyond_the_noise_lies_between_none_and_all_and_grows_with_the_offset(
        offset, noise, factor):
    offset = np.array(offset)
    share = beyond_noise(offset, noise)
    assert 0.0 <= share <= 1.0
    assert beyond_noise(factor * offset, noise) >= share
    assert beyond_noise(offset, 0.0) == 1.0


NOISE = 0.002


def offset_runs(scale, noise=NOISE):
    """Runs from a demonstrated start moved by ``scale`` times the size a hand's ``noise``
    gives an offset (``sqrt(D) noise``), from the skill taking that noise and from the same
    skill taking none, the run from the start itself, and the skill's spacing."""
    demos, times = demonstrations(seed=1, spread=0.015)
    skill = fit_skill(demos[1:], times[1:])
    start = demos[3][0]
    direction = np.array([0.6, 0.8])
    moved = start + scale * np.sqrt(2.0) * noise * direction
    noisy, clean = replace(skill, noise=noise), replace(skill, noise=0.0)
    return (noisy.reproduce(moved)[0], clean.reproduce(moved)[0], clean.reproduce(start)[0],
            skill.spacing)


def steps(Y):
    return np.linalg.norm(np.diff(Y, axis=0), axis=1)


def test_a_start_off_by_the_hands_noise_settles_onto_the_plan_within_a_few_steps():
    noisy, clean, own, _ = offset_runs(1.0)
    left = np.linalg.norm(noisy[10] - own[10])
    assert left < 0.5 * np.linalg.norm(clean[10] - own[10])
    assert steps(noisy).max() < 2.0 * steps(own).max()


def test_a_noise_of_many_spacings_settles_by_at_most_half_a_spacing_a_step():
    """Beside the same plan with the whole offset fading linearly (a few hundredths of a
    spacing a step), the noise's settling adds at most half a spacing to a step."""
    noisy, clean, _, spacing = offset_runs(1.0, noise=0.006)
    assert 4 * spacing < 0.006  # the noise is many spacings
    settling = np.linalg.norm(np.diff(noisy, axis=0) - np.diff(clean, axis=0), axis=1)
    assert settling.max() < 0.6 * spacing


def test_a_start_off_by_far_more_than_the_noise_keeps_its_offset():
    noisy, clean, own, _ = offset_runs(5.0)  # 14 mm: still guided
    assert np.linalg.norm(noisy[10] - clean[10]) < 0.1 * np.linalg.norm(clean[10] - own[10])


def test_a_branch_shown_from_nearly_one_start_guides_a_start_a_few_millimetres_away():
    """Four demonstrations of one motion and two of another from starts 0.3 mm apart: a
    start of the other 3 mm from them is guided along its motion, with no jump, closer to
    its own demonstration than the step alone (its branch's own reach is under 3 mm; the
    regression is not extrapolated from 0.3 mm)."""
    arc = planted_curve(np.linspace(0, 1, 2000))
    other = other_motion(arc)
    demos, times = demonstrations(k=4, seed=2, spread=0.008)
    tau = np.linspace(0.0, 1.0, 400)
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    moved = [other_motion(planted_curve(s) + np.asarray(d) * (1 - s)[:, None] ** 2)
             for d in ([0.0, 0.0], [0.0003, 0.0], [0.003, 0.0012])]
    skill = fit_skill(demos + moved[:2], times + [tau * 2.0] * 2)
    start = moved[2][0]
    assert skill.guide(skill.inside(start[None])[0]) is not None
    Y, T = skill.reproduce(start)
    assert np.linalg.norm(Y[-1] - GOAL) < 1e-3
    middle = share_of_way(Y, 0.1, 0.5)
    assert distance_to_path(middle, other).max() < 0.25 * distance_to_path(middle, arc).min()
    shown = max(float((steps(X) / np.diff(t)).max()) for X, t in
                zip(demos + moved[:2], times + [tau * 2.0] * 2, strict=True))
    assert (steps(Y) / np.diff(T)).max() < 2.0 * shown
    alone = skill.reproduce(start, guide=False)[0]  # 0.43 mm from it; guided: 0.33
    assert dtw_distance(Y, moved[2]) < 0.9 * dtw_distance(alone, moved[2])


def test_a_noisy_hands_start_is_guided_as_far_from_the_others_as_its_noise_scatters_it():
    """Demonstrations from starts 1 mm apart by a hand with 2 mm of noise: a start 5 mm from
    theirs (within the scatter of such a hand) is guided home at the demonstrated pace; the
    same skill taking no noise leaves it to the step alone."""
    demos, times = demonstrations(seed=4, spread=0.001)
    skill = fit_skill(demos, times)
    start = np.mean([X[0] for X in demos], axis=0) + 0.005 * np.array([0.6, 0.8])
    at = skill.inside(start[None])[0]
    noisy, clean = replace(skill, noise=NOISE), replace(skill, noise=0.0)
    assert clean.guide(at) is None
    assert noisy.guide(at) is not None
    Y, T = noisy.reproduce(start)
    assert np.linalg.norm(Y[-1] - GOAL) < 1e-3
    shown = max(float((steps(X) / np.diff(t)).max()) for X, t in zip(demos, times, strict=True))
    assert (steps(Y) / np.diff(T)).max() < 2.0 * shown


def held_out_lasa(names):
    """DTW of each guided held-out run of these LASA motions to its demonstration, metres."""
    from benchmarks.lasa_data import load

    out = []
    for name in names:
        motion = load(name)
        for k in range(7):
            keep = [i for i in range(7) if i != k]
            skill = fit_skill([motion.demos[i] for i in keep], [motion.times[i] for i in keep])
            out.append(dtw_distance(skill.reproduce(motion.demos[k][0])[0], motion.demos[k]))
    return np.array(out)


@pytest.mark.slow
def test_lasa_held_out_runs_are_followed_closer_with_the_demonstrations_in_the_plan(
        monkeypatch):
    """Where demonstrations cross or run close, the skill's own runs from their starts merge
    (a first-order step has one way on from a point); a plan of runs moved halfway to the
    demonstrations keeps their width. Every third LASA motion, all 7 left out in turn."""
    from benchmarks.lasa_data import MOTIONS

    names = MOTIONS[::3]
    blended = held_out_lasa(names)
    monkeypatch.setattr(skill_module, "DEMONSTRATED", 0.0)
    own = held_out_lasa(names)
    # training seeds 0-3: mean 0.91-0.93 times the own runs', median 0.87-0.96 times
    assert np.mean(blended) < 0.97 * np.mean(own)
    assert np.median(blended) < np.median(own)


def test_a_plans_runs_lie_the_set_share_of_the_way_to_the_demonstrations(monkeypatch):
    """At each share of an own run's arc length, its planned run lies ``DEMONSTRATED`` of the
    way from it to the demonstration from the same start at that share (taken here
    independently, by arc length along the demonstration to the goal)."""
    demos, times = demonstrations(seed=3, spread=0.015)
    for share in (0.0, 0.5, 1.0):
        monkeypatch.setattr(skill_module, "DEMONSTRATED", share)
        skill = fit_skill(demos, times)
        for (X, t), (P, u), path in zip(skill._own_flows(), skill._planned(), skill.paths,
                                        strict=True):
            shown = np.vstack([path - skill.goal, [0.0, 0.0]])
            length = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(shown, axis=0), axis=1))]
            own = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(X, axis=0), axis=1))]
            along = own / own[-1] * length[-1]
            there = np.column_stack([np.interp(along, length, shown[:, j]) for j in (0, 1)])
            np.testing.assert_allclose(P, X + share * (there - X), atol=1e-12)
            np.testing.assert_array_equal(u, t)


@pytest.mark.parametrize("off", [0.02, 0.03])
def test_a_start_off_a_planar_motions_plane_comes_in_at_no_more_than_the_shown_speed(off):
    """The planted motion drawn in the plane z = 0: a start 2-3 cm above a
    demonstrated one is guided along the plan while its height comes in; that coming in
    takes its time, so no step is faster than the fastest demonstrated speed."""
    demos, times = demonstrations(seed=2, spread=0.015)
    flat = [np.c_[X, np.zeros(len(X))] for X in demos]
    skill = fit_skill(flat[1:], times[1:])
    assert skill.basis.shape == (2, 3)  # learned in the plane
    Y, T = skill.reproduce(flat[0][0] + [0.0, 0.0, off])
    assert abs(Y[-1, 2]) < 1e-4 and np.linalg.norm(Y[-1, :2] - GOAL) < 1e-3
    shown = max(float((steps(X) / np.diff(t)).max()) for X, t in zip(flat, times, strict=True))
    moving = np.diff(T) > 0
    assert (steps(Y)[moving] / np.diff(T)[moving]).max() <= shown
