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
    SequenceMetadata,
    SequenceSettings,
    carried_paths,
    distance_to_path,
    fit_demonstrations,
    learned_paths,
    prepared_paths,
    rollout,
    training_patterns,
    windows,
)
from ngpca.sequence.fitting import (
    CLOSED_SMOOTHING,
    OPEN_SMOOTHING,
    balanced_patterns,
    timed_paths,
)
from ngpca.sequence.loops import arc_length, first_loop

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
    assert_allclose(model.centers_, by_hand.centers_)
    assert_allclose(paths[0], Y)


def test_several_demonstrations_share_the_smallest_spacing():
    paths, spacing = prepared_paths([SQUARE, CIRCLE], Preprocessing())
    assert spacing == pytest.approx(min(prepare_closed(SQUARE)[1], prepare_closed(CIRCLE)[1]))
    for Y in paths:
        assert_allclose(np.linalg.norm(np.diff(Y, axis=0), axis=1), spacing, rtol=0.05)


def test_windows_never_span_two_demonstrations():
    paths, spacing = prepared_paths([SQUARE, CIRCLE], Preprocessing())
    for window in (2, 3):
        P = training_patterns(paths, window)
        assert len(P) == sum(len(Y) - window + 1 for Y in paths)
        steps = np.linalg.norm(np.diff(P.reshape(len(P), window, 3), axis=1), axis=2)
        assert steps.max() < 1.1 * spacing  # the jump between the shapes is 16 cm


def test_paths_get_patterns_in_proportion_to_their_distinct_length():
    # the square goes round four times, the arc once: per metre of distinct motion the arc
    # has a quarter of the square's windows until they are repeated
    _, arc, _ = make_demonstration("arc", n_samples=300, seed=2, center=(0.25, 0.0, 0.36))
    paths, spacing = prepared_paths([SQUARE, arc], Preprocessing())
    window = 4
    lengths = [arc_length(first_loop(Y, spacing)[0])[-1] for Y in paths]
    plain = [len(Y) - window + 1 for Y in paths]
    P = balanced_patterns(paths, spacing, window)
    square_part = P[:plain[0]]
    assert_allclose(square_part, windows(paths[0], window))  # the densest path as it was
    repeats = (len(P) - plain[0]) / plain[1]
    assert repeats == round(plain[0] / lengths[0] / (plain[1] / lengths[1]))
    assert 3 <= repeats <= 5
    assert_allclose(P[plain[0]:].reshape(int(repeats), plain[1], -1)[-1],
                    windows(paths[1], window))
    assert_allclose(balanced_patterns(paths[:1], spacing, window),
                    training_patterns(paths[:1], window))  # one path: as it is


def test_a_path_shown_once_gets_its_share_of_the_units_beside_one_shown_four_times():
    # Neural Gas follows pattern density: unbalanced, the arc got 5-6 of these 39 units
    t_arc, arc, _ = make_demonstration("arc", seed=3)
    t_circle, circle, _ = make_demonstration("circle", seed=4, center=(0.25, 0.20, 0.20))
    model = fit_demonstrations([arc, circle], times=[t_arc, t_circle])
    arc_path, circle_path = carried_paths(model)
    points = model.centers_[:, -3:]
    on_arc = distance_to_path(points, arc_path) < distance_to_path(points, circle_path)
    share = arc_length(arc_path)[-1] / (arc_length(arc_path)[-1] +
                                        arc_length(first_loop(circle_path,
                                                              model.metadata_["spacing"])[0])[-1])
    # balanced, 10-13 of about 14.5 on seeds 3-8 (its end windows are fewer)
    assert share * model.n_units - 4 <= on_arc.sum() <= share * model.n_units + 3


def test_several_demonstrations_are_trained_together_with_callbacks():
    steps = []
    model, paths = train([SQUARE, CIRCLE], callback=lambda s, m: steps.append(s), **FAST)
    window = SequenceSettings().window
    assert model.metadata_["window"] == window and model.metadata_["n_demonstrations"] == 2
    assert model.centers_.shape == (FAST["n_units"], 3 * window) and len(paths) == 2
    assert steps and steps[-1] == model.n_iter_


def test_reloaded_model_reprepares_the_same_paths():
    for demos in ([SQUARE], [SQUARE, CIRCLE]):
        model, paths = train(demos, **FAST)
        for again, path in zip(paths, prepared_paths(demos, Preprocessing())[0], strict=True):
            assert_allclose(again, path)


def test_raw_training_keeps_the_samples():
    settings = SequenceSettings(preprocessing=None)
    model, paths = train([SQUARE, CIRCLE], settings, **FAST)
    assert_allclose(paths[1], CIRCLE)
    assert model.metadata_["preprocessing"] is None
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
    meta = SequenceMetadata.from_dict(model.metadata_)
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
