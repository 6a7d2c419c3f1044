"""Training checks itself (ngpca.sequence.verify): planted wrong-way, wrong-branch and
standing-still models are caught; good ones pass; open paths stop at their ends."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ngpca import preprocess
from ngpca.datasets import make_demonstration, plane_embedding, shape_curve, true_path
from ngpca.sequence import (
    SequenceModel,
    SequenceSettings,
    fit_demonstrations,
    fit_sequence,
    fit_verified,
    rollout,
    start_at_ddr,
    steps_to_reach,
    verify,
)
from ngpca.sequence.fitting import fit_prepared, preprocessing_of, timed_paths
from ngpca.sequence.ladder import LADDER
from ngpca.sequence.loops import mean_loop
from ngpca.sequence.verify import (
    APPROACH_STEPS,
    DirectionCheck,
    PathTrack,
    VerificationReport,
    far_directions,
    speed_correlation,
    verify_prepared,
    wrong_way_fraction,
)
from tests.helpers.models import train_together

_, EIGHT, _ = make_demonstration("figure_eight", seed=31)


def open_arc(seed=3, n=300):
    a = np.linspace(0, 1.2 * np.pi, n)
    clean = np.c_[0.25 + 0 * a, 0.06 * np.cos(a), 0.2 + 0.06 * np.sin(a)]
    return clean + np.random.default_rng(seed).normal(0, 0.002, clean.shape)


def test_a_good_model_passes_both_ways_with_its_far_starts():
    report = verify(fit_sequence(EIGHT, SequenceSettings(sigma_floor=0.75)), [EIGHT])
    assert report.passed, report.lines()
    assert report.approach_steps <= APPROACH_STEPS
    assert {c.reverse for c in report.checks} == {False, True}
    assert all(c.travelled >= 1.0 and c.wrong_way == 0 for c in report.checks)
    assert report.far_returned == report.far_total == 22  # 2 DDRs x 11 directions
    assert report.stalls == () and report.on_path_total > 50
    assert report.summary().startswith(
        f"Verified: follows the demonstration forward and reversed from "
        f"{report.on_path_total} starts on the path; 22/22 far starts return")


def with_a_rest_unit(model, x, size):
    """``model`` with one more unit: a ball of radius ``size`` round the window that stands
    still at ``x``, whose completion of that window is ``x`` again (a fixed point)."""
    units = model.estimator
    d, q = units.components_.shape[1:]
    planted = copy.deepcopy(units)
    planted.set_fitted(np.r_[units.centers_, np.tile(x, d // len(x))[None]],
                       np.r_[units.components_, np.eye(d)[:, :q][None]],
                       np.r_[units.eigenvalues_, np.full((1, q), size**2)],
                       np.r_[units.sigma2_, size**2],
                       variance_floor=min(units.variance_floor_, size**2))
    timing = {k: list(v) + [float(np.mean(v))] for k, v in model.metadata.to_dict().items()
              if k.endswith(("durations", "paces")) and v}
    return SequenceModel(planted, model.metadata, model.motions).with_metadata(**timing)


def test_a_planted_fixed_point_in_the_middle_of_the_path_is_caught():
    # a model on which the runs from the demonstration's start pass the planted rest unit
    # (31 units, 20,666 steps; on some other trainings they stop at it, and the direction
    # checks then catch it on their own)
    model = fit_sequence(EIGHT, SequenceSettings(sigma_floor=0.75), n_units=31, n_iter=20666)
    (path,), _, spacing = timed_paths([EIGHT], preprocessing_of(model))
    loop, _, _ = mean_loop(path, spacing)  # what the checks follow
    place = len(loop) // 6
    tangent = loop[place + 1] - loop[place - 1]
    beside = np.cross(tangent, [1.0, 0.0, 0.0])  # in the drawing plane, across the path
    rest = loop[place] + 0.6 * spacing * beside / np.linalg.norm(beside)
    report = verify(with_a_rest_unit(model, rest, 0.5 * spacing), [EIGHT])
    # from the demonstration's start both ways it runs on past that place ...
    assert all(not c.problem for c in report.checks), report.lines()
    # ... but started there it stands still, both ways
    assert not report.passed
    assert {"forward", "reversed"} <= {stall.split()[2] for stall in report.stalls}
    assert "starts on the path do not move on along it" in report.summary()


def test_a_planted_wrong_way_model_is_caught():
    # learned from the demonstration played backwards: on the path, near it, wrong order
    report = verify(fit_sequence(EIGHT[::-1]), [EIGHT])
    assert not report.passed
    assert all("wrong way" in c.problem for c in report.checks)
    assert "goes the wrong way" in report.summary()


def test_a_model_that_stands_still_is_caught():
    report = verify(fit_sequence(EIGHT, SequenceSettings.paper(), n_units=20), [EIGHT])
    assert not report.passed and report.problems


def test_a_planted_wrong_branch_is_caught():
    # the figure eight's points, but its second lobe taken the other way round: at the
    # crossing this motion turns onto the other branch; near the eight all the way, never
    # the eight's order
    phase = np.mod(np.linspace(0, 4, 1000, endpoint=False), 1.0)
    swapped = np.where(phase < 0.5, phase, 1.5 - phase)
    planted = plane_embedding(shape_curve("figure_eight", swapped), (0.25, 0.0, 0.20))
    planted += np.random.default_rng(1).normal(0.0, 0.002, planted.shape)
    model = fit_sequence(planted)
    assert verify(model, [planted]).passed  # a good model of what it learned ...
    report = verify(model, [EIGHT])  # ... but not of the figure eight
    assert not report.passed
    assert all("leaves the path" in c.problem or "wrong way" in c.problem
               for c in report.checks)


def test_distant_starts_that_crawl_back_fail_the_verification():
    check = DirectionCheck(0, False, True, 1.0, 0.0, 0.001, 8.0, 8.0, "")
    report = VerificationReport((check,), 22, 22, approach_steps=52.0)
    assert report.approach_slow and not report.passed
    assert report.summary().startswith(
        "Not verified: starts at DDR 1000 take a median of 52 steps to come back (the paper's "
        "Table 2: 36).")
    assert VerificationReport((check,), 22, 22, approach_steps=36.0).passed
    lost = VerificationReport((check,), 22, 22, approach_steps=float("inf"))
    assert not lost.passed and lost.problems == ["most starts at DDR 1000 do not come back"]
    assert not any("inf" in line for line in lost.lines())  # the per-check line too
    assert "most do not come back" in lost.lines()[-1]


def test_long_units_no_longer_make_distant_starts_crawl_back():
    # 24 long units on the eight and 20 on a square at 4 mm: with the paper's completion
    # everywhere each step from DDR 1000 contracts so little that the starts need far more
    # than Table 2's 36 (seen: 52 on the square); pulled in to the support they are back in a
    # step or two, and the square verifies as trained
    model = fit_sequence(EIGHT, n_units=24)
    report = verify(model, [EIGHT])
    assert report.passed and report.approach_steps <= 3, report.lines()
    directions = far_directions(3)
    path = true_path("figure_eight")
    paper = [steps_to_reach(rollout(model, start_at_ddr(path, 1000.0, d), 200,
                                    support=None).positions, path, 0.003)
             for d in directions]
    assert np.median([np.inf if n is None else n for n in paper]) > APPROACH_STEPS
    _, square, _ = make_demonstration("square", seed=31, noise=0.004)
    model, report = fit_verified([square], n_units=20)
    assert report.passed and report.attempt == "", report.lines()
    assert report.approach_steps <= 3


def circle_track(n=400, radius=0.05):
    a = np.linspace(0, 2 * np.pi, n + 1)
    return PathTrack(np.c_[radius * np.cos(a), radius * np.sin(a), 0 * a], True, 0.003)


def times_for(track, speed):
    """Times at the track's points for a speed ``speed(s)`` at arc length ``s``."""
    return np.r_[0.0, np.cumsum(np.diff(track.S) / speed(track.S[:-1]))]


