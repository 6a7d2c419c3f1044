"""Forward kinematics, Jacobian and inverse kinematics of the MiniARM (app.arm.kinematics)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import array_shapes, arrays
from numpy.testing import assert_allclose

from app.arm.kinematics import Arm, IKResult
from app.resources import miniarm_urdf

CENTRE = np.array([0.25, 0.0, 0.20])
ARM = Arm.load()
SHOULDER = ARM.urdf.get_transform("link2", "base_link")[:3, 3]  # on joint1's axis, fixed
REACH = 0.45  # shoulder to tip, fully stretched

angles = st.floats(-np.pi, np.pi, allow_nan=False)
near_home = arrays(np.float64, 7, elements=st.floats(-0.5, 0.5))
points = arrays(np.float64, 3, elements=st.floats(-1.5, 1.5))

URDF_PATH = miniarm_urdf()


def in_limits(q: np.ndarray) -> bool:
    return bool(np.all(q >= ARM.lower) and np.all(q <= ARM.upper))


def random_configurations(n: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).uniform(ARM.lower, ARM.upper, size=(n, 7))


# -- loading -------------------------------------------------------------------------------


def test_load_reads_the_chain_in_order():
    assert ARM.joint_names == [f"joint{i}" for i in range(1, 8)]
    assert ARM.base_link == "base_link" and ARM.ee_link == "ee_link"
    assert ARM.lower.shape == ARM.upper.shape == (7,)
    assert np.all(ARM.lower < ARM.upper)
    assert URDF_PATH.name == "miniarm.urdf" and URDF_PATH.is_file()


def test_home_is_a_comfortable_pose_over_the_demo_centre():
    assert in_limits(ARM.home)
    assert np.linalg.norm(ARM.fk(ARM.home) - CENTRE) < 1e-3
    assert np.all(np.minimum(ARM.home - ARM.lower, ARM.upper - ARM.home) > 0.5)


def test_load_rejects_a_missing_file(tmp_path):
    with pytest.raises(ValueError, match="not found"):
        Arm.load(tmp_path / "nope.urdf")


def test_load_rejects_a_file_that_is_not_urdf(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("this is <not xml")
    with pytest.raises(ValueError, match="could not parse"):
        Arm.load(bad)


def test_load_rejects_a_robot_without_ee_link(tmp_path):
    text = URDF_PATH.read_text().replace('"ee_link"', '"tool_link"')
    assert "tool_link" in text
    path = tmp_path / "noee.urdf"
    path.write_text(text)
    with pytest.raises(ValueError, match="noee.urdf.*ee_link"):
        Arm.load(path, ee_link="ee_link")


def test_load_rejects_a_floating_joint(tmp_path):
    text = URDF_PATH.read_text().replace(
        'name="joint4" type="revolute"', 'name="joint4" type="floating"'
    )
    assert "floating" in text
    path = tmp_path / "floating.urdf"
    path.write_text(text)
    with pytest.raises(ValueError, match="floating.urdf.*joint4.*floating"):
        Arm.load(path)


# -- forward kinematics ------------------------------------------------------------------


def test_fk_agrees_with_yourdfpy_on_random_configurations():
    Q = random_configurations(50, seed=1)
    expected = []
    for q in Q:
        ARM.urdf.update_cfg(q)
        expected.append(ARM.urdf.get_transform(ARM.ee_link, ARM.base_link)[:3, 3])
    assert_allclose(ARM.fk(Q), np.array(expected), atol=1e-9, rtol=0)


@settings(max_examples=30, deadline=None)
@given(shape=array_shapes(min_dims=0, max_dims=3, max_side=4), seed=st.integers(0, 2**32 - 1))
def test_fk_is_vectorised_over_leading_dimensions(shape, seed):
    Q = np.random.default_rng(seed).uniform(ARM.lower, ARM.upper, size=shape + (7,))
    X = ARM.fk(Q)
    assert X.shape == shape + (3,)
    flat = Q.reshape(-1, 7)
    assert_allclose(X.reshape(-1, 3), np.array([ARM.fk(q) for q in flat]).reshape(-1, 3))



@pytest.mark.parametrize("shape", [(4097,), (3, 1500), (2, 2, 1025)])
def test_large_batches_run_in_passes_and_give_every_configuration_its_own_frames(shape):
    """Batches beyond one pass (2,048 configurations) are split and joined again: each
    configuration's FK, Jacobian and joint positions are those it gets on its own."""
    Q = np.random.default_rng(7).uniform(ARM.lower, ARM.upper, size=shape + (7,))
    flat = Q.reshape(-1, 7)
    picked = [0, 2047, 2048, len(flat) - 1]
    X, J = ARM.fk(Q), ARM.jacobian(Q)
    assert X.shape == shape + (3,) and J.shape == shape + (3, 7)
    for k in picked:
        assert_allclose(X.reshape(-1, 3)[k], ARM.fk(flat[k]), rtol=0, atol=1e-15)
        assert_allclose(J.reshape(-1, 3, 7)[k], ARM.jacobian(flat[k]), rtol=0, atol=1e-15)
@pytest.mark.parametrize("bad", [np.zeros(6), np.zeros((2, 8)), np.full(7, np.nan), 0.0])
def test_fk_rejects_bad_configurations(bad):
    with pytest.raises(ValueError):
        ARM.fk(bad)


# -- Jacobian ----------------------------------------------------------------------------


@settings(max_examples=40, deadline=None)
@given(q=arrays(np.float64, 7, elements=angles))
def test_analytic_jacobian_matches_finite_differences(q):
    h = 1e-6
    numeric = np.stack(
        [(ARM.fk(q + h * np.eye(7)[i]) - ARM.fk(q - h * np.eye(7)[i])) / (2 * h) for i in range(7)],
        axis=1,
    )
    J = ARM.jacobian(q)
    assert J.shape == (3, 7)
    assert_allclose(J, numeric, atol=1e-8)


