"""What a sequence model carries in its file: its learned paths and training snapshots."""

from __future__ import annotations

import io

import numpy as np
import pytest

from app.resources import load_sample
from ngpca import NGPCA
from ngpca.io import EXTRA_MAX_BYTES
from ngpca.sequence import (
    SequenceSettings,
    carried_paths,
    carried_snapshots,
    fit_demonstrations,
    prepared_paths,
    start_on,
)
from ngpca.sequence.carried import MAX_SNAPSHOTS, SnapshotRecorder, Snapshots, carry
from tests.helpers.models import random_model


@pytest.fixture(scope="module")
def two_paths_model():
    demos = [load_sample("square")[1], load_sample("circle")[1]]
    return demos, fit_demonstrations(demos, n_iter=3000, callback_every=100,
                                     names=["sq.csv", "ring"])


def test_a_fitted_model_carries_its_prepared_paths_through_its_file(two_paths_model):
    demos, model = two_paths_model
    expected, _ = prepared_paths(demos, SequenceSettings().preprocessing)
    again = NGPCA.from_bytes(model.to_bytes())
    paths = carried_paths(again)
    assert len(paths) == 2
    for path, truth in zip(paths, expected, strict=True):
        np.testing.assert_allclose(path, truth, atol=1e-6)  # float32 in the file


def test_training_snapshots_are_evenly_spread_bounded_and_end_with_the_model(two_paths_model):
    _, model = two_paths_model
    snaps = carried_snapshots(NGPCA.from_bytes(model.to_bytes()))
    # 3000 / 100 callbacks, and one more where each path's training ends between two
    assert 30 <= len(snaps) <= 32 and snaps.step[-1] == model.n_iter_
    assert np.all(np.diff(snaps.step) > 0)
    np.testing.assert_allclose(snaps.centers[-1], model.centers_, atol=1e-5)
    first = snaps.model_at(model, 0)
    assert first.n_iter_ == snaps.step[0] and first.centers_.shape == model.centers_.shape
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


def test_refitting_forgets_what_the_old_fit_carried(two_paths_model):
    demos, model = two_paths_model
    refit = NGPCA.from_bytes(model.to_bytes())
    refit.fit(np.random.default_rng(0).normal(size=(200, 12)))
    assert carried_paths(refit) == [] and carried_snapshots(refit) is None


def test_extra_arrays_are_checked():
    model = random_model(3, 4, 1, np.random.default_rng(1))
    with pytest.raises(ValueError, match="name"):
        model.set_extra("Bad Name", np.zeros(3))
    with pytest.raises(ValueError, match="NaN or inf"):
        model.set_extra("path_0", np.array([[0.0, np.nan]]))
    with pytest.raises(ValueError, match="numbers"):
        model.set_extra("path_0", np.array(["a", "b"]))
    with pytest.raises(ValueError, match="at most"):
        model.set_extra("big", np.zeros(EXTRA_MAX_BYTES // 4 + 1))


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
    carry(model, [long_path], snaps)
    assert carried_paths(model) == []
    kept = carried_snapshots(model)
    assert 2 <= len(kept) <= EXTRA_MAX_BYTES // per < 100
    assert kept.step[0] == 0 and kept.step[-1] == 99
    assert sum(a.nbytes for a in model.extras_.values()) <= EXTRA_MAX_BYTES
    carry(model, [np.zeros((50, 3))] * 40, None)  # more paths than are carried
    assert carried_paths(model) == []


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
    bare = random_model(4, 6, 2, np.random.default_rng(0))
    with pytest.raises(ValueError, match="carries no learned paths"):
        start_on(bare, 1)