def test_a_point_at_a_crossing_lies_on_both_branches():
    # a figure eight (x = sin a, y = sin a cos a) crosses itself at a = 0 and a = pi
    a = np.linspace(0.0, 2 * np.pi, 401)
    loop = np.c_[0.05 * np.sin(a), 0.05 * np.sin(a) * np.cos(a), np.zeros_like(a)]
    track = PathTrack(loop, True, 0.002)
    near_crossing = np.array([0.0003, 0.0, 0.0])
    places = track.branches(near_crossing, 0.004)
    assert len(places) == 2
    assert sorted(abs(track.wrap(np.array(places) - x)).min() for x in (0.0, track.length / 2)
                  ) == pytest.approx([0.0, 0.0], abs=0.002)
    on_a_lobe = loop[100] + np.array([0.0, 0.0005, 0.0])
    assert track.branches(on_a_lobe, 0.004) == pytest.approx([track.nearest(on_a_lobe)])
    far = np.array([0.5, 0.5, 0.5])
    assert track.branches(far, 0.004) == [track.nearest(far)]
    # the nearest branch comes first
    lower = track.branches(np.array([0.0003, -0.0002, 0.0]), 0.004)
    assert track.nearest(np.array([0.0003, -0.0002, 0.0])) == pytest.approx(lower[0])


