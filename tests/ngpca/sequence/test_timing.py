"""The demonstrated timing is kept: resampled points carry time, units their seconds per step,
reproductions report real time; capacity follows the path length; loops are found."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from ngpca import NGPCA
from ngpca.datasets import make_demonstration, true_path, varying_speed_phase
from ngpca.limits import MAX_UNITS
from ngpca.preprocess import Preprocessing, prepare_timed
from ngpca.sequence import (
    SAMPLE_PERIOD,
    SEQUENCE_DEFAULTS,
    Reproducer,
    SequenceMetadata,
    SequenceModel,
    SequenceSettings,
    capacity,
    fit_demonstrations,
    rollout,
    timed_paths,
)
from ngpca.sequence.fitting import POINTS_PER_UNIT, TURNING_PER_UNIT, step_timing
from ngpca.sequence.loops import arc_length, first_loop, loop_end
from ngpca.sequence.reproduce import MAX_STEP, MIN_STEP

T, CIRCLE, CLEAN = make_demonstration("circle", seed=21, speed_ratio=4.0)
PACED = fit_demonstrations([CIRCLE], times=[T], n_units=20, n_iter=4000)


def test_the_planted_phase_speed_varies_four_times():
    steady = np.linspace(0, 1, 20001)
    speed = np.gradient(varying_speed_phase(steady, 4.0), steady)
    assert speed.max() / speed.min() == pytest.approx(4.0, rel=0.01)
    assert varying_speed_phase(np.array([1.0, 2.0]), 4.0) == pytest.approx([1.0, 2.0])


def test_resampled_points_carry_the_demonstrated_time():
    t = np.linspace(0.0, 10.0, 200) ** 2 / 10  # decelerating clock: slow start in space
    X = np.c_[np.linspace(0.0, 0.2, 200), np.zeros((200, 2))]
    Y, times, spacing = prepare_timed(X, t, Preprocessing(smoothing=0, spacing=0.01))
    # along a straight line at constant sample spacing, time at x is t(x) exactly
    expected = np.interp(Y[:, 0], X[:, 0], t)
    np.testing.assert_allclose(times, expected, atol=1e-9)


def place_speeds(positions, durations, path, bins=40):
    """Mean speed in each of ``bins`` stretches of ``path`` (by the step's midpoint)."""
    steps = np.linalg.norm(np.diff(positions, axis=0), axis=1)
    _, index = cKDTree(path).query((positions[1:] + positions[:-1]) / 2)
    where = index * bins // len(path)
    return np.array([steps[where == k].sum() / durations[where == k].sum()
                     if (where == k).any() else np.nan for k in range(bins)])


def test_a_planted_varying_speed_is_reproduced():
    model = fit_demonstrations([CIRCLE], times=[T])
    path = true_path("circle")
    shown = place_speeds(CLEAN, np.diff(T), path)
    result = rollout(model, CLEAN[0], 500)
    reproduced = place_speeds(result.positions[50:], np.diff(result.times[50:]), path)
    ok = np.isfinite(reproduced)
    assert ok.mean() > 0.9
    assert np.corrcoef(shown[ok], reproduced[ok])[0, 1] > 0.9
    mean_shown = arc_length(CLEAN)[-1] / (T[-1] - T[0])
    mean_reproduced = arc_length(result.positions[50:])[-1] / np.ptp(result.times[50:])
    assert mean_reproduced == pytest.approx(mean_shown, rel=0.1)


def test_a_slower_hand_gives_slower_steps():
    # the same positions shown at half the speed: every step takes twice as long
    model = fit_demonstrations([CIRCLE], times=[T], n_units=20, n_iter=4000)
    slow = fit_demonstrations([CIRCLE], times=[2 * T], n_units=20, n_iter=4000)
    np.testing.assert_allclose(rollout(slow, CLEAN[0], 100).times,
                               2 * rollout(model, CLEAN[0], 100).times)


def test_timing_survives_save_and_load():
    model = fit_demonstrations([CIRCLE], times=[T], n_units=20, n_iter=4000)
    again = SequenceModel.from_bytes(model.to_bytes())
    np.testing.assert_allclose(rollout(again, CLEAN[0], 50).times,
                               rollout(model, CLEAN[0], 50).times)


def test_a_model_without_timing_takes_the_sample_period():
    model = fit_demonstrations([CIRCLE], n_units=20, n_iter=4000)
    model = model.with_metadata(step_durations=[], reverse_step_durations=[], step_paces=[],
                                reverse_step_paces=[])
    for reverse in (False, True):
        np.testing.assert_allclose(np.diff(rollout(model, CLEAN[0], 10, reverse=reverse).times),
                                   SAMPLE_PERIOD)


def test_each_direction_times_the_step_it_predicts():
    # one unit wins every window: its forward duration is the mean step into a window's last
    # point, its reversed duration the mean step out of its first point
    dt = np.linspace(0.05, 0.25, 59)  # the hand slows down all the way
    t = np.r_[0.0, np.cumsum(dt)]
    path = np.c_[np.linspace(0.0, 0.1, 60), np.zeros((60, 2))]
    one = NGPCA(n_units=1, n_components=2, n_iter=50).fit(np.c_[path[:-3], path[1:-2],
                                                                 path[2:-1], path[3:]])
    timing = step_timing(one, [path], [t], window=4)
    forward, reverse = timing["step_durations"], timing["reverse_step_durations"]
    assert forward[0] == pytest.approx(dt[2:].mean())
    assert reverse[0] == pytest.approx(dt[:-2].mean())
    assert forward[0] > reverse[0]


def test_a_planted_varying_speed_is_reproduced_reversed():
    model = fit_demonstrations([CIRCLE], times=[T])
    assert speed_correlation_on_the_circle(model, reverse=True) > 0.9


def test_bad_step_durations_are_named():
    model = fit_demonstrations([CIRCLE], n_units=20, n_iter=4000)
    for bad in ([0.1] * 19, [0.1] * 19 + [-1.0], [0.1] * 19 + [float("nan")]):
        with pytest.raises(ValueError, match="step_durations"):  # refused as set or as used
            rollout(model.with_metadata(step_durations=bad), CLEAN[0], 3)


def test_capacity_follows_the_distinct_path_length():
    paths, _, spacing = timed_paths([CIRCLE], Preprocessing())
    one = capacity(paths, spacing)
    assert one == {"n_units": SEQUENCE_DEFAULTS["n_units"], "n_iter": SEQUENCE_DEFAULTS["n_iter"]}
    # the same loop demonstrated twice as long (more laps) needs no more units
    _, longer, _ = make_demonstration("circle", n_samples=2000, laps=8, seed=3)
    paths2, _, spacing2 = timed_paths([longer], Preprocessing(spacing=spacing))
    assert capacity(paths2, spacing2)["n_units"] == one["n_units"]
    # six distinct loops need what each needs alone (4 points per unit), added up
    shapes = [make_demonstration(s, seed=k, center=(0.25, 0.0, 0.2 + 0.15 * k))[1]
              for k, s in enumerate(["square", "circle", "figure_eight"] * 2)]
    paths6, _, spacing6 = timed_paths(shapes, Preprocessing())
    six = capacity(paths6, spacing6)
    alone = [capacity([Y], spacing6)["n_units"] for Y in paths6]
    lengths = [arc_length(first_loop(Y, spacing6)[0])[-1] for Y in paths6]
    assert six["n_units"] == sum(alone)
    assert all(units >= max(one["n_units"], np.ceil(length / (4 * spacing6)))
               for units, length in zip(alone, lengths, strict=True))
    assert six["n_units"] > 4 * one["n_units"] and six["n_iter"] > 4 * one["n_iter"]
    model = fit_demonstrations(shapes, n_iter=2000)
    assert model.estimator.n_units == six["n_units"]


def test_capacity_follows_how_far_the_path_turns():
    # a trefoil's heading turns through two full turns a loop (4 pi): 52 units at 14 degrees
    # each, more than its length asks for (the same loop with the noise averaged out)
    _, X, _ = make_demonstration("trefoil", noise=0.0)
    paths, _, spacing = timed_paths([X], Preprocessing())
    by_length = arc_length(first_loop(paths[0], spacing)[0])[-1] / (POINTS_PER_UNIT * spacing)
    units = capacity(paths, spacing)["n_units"]
    assert by_length < 36 and 40 <= units <= np.ceil(4 * np.pi * 1.02 / TURNING_PER_UNIT)
    # a circle of the trefoil's length turns once: the length decides
    radius = arc_length(first_loop(paths[0], spacing)[0])[-1] / (2 * np.pi)
    angle = np.linspace(0, 8 * np.pi, 2000)
    circle = np.c_[0.25 + radius * np.cos(angle), radius * np.sin(angle), 0.2 + 0 * angle]
    paths_c, _, spacing_c = timed_paths([circle], Preprocessing(spacing=spacing))
    assert capacity(paths_c, spacing_c)["n_units"] == pytest.approx(by_length, abs=1.5)


def test_loops_close_where_the_path_comes_back_heading_its_way():
    phase = np.linspace(0, 3, 900, endpoint=False)
    eight = np.c_[np.sin(2 * np.pi * phase), np.sin(2 * np.pi * phase) * np.cos(2 * np.pi * phase)]
    # starts at the crossing: passing it again half a lap later does not close the loop
    assert loop_end(eight, 0.01) == pytest.approx(303, abs=3)
    line = np.r_[np.linspace(0, 1, 100), np.linspace(1, 0, 100)[1:]] * 0.3
    out_and_back = np.c_[np.r_[line, line[1:]], np.zeros(2 * len(line) - 1)]
    end = loop_end(out_and_back, 0.003)
    assert end is not None and end > 190  # back at the start and heading out again
    assert loop_end(np.c_[np.linspace(0, 1, 50), np.zeros(50)], 0.02) is None


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="demonstration 2: the demonstration does not move"):
        fit_demonstrations([CIRCLE, np.tile(CIRCLE[:1], (50, 1))])
    with pytest.raises(ValueError, match="share one dimension"):
        fit_demonstrations([CIRCLE, CIRCLE[:, :2]])
    with pytest.raises(ValueError, match="sample times"):
        fit_demonstrations([CIRCLE], times=[T[:-1]])
    with pytest.raises(ValueError, match="strictly increasing"):
        fit_demonstrations([CIRCLE], times=[T[::-1]])
    with pytest.raises(ValueError, match="2 lists of sample times for 1"):
        fit_demonstrations([CIRCLE], times=[T, T])


