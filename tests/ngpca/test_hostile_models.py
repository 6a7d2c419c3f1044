"""Hostile model files: crafted, damaged and degenerate ``.npz`` files are refused with a
``ValueError`` naming the file, before anything large is read (issue 10)."""

from __future__ import annotations

import io
import json
import os
import tracemalloc
import zipfile

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import array_shapes, arrays, scalar_dtypes

from ngpca import NGPCA
from ngpca._json import parse_json
from ngpca.limits import MAX_JSON_DEPTH
from ngpca.model_file import MODEL_MEMBERS
from ngpca.sequence import SequenceModel, fit_sequence, rollout
from tests.helpers.models import random_model

SOURCE = "crafted.npz"


def _members(model: NGPCA) -> dict[str, np.ndarray]:
    with np.load(io.BytesIO(model.to_bytes())) as npz:
        return {k: npz[k] for k in npz.files}


def _npz(files: dict) -> bytes:
    buffer = io.BytesIO()
    np.savez(buffer, **files)
    return buffer.getvalue()


def _with_meta(files: dict, meta) -> bytes:
    return _npz({**files, "meta": np.array(json.dumps(meta))})


def _meta(files: dict) -> dict:
    return json.loads(str(files["meta"]))


@pytest.fixture(scope="module")
def good():
    return _members(random_model(3, 4, 2, np.random.default_rng(1)))


@pytest.fixture(scope="module")
def sequence_files():
    t = np.linspace(0, 2 * np.pi, 120)
    X = 0.1 * np.c_[np.cos(t), np.sin(t), 0 * t] + [0.3, 0, 0.2]
    return _members(fit_sequence(X, n_iter=2000, n_units=10))


def _refused(data: bytes, match: str) -> None:
    for reader in (NGPCA, SequenceModel):
        with pytest.raises(ValueError, match=match) as info:
            reader.from_bytes(data, source=SOURCE)
        assert SOURCE in str(info.value)


@pytest.mark.parametrize(("meta", "match"), [
    ([1, 2], "list, not a JSON object"),
    (3.5, "float, not a JSON object"),
    ("text", "str, not a JSON object"),
    (None, "NoneType"),
    ({"format": "ngpca-model", "version": 1}, "training parameters"),
    ({"format": "ngpca-model", "version": 1, "params": [1]}, "training parameters"),
    ({"format": "ngpca-model", "version": "1", "params": {}}, "version"),
])
def test_metadata_of_the_wrong_type_is_refused(good, meta, match):
    _refused(_with_meta(good, meta), match)


@pytest.mark.parametrize(("change", "match"), [
    ({"n_iter_": "many"}, "n_iter_"),
    ({"n_iter_": -1}, "n_iter_"),
    ({"variance_floor_": "x"}, "variance_floor_"),
    ({"variance_floor_": -1.0}, "variance_floor_"),
    ({"metadata": [1]}, "'metadata' must be a JSON object"),
])
def test_typed_metadata_fields(good, change, match):
    _refused(_with_meta(good, {**_meta(good), **change}), match)


@pytest.mark.parametrize(("params", "match"), [
    ({"min_variance": "x"}, "min_variance"),
    ({"min_variance": [1]}, "min_variance"),
    ({"seed": "abc"}, "seed"),
    ({"seed": -3}, "seed"),
    ({"rho": [1e300, 1e-300]}, "rho"),
    ({"rho": "ab"}, "rho"),
    ({"eps": [0.5, "a"]}, "eps"),
    ({"n_components": 0}, "n_components"),
    ({"n_components": "2"}, "n_components"),
    ({"n_units": 0}, "n_units"),
    ({"ranking": 3}, "ranking"),
    ({"surprise": 1}, "unknown training parameters"),
])
def test_bad_parameters_are_value_errors(good, params, match):
    meta = _meta(good)
    _refused(_with_meta(good, {**meta, "params": {**meta["params"], **params}}), match)


def test_deeply_nested_metadata_is_refused_before_parsing(good):
    deep = "[" * 100_000 + "]" * 100_000
    text = json.dumps({**_meta(good)})[:-1] + f', "metadata": {{"x": {deep}}}}}'
    _refused(_npz({**good, "meta": np.array(text)}), "nests")
    assert parse_json("[" * MAX_JSON_DEPTH + "]" * MAX_JSON_DEPTH, "ok") is not None


