"""``export --float32`` of a model in extreme units (issue 28): every constant written fits
single precision, or the export is refused naming the range.

The truth is the header's own text: each ``...f`` literal read back as a float32 must be
finite, and the variances (``sigma2``) nonzero, as they are in double.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from app.cli import main
from app.resources import sample_path
from ngpca.export_c import export_header
from ngpca.io import load_demo
from ngpca.sequence import fit_sequence

LITERAL = re.compile(r"(?<![\w.])[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?f\b")


def square_in_units(scale: float):
    _, X = load_demo(sample_path("square"))
    return fit_sequence(X * scale, n_units=6, n_iter=2000)


def sigma2_literals(header: str) -> list[float]:
    block = header[header.index("ngpca__sigma2["):]
    block = block[block.index("{") + 1:block.index("}")]
    return [float(v.strip().rstrip("f")) for v in block.replace("\n", " ").split(",")]


@pytest.mark.parametrize("exponent", [-40, -30, -20, -17, -10, 0, 10, 17, 20, 30, 100])
def test_a_single_precision_header_holds_its_values_or_is_refused(exponent):
    model = square_in_units(10.0**exponent)
    try:
        header = export_header(model, float32=True)
    except ValueError as refused:
        assert "single precision holds magnitudes" in str(refused)
        assert "\n" not in str(refused)
        assert abs(exponent) >= 17  # variances of 1e-34 or lengths of 1e+17 and beyond
        return
    assert abs(exponent) <= 17
    values = np.array([float(v.rstrip("f")) for v in LITERAL.findall(header)], dtype=np.float32)
    assert values.size > 50 and np.isfinite(values).all()
    assert all(v != 0 for v in sigma2_literals(header))  # not flushed to zero
    assert "inf" not in " ".join(LITERAL.findall(header))


def test_the_command_line_refuses_a_model_in_1e100_units_and_writes_nothing(tmp_path, capsys):
    model = square_in_units(1e100)
    model.save(tmp_path / "big.npz")
    out = tmp_path / "model.h"
    assert main(["export", str(tmp_path / "big.npz"), "--float32", "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "single precision holds magnitudes" in err and err.count("\n") == 1
    assert not out.exists()
    assert main(["export", str(tmp_path / "big.npz"), "-o", str(out)]) == 0  # double is fine
