"""ROS 2 bags of a run through the arm (``reproduce --through-arm -o run.mcap``), read back by
two independent implementations: ``rosbags``' storage readers and ``mcap`` with
``mcap-ros2-support``'s decoder. Checked against the CSV of the same run, yourdfpy's forward
kinematics and the URDF's joint limits, on the MiniARM and two published arms."""

from __future__ import annotations

import csv
import json
import os
import re
from pathlib import Path

import numpy as np
import pytest
import yourdfpy
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore
from scipy.spatial.transform import Rotation

import app.arm.ros_bag as ros_bag
from app.arm.kinematics import MAX_JOINT_STEP, Arm
from app.arm.workspace import placed_sample, sample_placement
from app.cli import main
from app.resources import miniarm_urdf
from ngpca import __version__
from ngpca.sequence import SequenceModel, carried_paths, fit_sequence
from tests.helpers.files import REPO, robots_dir

TYPES = get_typestore(Stores.ROS2_JAZZY)
EXPECTED_TOPICS = {
    "/joint_trajectory": "trajectory_msgs/msg/JointTrajectory",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/tf_static": "tf2_msgs/msg/TFMessage",
    "/robot_description": "std_msgs/msg/String",
    "/ngpca/path": "nav_msgs/msg/Path",
    "/ngpca/demonstrations": "visualization_msgs/msg/MarkerArray",
    "/ngpca/units": "visualization_msgs/msg/MarkerArray",
    "/ngpca/info": "std_msgs/msg/String",
}
ARMS = {"miniarm": None, "panda": "panda_description/urdf/panda.urdf",
        "ur5": "ur_description/urdf/ur5_robot.urdf"}
STEPS, NOISE, SEED = 150, 0.05, 3


def read_with_rosbags(path: Path) -> dict[str, list]:
    """``topic -> [(log time ns, type, message), ...]`` through rosbags' reader (a bag
    folder, an ``.mcap`` or a ``.db3`` file)."""
    with Reader(path) as reader:
        return _collect(reader.connections, reader.messages())


def _collect(connections, messages) -> dict[str, list]:
    topics = {c.topic: [] for c in connections}
    for connection, stamp, raw in messages:
        topics[connection.topic].append(
            (stamp, connection.msgtype, TYPES.deserialize_cdr(raw, connection.msgtype)))
    return topics


def read_with_mcap(path: Path) -> dict[str, list]:
    """The same through ``mcap`` and ``mcap-ros2-support``'s decoder."""
    topics: dict[str, list] = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for channel in reader.get_summary().channels.values():
            topics[channel.topic] = []
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            topics[channel.topic].append((message.log_time, schema.name, decoded))
    return topics


READERS = {"rosbags": read_with_rosbags, "mcap": read_with_mcap}


def read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


def stamp(header) -> int:
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def chain_joint_names(urdf: yourdfpy.URDF, ee_link: str) -> list[str]:
    """The moving, non-mimic joints from the base to ``ee_link``, walked here from the file."""
    by_child = {j.child: j for j in urdf.robot.joints}
    names, link = [], ee_link
    while link in by_child:
        joint = by_child[link]
        if joint.type != "fixed" and joint.mimic is None:
            names.append(joint.name)
        link = joint.parent
    return names[::-1]


@pytest.fixture(scope="module", params=sorted(ARMS))
def run(request, tmp_path_factory):
    """A model trained for one arm, and the same run written as CSV, MCAP, db3 and folder."""
    name = request.param
    folder = tmp_path_factory.mktemp(name)
    urdf_path = miniarm_urdf() if ARMS[name] is None else robots_dir() / ARMS[name]
    arm = Arm.load(urdf_path)
    _, X = placed_sample("circle", sample_placement(arm))
    model_path = folder / "model.npz"
    fit_sequence(X).save(model_path)
    model = SequenceModel.load(model_path)
    start = carried_paths(model)[0][0]
    args = ["reproduce", str(model_path), "--steps", str(STEPS), "--start",
            ",".join(repr(float(v)) for v in start), "--through-arm", "--noise", str(NOISE),
            "--seed", str(SEED), *([] if ARMS[name] is None else ["--urdf", str(urdf_path)])]
    outputs = {kind: folder / f"run{kind}" for kind in (".csv", ".mcap", ".db3", "")}
    for out in outputs.values():
        assert main([*args, "-o", str(out)]) == 0
    urdf = yourdfpy.URDF.load(str(urdf_path), load_meshes=False)
    return dict(name=name, arm=arm, urdf=urdf, model=model, start=start, outputs=outputs,
                csv=read_csv(outputs[".csv"]))


