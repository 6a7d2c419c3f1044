"""Any serial URDF arm: chains, mimic and prismatic joints, meshes, placement, errors, CLI.

Small robots are written to ``tmp_path`` with known closed-form kinematics; a published arm
(the Franka Panda, UR5 and Kinova of the ``example-robot-data`` wheel, test extra) is checked
against yourdfpy's own forward kinematics.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path

import numpy as np
import pytest
import trimesh
import yourdfpy
from numpy.testing import assert_allclose

from app.arm.kinematics import Arm
from app.arm.learned_kinematics import fit_kinematics, kinematics_errors, kinematics_patterns
from app.arm.meshes import PROXY_RADIUS, resolve_mesh, visual_robot
from app.arm.plant import ArmPlant
from app.arm.spec import ArmSpec, arm_data_dir
from app.arm.workspace import (
    SHIPPED,
    place_path,
    placed_sample,
    sample_placement,
    workspace_placement,
)
from app.cli import build_parser, join_vector_values, main
from app.resources import SAMPLES, load_sample
from app.studio.uploads import check_path
from ngpca.sequence.verify import REACHED
from tests.helpers.files import robots_dir

L1, L2, L3 = 0.3, 0.2, 0.1
LIMIT = '<limit lower="{lo}" upper="{hi}" effort="1" velocity="1"/>'


def joint(name, kind, parent, child, xyz="0 0 0", axis="0 0 1", lo=-2.5, hi=2.5, extra=""):
    limit = "" if kind in ("fixed", "continuous") else LIMIT.format(lo=lo, hi=hi)
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/>'
            f'<child link="{child}"/><origin xyz="{xyz}" rpy="0 0 0"/><axis xyz="{axis}"/>'
            f'{limit}{extra}</joint>')


def robot(links, joints, name="test") -> str:
    body = "".join(links if isinstance(links[0], str) and links[0].startswith("<")
                   else [f'<link name="{n}"/>' for n in links])
    return f'<?xml version="1.0"?><robot name="{name}">{body}{"".join(joints)}</robot>'


def write(tmp_path: Path, text: str, name: str = "robot.urdf") -> Path:
    path = tmp_path / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


EEF = "${prefix}link_eef"  # a xacro leftover


def planar_text() -> str:
    """Three revolute z joints in the x-y plane, link lengths L1, L2, L3, tip named oddly."""
    return robot(["base", "l1", "l2", "l3", EEF], [
        joint("j1", "revolute", "base", "l1"),
        joint("j2", "revolute", "l1", "l2", xyz=f"{L1} 0 0"),
        joint("j3", "revolute", "l2", "l3", xyz=f"{L2} 0 0", lo=-1.0, hi=2.0),
        joint("tip", "fixed", "l3", EEF, xyz=f"{L3} 0 0"),
    ])


def planar_fk(q: np.ndarray) -> np.ndarray:
    a1, a2, a3 = q[..., 0], q[..., 0] + q[..., 1], q[..., 0] + q[..., 1] + q[..., 2]
    x = L1 * np.cos(a1) + L2 * np.cos(a2) + L3 * np.cos(a3)
    y = L1 * np.sin(a1) + L2 * np.sin(a2) + L3 * np.sin(a3)
    return np.stack([x, y, np.zeros_like(x)], axis=-1)


def spatial_text() -> str:
    """A small 4-joint arm standing on z = 0: yaw, then three pitches."""
    return robot(["base", "s", "u", "f", "w", "pen"], [
        joint("yaw", "revolute", "base", "s", xyz="0 0 0.1", lo=-3, hi=3),
        joint("shoulder", "revolute", "s", "u", axis="0 1 0", lo=-1.5, hi=1.5),
        joint("elbow", "revolute", "u", "f", xyz="0 0 0.25", axis="0 1 0", lo=0.1, hi=2.5),
        joint("wrist", "revolute", "f", "w", xyz="0 0 0.2", axis="0 1 0", lo=-2, hi=2),
        joint("pen", "fixed", "w", "pen", xyz="0 0 0.05"),
    ])


@pytest.fixture
def planar(tmp_path) -> Arm:
    return Arm.load(write(tmp_path, planar_text()))


@pytest.fixture
def spatial_path(tmp_path) -> Path:
    return write(tmp_path, spatial_text(), "spatial.urdf")


def yourdfpy_fk(arm: Arm, Q: np.ndarray) -> np.ndarray:
    """The EE position by yourdfpy (joints off the chain at 0)."""
    names = arm.urdf.actuated_joint_names
    out = []
    for q in Q:
        cfg = dict(zip(arm.joint_names, q, strict=True))
        arm.urdf.update_cfg(np.array([cfg.get(n, 0.0) for n in names]))
        out.append(arm.urdf.get_transform(arm.ee_link, arm.base_link)[:3, 3])
    return np.array(out)


def numeric_jacobian(arm: Arm, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    return np.stack([(arm.fk(q + h * e) - arm.fk(q - h * e)) / (2 * h)
                     for e in np.eye(arm.n_joints)], axis=1)


def random_q(arm: Arm, n: int, seed: int) -> np.ndarray:
    low, high = arm.sampling_bounds()
    return np.random.default_rng(seed).uniform(low, high, size=(n, arm.n_joints))


# -- chains ----------------------------------------------------------------------------


def test_planar_arm_matches_its_closed_form_fk_and_jacobian(planar):
    assert planar.joint_names == ["j1", "j2", "j3"] and planar.ee_link == EEF
    Q = random_q(planar, 40, seed=0)
    assert_allclose(planar.fk(Q), planar_fk(Q), atol=1e-12)
    for q in Q[:5]:
        assert_allclose(planar.jacobian(q), numeric_jacobian(planar, q), atol=1e-7)


def test_home_is_the_middle_of_the_ranges_and_can_be_given(planar, tmp_path):
    assert_allclose(planar.home, [0.0, 0.0, 0.5])
    given = Arm.load(planar.path, home=[0.1, -0.2, 0.3])
    assert_allclose(given.home, [0.1, -0.2, 0.3])
    with pytest.raises(ValueError, match="home"):
        Arm.load(planar.path, home=[0.0, 0.0, 2.5])  # j3's upper limit is 2.0


def test_ik_round_trips_and_respects_the_limits(planar):
    rng = np.random.default_rng(1)
    # postures within a radian of home (a local solver can stall on the limits farther out)
    for q in np.clip(planar.home + rng.uniform(-1, 1, (20, 3)), planar.lower, planar.upper):
        target = planar.fk(q)
        res = planar.ik(target)
        assert res.reached and res.error <= 1e-4
        assert np.all(res.q >= planar.lower) and np.all(res.q <= planar.upper)
        assert_allclose(planar.fk(res.q), target, atol=1e-4)


def test_the_null_space_pull_goes_to_home(planar):
    # a target reachable with many postures: the solution is the one nearest home
    home = np.array([0.4, 0.5, 0.6])
    arm = Arm(planar.urdf, home=home)
    res = arm.ik(arm.fk(home), home + 0.3)
    assert res.reached
    assert np.linalg.norm(res.q - home) < 0.05


def test_prismatic_joint_slides_along_its_axis(tmp_path):
    text = robot(["base", "a", "b", "tip"], [
        joint("turn", "revolute", "base", "a", xyz="0 0 0.1"),
        joint("slide", "prismatic", "a", "b", xyz="0.1 0 0", axis="1 0 0", lo=0.0, hi=0.2),
        joint("t", "fixed", "b", "tip", xyz="0.05 0 0"),
    ])
    arm = Arm.load(write(tmp_path, text))
    assert arm.prismatic.tolist() == [False, True] and arm.upper[1] == 0.2
    q = np.array([0.7, 0.12])
    r = 0.1 + 0.12 + 0.05
    assert_allclose(arm.fk(q), [r * np.cos(0.7), r * np.sin(0.7), 0.1], atol=1e-12)
    assert_allclose(arm.jacobian(q)[:, 1], [np.cos(0.7), np.sin(0.7), 0.0], atol=1e-12)
    assert_allclose(arm.fk(random_q(arm, 20, 3)), yourdfpy_fk(arm, random_q(arm, 20, 3)),
                    atol=1e-12)
    far = arm.ik([0.0, 0.5, 0.1])  # needs r = 0.5 > 0.35: the slide stops at its limit
    assert not far.reached and far.q[1] == pytest.approx(0.2)


def test_mimic_joint_follows_its_master(tmp_path):
    mimic = '<mimic joint="j1" multiplier="2" offset="0.1"/>'
    text = robot(["base", "a", "b", "tip"], [
        joint("j1", "revolute", "base", "a", lo=-1, hi=1),
        joint("j2", "revolute", "a", "b", xyz=f"{L1} 0 0", lo=-3, hi=3, extra=mimic),
        joint("t", "fixed", "b", "tip", xyz=f"{L2} 0 0"),
    ])
    arm = Arm.load(write(tmp_path, text))
    assert arm.joint_names == ["j1"] and arm.n_joints == 1
    q = np.array([0.3])
    a2 = 0.3 + 2 * 0.3 + 0.1
    assert_allclose(arm.fk(q), [L1 * np.cos(0.3) + L2 * np.cos(a2),
                                L1 * np.sin(0.3) + L2 * np.sin(a2), 0.0], atol=1e-12)
    assert_allclose(arm.jacobian(q), numeric_jacobian(arm, q), atol=1e-7)
    Q = random_q(arm, 10, 4)
    assert_allclose(arm.fk(Q), yourdfpy_fk(arm, Q), atol=1e-12)


def test_continuous_joints_are_unbounded(tmp_path):
    text = robot(["base", "a", "tip"], [
        joint("spin", "continuous", "base", "a"),
        joint("t", "fixed", "a", "tip", xyz="0.2 0 0"),
    ])
    arm = Arm.load(write(tmp_path, text))
    assert arm.lower[0] == -np.inf and arm.upper[0] == np.inf and arm.home[0] == 0.0
    assert_allclose(arm.fk([4.0]), [0.2 * np.cos(4.0), 0.2 * np.sin(4.0), 0.0], atol=1e-12)
    assert arm.ik(arm.fk([3.0]), [2.9]).reached


def test_without_ee_link_the_longest_chain_is_chosen_and_logged(tmp_path, caplog):
    # a short side branch, and a gripper of two tied fingers with a tool frame on the palm
    text = robot(["base", "a", "side", "b", "palm", "tcp", "left", "right"], [
        joint("j1", "revolute", "base", "a"),
        joint("s", "revolute", "a", "side", xyz="0 0.1 0"),
        joint("j2", "revolute", "a", "b", xyz="0.2 0 0"),
        joint("p", "revolute", "b", "palm", xyz="0.2 0 0"),
        joint("tcp", "fixed", "palm", "tcp", xyz="0.1 0 0"),
        joint("fl", "prismatic", "palm", "left", axis="0 1 0", lo=0, hi=0.04),
        joint("fr", "prismatic", "palm", "right", axis="0 -1 0", lo=0, hi=0.04,
              extra='<mimic joint="fl"/>'),
    ])
    with caplog.at_level(logging.INFO, logger="app"):
        arm = Arm.load(write(tmp_path, text))
    assert arm.ee_link == "tcp" and arm.joint_names == ["j1", "j2", "p"]
    assert "'tcp'" in caplog.text and "longest actuated chain" in caplog.text


def test_a_mimic_joint_whose_master_is_off_the_chain_is_held(tmp_path):
    # the right finger mimics the left one, which is not on the chain to the right finger
    text = robot(["base", "palm", "left", "right"], [
        joint("wrist", "revolute", "base", "palm", xyz="0 0 0.1"),
        joint("fl", "prismatic", "palm", "left", axis="0 1 0", lo=0.01, hi=0.04),
        joint("fr", "prismatic", "palm", "right", axis="0 -1 0", lo=0, hi=0.08,
              extra='<mimic joint="fl" multiplier="2"/>'),
    ])
    arm = Arm.load(write(tmp_path, text), ee_link="right")
    assert arm.joint_names == ["wrist"]
    # fl held at 0 clipped into [0.01, 0.04]: fr = 0.02 along -y, turned by the wrist
    assert_allclose(arm.fk([np.pi / 2]), [0.02, 0.0, 0.1], atol=1e-12)


# -- the arm in the loop, for any n ------------------------------------------------------


@pytest.mark.slow
def test_the_closed_loop_and_the_learned_kinematics_work_for_four_joints(spatial_path):
    arm = Arm.load(spatial_path)
    plant = ArmPlant(arm)
    target = arm.fk(arm.home + 0.2)
    assert_allclose(plant(target), target, atol=1e-4)  # e = 0: fk(ik(x)) = x (eq. 13)
    theta_hat = plant.q.copy()
    noisy = plant(target, noise=0.1, rng=np.random.default_rng(0))
    assert 1e-4 < np.linalg.norm(noisy - target) < 0.05  # eq. 18 on the 4 joints
    assert_allclose(plant.q, theta_hat, atol=1e-6)  # the command itself is not perturbed
    learned = fit_kinematics(arm, n_units=10, n_samples=2000, n_iter=5000)
    assert learned.model.n_components == 4 and learned.model.n_features_in_ == 7
    q = kinematics_patterns(arm, 200, np.random.default_rng(1))[:, :4]
    fk, ik = kinematics_errors(learned, arm, q)
    spread = np.linalg.norm(arm.fk(q) - arm.fk(q).mean(axis=0), axis=1).mean()
    assert fk.mean() < 0.1 * spread and ik.mean() < 0.1 * spread


def test_a_path_out_of_reach_names_its_first_unreachable_point(spatial_path):
    arm = Arm.load(spatial_path)
    X = np.linspace([0.2, 0.0, 0.3], [0.9, 0.0, 0.3], 30)  # reach is 0.5 m from the shoulder
    with pytest.raises(ValueError, match=r"far.csv leaves the arm's reach: point \d+"):
        check_path(X, "far.csv", arm)


# -- errors ----------------------------------------------------------------------------


def test_bad_robots_get_errors_naming_the_file_and_the_problem(tmp_path):
    broken = write(tmp_path, "<robot name='x'><link name='a'>", "broken.urdf")
    with pytest.raises(ValueError, match="broken.urdf.*not valid XML"):
        Arm.load(broken)
    still = write(tmp_path, robot(["a", "b"], [joint("f", "fixed", "a", "b")]), "still.urdf")
    with pytest.raises(ValueError, match="still.urdf.*no actuated chain"):
        Arm.load(still)
    two_parents = robot(["a", "b", "c", "d"], [
        joint("j1", "revolute", "a", "b"), joint("j2", "revolute", "b", "d"),
        joint("j3", "revolute", "c", "d")])
    with pytest.raises(ValueError, match="tree.urdf.*'d' is the child of two joints"):
        Arm.load(write(tmp_path, two_parents, "tree.urdf"))
    planar = write(tmp_path, planar_text(), "planar.urdf")
    with pytest.raises(ValueError, match="planar.urdf.*no end-effector link named 'nope'"):
        Arm.load(planar, ee_link="nope")
    apart = robot(["a", "b", "lonely"], [joint("j1", "revolute", "a", "b")])
    with pytest.raises(ValueError, match="apart.urdf.*no single chain.*'lonely'"):
        Arm.load(write(tmp_path, apart, "apart.urdf"), ee_link="lonely")
    unlimited = planar_text().replace(LIMIT.format(lo=-1.0, hi=2.0), "")
    with pytest.raises(ValueError, match="j3.*without <limit"):
        Arm.load(write(tmp_path, unlimited, "unlimited.urdf"))


# -- meshes ----------------------------------------------------------------------------


def visual(mesh: str, collision: str | None = None) -> str:
    col = f"<collision><geometry>{collision}</geometry></collision>" if collision else ""
    return f'<visual><geometry><mesh filename="{mesh}"/></geometry></visual>{col}'


def meshed_text(base_mesh: str, link_mesh: str, collision: str | None = None) -> str:
    links = [f'<link name="base">{visual(base_mesh)}</link>',
             f'<link name="a">{visual(link_mesh, collision)}</link>', '<link name="tip"/>']
    return robot(links, [joint("j", "revolute", "base", "a"),
                         joint("t", "fixed", "a", "tip", xyz="0.2 0 0")])


@pytest.fixture
def package(tmp_path) -> Path:
    """A ROS package ``my_arm`` with an STL and an OBJ mesh and a URDF inside it."""
    root = tmp_path / "ws" / "my_arm"
    (root / "meshes").mkdir(parents=True)
    trimesh.creation.box(extents=(0.1, 0.1, 0.1)).export(root / "meshes" / "base.stl")
    trimesh.creation.icosphere(radius=0.05).export(root / "meshes" / "link.obj")
    return root


def test_package_and_relative_meshes_are_found_and_loaded(package):
    urdf = write(package / "urdf", meshed_text("package://my_arm/meshes/base.stl",
                                               "../meshes/link.obj"))
    shown = visual_robot(urdf)
    assert shown.replaced == []
    sizes = sorted(len(g.vertices) for g in shown.urdf.scene.geometry.values())
    assert sizes == sorted([len(trimesh.load(package / "meshes" / f, force="mesh").vertices)
                            for f in ("base.stl", "link.obj")])
    assert Arm.load(urdf).ee_link == "tip"


def test_packages_are_found_in_package_paths_and_ros_package_path(package, tmp_path,
                                                                  monkeypatch):
    elsewhere = tmp_path / "elsewhere"
    ref = "package://my_arm/meshes/base.stl"
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    assert resolve_mesh(ref, elsewhere) is None
    assert resolve_mesh(ref, elsewhere, [package.parent]) == package / "meshes" / "base.stl"
    assert resolve_mesh(ref, elsewhere, [package]) == package / "meshes" / "base.stl"
    monkeypatch.setenv("ROS_PACKAGE_PATH", f"/nonexistent:{package.parent}")
    assert resolve_mesh(ref, elsewhere) == package / "meshes" / "base.stl"


def test_collada_meshes_load(package):
    trimesh.creation.box(extents=(0.1, 0.2, 0.3)).export(package / "meshes" / "box.dae")
    urdf = write(package / "urdf", meshed_text("package://my_arm/meshes/box.dae",
                                               "package://my_arm/meshes/link.obj"))
    shown = visual_robot(urdf)
    assert shown.replaced == []
    extents = sorted(sorted(g.extents.round(3)) for g in shown.urdf.scene.geometry.values())
    assert [0.1, 0.2, 0.3] in [list(e) for e in extents]


def test_missing_and_broken_meshes_are_replaced_and_logged(package, caplog):
    (package / "meshes" / "broken.stl").write_bytes(b"solid nothing here\x00\x01")
    urdf = write(package / "urdf", meshed_text("package://my_arm/meshes/gone.stl",
                                               "package://other_pkg/link.stl",
                                               collision='<box size="0.1 0.02 0.03"/>'))
    with caplog.at_level(logging.WARNING, logger="app"):
        shown = visual_robot(urdf)
    assert len(shown.replaced) == 2
    assert "gone.stl (a sphere)" in shown.replaced[0]
    assert "other_pkg/link.stl (collision geometry)" in shown.replaced[1]
    assert "gone.stl" in caplog.text and "other_pkg" in caplog.text
    extents = sorted(tuple(sorted(g.extents.round(3))) for g in shown.urdf.scene.geometry.values())
    assert (0.02, 0.03, 0.1) in extents and (2 * PROXY_RADIUS,) * 3 in extents
    broken = write(package / "urdf", meshed_text("package://my_arm/meshes/broken.stl",
                                                 "../meshes/link.obj"), "broken.urdf")
    assert [r.split(":")[0] for r in visual_robot(broken).replaced] == ["base"]


# -- placement ---------------------------------------------------------------------------


def test_the_samples_are_placed_where_the_arm_reaches(spatial_path):
    arm = Arm.load(spatial_path)
    placement = workspace_placement(arm)
    assert arm.reachable(placement.grid()).all()
    assert placement.center[2] - placement.size / 2 > 0  # above the floor
    assert abs(placement.u @ placement.v) < 1e-12 and placement.v[2] == 1.0
    for shape in SAMPLES:
        _, X = placed_sample(shape, placement)
        assert arm.reachable(X[::20]).all(), shape
        lo, hi = X.min(axis=0), X.max(axis=0)
        assert np.max(hi - lo) == pytest.approx(placement.size, rel=0.15)
    assert sample_placement(Arm.load()) is SHIPPED


def test_a_planar_arm_draws_in_its_horizontal_plane_and_the_studio_shows_it(tmp_path):
    from app.studio.server import start

    mounted = planar_text().replace('<child link="l1"/><origin xyz="0 0 0"',
                                    '<child link="l1"/><origin xyz="0 0 0.2"')
    assert mounted != planar_text()
    urdf = write(tmp_path, mounted, "planar.urdf")
    arm = Arm.load(urdf)
    placement = workspace_placement(arm)
    assert placement.flat and abs(placement.normal[2]) == pytest.approx(1.0)
    assert placement.center[2] == pytest.approx(0.2)
    _, X = placed_sample("figure_eight", placement)
    assert_allclose(X[:, 2], 0.2, atol=1e-12)  # the off-plane noise is dropped
    assert arm.reachable(X[::20]).all()
    studio = start(port=0, data_dir=tmp_path / "data", fast_render=True, arm=ArmSpec(urdf))
    try:
        assert studio.arm.ee_link == EEF and studio.scene.replaced_meshes == []
        assert studio.server.initial_camera.position[2] > 0.2  # looking down on the plane
    finally:
        studio.server.stop()


def test_place_path_is_the_identity_on_the_shipped_placement():
    _, X = load_sample("circle")
    assert_allclose(place_path(X, SHIPPED), X, atol=1e-15)


# -- the command line --------------------------------------------------------------------


def test_home_with_a_leading_minus_parses():
    for argv in (["serve", "--home", "-0.1,0.2,-3"], ["serve", "--home=-0.1,0.2,-3"]):
        args = build_parser().parse_args(join_vector_values(argv))
        assert args.home == (-0.1, 0.2, -3.0)
    args = build_parser().parse_args(join_vector_values(
        ["reproduce", "m.npz", "--steps", "3", "--start", "-0.1,0,0.2", "-o", "o.csv"]))
    assert_allclose(args.start, [-0.1, 0.0, 0.2])
    args = build_parser().parse_args(join_vector_values(
        ["experiment", "noise", "--urdf", "a.urdf", "--ee-link", "${prefix}link_eef",
         "--package-path", "x", "--package-path", "y"]))
    assert args.urdf == Path("a.urdf") and args.ee_link == "${prefix}link_eef"
    assert args.package_path == [Path("x"), Path("y")]


def test_a_second_arm_keeps_its_work_apart(tmp_path, spatial_path):
    assert arm_data_dir(tmp_path, Arm.load()) == tmp_path
    assert arm_data_dir(tmp_path, ArmSpec(spatial_path).load()) == tmp_path / "arms" / "spatial"


def test_noise_experiment_runs_on_another_arm(spatial_path, tmp_path, capsys):
    code = main(["experiment", "noise", "--quick", "--urdf", str(spatial_path),
                 "--out", str(tmp_path / "out")])
    assert code == 0 and (tmp_path / "out" / "noise.csv").is_file()
    rows = (tmp_path / "out" / "noise.csv").read_text().splitlines()
    assert len(rows) == 5  # header, two levels x two directions


def test_a_bad_urdf_on_the_command_line_is_an_error(tmp_path, capsys):
    assert main(["experiment", "noise", "--urdf", str(tmp_path / "none.urdf")]) == 2
    assert "none.urdf" in capsys.readouterr().err


# -- a published arm ---------------------------------------------------------------------


PUBLISHED = {"panda": ("panda_description/urdf/panda.urdf", "panda_hand_tcp", 7),
             "ur5": ("ur_description/urdf/ur5_robot.urdf", "ee_link", 6),
             "kinova": ("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector", 6)}


@pytest.mark.parametrize("name", sorted(PUBLISHED))
def test_published_arm_fk_agrees_with_yourdfpy_and_ik_round_trips(name):
    file, ee, n = PUBLISHED[name]
    arm = Arm.load(robots_dir() / file)
    assert arm.ee_link == ee and arm.n_joints == n
    Q = random_q(arm, 30, seed=5)
    assert_allclose(arm.fk(Q), yourdfpy_fk(arm, Q), atol=1e-12)
    for q in Q[:3]:
        assert_allclose(arm.jacobian(q), numeric_jacobian(arm, q), atol=1e-6)
    reached = 0
    for q in Q:
        res = arm.ik(arm.fk(q))
        assert np.all(res.q >= arm.lower) and np.all(res.q <= arm.upper)
        if res.reached:
            assert_allclose(arm.fk(res.q), arm.fk(q), atol=1e-4)
            reached += 1
    assert reached >= 0.8 * len(Q)


def test_published_arm_meshes_resolve_through_its_package():
    shown = visual_robot(robots_dir() / PUBLISHED["panda"][0])
    assert shown.replaced == [] and len(shown.urdf.scene.geometry) > 10
    assert isinstance(shown.urdf, yourdfpy.URDF)


def test_the_studio_scene_builds_for_a_published_arm(tmp_path):
    from app.studio.server import start

    studio = start(port=0, data_dir=tmp_path, fast_render=True,
                   arm=ArmSpec(robots_dir() / PUBLISHED["panda"][0]))
    try:
        arm = studio.arm
        assert studio.session.data_dir == tmp_path / "arms" / "panda"
        assert studio.scene.replaced_meshes == []
        X = studio.state.active_demo.X
        assert arm.reachable(X[::25]).all()
        names = studio.scene.robot.get_actuated_joint_names()
        assert set(arm.joint_names) <= set(names) and "panda_finger_joint1" in names
        studio.scene.show_arm(arm.home)
        assert_allclose(studio.scene.gizmo.position, arm.fk(arm.home), atol=1e-6)
        studio.training.start(studio.panel.train.training_setup())  # the defaults
        deadline = time.monotonic() + 120
        while (studio.state.learned is None or studio.training.running) and \
                time.monotonic() < deadline:
            time.sleep(0.05)
        distances = []
        for _ in range(40):
            studio.playback.step()
            distances.append(studio.playback.player.distance)
        player = studio.playback.player
        # on the path: mostly within eq. 19's E_th, and never more than the verification's
        # REACHED spacings off (a 31 cm square has 1 cm spacings: the arm's 1 mm of wobble
        # about the learned path comes and goes from step to step)
        spacing = studio.state.learned.model.metadata.spacing
        assert player.reached_at is not None and player.reached_at < 10
        assert np.median(distances[10:]) < 1e-3
        assert max(distances[10:]) < REACHED * spacing
        assert studio.plant.arm_plant.last_ik.error < 1e-3  # the Panda went where commanded
    finally:
        studio.playback.pause()
        studio.server.stop()


def test_the_studio_starts_on_an_arm_whose_meshes_are_missing(tmp_path):
    from app.studio.server import start

    links = [f'<link name="{n}">{visual(f"package://gone/{n}.stl")}</link>'
             for n in ("base", "s", "u", "f", "w")] + ['<link name="pen"/>']
    text = spatial_text()
    for name in ("base", "s", "u", "f", "w"):
        text = text.replace(f'<link name="{name}"/>', "")
    text = text.replace('<robot name="test">', '<robot name="test">' + "".join(links))
    urdf = write(tmp_path, text, "ghost.urdf")
    studio = start(port=0, data_dir=tmp_path / "data", fast_render=True, arm=ArmSpec(urdf))
    try:
        assert len(studio.scene.replaced_meshes) == 5
        assert studio.arm.reachable(studio.state.active_demo.X[::25]).all()
    finally:
        studio.server.stop()