def test_a_reproduction_timed_like_the_demonstration_follows_its_speed_profile():
    track = circle_track()
    wave = lambda s: 1.0 + 0.75 * np.sin(2 * np.pi * s / track.length)  # noqa: E731
    shown = times_for(track, wave)
    s = np.arange(0.0, 1.3 * track.length, 0.003)  # one and a bit loops, one step each
    same = np.r_[0.0, np.cumsum(0.003 / wave(s[:-1] % track.length))]
    assert speed_correlation(track, shown, s % track.length, same) > 0.99
    opposite = np.r_[0.0, np.cumsum(0.003 / (2.0 - wave(s[:-1] % track.length)))]
    assert speed_correlation(track, shown, s % track.length, opposite) < -0.99


def test_a_steady_demonstration_has_no_speed_profile_to_follow():
    track = circle_track()
    shown = times_for(track, lambda s: np.ones_like(s))
    s = np.arange(0.0, track.length, 0.003)
    times = np.r_[0.0, np.cumsum(np.random.default_rng(0).uniform(0.5, 2.0, len(s) - 1))]
    assert np.isnan(speed_correlation(track, shown, s, times))


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(2, 120), dim=st.integers(2, 3),
       closed=st.booleans(), reach=st.floats(0.3, 3.0))
def test_the_compiled_tracker_places_points_as_the_numpy_reference_does(seed, n, dim, closed,
                                                                        reach):
    rng = np.random.default_rng(seed)
    path = np.cumsum(rng.normal(size=(n, dim)) * 0.003, axis=0)
    track = PathTrack(path, closed, 0.003 * reach)
    points = path[rng.integers(0, n, 25)] + rng.normal(size=(25, dim)) * 0.002
    s0 = rng.uniform(0.0, track.length)
    for got, expected in zip(track.follow(points, s0), track.follow_reference(points, s0),
                             strict=True):
        np.testing.assert_array_equal(got, expected)


def test_a_demonstration_slowing_at_its_corners_verifies_as_trained_with_its_timing():
    # speed varying 4x with the slowest at the corners, at 4 mm: paced steps keep the
    # corners' slowing down, and the first rung verifies (no floor rung blurs the profile)
    t, X, _ = make_demonstration("square", noise=0.004, seed=41, speed_ratio=4.0,
                                 speed_cycles=4)
    model, report = fit_verified([X], times=[t])
    assert report.passed and report.attempt == "", report.lines()
    assert report.speed_correlation > 0.9


def test_a_floor_rung_never_lowers_the_floor():
    _, floor_rung = LADDER[1]
    settings, params = floor_rung(SequenceSettings(sigma_floor=1.2), {"min_variance": 1e-6,
                                                                      "n_units": 9}, {})
    assert settings.sigma_floor == 1.2 and params == {"n_units": 9}


def test_a_rung_that_changes_nothing_is_not_trained_again():
    # a floor of 0.85 already holds the ladder's first three floor rungs: six units on the
    # eight climb from the settings as given straight to twice the units
    retries = []
    _, report = fit_verified([EIGHT], SequenceSettings(sigma_floor=0.85), n_units=6,
                             n_iter=6000, on_retry=lambda rung, why: retries.append(rung))
    assert retries[0] == "twice the units" and "0.675" not in report.attempt
    assert all(not rung.startswith(("a sigma floor of 0.7", "a sigma floor of 0.8"))
               for rung in retries)


def test_open_paths_stop_at_their_end_and_start():
    arc = open_arc()
    report = verify(fit_sequence(arc), [arc])
    assert report.passed, report.lines()
    assert all(not c.closed and c.travelled > 0.95 for c in report.checks)