@pytest.mark.slow
@pytest.mark.parametrize("reader", sorted(READERS))
def test_the_bag_holds_the_run_as_the_csv_and_yourdfpy_see_it(run, reader):
    topics = READERS[reader](run["outputs"][".mcap"])
    assert {topic: entries[0][1] for topic, entries in topics.items()} == EXPECTED_TOPICS
    header, rows = run["csv"]
    urdf, arm = run["urdf"], run["arm"]
    for topic in EXPECTED_TOPICS:
        assert len(topics[topic]) == (len(rows) if topic in ("/joint_states", "/tf") else 1)

    # the joint trajectory: the URDF's actuated chain joints, the CSV's values and times
    trajectory = topics["/joint_trajectory"][0][2]
    assert list(trajectory.joint_names) == header[4:] == chain_joint_names(urdf, arm.ee_link)
    assert stamp(trajectory.header) == 0  # "start on receipt" for a trajectory controller
    Q = np.array([p.positions for p in trajectory.points])
    np.testing.assert_allclose(Q, rows[:, 4:], rtol=1e-9, atol=1e-12)  # CSV prints .10g
    since = np.array([p.time_from_start.sec + p.time_from_start.nanosec * 1e-9
                      for p in trajectory.points])
    np.testing.assert_allclose(since, rows[:, 0], atol=2e-9)
    assert np.all(np.diff(since) > 0)
    velocities = np.array([p.velocities for p in trajectory.points])
    assert np.abs(velocities[[0, -1]]).max() == 0  # starts and ends at rest
    np.testing.assert_allclose(velocities[1:-1], (Q[2:] - Q[:-2])
                               / (since[2:] - since[:-2])[:, None], rtol=1e-6, atol=1e-9)

    # within the joint limits, each step within the IK's step limit
    limits = {j.name: (j.limit.lower, j.limit.upper) for j in urdf.robot.joints
              if j.type in ("revolute", "prismatic")}
    for k, name in enumerate(trajectory.joint_names):
        if name in limits:
            assert limits[name][0] <= Q[:, k].min() and Q[:, k].max() <= limits[name][1]
    assert np.abs(np.diff(Q, axis=0)).max() <= MAX_JOINT_STEP

    # joint states: every actuated joint of the URDF, stamps increasing with the run's time
    states = [entry[2] for entry in topics["/joint_states"]]
    assert all(list(s.name) == list(urdf.actuated_joint_names) for s in states)
    stamps = np.array([stamp(s.header) for s in states])
    assert np.all(np.diff(stamps) > 0)
    np.testing.assert_allclose((stamps - stamps[0]) * 1e-9, rows[:, 0], atol=2e-9)
    assert [entry[0] for entry in topics["/joint_states"]] == list(stamps)
    columns = [list(states[0].name).index(n) for n in header[4:]]
    np.testing.assert_allclose(np.array([s.position for s in states])[:, columns], rows[:, 4:],
                               rtol=1e-9, atol=1e-12)

    # /tf + /tf_static composed along the tree: yourdfpy's forward kinematics of every link
    static = topics["/tf_static"][0][2].transforms
    for i in range(0, len(rows), 15):
        tf = topics["/tf"][i][2].transforms
        assert {stamp(t.header) for t in tf} <= {stamps[i]}
        urdf.update_cfg(dict(zip(states[i].name, states[i].position, strict=True)))
        for link, pose in world_poses([*static, *tf], urdf.base_link).items():
            np.testing.assert_allclose(pose, urdf.get_transform(link, urdf.base_link),
                                       atol=1e-9, err_msg=link)
        assert len(world_poses([*static, *tf], urdf.base_link)) == len(urdf.link_map)

    # the end-effector path is the CSV's x, y, z
    poses = topics["/ngpca/path"][0][2].poses
    np.testing.assert_allclose([[p.pose.position.x, p.pose.position.y, p.pose.position.z]
                                for p in poses], rows[:, 1:4], rtol=1e-9, atol=1e-12)
    assert topics["/robot_description"][0][2].data == Path(arm.path).read_text()

    info = json.loads(topics["/ngpca/info"][0][2].data)
    meta = run["model"].metadata
    assert info["noise_e"] == NOISE and info["seed"] == SEED
    np.testing.assert_allclose(info["start"], run["start"])
    assert info["verified"] == meta.verified and info["verification"] == meta.verification
    assert info["ngpca_studio_version"] == __version__


