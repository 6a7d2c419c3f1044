"""Model and demonstration files: round trips, corrupted and foreign files, atomic writes."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from ngpca import NGPCA
from ngpca.files import atomic_write_bytes
from ngpca.io import demo_from_csv, demo_to_csv, load_demo, save_demo
from tests.helpers.models import random_model


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000), m=st.integers(1, 6), d=st.integers(2, 9))
def test_model_round_trip_keeps_every_array_and_parameter(seed, m, d):
    rng = np.random.default_rng(seed)
    model = random_model(m, d, int(rng.integers(1, d)), rng)
    back = NGPCA.from_bytes(model.to_bytes())
    for name in ("centers_", "components_", "eigenvalues_", "sigma2_"):
        np.testing.assert_array_equal(getattr(back, name), getattr(model, name))
    assert back.get_params() == model.get_params()
    x = rng.normal(size=d)
    known = np.arange(d) < d // 2
    np.testing.assert_array_equal(back.complete_masked(x, known)[0],
                                  model.complete_masked(x, known)[0])


def test_trained_model_saves_and_loads(tmp_path):
    X = np.random.default_rng(0).normal(size=(200, 4))
    model = NGPCA(n_units=3, n_components=2, n_iter=500).fit(X)
    model.save(tmp_path / "m.npz")
    back = NGPCA.load(tmp_path / "m.npz")
    np.testing.assert_array_equal(back.history_, model.history_)
    assert back.n_iter_ == 500
    assert list(tmp_path.iterdir()) == [tmp_path / "m.npz"]


def _npz(**arrays) -> bytes:
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return buffer.getvalue()


def test_corrupted_and_foreign_model_files_are_rejected(tmp_path):
    good = random_model(2, 4, 2, np.random.default_rng(0)).to_bytes()
    with pytest.raises(ValueError, match="not a readable .npz"):
        NGPCA.from_bytes(good[: len(good) // 2])
    with pytest.raises(ValueError, match="does not have: 'weights.npy'"):
        NGPCA.from_bytes(_npz(weights=np.zeros(3)))
    with np.load(io.BytesIO(good)) as npz:
        files = {k: npz[k] for k in npz.files}
    with pytest.raises(ValueError, match="not an NGPCA model"):
        NGPCA.from_bytes(_npz(**{**files, "meta": np.array(json.dumps({"format": "other"}))}))
    with pytest.raises(ValueError, match="version"):
        NGPCA.from_bytes(_npz(**{**files, "meta": np.array(json.dumps({"format": "ngpca-model",
                                                                        "version": 99}))}))
    files["sigma2_"] = np.array([np.nan, 1.0])
    with pytest.raises(ValueError, match="NaN"):
        NGPCA.from_bytes(_npz(**files))
    files["sigma2_"] = np.ones(3)
    with pytest.raises(ValueError, match="shape"):
        NGPCA.from_bytes(_npz(**files))
    with pytest.raises(ValueError, match="cannot read"):
        NGPCA.load(tmp_path / "missing.npz")


def test_pickled_arrays_are_never_loaded():
    objects = np.array([{"evil": 1}], dtype=object)
    buffer = io.BytesIO()
    np.savez(buffer, meta=np.array("{}"), centers_=objects)
    with pytest.raises(ValueError):
        NGPCA.from_bytes(buffer.getvalue())


def test_atomic_write_leaves_the_old_file_when_writing_fails(tmp_path, monkeypatch):
    target = tmp_path / "demo.csv"
    target.write_text("old")

    def failing_replace(src, dst):
        raise OSError("disk gone")

    monkeypatch.setattr("ngpca.files.os.replace", failing_replace)
    with pytest.raises(ValueError, match="disk gone"):
        atomic_write_bytes(target, b"new contents")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["demo.csv"]


finite = st.floats(-10, 10, allow_nan=False, width=64)


@settings(max_examples=30, deadline=None)
@given(X=arrays(np.float64, st.tuples(st.integers(3, 50), st.just(3)), elements=finite))
def test_demo_csv_round_trip(X):
    t = np.arange(len(X)) * 0.08
    t2, X2 = demo_from_csv(demo_to_csv(t, X))
    np.testing.assert_allclose(t2, t, rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(X2, X, rtol=1e-8, atol=1e-12)


@pytest.mark.parametrize("text, message", [
    ("", "empty"),
    ("a,b,c\n1,2,3\n", "lacks the column"),
    ("t,x,y\n0,1,2\n", "lacks the column\\(s\\) z"),
    ("t,x,y,z\n0,1,2,3\n1,1,2\n2,1,2,3\n", "expected 4 values"),
    ("t,x,y,z\n0,1,2,3\n1,1,oops,3\n2,1,2,3\n", "not a number"),
    ("t,x,y,z\n0,1,2,3\n1,1,nan,3\n2,1,2,3\n", "NaN"),
    ("t,x,y,z\n0,1,2,3\n", "at least 3"),
    ("t,x,y,z\n0,1,2,3\n0,1,2,3\n1,1,2,3\n", "increasing"),
])
def test_bad_demonstration_csv_says_what_is_wrong(text, message):
    with pytest.raises(ValueError, match=message):
        demo_from_csv(text)


def test_demo_columns_may_come_in_any_order_and_binary_files_are_refused(tmp_path):
    t, X = demo_from_csv("z,y,x,t,extra\n3,2,1,0,9\n6,5,4,1,9\n9,8,7,2,9\n")
    np.testing.assert_array_equal(X[0], [1, 2, 3])
    (tmp_path / "b.csv").write_bytes(b"\x89PNG\x00\xff\xfe")
    with pytest.raises(ValueError, match="not a text file"):
        load_demo(tmp_path / "b.csv")
    save_demo(tmp_path / "d.csv", t, X)
    np.testing.assert_array_equal(load_demo(tmp_path / "d.csv")[1], X)
