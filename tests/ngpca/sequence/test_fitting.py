"""Learning one model of one demonstration or several together (ngpca.sequence.fitting)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from numpy.testing import assert_allclose

from ngpca import NGPCA
from ngpca.datasets import make_demonstration, true_path
from ngpca.preprocess import Preprocessing, prepare, prepare_timed
from ngpca.sequence import (
    SEQUENCE_DEFAULTS,
    SequenceSettings,
    distance_to_path,
    fit_demonstrations,
    fit_sequence,
    learned_paths,
    prepared_paths,
    rollout,
    training_patterns,
    verify,
    windows,
)
from ngpca.sequence.fitting import (
    CLOSED_SMOOTHING,
    MAX_COARSENING,
    OPEN_SMOOTHING,
    capacity,
    least_spacing,
    prepare_demonstration,
    timed_paths,
    unit_shares,
)
from tests.helpers.models import train_together

_, SQUARE, _ = make_demonstration("square", n_samples=600, seed=0)
_, CIRCLE, _ = make_demonstration("circle", n_samples=600, size=0.06, seed=1,
                                  center=(0.25, 0.0, 0.36))
FAST = {"n_units": 12, "n_iter": 6000}
# how a closed motion is smoothed for a sequence model: twiced, CLOSED_SMOOTHING times wider
CLOSED = Preprocessing(smoothing=CLOSED_SMOOTHING * Preprocessing().smoothing)


def prepare_closed(X, settings: Preprocessing = CLOSED):
    return prepare(X, settings, twicing=True)


def train(demos, settings: SequenceSettings | None = None, **params):
    model = fit_demonstrations(demos, settings or SequenceSettings(), **params)
    return model, learned_paths(model, demos)


def test_one_demonstration_is_the_estimator_on_its_windows():
    model, paths = train([SQUARE], **FAST)
    Y, spacing = prepare_closed(SQUARE)
    settings = SequenceSettings()
    by_hand = NGPCA(**{**SEQUENCE_DEFAULTS, **FAST},
                    min_variance=(settings.sigma_floor * spacing) ** 2)
    by_hand.fit(windows(Y, settings.window))
    assert_allclose(model.estimator.centers_, by_hand.centers_)
    assert_allclose(paths[0], Y)


def test_several_demonstrations_share_one_spacing():
    paths, spacing = prepared_paths([SQUARE, CIRCLE], Preprocessing())
    own = prepare_closed(SQUARE)[1], prepare_closed(CIRCLE)[1]
    assert spacing == pytest.approx(min(max(own), MAX_COARSENING * min(own)))
    for Y in paths:
        assert_allclose(np.linalg.norm(np.diff(Y, axis=0), axis=1), spacing, rtol=0.05)


def test_windows_never_span_two_demonstrations():
    paths, spacing = prepared_paths([SQUARE, CIRCLE], Preprocessing())
    for window in (2, 3):
        P = training_patterns(paths, window)
        assert len(P) == sum(len(Y) - window + 1 for Y in paths)
        steps = np.linalg.norm(np.diff(P.reshape(len(P), window, 3), axis=1), axis=2)
        assert steps.max() < 1.1 * spacing  # the jump between the shapes is 16 cm


def circle_and_arc(seed: int):
    """A 6 cm circle shown for 4 laps and a 6 cm arc shown once, 16 cm apart, 2 mm noise."""
    tc, circle, _ = make_demonstration("circle", n_samples=1000, laps=4.0, size=0.06,
                                       noise=0.002, seed=seed, center=(0.25, -0.08, 0.2))
    ta, arc, _ = make_demonstration("arc", n_samples=300, size=0.06, noise=0.002,
                                    seed=seed + 50, center=(0.25, 0.08, 0.2))
    return [circle, arc], [tc, ta]


def test_each_path_gets_the_units_it_would_get_alone():
    _, arc, _ = make_demonstration("arc", n_samples=300, seed=2, center=(0.25, 0.0, 0.36))
    _, trefoil, _ = make_demonstration("trefoil", seed=5, center=(0.25, 0.2, 0.36))
    paths, _, spacing = timed_paths([SQUARE, arc, trefoil], Preprocessing())
    window = SequenceSettings().window
    alone = [capacity([Y], spacing, window)["n_units"] for Y in paths]
    assert capacity(paths, spacing, window)["n_units"] == sum(alone)
    assert list(unit_shares(paths, spacing, sum(alone), window)) == alone
    # twice as many: twice each, but never more than half a path's windows (the short arc)
    most = np.array([(len(Y) - window + 1) // 2 for Y in paths])
    doubled = unit_shares(paths, spacing, 2 * sum(alone), window)
    assert most[1] < 2 * alone[1] and doubled[1] == most[1]
    assert np.abs(doubled - 2 * np.array(alone))[[0, 2]].max() <= 1
    assert list(unit_shares(paths, spacing, 2, window)) == [1, 1, 1]  # at least one each
    few = [Y[:9] for Y in paths]  # 6 windows each: at most 3 units
    assert list(unit_shares(few, spacing, 100, window)) == [3, 3, 3]


def test_each_path_is_trained_as_it_would_be_alone():
    model, paths = train([SQUARE, CIRCLE], n_units=20, n_iter=4000)
    units = unit_shares(paths, model.metadata.spacing, 20, model.metadata.window)
    offset = 0
    for Y, k in zip(paths, units, strict=True):
        alone = NGPCA(**{**model.estimator.get_params(), "n_units": int(k),
                         "n_iter": round(4000 * k / 20)})
        alone.fit(windows(Y, model.metadata.window))
        assert_allclose(model.estimator.centers_[offset:offset + k], alone.centers_)
        assert_allclose(model.estimator.components_[offset:offset + k], alone.components_)
        offset += k
    assert offset == model.estimator.n_units == 20 and model.estimator.n_iter_ == 4000


@pytest.mark.parametrize("seed", [5, 6])
def test_an_open_path_beside_a_closed_one_rests_at_its_ends(seed):
    # trained on the windows of both at once, the arc's repeated to the circle's density,
    # the same units leave the arc by 6-12 mm (seeds 5-10); each path alone, all 6 rest
    demos, times = circle_and_arc(seed)
    model = fit_demonstrations(demos, times=times)
    report = verify(model, demos, times=times)
    arc_checks = [c for c in report.checks if c.demonstration == 1]
    assert len(arc_checks) == 2 and all(c.problem == "" for c in arc_checks), report.lines()
    model = train_together(model, [1, 4])
    report = verify(model, demos, times=times)
    assert any(c.problem for c in report.checks if c.demonstration == 1)


def test_several_demonstrations_are_trained_one_after_the_other_with_callbacks():
    seen = []
    model, paths = train([SQUARE, CIRCLE],
                         callback=lambda s, m: seen.append((s, len(m.centers_), m.n_iter)),
                         **FAST)
    window = SequenceSettings().window
    assert model.metadata.window == window and model.metadata.n_demonstrations == 2
    assert model.estimator.centers_.shape == (FAST["n_units"], 3 * window) and len(paths) == 2
    steps, units, totals = map(np.array, zip(*seen, strict=True))
    assert np.all(np.diff(steps) > 0) and steps[-1] == model.estimator.n_iter_ == FAST["n_iter"]
    assert set(totals) == {FAST["n_iter"]}  # progress against the whole training
    first = units[0]  # the first path's units, then both paths'
    assert 0 < first < FAST["n_units"] and set(units) == {first, FAST["n_units"]}


def test_stopping_during_the_second_path_keeps_the_units_trained_so_far():
    stop_at = FAST["n_iter"] * 3 // 4
    model, _ = train([SQUARE, CIRCLE], callback=lambda s, m: s >= stop_at, **FAST)
    first = unit_shares(learned_paths(model, [SQUARE, CIRCLE]),
                        model.metadata.spacing, FAST["n_units"], 4)[0]
    assert model.estimator.n_units == len(model.estimator.centers_) == FAST["n_units"]
    assert stop_at <= model.estimator.n_iter_ < FAST["n_iter"] and first < FAST["n_units"]


def test_reloaded_model_reprepares_the_same_paths():
    for demos in ([SQUARE], [SQUARE, CIRCLE]):
        model, paths = train(demos, **FAST)
        for again, path in zip(paths, prepared_paths(demos, Preprocessing())[0], strict=True):
            assert_allclose(again, path)


def test_raw_training_keeps_the_samples():
    settings = SequenceSettings(preprocessing=None)
    model, paths = train([SQUARE, CIRCLE], settings, **FAST)
    assert_allclose(paths[1], CIRCLE)
    assert model.metadata.preprocessing is None
    assert_allclose(learned_paths(model, [SQUARE])[0], SQUARE)


def test_the_start_point_decides_which_learned_path_is_reproduced():
    model, (square, circle) = train([SQUARE, CIRCLE], n_units=24, n_iter=20000)
    for start, own, other in ((square[0], square, circle), (circle[0], circle, square)):
        end = rollout(model, start + 0.003, 150).positions[-40:]
        assert distance_to_path(end, own).max() < 0.005
        assert distance_to_path(end, other).min() > 0.02


def test_nothing_to_train_on_says_what_to_do():
    with pytest.raises(ValueError, match="no demonstration"):
        fit_demonstrations([])


def test_demonstrations_of_different_dimension_are_refused():
    with pytest.raises(ValueError, match="share one dimension"):
        fit_demonstrations([SQUARE, SQUARE[:, :2]])


def test_the_metadata_names_the_demonstrations():
    model = fit_demonstrations([SQUARE, CIRCLE], names=["a.csv", "b.csv"], **FAST)
    meta = model.metadata
    assert meta.demonstrations == ("a.csv", "b.csv") and meta.n_demonstrations == 2
    assert meta.point_dim == 3 and meta.window == SequenceSettings().window


def test_a_path_shown_once_is_smoothed_wider_and_lies_nearer_its_planted_curve():
    settings = Preprocessing()
    wider = Preprocessing(smoothing=OPEN_SMOOTHING * settings.smoothing)
    off = {"as set": [], "open": []}
    for seed in range(20):
        t, X, clean = make_demonstration("arc", n_samples=300, noise=0.004, seed=100 + seed)
        (Y,), _, spacing = timed_paths([X], settings, [t])
        assert_allclose(Y, prepare_timed(X, t, replace(wider, spacing=spacing))[0])
        off["open"].append(distance_to_path(Y, true_path("arc")).max())
        plain = prepare_timed(X, t, replace(settings, spacing=spacing))[0]
        off["as set"].append(distance_to_path(plain, true_path("arc")).max())
    assert np.mean(off["open"]) < 0.9 * np.mean(off["as set"])
    # a closed motion is twiced: its laps average the noise
    (Y,), _, spacing = timed_paths([SQUARE], settings)
    assert_allclose(Y, prepare_closed(SQUARE, replace(CLOSED, spacing=spacing))[0])
    # and no smoothing stays none
    arc = make_demonstration("arc", n_samples=300, seed=1)[1]
    (Y,), _, spacing = timed_paths([arc], Preprocessing(smoothing=0.0))
    assert_allclose(Y, prepare(arc, Preprocessing(smoothing=0.0, spacing=spacing))[0])


def test_several_demonstrations_share_the_largest_own_spacing_within_bounds():
    def own(X, t):
        return prepare_demonstration(X, t, Preprocessing())[2]

    def common(*demos):
        return timed_paths([X for X, _ in demos], Preprocessing(), [t for _, t in demos])[2]

    t, _, circle = make_demonstration("circle", size=0.06, seed=8)
    _, _, arc = make_demonstration("arc", n_samples=1000, size=0.05, seed=9,
                                   center=(0.25, 0.16, 0.20))
    _, _, small = make_demonstration("circle", size=0.02, seed=9, center=(0.25, 0.16, 0.20))
    # clean: the larger of two own spacings, unless that is over MAX_COARSENING the smaller
    assert own(arc, t) < own(circle, t) < MAX_COARSENING * own(arc, t)
    assert common((circle, t), (arc, t)) == pytest.approx(own(circle, t))
    assert own(circle, t) > MAX_COARSENING * own(small, t)
    assert common((circle, t), (small, t)) == pytest.approx(MAX_COARSENING * own(small, t))
    # never below what the noisiest allows: a noisy circle beside a small clean arc
    t1, noisy, _ = make_demonstration("circle", size=0.06, noise=0.004, seed=8)
    floor = least_spacing(noisy, t1, Preprocessing())
    assert MAX_COARSENING * own(small, t) < floor <= own(noisy, t1)
    assert common((noisy, t1), (small, t)) == pytest.approx(floor)


@pytest.mark.parametrize("turn", [0.9, 1.2, 1.3])
def test_an_open_path_is_reproduced_to_its_end_as_to_its_start(turn):
    # resampled to a whole number of steps, a clean arc's end is kept as its start is:
    # stepping from the start, the last point used to lie up to a step short of the end
    a = np.linspace(0, turn * np.pi, 300)
    clean = np.c_[0.25 + 0 * a, 0.06 * np.cos(a), 0.2 + 0.06 * np.sin(a)]
    model = fit_sequence(clean)
    spacing = model.metadata.spacing
    end = rollout(model, clean[0], 200).positions[-1]
    start = rollout(model, clean[-1], 200, reverse=True).positions[-1]
    to_end, to_start = (np.linalg.norm(p - q) / spacing
                        for p, q in ((end, clean[-1]), (start, clean[0])))
    assert to_end < 0.35 and to_end == pytest.approx(to_start, abs=0.02)
