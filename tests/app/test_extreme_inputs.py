"""Extreme options and robots give one clear line and exit 2 (issue 28, reliability).

Each case is run through the command line; the rule is exit 2, one line on stderr, no
traceback, no number longer than a few digits, nothing written.
"""

from __future__ import annotations

import re

import pytest
from hypothesis import given
from hypothesis import strategies as st

from app.cli import main
from app.resources import sample_path
from ngpca.messages import number, short_numbers

QUICK = ["--iterations", "2000", "--units", "10", "--allow-unverified"]
LONG_DIGITS = re.compile(r"\d{17,}")


def chain_urdf(path, n: int) -> str:
    links = "".join(f'<link name="l{i}"/>' for i in range(n + 1))
    joints = "".join(
        f'<joint name="j{i}" type="revolute"><parent link="l{i}"/><child link="l{i + 1}"/>'
        '<origin xyz="0 0 0.001"/><axis xyz="0 1 0"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>' for i in range(n))
    path.write_text(f'<robot name="long">{links}{joints}</robot>')
    return str(path)


def loop_urdf(path) -> str:
    limit = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'
    path.write_text(f'<robot name="loop"><link name="a"/><link name="b"/>'
                    f'<joint name="ab" type="revolute"><parent link="a"/><child link="b"/>'
                    f'<axis xyz="0 0 1"/>{limit}</joint>'
                    f'<joint name="ba" type="revolute"><parent link="b"/><child link="a"/>'
                    f'<axis xyz="0 0 1"/>{limit}</joint></robot>')
    return str(path)


@pytest.fixture(scope="module")
def model(tmp_path_factory) -> str:
    path = tmp_path_factory.mktemp("model") / "square.npz"
    assert main(["train", str(sample_path("square")), "-o", str(path), *QUICK]) == 0
    return str(path)


def refused(args, capsys, message: str) -> str:
    code = main([str(a) for a in args])
    err = capsys.readouterr().err
    assert code == 2, err
    lines = [line for line in err.splitlines() if not line.startswith("INFO: ")]  # the log
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in err, err
    assert not LONG_DIGITS.search(err), err
    return lines[0]


@pytest.mark.parametrize(("option", "message"), [
    (["--sigma-floor", "1e200"], "sigma_floor must be 0 (none) or lie in 0.001 .. 100"),
    (["--sigma-floor", "1e-300"], "sigma_floor must be 0 (none) or lie in 0.001 .. 100"),
    (["--smoothing", "1e-200"], "smoothing must be 0 (none) or lie in 0.01 .. 1000"),
    (["--smoothing", "1e-5"], "smoothing must be 0 (none) or lie in 0.01 .. 1000"),
    (["--spacing", "1e300"], "at least two steps of 1e+303 mm are needed"),
])
def test_extreme_training_options_are_refused(tmp_path, capsys, option, message):
    out = tmp_path / "m.npz"
    refused(["train", sample_path("square"), "-o", out, *QUICK, *option], capsys, message)
    assert not out.exists()


@pytest.mark.parametrize("start", ["1e150,0,0", "-1e149,1e150,0.2", "0.2,1e120,0"])
def test_a_start_of_150_digits_is_shown_short(model, tmp_path, capsys, start):
    err = refused(["reproduce", model, "--steps", "3", "--start", start, "--through-arm",
                   "-o", tmp_path / "r.csv"], capsys, "out of the arm's reach")
    assert len(err) < 200


@pytest.mark.parametrize("robot", ["a 2,000-joint chain", "a joint loop"])
@pytest.mark.parametrize("sub", ["reproduce", "experiment"])
def test_a_robot_no_arm_can_be_made_of_is_refused(model, tmp_path, capsys, robot, sub):
    if robot == "a joint loop":
        urdf, message = loop_urdf(tmp_path / "loop.urdf"), "the joints 'ab', 'ba' form a loop"
    else:
        urdf, message = chain_urdf(tmp_path / "long.urdf", 2000), "2,000 moving joints"
    args = (["reproduce", model, "--steps", "3", "--start", "0.2,0,0.2", "--through-arm",
             "-o", tmp_path / "r.csv"] if sub == "reproduce"
            else ["experiment", "kinematics", "--quick", "--out", tmp_path / "results"])
    refused([*args, "--urdf", urdf], capsys, message)
    assert not (tmp_path / "r.csv").exists()


@given(st.floats(allow_nan=False, allow_infinity=False, min_value=-1e307, max_value=1e307))
def test_any_number_is_shown_in_a_few_characters(value):
    assert len(number(value)) <= 12
    assert float(number(value)) == pytest.approx(value, rel=1e-3, abs=1e-4)


@given(st.floats(allow_nan=False, allow_infinity=False, min_value=-1e308, max_value=1e308),
       st.integers(0, 6))
def test_long_numbers_in_a_message_are_shortened(value, decimals):
    message = f"point ({value:.{decimals}f}, 0.0000) m is {abs(value) * 10:.1f} mm away"
    short = short_numbers(message)
    assert not LONG_DIGITS.search(short)
    assert short == message or len(short) < len(message)
    if abs(value) < 1e14:
        assert short == message  # numbers of human size stay as they were