def without_paces(model):
    """``model`` as trained before paces were kept: one duration per unit."""
    return model.with_metadata(step_paces=[], reverse_step_paces=[])


def speed_correlation_on_the_circle(model, reverse):
    path = true_path("circle")
    shown = place_speeds(CLEAN, np.diff(T), path)
    result = rollout(model, CLEAN[0], 500, reverse=reverse)
    reproduced = place_speeds(result.positions[50:], np.diff(result.times[50:]), path)
    ok = np.isfinite(reproduced)
    assert ok.mean() > 0.9
    return np.corrcoef(shown[ok], reproduced[ok])[0, 1]


@pytest.mark.parametrize("reverse", [False, True], ids=["forward", "reverse"])
def test_paced_steps_keep_the_speed_where_the_reproduction_takes_shorter_steps(reverse):
    # a fat sigma floor: the reproduction's steps are shorter than the demonstrated spacing,
    # by an amount that varies within each unit. One duration per unit turns that into
    # speed (the correlation falls below the 0.9); a pace (seconds per metre)
    # times each step's length keeps the demonstrated speed of the place.
    model = fit_demonstrations([CIRCLE], SequenceSettings(sigma_floor=1.2), times=[T])
    assert speed_correlation_on_the_circle(model, reverse) > 0.95
    assert speed_correlation_on_the_circle(without_paces(model), reverse) < 0.9


