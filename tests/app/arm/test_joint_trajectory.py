"""Joint trajectories through the arm (``ngpca-studio reproduce --through-arm``), checked with
an independent forward kinematics (yourdfpy) and the URDF's joint limits."""

from __future__ import annotations

import csv
import re
from pathlib import Path

import numpy as np
import pytest
import yourdfpy

from app.arm.joint_trajectory import reproduce_through_arm
from app.arm.kinematics import MAX_JOINT_STEP, Arm
from app.cli import main
from app.resources import miniarm_urdf
from ngpca.datasets import true_path
from ngpca.io import load_demo
from ngpca.sequence import SequenceModel, distance_to_path, fit_sequence
from tests.helpers.files import REPO

ARM = Arm.load()


@pytest.fixture(scope="module")
def urdf() -> yourdfpy.URDF:
    return yourdfpy.URDF.load(str(miniarm_urdf()))


@pytest.fixture(scope="module")
def eight(tmp_path_factory) -> tuple[Path, np.ndarray]:
    """The figure-eight sample's default model, saved, and the demonstration."""
    _, X = load_demo(REPO / "static" / "figure_eight.csv")
    path = tmp_path_factory.mktemp("model") / "eight.npz"
    fit_sequence(X).save(path)
    return path, X


def read_trajectory(path: Path) -> tuple[list[str], np.ndarray]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


@pytest.mark.slow
@pytest.mark.parametrize("flags", [[], ["--reverse"], ["--noise", "0.1"],
                                   ["--reverse", "--noise", "0.15", "--seed", "4"]])
def test_exported_rows_are_a_feasible_joint_trajectory(eight, urdf, tmp_path, flags):
    model_path, X = eight
    out = tmp_path / "joints.csv"
    start = ",".join(repr(float(v)) for v in X[0])
    assert main(["reproduce", str(model_path), "--steps", "300", "--start", start,
                 "--through-arm", "-o", str(out), *flags]) == 0
    header, rows = read_trajectory(out)
    actuated = [j for j in urdf.robot.joints if j.type != "fixed"]
    assert header == ["t", "x", "y", "z", *(j.name for j in actuated)]
    assert rows.shape == (301, 4 + len(actuated))
    # real time: every step lasts its length times the demonstrated pace of one of the
    # model's units (its length within 0.25 .. 2 spacings); without noise the arm is where
    # it was sent, so the length is the move between rows
    meta = SequenceModel.load(model_path).metadata
    paces = np.array(meta.reverse_step_paces if "--reverse" in flags else meta.step_paces)
    steps = np.diff(rows[:, 0])
    low, high = 0.25 * meta.spacing, 2 * meta.spacing
    assert paces.min() * low - 1e-7 <= steps.min() and steps.max() <= paces.max() * high + 1e-7
    if "--noise" not in flags:
        lengths = np.clip(np.linalg.norm(np.diff(rows[:, 1:4], axis=0), axis=1), low, high)
        mismatch = np.abs(steps[:, None] / (lengths[:, None] * paces[None]) - 1).min(axis=1)
        assert mismatch.max() < 0.01  # the IK reaches each target within its tolerance
    Q = rows[:, 4:]
    for row, q in zip(rows, Q, strict=True):  # x,y,z is the FK of the joint columns
        urdf.update_cfg(dict(zip(header[4:], q, strict=True)))
        tip = urdf.get_transform("ee_link", urdf.base_link)[:3, 3]
        assert np.abs(tip - row[1:4]).max() < 1e-6
    assert np.abs(np.diff(Q, axis=0)).max() <= MAX_JOINT_STEP
    lower = np.array([j.limit.lower for j in actuated])
    upper = np.array([j.limit.upper for j in actuated])
    assert (Q - lower).min() >= 0 and (upper - Q).min() >= 0
    # the arm goes where the motion goes: round the planted figure eight
    distance = distance_to_path(rows[:, 1:4], true_path("figure_eight"))
    assert np.median(distance) < 0.002 and distance.max() < (0.02 if "--noise" in flags else 0.005)