@pytest.mark.parametrize("array", [
    np.array(["a", "b"]), np.array([1 + 2j, 3j]), np.array([True, False]),
    np.array([b"xy"]), np.zeros(2, dtype=[("a", float)]),
])
def test_arrays_that_are_not_numbers_are_refused(good, array):
    _refused(_npz({**good, "sigma2_": array}), "must hold numbers")


def test_object_arrays_are_refused_without_unpickling(good):
    evil = np.array([{"evil": 1}], dtype=object)
    buffer = io.BytesIO()
    np.savez(buffer, **{**good, "centers_": evil}, allow_pickle=True)
    _refused(buffer.getvalue(), "must hold numbers")


def test_unknown_members_are_refused(good):
    _refused(_npz({**good, "extra": np.zeros(3)}), "does not have: 'extra.npy'")
    raw = io.BytesIO(_npz(good))
    with zipfile.ZipFile(raw, "a") as archive:
        archive.writestr("notes.txt", "hello")
    _refused(raw.getvalue(), "notes.txt")


def test_a_member_claiming_gigabytes_is_refused_without_reading_it(good):
    """A header for 2 GiB of float64 with almost no data: refused from the header alone."""
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f8", "fortran_order": False, "shape": (2**27, 2)})
    files = {k: v for k, v in good.items() if k != "history_"}
    raw = io.BytesIO(_npz(files))
    with zipfile.ZipFile(raw, "a", compression=zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("history_.npy", header.getvalue() + bytes(1024))
    tracemalloc.start()
    _refused(raw.getvalue(), "would take")
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 20 * 2**20


def test_a_zip_bomb_member_is_refused_from_its_declared_size(good):
    raw = io.BytesIO(_npz(good))
    with zipfile.ZipFile(raw, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name, value in good.items():
            buf = io.BytesIO()
            np.save(buf, value)
            archive.writestr(f"{name}.npy", buf.getvalue())
        header = io.BytesIO()
        np.lib.format.write_array_header_1_0(
            header, {"descr": "<f8", "fortran_order": False, "shape": (2**25 + 1,)})
    raw2 = io.BytesIO()
    with zipfile.ZipFile(raw2, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name, value in good.items():
            if name != "sigma2_":
                buf = io.BytesIO()
                np.save(buf, value)
                archive.writestr(f"{name}.npy", buf.getvalue())
        with archive.open("sigma2_.npy", "w", force_zip64=True) as member:
            member.write(header.getvalue())
            chunk = bytes(2**20)
            for _ in range(300):  # 300 MiB of zeros, ~300 kB compressed
                member.write(chunk)
    assert len(raw2.getvalue()) < 2 * 2**20
    _refused(raw2.getvalue(), "MiB|bytes")


def test_duplicate_and_missing_members(good):
    _refused(_npz({k: v for k, v in good.items() if k != "sigma2_"}), "lacks sigma2_")
    raw = io.BytesIO(_npz(good))
    with pytest.warns(UserWarning), zipfile.ZipFile(raw, "a") as archive:
        archive.writestr("sigma2_.npy", b"x")
    _refused(raw.getvalue(), "twice")


def test_damaged_member_data_is_a_value_error(good):
    data = bytearray(_npz(good))
    start = data.index(b"sigma2_.npy") + len("sigma2_.npy") + 128  # its first value
    data[start:start + 8] = b"\xff" * 8
    with pytest.raises(ValueError):
        NGPCA.from_bytes(bytes(data), source=SOURCE)


@pytest.mark.parametrize(("name", "make", "match"), [
    ("centers_", lambda f: f["centers_"][:0], "m >= 1 units"),
    ("sigma2_", lambda f: np.full_like(f["sigma2_"], 5e-324), "sigma2_|variances"),
    ("sigma2_", lambda f: f["sigma2_"] * 1e-20, "sigma2_ is"),
    ("eigenvalues_", lambda f: -f["eigenvalues_"], "positive"),
    ("components_", lambda f: f["components_"] * 1.01, "orthonormal"),
    ("components_", lambda f: np.ones_like(f["components_"]), "orthonormal"),
    ("centers_", lambda f: f["centers_"] * 1e200, "magnitude"),
    ("history_", lambda f: np.zeros((3, 3)), "history_"),
])
def test_degenerate_models_are_refused(good, name, make, match):
    _refused(_npz({**good, name: make(good)}), match)


@pytest.mark.parametrize("window", [0, 1, None, [2], "4", 2.5])
def test_a_bad_sequence_window_is_refused_where_it_is_used(sequence_files, window):
    meta = _meta(sequence_files)
    meta["metadata"]["window"] = window
    with pytest.raises(ValueError, match="window"):  # on reading it, or at the latest on use
        rollout(SequenceModel.from_bytes(_with_meta(sequence_files, meta), source=SOURCE),
                [0.4, 0.0, 0.2], 5)


# -- the guarantee under fuzzing -----------------------------------------------------------
def _check_guarantee(data: bytes) -> None:
    """Either a ValueError naming the source, or a model whose recall is finite."""
    try:
        model = SequenceModel.from_bytes(data, source=SOURCE).estimator
    except ValueError as exc:
        assert SOURCE in str(exc)
        return
    d = model.n_features_in_
    for x in (model.centers_[0], np.zeros(d)):
        z, unit = model.complete_masked(x, np.arange(d) < max(d // 2, 1))
        assert np.isfinite(z).all() and 0 <= unit < len(model.centers_)


def test_a_zip_of_a_version_python_cannot_read_is_refused_with_a_reason(good):
    raw = bytearray(_npz(good))
    entry = raw.find(b"PK\x01\x02")  # the first central directory entry
    raw[entry + 6 : entry + 8] = (99).to_bytes(2, "little")  # "needs zip version 9.9"
    with pytest.raises(ValueError, match="its zip archive uses zip file version 9.9"):
        NGPCA.from_bytes(bytes(raw))
    _check_guarantee(bytes(raw))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_fuzz_mutated_bytes(good, data):
    raw = bytearray(_npz(good))
    for _ in range(data.draw(st.integers(1, 8))):
        kind = data.draw(st.sampled_from(["flip", "cut", "insert"]))
        at = data.draw(st.integers(0, len(raw) - 1))
        if kind == "flip":
            raw[at] = data.draw(st.integers(0, 255))
        elif kind == "cut":
            del raw[at:at + data.draw(st.integers(1, 64))]
        else:
            raw[at:at] = data.draw(st.binary(min_size=1, max_size=32))
        if not raw:
            break
    _check_guarantee(bytes(raw))


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(name=st.sampled_from(sorted(set(MODEL_MEMBERS) - {"meta"})),
       array=arrays(scalar_dtypes(), array_shapes(min_dims=0, max_dims=4, max_side=5)))
def test_fuzz_mutated_arrays(good, name, array):
    _check_guarantee(_npz({**good, name: array}))


json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=5),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=5), inner,
                                                                max_size=3),
    max_leaves=10)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(where=st.sampled_from(["top", "params", "metadata"]),
       key=st.sampled_from(["format", "version", "params", "n_iter_", "variance_floor_",
                            "metadata", "n_units", "n_components", "eps", "rho", "seed",
                            "min_variance", "window", "point_dim", "preprocessing",
                            "spacing"]),
       value=json_values)
def test_fuzz_mutated_metadata(sequence_files, where, key, value):
    meta = _meta(sequence_files)
    target = meta if where == "top" else meta.setdefault(where, {})
    if isinstance(target, dict):
        target[key] = value
    data = _with_meta(sequence_files, meta)
    _check_guarantee(data)
    try:
        model = SequenceModel.from_bytes(data, source=SOURCE)
    except ValueError:
        return
    try:
        result = rollout(model, model.estimator.centers_[0][:3], 3)
    except ValueError:
        return
    assert np.isfinite(result.positions).all()


@pytest.mark.parametrize("kind", ["fifo", "directory", "device"])
def test_special_files_are_refused_as_models_without_reading(tmp_path, kind):
    path = tmp_path / "model.npz"
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "directory":
        path.mkdir()
    else:
        path = "/dev/zero"
    with pytest.raises(ValueError, match="not a regular file"):
        NGPCA.load(path)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data(), name=st.sampled_from(["centers_", "components_", "eigenvalues_",
                                             "sigma2_"]))
def test_fuzz_mutated_values_of_the_right_shape(good, data, name):
    """Values anywhere in float64 (tiny, huge, subnormal, NaN) in arrays of valid shapes."""
    array = data.draw(arrays(np.float64, good[name].shape,
                             elements=st.floats(allow_nan=True, allow_infinity=True,
                                                allow_subnormal=True, width=64)))
    _check_guarantee(_npz({**good, name: array}))