def test_a_unit_s_pace_is_its_steps_seconds_over_their_length():
    # raw samples every 0.08 s of a hand slowing along a line: shorter and shorter steps
    dt = np.full(59, SAMPLE_PERIOD)
    t = np.r_[0.0, np.cumsum(dt)]
    x = np.r_[0.0, np.cumsum(np.linspace(0.004, 0.001, 59))]
    path = np.c_[x, np.zeros((60, 2))]
    one = NGPCA(n_units=1, n_components=2, n_iter=50).fit(np.c_[path[:-3], path[1:-2],
                                                                 path[2:-1], path[3:]])
    timing = step_timing(one, [path], [t], window=4)
    forward, reverse = timing["step_paces"], timing["reverse_step_paces"]
    steps = np.diff(x)
    assert forward[0] == pytest.approx(dt[2:].sum() / steps[2:].sum())
    assert reverse[0] == pytest.approx(dt[:-2].sum() / steps[:-2].sum())


@pytest.mark.parametrize("reverse", [False, True], ids=["forward", "reverse"])
def test_a_step_lasts_its_length_times_its_winner_s_pace(reverse):
    model = fit_demonstrations([CIRCLE], times=[T], n_units=20, n_iter=4000)
    meta = model.metadata
    paces = np.array(meta.reverse_step_paces if reverse else meta.step_paces)
    offset = np.array([0.03, -0.02, 0.01])
    x0 = CLEAN[0] + offset + np.array([0.02, 0.0, 0.01])  # off the path: long steps first
    reproducer = Reproducer(model, x0, reverse, offset=offset)
    with pytest.raises(ValueError, match="predict"):
        reproducer.duration(0)
    current, seconds, raw = x0, [], []
    for _ in range(60):
        target, winner = reproducer.predict()
        raw.append(np.linalg.norm(target - current))
        length = np.clip(raw[-1], MIN_STEP * meta.spacing, MAX_STEP * meta.spacing)
        seconds.append(reproducer.duration(winner))
        assert seconds[-1] == pytest.approx(paces[winner] * length, rel=1e-12)
        reproducer.observe(target)
        assert reproducer.duration(winner) == seconds[-1]  # observing does not change it
        current = target
    expected = np.diff(rollout(model, x0, 60, reverse, offset=offset).times)
    np.testing.assert_allclose(seconds, expected, rtol=1e-12)
    assert raw[0] > MAX_STEP * meta.spacing  # the first steps were long: their time capped