def world_poses(transforms, base: str) -> dict[str, np.ndarray]:
    """Every frame's 4 x 4 pose in ``base`` from parent -> child transforms."""
    local = {}
    for t in transforms:
        T = np.eye(4)
        r = t.transform.rotation
        T[:3, :3] = Rotation.from_quat([r.x, r.y, r.z, r.w]).as_matrix()
        T[:3, 3] = [t.transform.translation.x, t.transform.translation.y,
                    t.transform.translation.z]
        local[t.child_frame_id] = (t.header.frame_id, T)
    poses = {base: np.eye(4)}

    def pose(link: str) -> np.ndarray:
        if link not in poses:
            parent, T = local[link]
            poses[link] = pose(parent) @ T
        return poses[link]

    for link in local:
        pose(link)
    return poses


@pytest.mark.slow
@pytest.mark.parametrize("reader", sorted(READERS))
def test_the_units_and_demonstrations_are_drawn_as_the_studio_draws_them(run, reader):
    from app.studio.geometry import unit_geometry

    topics = READERS[reader](run["outputs"][".mcap"])
    markers = topics["/ngpca/units"][0][2].markers
    drawn = unit_geometry(run["model"].estimator)
    assert len(markers) == run["model"].estimator.n_units
    for marker, center, wxyz, scale in zip(markers, drawn.centers, drawn.wxyzs, drawn.scales,
                                           strict=True):
        assert marker.type == 2 and marker.header.frame_id == run["urdf"].base_link  # SPHERE
        position = [marker.pose.position.x, marker.pose.position.y, marker.pose.position.z]
        np.testing.assert_allclose(position, center, atol=1e-12)
        o = marker.pose.orientation
        R = Rotation.from_quat([o.x, o.y, o.z, o.w]).as_matrix()
        half = np.array([marker.scale.x, marker.scale.y, marker.scale.z]) / 2  # diameters
        R_studio = Rotation.from_quat([*wxyz[1:], wxyz[0]]).as_matrix()
        np.testing.assert_allclose(R @ np.diag(half**2) @ R.T,
                                   R_studio @ np.diag(scale**2) @ R_studio.T, atol=1e-12)
    lines = topics["/ngpca/demonstrations"][0][2].markers
    paths = carried_paths(run["model"])
    assert len(lines) == len(paths) >= 1
    for line, path in zip(lines, paths, strict=True):
        np.testing.assert_allclose([[p.x, p.y, p.z] for p in line.points], path, atol=1e-12)


@pytest.mark.slow
def test_sqlite3_file_and_folder_hold_the_same_run(run):
    mcap = read_with_rosbags(run["outputs"][".mcap"])
    for kind in (".db3", ""):
        other = read_with_rosbags(run["outputs"][kind])
        assert {t: e[0][1] for t, e in other.items()} == EXPECTED_TOPICS
        for topic in ("/joint_states",):
            np.testing.assert_array_equal([m.position for _, _, m in other[topic]],
                                          [m.position for _, _, m in mcap[topic]])
    folder = run["outputs"][""]
    assert sorted(p.name for p in folder.iterdir()) == ["metadata.yaml", "run.db3"]
    with Reader(folder) as reader:
        assert json.loads(reader.storage.metadata.custom["ngpca"])["noise_e"] == NOISE


# -- bad input ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def square_model(tmp_path_factory) -> tuple[Path, str]:
    _, X = placed_sample("square")
    path = tmp_path_factory.mktemp("square") / "square.npz"
    fit_sequence(X).save(path)
    return path, ",".join(repr(float(v)) for v in X[0])


def reproduce(model: tuple[Path, str], out: Path, *extra: str) -> int:
    path, start = model
    return main(["reproduce", str(path), "--steps", "40", "--start", start, "--through-arm",
                 "-o", str(out), *extra])


@pytest.mark.parametrize("name", ["run.bag", "run.txt", "run.mcap2"])
def test_an_output_suffix_that_names_no_storage_is_refused_before_the_run(square_model, tmp_path,
                                                                         capsys, name):
    assert reproduce(square_model, tmp_path / name) == 2
    err = capsys.readouterr().err
    assert Path(name).suffix in err and ".mcap" in err and ".db3" in err
    assert err.count("\n") == 1 and list(tmp_path.iterdir()) == []


