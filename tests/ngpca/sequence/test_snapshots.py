"""What a sequence model keeps beside its units and in its file: its learned paths (motions)
and training snapshots."""

from __future__ import annotations

import io

import numpy as np
import pytest

from app.resources import load_sample
from ngpca import NGPCA
from ngpca.model_file import EXTRA_MAX_BYTES
from ngpca.sequence import (
    Motion,
    SequenceMetadata,
    SequenceModel,
    SequenceSettings,
    carried_paths,
    carried_snapshots,
    fit_demonstrations,
    prepared_paths,
    start_on,
)
from ngpca.sequence.snapshots import MAX_SNAPSHOTS, SnapshotRecorder, Snapshots
from tests.helpers.models import random_model


@pytest.fixture(scope="module")
def two_paths_model():
    demos = [load_sample("square")[1], load_sample("circle")[1]]
    return demos, fit_demonstrations(demos, n_iter=3000, callback_every=100,
                                     names=["sq.csv", "ring"])


def test_a_fitted_model_carries_its_prepared_paths_through_its_file(two_paths_model):
    demos, model = two_paths_model
    expected, _ = prepared_paths(demos, SequenceSettings().preprocessing)
    again = SequenceModel.from_bytes(model.to_bytes())
    paths = carried_paths(again)
    assert [(m.name, m.kind) for m in again.motions] == [("sq.csv", "path"), ("ring", "path")]
    assert len(paths) == 2
    for path, truth in zip(paths, expected, strict=True):
        np.testing.assert_allclose(path, truth, atol=1e-6)  # float32 in the file


def test_training_snapshots_are_evenly_spread_bounded_and_end_with_the_model(two_paths_model):
    _, model = two_paths_model
    snaps = carried_snapshots(SequenceModel.from_bytes(model.to_bytes()))
    estimator = model.estimator
    # 3000 / 100 callbacks, and one more where each path's training ends between two
    assert 30 <= len(snaps) <= 32 and snaps.step[-1] == estimator.n_iter_
    assert np.all(np.diff(snaps.step) > 0)
    np.testing.assert_allclose(snaps.centers[-1], estimator.centers_, atol=1e-5)
    first = snaps.model_at(estimator, 0)
    assert first.n_iter_ == snaps.step[0] and first.centers_.shape == estimator.centers_.shape
    # the units move during training: the first snapshot is not the last
    assert np.abs(snaps.centers[0] - snaps.centers[-1]).max() > 1e-3


def test_the_recorder_keeps_at_most_its_limit_and_always_the_last():
    rng = np.random.default_rng(0)
    model = random_model(4, 6, 2, rng)
    recorder = SnapshotRecorder()
    for step in range(1, 1001):
        recorder.record(step, model)
    snaps = recorder.snapshots()
    assert len(snaps) <= MAX_SNAPSHOTS and snaps.step[-1] == 1000
    gaps = np.diff(snaps.step[:-1])
    assert gaps.min() == gaps.max()  # evenly spread


def test_the_estimator_of_a_sequence_file_is_a_plain_estimator(two_paths_model):
    _, model = two_paths_model
    estimator = NGPCA.from_bytes(model.to_bytes())
    assert not hasattr(estimator, "metadata_") and not hasattr(estimator, "extras_")
    estimator.set_params(n_iter=500).fit(np.random.default_rng(0).normal(size=(200, 12)))
    assert estimator.n_iter_ == 500 and estimator.get_params()["n_iter"] == 500
    with pytest.raises(ValueError, match="unknown NGPCA parameter"):
        estimator.set_params(windows=3)


