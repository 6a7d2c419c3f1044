"""A reproduction plays one motion: the recall considers only that motion's units.

Truths used: a model built here holding only one motion's units (its arrays sliced and set
anew, its timing sliced), and the shapes themselves (the shipped samples' learned paths),
judged by distance to the shape's own path and by the direction of travel along it.
"""

from __future__ import annotations

import numpy as np
import pytest

from app.resources import sample_path
from ngpca import NGPCA
from ngpca.datasets import make_demonstration
from ngpca.io import load_demo
from ngpca.sequence import (
    ANY_MOTION,
    Reproducer,
    SequenceModel,
    distance_to_path,
    fit_demonstrations,
    fit_motions,
    rollout,
)


@pytest.fixture(scope="module")
def two_paths() -> SequenceModel:
    """A circle and a square trained together, quickly (unverified)."""
    demos = [make_demonstration(shape, noise=0.001, seed=3)[1] for shape in ("circle", "square")]
    return fit_demonstrations(demos, names=["circle", "square"], n_iter=4000, seed=1)


def only(model: SequenceModel, k: int) -> SequenceModel:
    """A model holding only motion ``k``'s units: its arrays sliced and set on a new
    estimator, its per-unit timing sliced."""
    start, stop = model.motions[k].units
    est = model.estimator
    alone = NGPCA(**{**est.get_params(), "n_units": stop - start})
    alone.set_fitted(est.centers_[start:stop].copy(), est.components_[start:stop].copy(),
                     est.eigenvalues_[start:stop].copy(), est.sigma2_[start:stop].copy(),
                     variance_floor=est.variance_floor_)
    meta = model.metadata
    timing = {name: getattr(meta, name)[start:stop] for name in
              ("step_durations", "reverse_step_durations", "step_paces", "reverse_step_paces")}
    return SequenceModel(alone, meta.__class__(**{**meta.__dict__, **timing}))


def test_paths_trained_together_own_consecutive_units(two_paths):
    ranges = [m.units for m in two_paths.motions]
    assert ranges[0][0] == 0 and ranges[0][1] == ranges[1][0]
    assert ranges[-1][1] == two_paths.estimator.n_units


@pytest.mark.parametrize("k", [0, 1])
@pytest.mark.parametrize("reverse", [False, True])
def test_a_motions_recall_is_the_recall_of_a_model_of_its_units_alone(two_paths, k, reverse):
    alone = only(two_paths, k)
    first = two_paths.motions[k].units[0]
    rng = np.random.default_rng(k)
    path = two_paths.motions[k].paths[0]
    for start in (path[0], path[len(path) // 3] + rng.normal(0, 0.01, 3), path[0] + 0.3):
        played = rollout(two_paths, start, 120, reverse=reverse, motion=k)
        truth = rollout(alone, start, 120, reverse=reverse)
        np.testing.assert_array_equal(played.positions, truth.positions)
        np.testing.assert_array_equal(played.winners, truth.winners + first)
        np.testing.assert_array_equal(played.times, truth.times)
    # the step-by-step loop (another plant) too
    noisy = rollout(two_paths, path[5], 40, reverse=reverse, motion=k, noise=0.02, rng=4,
                    plant=lambda target, noise, rng: target * (1 + noise * (rng.random(3) - .5)))
    truth = rollout(alone, path[5], 40, reverse=reverse, noise=0.02, rng=4)
    np.testing.assert_array_equal(noisy.positions, truth.positions)


def test_any_is_the_papers_recall_over_all_units(two_paths):
    plain = SequenceModel(two_paths.estimator, two_paths.metadata)  # no motions recorded
    start = two_paths.motions[1].paths[0][7]
    a = rollout(two_paths, start, 150, motion=ANY_MOTION)
    b = rollout(plain, start, 150)
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.winners, b.winners)


def test_without_a_motion_the_start_chooses_one_and_the_run_keeps_it(two_paths):
    for k, motion in enumerate(two_paths.motions):
        others = np.vstack([m.paths[0] for j, m in enumerate(two_paths.motions) if j != k])
        path = motion.paths[0]
        start = path[np.argmax(distance_to_path(path, others))]  # well away from the others
        reproducer = Reproducer(two_paths, start)
        assert reproducer.motion == k
        assert np.argmin(reproducer.start_potentials(start)) == k
        winners = reproducer.run(200)[2]
        assert reproducer.motion == k
        assert np.all((winners >= motion.units[0]) & (winners < motion.units[1]))


def test_an_unknown_motion_is_named(two_paths):
    with pytest.raises(ValueError, match="no motion 'triangle'.*circle"):
        rollout(two_paths, np.zeros(3), 3, motion="triangle")
    with pytest.raises(ValueError, match="no motion 5"):
        Reproducer(two_paths, np.zeros(3), motion=5)


def progress_along(positions: np.ndarray, path: np.ndarray) -> np.ndarray:
    """Each step's cosine with the path's direction at the nearest point of the path (the
    path as learned: a loop in its demonstrated order)."""
    tangent = np.gradient(path, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    steps = np.diff(positions, axis=0)
    nearest = np.argmin(((positions[:-1, None] - path[None]) ** 2).sum(-1), axis=1)
    moved = np.linalg.norm(steps, axis=1)
    return (steps * tangent[nearest]).sum(1) / np.maximum(moved, 1e-12)


@pytest.mark.slow
def test_the_shipped_trio_trained_together_verifies_and_each_plays_on_its_own_shape():
    """The square, circle and figure eight share one centre and touch; trained together with
    every unit owned by one motion they verify, and each, played from its start, stays on
    its own shape and goes its demonstrated way (the paper's recall over all units leaves the
    square by tens of millimetres: what did not verify before)."""
    names = ("square", "circle", "figure_eight")
    loaded = [load_demo(sample_path(name)) for name in names]
    model = fit_motions([X for _, X in loaded], [t for t, _ in loaded], names)
    assert model.verified, model.report.summary()
    assert [m.kind for m in model.motions] == ["path"] * 3
    for k, ((_, X), motion) in enumerate(zip(loaded, model.motions, strict=True)):
        path = motion.paths[0]
        for reverse in (False, True):
            run = rollout(model, path[0], 300, reverse=reverse, motion=k).positions
            assert distance_to_path(run, X).max() < 0.005, (names[k], reverse)
            way = progress_along(run[20:], path)
            assert np.median(way) * (-1 if reverse else 1) > 0.8, (names[k], reverse)
    square = model.motions[0].paths[0]
    mixed = rollout(model, square[0], 300, motion=ANY_MOTION).positions
    assert distance_to_path(mixed, loaded[0][1]).max() > 0.02