def test_a_bag_without_the_arm_is_refused(square_model, tmp_path, capsys):
    path, start = square_model
    assert main(["reproduce", str(path), "--steps", "5", "--start", start, "-o",
                 str(tmp_path / "run.mcap")]) == 2
    assert "--through-arm" in capsys.readouterr().err and list(tmp_path.iterdir()) == []


def test_an_existing_bag_folder_is_not_overwritten(square_model, tmp_path, capsys):
    (tmp_path / "bag").mkdir()
    (tmp_path / "bag" / "keep.txt").write_text("mine")
    assert reproduce(square_model, tmp_path / "bag") == 2
    assert "exists already" in capsys.readouterr().err
    assert [p.name for p in (tmp_path / "bag").iterdir()] == ["keep.txt"]


def test_joint_and_link_names_ros_would_refuse_are_named(square_model, tmp_path, capsys):
    text = miniarm_urdf().read_text()
    text = re.sub(r'"joint2"', '"elbow.pitch"', text)
    text = re.sub(r'"joint5"', '"5th joint"', text)
    text = re.sub(r'"link3"', '"/link3"', text)
    urdf = tmp_path / "odd.urdf"
    urdf.write_text(text)
    assert reproduce(square_model, tmp_path / "run.mcap", "--urdf", str(urdf)) == 2
    err = capsys.readouterr().err
    assert "'elbow.pitch'" in err and "'5th joint'" in err and "'/link3'" in err
    assert "joint1" not in err and not (tmp_path / "run.mcap").exists()
    # the CSV takes any names (it is not for ROS)
    assert reproduce(square_model, tmp_path / "run.csv", "--urdf", str(urdf)) == 0


@pytest.mark.parametrize("name", ["run.mcap", "run.db3", "bag"])
def test_an_interrupted_write_leaves_no_half_bag(square_model, tmp_path, monkeypatch, name):
    out = tmp_path / name
    if out.suffix:
        out.write_bytes(b"the earlier bag")
    written = []

    class Interrupted(ros_bag.Writer):
        def write(self, connection, timestamp, data):
            written.append(connection.topic)
            if len(written) == 30:  # in the middle of the joint states
                raise KeyboardInterrupt
            super().write(connection, timestamp, data)

    monkeypatch.setattr(ros_bag, "Writer", Interrupted)
    assert reproduce(square_model, out) == 130
    assert len(written) == 30
    leftovers = sorted(p.name for p in tmp_path.iterdir())
    if out.suffix:
        assert leftovers == [name] and out.read_bytes() == b"the earlier bag"
    else:
        assert leftovers == []
    monkeypatch.undo()
    assert reproduce(square_model, out) == 0  # and the next write goes through
    assert read_with_rosbags(out)["/joint_states"]


def test_the_guide_reader_script_prints_the_bags_contents(square_model, tmp_path):
    """The decoded summary in docs/guide/ros.md comes from the script shown there."""
    out = tmp_path / "run.mcap"
    assert reproduce(square_model, out) == 0
    guide = (REPO / "docs" / "guide" / "ros.md").read_text()
    script = re.search(r"```python\n(# bag_summary\.py.*?)```", guide, re.S).group(1)
    (tmp_path / "bag_summary.py").write_text(script)
    import subprocess
    import sys

    result = subprocess.run([sys.executable, str(tmp_path / "bag_summary.py"), str(out)],
                            capture_output=True, text=True, timeout=120,
                            env={**os.environ, "PYTHONPATH": str(REPO)})
    assert result.returncode == 0, result.stderr
    for topic, msgtype in EXPECTED_TOPICS.items():
        assert re.search(rf"{re.escape(topic)}\s+{re.escape(msgtype)}", result.stdout)
    assert "joint1" in result.stdout


def test_a_run_a_robot_could_not_follow_is_refused(square_model):
    """The writer checks the joint limits and the step limit itself (the studio's player
    does not stop at a jump)."""
    arm = Arm.load()
    model = SequenceModel.load(square_model[0])
    Q = np.tile(arm.home, (4, 1))
    t = np.arange(4) * 0.1
    ros_bag.ArmRun(t, Q, arm, model)  # fine
    jump = Q.copy()
    jump[2:, 3] += MAX_JOINT_STEP + 0.01
    with pytest.raises(ValueError, match="step 2 moves joint 'joint4' by 0.310 in 0.100 s"):
        ros_bag.ArmRun(t, jump, arm, model)
    beyond = Q.copy()
    beyond[1, 1] = arm.upper[1] + 1e-6
    with pytest.raises(ValueError, match="step 1 puts joint 'joint2'"):
        ros_bag.ArmRun(t, beyond, arm, model)
    with pytest.raises(ValueError, match="increasing times"):
        ros_bag.ArmRun(t[::-1], Q, arm, model)