def test_an_open_path_that_circles_about_its_end_instead_of_resting_is_caught():
    # seen when all paths were trained together, the arc's windows repeated 4 times to the
    # loops' density (124 units, floor 0.75): the arc reaches its end and keeps circling
    # within about a millimetre of it, 0.8 mm a step. Each path trained alone, it rests.
    tc, circle, _ = make_demonstration("circle", seed=1, speed_ratio=4.0, center=(0.25, 0, 0.2))
    te, eight, _ = make_demonstration("figure_eight", seed=2, center=(0.25, 0.0, 0.3))
    ta, arc, _ = make_demonstration("arc", n_samples=300, seed=3, center=(0.25, 0.0, 0.4))
    demos, times = [circle, eight, arc], [tc, te, ta]
    model = fit_demonstrations(demos, SequenceSettings(sigma_floor=0.75), times=times,
                               n_units=124, n_iter=82_666)
    model = train_together(model, [1, 1, 4])
    report = verify(model, demos, times=times)
    for reverse, end in ((False, "end"), (True, "start")):
        rest = rollout(model, arc[0] if not reverse else arc[-1], 300, reverse=reverse)
        assert np.linalg.norm(np.diff(rest.positions[-100:], axis=0), axis=1).sum() > 0.02
        assert report.checks[4 + reverse].problem.startswith(
            f"demonstration 3 {'reversed' if reverse else 'forward'} reaches the path's {end} "
            "but does not rest there")


def test_an_unverifiable_model_is_saved_marked_with_the_reason():
    model, report = fit_verified([EIGHT], SequenceSettings.paper(), n_units=20, n_iter=3000)
    assert not report.passed
    meta = SequenceModel.from_bytes(model.to_bytes()).metadata
    assert meta.verified is False and meta.verification.startswith("Not verified: ")
    assert meta.window == 2  # the user's settings are kept when no rung verifies


def test_the_ladder_retries_until_a_rung_verifies():
    # 6 units cannot hold the figure eight; the ladder climbs until a model verifies
    first = verify(fit_sequence(EIGHT, n_units=6, n_iter=6000), [EIGHT])
    assert not first.passed
    retries = []
    model, report = fit_verified([EIGHT], n_units=6, n_iter=6000,
                                 on_retry=lambda rung, why: retries.append((rung, why)))
    assert report.passed
    # each rung climbed was announced with why the last model did not verify, and the
    # climbing stopped at the first model that did
    assert [rung for rung, _ in retries] == report.attempt.split(", ")
    assert all(why.startswith("the model did not verify: ") for _, why in retries)
    assert retries[0][1].endswith(first.problems[0])
    # from the default floor of 0.75 the 0.675 and 0.75 rungs change nothing: the 0.825
    # floor, then twice the units
    assert report.attempt.startswith(", ".join(name for name, _ in LADDER[3:5]))
    assert (model.estimator.n_units, model.estimator.n_iter) == (12, 12000)
    meta = model.metadata
    assert meta.window == (6 if "windows two points longer" in report.attempt else 4)
    floors = [float(name.split()[4]) for name in report.attempt.split(", ")
              if name.startswith("a sigma floor of")]
    assert meta.sigma_floor == max(floors)
    assert meta.verified is True and (
        "Trained with a sigma floor of 0.825 spacings, twice the units" in meta.verification)


def test_a_stopped_training_is_verified_as_it_is():
    calls = []

    def stop(step, model):
        calls.append(step)
        return True

    model, report = fit_verified([EIGHT], SequenceSettings.paper(), callback=stop,
                                 n_units=20, callback_every=100)
    assert model.estimator.n_iter_ <= 100 and not report.passed and len(calls) == 1


def test_demonstrations_that_run_together_are_named_in_the_report():
    # the same circle shown twice, 1 mm apart, the same way round: no model can tell them
    # apart, and the report says so in the user's words
    _, first, _ = make_demonstration("circle", n_samples=300, laps=1.5, seed=5)
    second = first + [0.0, 0.001, 0.0]
    model, report = fit_verified([first, second], labels=["Left", "Right"], n_iter=3000)
    assert len(report.shared) == 1
    assert report.shared[0].startswith("Left and Right run together the same way")
    if not report.passed:
        assert report.shared[0] in report.summary()
        assert report.shared[0] in model.metadata.verification


def test_demonstrations_apart_have_nothing_shared():
    _, first, _ = make_demonstration("circle", n_samples=300, laps=1.5, seed=5)
    _, report = fit_verified([first, first + [0.0, 0.15, 0.0]], n_iter=3000)
    assert report.shared == ()