def test_noise_is_on_the_joints_and_seeded(eight):
    model_path, X = eight
    model = SequenceModel.load(model_path)
    _, P0, Q0 = reproduce_through_arm(model, ARM, X[0], 50)
    _, P1, Q1 = reproduce_through_arm(model, ARM, X[0], 50, noise=0.1, rng=1)
    _, _, Q2 = reproduce_through_arm(model, ARM, X[0], 50, noise=0.1, rng=1)
    np.testing.assert_array_equal(Q1, Q2)
    assert not np.allclose(Q0, Q1)
    np.testing.assert_allclose(P1, ARM.fk(Q1))


@pytest.mark.parametrize("offset", [(0.03, 0.0, 0.0), (0.0, -0.02, 0.015)])
def test_an_offset_moves_the_motion_through_the_arm(eight, tmp_path, offset):
    """eq. 13: the arm plays the same motion translated by ``P_d``, with the CLI too."""
    model_path, X = eight
    model = SequenceModel.load(model_path)
    offset = np.asarray(offset)
    _, P0, _ = reproduce_through_arm(model, ARM, X[0], 60)
    _, P1, _ = reproduce_through_arm(model, ARM, X[0] + offset, 60, offset=offset)
    # the arm's tip reaches each target within the IK's tolerance (sub-millimetre)
    np.testing.assert_allclose(P1 - offset, P0, atol=1e-3)
    assert np.linalg.norm(P1 - P0, axis=1).min() > 0.5 * np.linalg.norm(offset)
    out = tmp_path / "joints.csv"
    start = ",".join(repr(float(v)) for v in X[0] + offset)
    assert main(["reproduce", str(model_path), "--steps", "60", "--start", start,
                 "--offset", ",".join(repr(float(v)) for v in offset), "--through-arm",
                 "-o", str(out)]) == 0
    _, rows = read_trajectory(out)
    np.testing.assert_allclose(rows[:, 1:4], P1, atol=1e-9)


def shifted_model(shift) -> tuple[object, np.ndarray]:
    _, X = load_demo(REPO / "static" / "square.csv")
    X = X + np.asarray(shift)
    return fit_sequence(X, n_iter=5000), X


def test_a_motion_out_of_reach_names_its_start_and_writes_nothing(tmp_path, capsys):
    model, X = shifted_model([1.0, 0.0, 0.0])  # a metre away: beyond the arm's reach
    with pytest.raises(ValueError, match=r"the start point \(1\.2497, -0\.0487, 0\.1548\) m "
                                         r"is out of the arm's reach"):
        reproduce_through_arm(model, ARM, X[0], 10)
    model.save(tmp_path / "far.npz")
    start = ",".join(repr(float(v)) for v in X[0])
    assert main(["reproduce", str(tmp_path / "far.npz"), "--steps", "10", "--start", start,
                 "--through-arm", "-o", str(tmp_path / "out.csv")]) == 2
    assert "out of the arm's reach" in capsys.readouterr().err
    assert not (tmp_path / "out.csv").exists()


def test_a_motion_that_leaves_the_reach_names_the_first_unreachable_target(tmp_path):
    model, X = shifted_model([0.16, 0.0, 0.1])  # partly beyond the reach
    x0 = X[np.flatnonzero(ARM.reachable(X[::10]))[0] * 10]
    with pytest.raises(ValueError, match=r"step (\d+)'s target \((.+)\) m is out") as info:
        reproduce_through_arm(model, ARM, x0, 400)
    found = re.search(r"step (\d+)'s target \((.+)\) m", str(info.value))
    step, point = int(found[1]), np.array([float(v) for v in found[2].split(", ")])
    assert ARM.ik(point, tol=1e-3).error > 1e-3 - 1e-4  # independently: the IK cannot get there
    _, _, Q = reproduce_through_arm(model, ARM, x0, step - 1)  # the steps before it are fine
    assert len(Q) == step


def test_bad_arguments_raise(eight):
    model = SequenceModel.load(eight[0])
    x0 = eight[1][0]
    for kwargs, message in (({"noise": 1.5}, "noise"), ({"n_steps": -1}, "n_steps")):
        args = {"n_steps": 5, **kwargs}
        with pytest.raises(ValueError, match=message):
            reproduce_through_arm(model, ARM, x0, **args)