def test_jacobian_is_vectorised():
    Q = random_configurations(5, seed=2)
    assert_allclose(ARM.jacobian(Q), np.stack([ARM.jacobian(q) for q in Q]))


# -- inverse kinematics -------------------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(offset=near_home)
def test_ik_reaches_poses_of_the_arm_near_home(offset):
    q_true = np.clip(ARM.home + offset, ARM.lower, ARM.upper)
    target = ARM.fk(q_true)
    res = ARM.ik(target)
    assert isinstance(res, IKResult)
    assert res.reached and res.error <= 1e-4
    assert np.linalg.norm(ARM.fk(res.q) - target) <= 1e-4
    assert in_limits(res.q)
    assert_allclose(res.position, ARM.fk(res.q))


@settings(max_examples=60, deadline=None)
@given(target=points, offset=near_home)
def test_ik_always_returns_a_finite_pose_within_the_limits(target, offset):
    res = ARM.ik(target, q0=ARM.home + 3 * offset)
    assert res.q.shape == (7,) and np.isfinite(res.q).all() and in_limits(res.q)
    assert np.isclose(res.error, np.linalg.norm(res.position - target))
    assert res.reached == (res.error <= 1e-4)


def test_ik_warm_start_on_the_solution_needs_no_iteration():
    target = CENTRE + [0.03, -0.02, 0.04]
    first = ARM.ik(target)
    again = ARM.ik(target, first.q)
    assert again.iterations == 0 and np.array_equal(again.q, first.q)


def test_ik_is_smooth_along_a_dense_path():
    t = np.linspace(0.0, 4 * np.pi, 628, endpoint=False)  # two laps, about 1 mm apart
    path = CENTRE + 0.05 * np.stack([np.cos(t), np.sin(t) * np.sin(0.5), np.sin(t)], axis=1)
    q, Q = ARM.home, []
    for target in path:
        res = ARM.ik(target, q)
        assert res.reached
        q = res.q
        Q.append(q)
    Q = np.array(Q)
    assert np.abs(np.diff(Q, axis=0)).max() < 0.01  # radians per millimetre of path
    # a closed path gives closed joint motion: the second lap retraces the first
    assert np.abs(Q[:314] - Q[314:]).max() < 0.01


@pytest.mark.parametrize("target", [[2.0, 0.0, 0.2], [0.5, 1.5, 0.8], [-1.0, -1.0, 0.3]])
def test_unreachable_target_gives_the_closest_pose_pointing_at_it(target):
    target = np.asarray(target)
    res = ARM.ik(target)
    assert not res.reached
    assert np.isfinite(res.q).all() and in_limits(res.q)
    assert_allclose(res.position, ARM.fk(res.q))
    to_target, to_tip = target - SHOULDER, res.position - SHOULDER
    cosine = to_target @ to_tip / np.linalg.norm(to_target) / np.linalg.norm(to_tip)
    assert cosine > 0.99
    assert np.linalg.norm(to_tip) > 0.95 * REACH  # stretched out toward it
    assert res.error < np.linalg.norm(to_target) - 0.95 * REACH


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"target": [0.2, 0.0]}, "target"),
        ({"target": [0.2, np.nan, 0.1]}, "target"),
        ({"target": CENTRE, "q0": np.zeros(6)}, "q0"),
        ({"target": CENTRE, "tol": 0.0}, "tol"),
        ({"target": CENTRE, "max_iter": 0}, "max_iter"),
    ],
)
def test_ik_rejects_bad_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ARM.ik(**kwargs)


def test_ik_clamps_a_start_outside_the_limits():
    res = ARM.ik(CENTRE, q0=ARM.upper + 1.0)
    assert res.reached and in_limits(res.q)


# -- the workspace of the sample demonstrations --------------------------------------------


def square(n_side: int = 25, side: float = 0.10) -> np.ndarray:
    """A closed square, (4 n_side, 2) in plane coordinates, centred at 0."""
    s = np.linspace(-side / 2, side / 2, n_side, endpoint=False)
    h = np.full(n_side, side / 2)
    return np.concatenate([np.stack(e, axis=1) for e in [(s, -h), (h, s), (-s, h), (-h, -s)]])


def circle(n: int = 100, diameter: float = 0.10) -> np.ndarray:
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    return diameter / 2 * np.stack([np.cos(t), np.sin(t)], axis=1)


PLANES = {  # two orthonormal in-plane directions
    "vertical x-z": (np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])),
    "vertical y-z": (np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])),
    "tilted 40 deg": (np.array([0.0, 1.0, 0.0]), np.array([np.sin(0.7), 0.0, np.cos(0.7)])),
}


@pytest.mark.parametrize("shape", [square, circle])
@pytest.mark.parametrize("plane", list(PLANES))
def test_demonstration_shapes_are_reachable(shape, plane):
    u, v = PLANES[plane]
    uv = shape()
    path = CENTRE + uv[:, :1] * u + uv[:, 1:] * v
    assert ARM.reachable(path).all()


def test_the_ball_of_8_cm_around_the_centre_is_reachable_with_margin():
    d = np.random.default_rng(3).normal(size=(200, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    for radius in (0.08, 0.12):
        assert all(ARM.ik(CENTRE + radius * x).reached for x in d)


def test_reachable_flags_the_points_out_of_reach():
    path = np.array([CENTRE, CENTRE + [0.05, 0, 0], [1.0, 0.0, 0.2], CENTRE])
    assert ARM.reachable(path).tolist() == [True, True, False, True]
    with pytest.raises(ValueError):
        ARM.reachable(np.zeros((3, 2)))