def test_motions_and_snapshots_are_checked():
    estimator = random_model(3, 6, 1, np.random.default_rng(1))
    with pytest.raises(ValueError, match="NaN or inf"):
        Motion.path("a", np.array([[0.0, np.nan, 0.0]] * 2))
    with pytest.raises(ValueError, match="kind"):
        Motion("a", "dance", (np.zeros((2, 3)),))
    with pytest.raises(ValueError, match="holds one path"):
        Motion("a", "path", (np.zeros((2, 3)), np.zeros((2, 3))))
    with pytest.raises(ValueError, match=r"shape \(N, 3\)"):
        Motion("a", "skill", (np.zeros((2, 3)), np.zeros((1, 3))))
    with pytest.raises(ValueError, match="at most"):
        SequenceModel(estimator, SequenceMetadata(), [Motion.path("a", np.zeros((2, 3)))] * 33)
    with pytest.raises(ValueError, match="at most"):
        SequenceModel(estimator, SequenceMetadata(),
                      [Motion.path("a", np.zeros((EXTRA_MAX_BYTES // 24 + 1, 3)))])
    bad = Snapshots(np.arange(2.0), np.zeros((2, 4, 6)), np.zeros((2, 4, 6, 1)),
                    np.ones((2, 4, 1)), np.ones((2, 4)))
    with pytest.raises(ValueError, match="snapshot centers"):
        SequenceModel(estimator, SequenceMetadata(), snapshots=bad)


def test_a_skill_keeps_its_demonstrations_together_through_its_file():
    estimator = random_model(3, 6, 1, np.random.default_rng(4))
    shown = [np.c_[np.linspace(0, 1, n), np.zeros((n, 2))] for n in (5, 7)]
    motions = [Motion.path("loop", np.ones((4, 3))), Motion("reach", "skill", tuple(shown))]
    model = SequenceModel(estimator, SequenceMetadata(window=2), motions)
    back = SequenceModel.from_bytes(model.to_bytes())
    assert [(m.name, m.kind, len(m.paths)) for m in back.motions] == \
        [("loop", "path", 1), ("reach", "skill", 2)]
    np.testing.assert_array_equal(back.motions[1].paths[1], shown[1])
    np.testing.assert_array_equal(back.motions[1].goal, [1.0, 0.0, 0.0])


def test_a_file_with_a_bad_extra_array_is_refused():
    model = random_model(3, 4, 1, np.random.default_rng(2))
    with np.load(io.BytesIO(model.to_bytes())) as npz:
        files = {name: npz[name] for name in npz.files}
    files["extra.path_0"] = np.array([[np.inf, 0.0, 0.0]])
    buffer = io.BytesIO()
    np.savez(buffer, **files)
    with pytest.raises(ValueError, match="upload.npz: extra array 'path_0' holds NaN"):
        NGPCA.from_bytes(buffer.getvalue(), source="upload.npz")


def test_what_does_not_fit_the_budget_is_left_out_or_thinned_never_refused():
    model = random_model(400, 12, 2, np.random.default_rng(0))
    per = 8 * (1 + 400 * (12 + 24 + 2 + 1))
    snaps = Snapshots(np.arange(100.0), np.zeros((100, 400, 12)), np.zeros((100, 400, 12, 2)),
                      np.ones((100, 400, 2)), np.ones((100, 400)))
    long_path = np.zeros((EXTRA_MAX_BYTES // 8, 3))  # alone it would fill the whole budget
    trained = SequenceModel.trained(model, SequenceMetadata(window=4), [long_path], snaps)
    assert carried_paths(trained) == []
    kept = carried_snapshots(trained)
    assert 2 <= len(kept) <= EXTRA_MAX_BYTES // per < 100
    assert kept.step[0] == 0 and kept.step[-1] == 99
    assert len(trained.to_bytes()) <= EXTRA_MAX_BYTES + 2 * per + 8 * model.centers_.size * 40
    many = SequenceModel.trained(model, SequenceMetadata(window=4), [np.zeros((50, 3))] * 40,
                                 None)  # more paths than are carried
    assert carried_paths(many) == []


def test_a_start_on_a_learned_demonstration_by_number_or_name(two_paths_model):
    demos, model = two_paths_model
    square, circle = prepared_paths(demos, SequenceSettings().preprocessing)[0]
    np.testing.assert_allclose(start_on(model, 1), square[0], atol=1e-6)
    np.testing.assert_allclose(start_on(model, "1"), square[0], atol=1e-6)
    np.testing.assert_allclose(start_on(model, "ring"), circle[0], atol=1e-6)
    np.testing.assert_allclose(start_on(model, 2, reverse=True), circle[-1], atol=1e-6)
    for unknown in (0, 3, "3", "circle", True, 1.0):
        with pytest.raises(ValueError, match=r"it learned 1 \(sq.csv\), 2 \(ring\)"):
            start_on(model, unknown)
    bare = SequenceModel(random_model(4, 6, 2, np.random.default_rng(0)))
    with pytest.raises(ValueError, match="carries no learned paths"):
        start_on(bare, 1)