@pytest.mark.slow
def test_ctrl_c_at_any_moment_leaves_the_earlier_bag_or_a_whole_one(square_model, tmp_path):
    """A real SIGINT to ``ngpca-studio reproduce`` at several moments of its run (the write
    comes last): the output is the earlier file or a complete bag, and no temporary is left."""
    import signal
    import subprocess
    import sys
    import time

    path, start = square_model
    out = tmp_path / "run.mcap"
    command = [sys.executable, "-m", "app.cli", "reproduce", str(path), "--steps", "400",
               "--start", start, "--through-arm", "-o", str(out)]
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    began = time.monotonic()
    subprocess.run(command, env=env, check=True, capture_output=True, timeout=300)
    whole = time.monotonic() - began
    outcomes = set()
    for fraction in (0.25, 0.5, 0.85, 0.95, 0.99):  # 0.25: before the rename, even if
        # this run is much faster than the timed one (a loaded machine)
        out.write_bytes(b"the earlier bag")
        process = subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL,
                                   stderr=subprocess.DEVNULL)
        time.sleep(whole * fraction)
        process.send_signal(signal.SIGINT)
        code = process.wait(timeout=300)
        assert sorted(p.name for p in tmp_path.iterdir()) == ["run.mcap"]
        if out.read_bytes() == b"the earlier bag":
            outcomes.add("earlier")
            assert code in (130, -signal.SIGINT)  # main()'s exit, or still importing
        else:
            outcomes.add("whole")
            assert len(read_with_mcap(out)["/joint_states"]) == 401
    assert "earlier" in outcomes  # at least one interrupt came before the rename



@pytest.mark.parametrize("name", ["miniarm", "panda", "ur5", "kinova"])
def test_tf_of_random_configurations_is_yourdfpys_forward_kinematics(name):
    """Random configurations within the limits (continuous joints over two turns), mimic
    and off-chain joints included: the transforms composed along the tree are yourdfpy's."""
    from hypothesis import given, settings
    from hypothesis import strategies as st

    file = {"kinova": "kinova_description/robots/kinova.urdf", **ARMS}[name]
    urdf_path = miniarm_urdf() if file is None else robots_dir() / file
    arm = Arm.load(urdf_path)
    urdf = yourdfpy.URDF.load(str(urdf_path), load_meshes=False)
    low = np.where(np.isfinite(arm.lower), arm.lower, -2 * np.pi)
    high = np.where(np.isfinite(arm.upper), arm.upper, 2 * np.pi)

    @settings(max_examples=15, deadline=None)
    @given(st.integers(0, 2**32 - 1))
    def check(seed):
        Q = np.random.default_rng(seed).uniform(low, high, size=(3, arm.n_joints))
        names, values = ros_bag.joint_values(arm, Q)
        moving, fixed = ros_bag.link_transforms(arm, values)
        for i in range(len(Q)):
            urdf.update_cfg(dict(zip(names, values[i], strict=True)))
            frames = [(p, c, moving.translations[i, k], moving.rotations[i, k])
                      for k, (p, c) in enumerate(zip(moving.parents, moving.children,
                                                     strict=True))]
            frames += [(p, c, fixed.translations[0, k], fixed.rotations[0, k])
                       for k, (p, c) in enumerate(zip(fixed.parents, fixed.children,
                                                      strict=True))]
            poses = {urdf.base_link: np.eye(4)}
            for _ in frames:  # a tree is composed in at most as many passes as joints
                for parent, child, p, q in frames:
                    if parent in poses and child not in poses:
                        T = np.eye(4)
                        T[:3, :3], T[:3, 3] = Rotation.from_quat(q).as_matrix(), p
                        poses[child] = poses[parent] @ T
            assert len(poses) == len(urdf.link_map)
            for link, pose in poses.items():
                np.testing.assert_allclose(pose, urdf.get_transform(link, urdf.base_link),
                                           atol=1e-10, err_msg=link)

    check()