def test_the_summary_of_several_demonstrations_speaks_of_each():
    checks = tuple(DirectionCheck(k, reverse, True, 1.0, 0.0, 0.001, seconds, shown, "", corr)
                   for k, seconds, shown, corr in ((0, 8.0, 8.0, 0.95), (1, 21.0, 20.0, 0.91),
                                                   (2, 9.5, 10.0, float("nan")))
                   for reverse in (False, True))
    summary = VerificationReport(checks, 8, 8, 20.0).summary()
    assert summary.startswith("Verified: follows each of the 3 demonstrations forward and "
                              "reversed; 8/8 far starts return")
    assert "each takes 95%–105% of its demonstrated time" in summary
    assert "the speed correlating 0.91 or better" in summary


def test_going_back_step_after_step_is_the_wrong_way_a_hairpin_jump_is_not():
    spacing = 0.003
    ahead = np.full(100, spacing)
    assert wrong_way_fraction(ahead, spacing) == 0.0
    assert wrong_way_fraction(-ahead, spacing) == 1.0
    back_for_five = ahead.copy()
    back_for_five[40:45] = -spacing
    assert wrong_way_fraction(back_for_five, spacing) == pytest.approx(0.05)
    # an out-and-back's tip as the tracker sees it (seed 52 at 4 mm of noise): a place
    # behind, then a jump ahead, once a loop
    hairpin = ahead.copy()
    hairpin[[30, 80]] = -1.02 * spacing
    hairpin[[31, 81]] = 2.61 * spacing
    assert wrong_way_fraction(hairpin, spacing) == 0.0
    assert np.mean(hairpin < -0.3 * spacing) == 0.02  # what one step at a time counted


@given(st.lists(st.floats(-3.0, 3.0), min_size=1, max_size=60))
def test_the_wrong_way_fraction_counts_no_more_than_the_steps_that_go_back(steps):
    progress = np.array(steps) * 0.003
    fraction = wrong_way_fraction(progress, 0.003)
    assert 0.0 <= fraction <= np.mean(progress < -0.3 * 0.003)


def test_one_lap_that_strays_is_judged_against_the_mean_of_the_laps():
    # the hand strays 12 mm outwards once in the first of four laps: a model of the laps'
    # mean (here trained on the laps without the stray, so that it surely is one) is judged
    # against the mean of the strayed laps (3 mm out there), not against the first lap
    t, X, clean = make_demonstration("circle", seed=5, noise=0.001)
    centre = clean.mean(axis=0)
    radial = (clean - centre) / np.linalg.norm(clean - centre, axis=1, keepdims=True)
    bump = 0.012 * np.exp(-0.5 * ((np.arange(len(X)) - 120) / 12.0) ** 2)
    strayed = X + bump[:, None] * radial
    report = verify(fit_sequence(X, t=t), [strayed], times=[t])
    assert [c.problem for c in report.checks] == ["", ""], report.lines()


@pytest.mark.parametrize("dimension", [1, 2, 3, 4, 6])
def test_far_directions_are_distinct_nonzero_and_fit_the_space(dimension):
    directions = far_directions(dimension)
    assert directions.shape[1] == dimension and np.all(np.abs(directions).sum(axis=1) > 0)
    assert len({tuple(d) for d in directions}) == len(directions)
    # every sign pattern of the first (up to three) coordinates is a start direction
    corners = {tuple(np.sign(d[:3])) for d in directions if np.all(d[:3] != 0)}
    assert len(corners) == 2 ** min(dimension, 3)
    assert np.all(directions[:, 3:] == 0)


def test_small_noisy_shapes_verify_as_trained_once_their_steps_stay_above_the_noise(monkeypatch):
    # 6 cm circles and figure eights at 4 mm of hand noise: at 1/30 of their extent (2 mm)
    # the step is about twice the noise a smoothed point keeps, and at the floor of 0.6 the
    # model learns to stand still; three times the noise (preprocess.NOISE_SPACING) gives
    # steps of about 3.3 mm (at the default floor of 0.75 the six verify 6 and 4 times)
    verified, default = {}, preprocess.NOISE_SPACING
    settings = SequenceSettings(sigma_floor=0.6)
    for floor in (default, 0.0):
        monkeypatch.setattr(preprocess, "NOISE_SPACING", floor)
        verified[floor] = 0
        for shape in ("circle", "figure_eight"):
            for seed in (301, 302, 303):
                t, X, _ = make_demonstration(shape, size=0.06, noise=0.004, seed=seed)
                paths, times, spacing = timed_paths([X], SequenceSettings().preprocessing, [t])
                model = fit_prepared(paths, times, spacing, settings)
                verified[floor] += verify_prepared(model, paths, times, spacing).passed
    assert verified[default] >= 5 and verified[0.0] <= 2
