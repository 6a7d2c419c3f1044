"""Hostile demonstration CSVs: special files, oversize files, malformed rows and numbers are
refused with a message naming the file and the line (issue 10)."""

from __future__ import annotations

import os
import threading

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ngpca.io import demo_from_bytes, demo_from_csv, demo_to_csv, load_demo
from ngpca.limits import MAX_DEMO_BYTES

GOOD = "t,x,y,z\n" + "".join(f"{i * 0.08:.2f},{0.2 + 0.01 * i},0,0.2\n" for i in range(12))


def test_a_byte_order_mark_is_read_by_files_and_uploads_alike(tmp_path):
    path = tmp_path / "bom.csv"
    path.write_bytes(b"\xef\xbb\xbf" + GOOD.encode())
    t, X = load_demo(path)
    t2, X2 = demo_from_bytes(GOOD.encode(), "upload")
    np.testing.assert_array_equal(X, X2)


def test_a_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "demo.csv"
    os.mkfifo(fifo)
    result = []
    reader = threading.Thread(target=lambda: result.append(_message(load_demo, fifo)),
                              daemon=True)
    reader.start()
    reader.join(10)
    assert not reader.is_alive(), "reading a FIFO blocked"
    assert "not a regular file (a FIFO)" in result[0]


@pytest.mark.parametrize(("path", "kind"), [("/dev/zero", "character device"),
                                            ("/dev/null", "character device")])
def test_devices_are_refused_without_reading(path, kind):
    assert kind in _message(load_demo, path)


def test_a_directory_is_refused(tmp_path):
    assert "a directory" in _message(load_demo, tmp_path)


def test_an_oversized_file_is_refused_before_reading(tmp_path):
    big = tmp_path / "big.csv"
    with open(big, "wb") as f:
        f.truncate(MAX_DEMO_BYTES + 1)  # sparse: no disk used
    assert "MiB; the limit" in _message(load_demo, big)
    assert "limited to" in _message(demo_from_bytes, b"x" * (MAX_DEMO_BYTES + 1), "upload")


@pytest.mark.parametrize(("text", "message"), [
    ("t,x,y,z\n0,1,2,3\n1,1,2,3,9\n2,1,2,3\n", "line 3: expected 4 values"),
    ("t,x,y,z\n0,1,2,3\n1,1,2\n2,1,2,3\n", "line 3: expected 4 values"),
    ("t,x,y,z\n0,1,2,3\n1,0.2_5,2,3\n2,1,2,3\n", "line 3: '0.2_5'"),
    ("t,x,y,z\n0,1,2,3\n1,1+2j,2,3\n2,1,2,3\n", "line 3: '1\\+2j'"),
    ("t,x,y,z\n0,1,2,3\n1,(1+0j),2,3\n2,1,2,3\n", "line 3"),
    ("t,x,y,z\n0,1,2,3\n1,nan,2,3\n2,1,2,3\n", "line 3: 'nan'"),
    ("t,x,y,z\n0,1,2,3\n1,-inf,2,3\n2,1,2,3\n", "line 3: '-inf'"),
    ("t,x,y,z\n0,1,2,3\n1,Infinity,2,3\n2,1,2,3\n", "line 3"),
    ("t,x,y,z\n0,1,2,3\n1,0x10,2,3\n2,1,2,3\n", "line 3: '0x10'"),
    ("t,x,y,z\n0,1,2,3\n1,1e999,2,3\n2,1,2,3\n", "line 3: a value is too large"),
    ("t,x,y,z\n0,1,2,3\n1,,2,3\n2,1,2,3\n", "line 3: ''"),
    ("t,x,y,z\n0,nan,2,3\n", "line 2: 'nan'"),  # the NaN, not "too few points"
    ("t,x,y,z\n0,1,2,3\n", "has 1 point; at least 3"),
    ("t,x,y,z\n0,1,2,3\n1,1,2,3\n1,1,2,3\n", "line 4: times t must be strictly increasing"),
])
def test_malformed_rows_and_numbers_name_the_line(text, message):
    with pytest.raises(ValueError, match=message):
        demo_from_csv(text, source="d.csv")


def test_plain_decimal_notations_are_read():
    t, X = demo_from_csv("t,x,y,z\n0,+1.5,-2.,.5\n1,1E-3,2e+2,3\n2, 1 ,2,3\r\n")
    np.testing.assert_array_equal(X[:2], [[1.5, -2.0, 0.5], [1e-3, 200.0, 3.0]])
    t, X = demo_from_csv('"t","x","y","z"\n"0","1","2","3"\n1,1,2,3\n2,1,2,3\n')
    np.testing.assert_array_equal(X[0], [1, 2, 3])


def _message(function, *args) -> str:
    with pytest.raises(ValueError) as info:
        function(*args)
    return str(info.value)


# -- the guarantee under fuzzing -----------------------------------------------------------
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_fuzz_mutated_csv_bytes(data):
    raw = bytearray(GOOD.encode())
    for _ in range(data.draw(st.integers(1, 6))):
        at = data.draw(st.integers(0, max(len(raw) - 1, 0)))
        kind = data.draw(st.sampled_from(["flip", "cut", "insert"]))
        if kind == "flip" and raw:
            raw[at] = data.draw(st.integers(0, 255))
        elif kind == "cut":
            del raw[at:at + data.draw(st.integers(1, 16))]
        else:
            raw[at:at] = data.draw(st.sampled_from(
                [b",", b"\n", b"nan", b"_", b"j", b"e9", b"\xef\xbb\xbf", b"\x00", b"-", b"."]))
    try:
        t, X = demo_from_bytes(bytes(raw), "fuzz.csv")
    except ValueError as exc:
        assert "fuzz.csv" in str(exc)
        return
    assert np.isfinite(X).all() and np.all(np.diff(t) > 0) and X.shape == (len(t), 3)
    back = demo_from_csv(demo_to_csv(t, X))  # what was read is what a write keeps
    np.testing.assert_allclose(back[1], X, rtol=1e-8)