def test_a_model_saved_before_paces_keeps_one_duration_per_unit():
    model = without_paces(fit_demonstrations([CIRCLE], times=[T], n_units=20, n_iter=4000))
    with np.load(io.BytesIO(model.to_bytes())) as npz:
        files = {name: npz[name] for name in npz.files}
    meta = json.loads(str(files["meta"]))
    del meta["metadata"]["step_paces"], meta["metadata"]["reverse_step_paces"]  # an older file
    files["meta"] = np.array(json.dumps(meta))
    buffer = io.BytesIO()
    np.savez(buffer, **files)
    again = SequenceModel.from_bytes(buffer.getvalue())
    read = again.metadata
    assert read.step_paces == read.reverse_step_paces == ()
    for reverse in (False, True):
        result = rollout(again, CLEAN[0], 50, reverse=reverse)
        durations = np.array(read.reverse_step_durations if reverse else read.step_durations)
        np.testing.assert_allclose(np.diff(result.times), durations[result.winners], rtol=1e-12)


def test_paces_survive_save_and_load():
    model = fit_demonstrations([CIRCLE], times=[T], n_units=20, n_iter=4000)
    meta = model.metadata
    assert len(meta.step_paces) == len(meta.reverse_step_paces) == 20
    again = SequenceModel.from_bytes(model.to_bytes()).metadata
    assert again.step_paces == meta.step_paces
    assert again.reverse_step_paces == meta.reverse_step_paces
    # about the demonstration's mean seconds per metre
    mean_pace = (T[-1] - T[0]) / arc_length(CLEAN)[-1]
    assert np.median(meta.step_paces) == pytest.approx(mean_pace, rel=0.3)


@pytest.mark.parametrize("bad", [["0.1"], [-1.0], [float("nan")], [0.0], "fast",
                                 [1.0] * (MAX_UNITS + 1)])
@pytest.mark.parametrize("key", ["step_paces", "reverse_step_paces"])
def test_bad_step_paces_in_a_file_are_named(key, bad):
    with pytest.raises(ValueError, match=key):
        SequenceMetadata.from_dict({"window": 4, key: bad})


def test_paces_that_do_not_fit_the_model_are_named():
    model = fit_demonstrations([CIRCLE], n_units=20, n_iter=4000)
    with pytest.raises(ValueError, match="step_paces"):
        rollout(model.with_metadata(step_paces=[30.0] * 19), CLEAN[0], 3)
    with pytest.raises(ValueError, match="spacing"):
        rollout(model.with_metadata(step_paces=[30.0] * 20, spacing=None), CLEAN[0], 3)


@settings(max_examples=50, deadline=None)
@given(lengths=st.lists(st.floats(0.0, 1e3), min_size=1, max_size=20),
       winner=st.integers(0, 19), reverse=st.booleans())
def test_a_paced_step_s_seconds_grow_with_its_length_within_the_bounds(lengths, winner,
                                                                       reverse):
    reproducer = Reproducer(PACED, CLEAN[0], reverse)
    meta = PACED.metadata
    pace = (meta.reverse_step_paces if reverse else meta.step_paces)[winner]
    lengths = np.sort(np.array(lengths)) * meta.spacing
    seconds = reproducer.seconds(np.full(len(lengths), winner), lengths)
    assert np.all(np.diff(seconds) >= 0)
    low, high = pace * MIN_STEP * meta.spacing, pace * MAX_STEP * meta.spacing
    assert np.all((seconds >= low * (1 - 1e-15)) & (seconds <= high * (1 + 1e-15)))


@settings(max_examples=50, deadline=None)
@given(paces=st.lists(st.floats(1e-6, 1e6), max_size=MAX_UNITS))
def test_any_positive_paces_round_trip_through_the_metadata(paces):
    meta = SequenceMetadata(window=4, spacing=0.003, step_paces=tuple(paces),
                            reverse_step_paces=tuple(reversed(paces)))
    again = SequenceMetadata.from_dict(json.loads(json.dumps(meta.to_dict())))
    assert again == meta
