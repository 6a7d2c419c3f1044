"""Checks on uploaded demonstrations and models (app.studio.uploads)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from app.arm.kinematics import Arm
from app.studio.uploads import check_path, demonstration_from_bytes, model_from_upload
from ngpca.datasets import make_demonstration
from ngpca.io import demo_to_csv
from ngpca.sequence import fit_sequence

ARM = Arm.load()
T, X, _ = make_demonstration("square", n_samples=200, seed=1)
GOOD = demo_to_csv(T, X).encode()


def test_a_good_csv_comes_back_as_times_and_points():
    t, Xb = demonstration_from_bytes(GOOD, "square.csv", ARM)
    assert_allclose(t, T, atol=1e-9)
    assert_allclose(Xb, X, atol=1e-9)


def test_a_byte_order_mark_is_accepted():
    t, _ = demonstration_from_bytes(b"\xef\xbb\xbf" + GOOD, "excel.csv", ARM)
    assert len(t) == len(T)


@pytest.mark.parametrize(("content", "message"), [
    (b"\x89PNG\r\n\x1a\n\x00\x00\xff\xfe", "not a text file"),
    (b"t,x,y,z\x00\x00\n", "binary"),
    (b"time,a,b\n0,1,2\n", "lacks the column"),
    (b"t,x,y,z\n0,0.2,0,0.2\n0.08,0.2,0,nan\n", "line 3: 'nan'"),
    (b"t,x,y,z\n0,0.2,0,0.2\n", "has 1 point; at least 10"),
    (b"t,x,y,z\n" + b"".join(f"{i},0.2,0,0.2\n".encode() for i in range(9)) + b"9,0.2,0,nan\n",
     "NaN"),
    (b"t,x,y,z\n" + b"".join(f"{i},0.25,0.0,0.2\n".encode() for i in range(20)), "spans only"),
])
def test_bad_uploads_say_what_is_wrong(content, message):
    with pytest.raises(ValueError, match=message):
        demonstration_from_bytes(content, "bad.csv", ARM)


def test_a_path_out_of_reach_is_refused_with_the_first_bad_point():
    far = X + np.array([1.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"leaves the arm's reach.*point 1 \(1\.2"):
        check_path(far, "far.csv", ARM)


def test_a_partly_reachable_path_names_its_first_unreachable_point():
    partly = X.copy()
    partly[150:] += np.array([0.0, 0.0, 2.0])
    with pytest.raises(ValueError, match="point 151"):
        check_path(partly, "partly.csv", ARM)


def test_a_model_file_round_trips_and_other_files_are_refused():
    model = fit_sequence(X, n_units=5, n_iter=1000, backend="numpy")
    assert_allclose(model_from_upload(model.to_bytes(), "m.npz").estimator.centers_,
                    model.estimator.centers_)
    with pytest.raises(ValueError, match="not a readable .npz"):
        model_from_upload(GOOD, "square.csv")


def test_a_model_of_2d_points_is_refused():
    flat = fit_sequence(X[:, :2], n_units=5, n_iter=1000, backend="numpy")
    with pytest.raises(ValueError, match="2-D points"):
        model_from_upload(flat.to_bytes(), "flat.npz")
