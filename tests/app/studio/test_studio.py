"""The studio in-process without a browser: persistence, stopping, bad input, concurrency."""

from __future__ import annotations

import socket
import threading
import time

import numpy as np
import pytest

from app.studio.server import PortBusyError, start
from ngpca.io import demo_to_csv
from tests.helpers.files import six_demonstrations
from tests.helpers.waiting import train_quickly, wait_trained, wait_until


def test_a_new_data_dir_starts_on_the_square_sample(studio):
    demo = studio.state.active_demo
    assert demo.name == "Square" and demo.kind == "sample" and len(studio.state.demos) == 1
    assert studio.state.learned is None and studio.problems == []
    assert studio.panel.teach.demo.value == "1. Square"


def test_work_is_saved_as_made_and_reopened(data_dir):
    first = start(port=0, data_dir=data_dir)
    try:
        first.demos.load_sample("circle")
        train_quickly(first)
        model = first.state.learned.model.estimator
    finally:
        first.server.stop()
    again = start(port=0, data_dir=data_dir)
    try:
        assert [d.name for d in again.state.demos] == ["Square", "Circle"]
        assert again.state.active_demo.name == "Circle"
        learned = again.state.learned
        np.testing.assert_allclose(learned.model.estimator.centers_, model.centers_)
        assert learned.trained_on == [again.state.active_demo.key]
        assert again.scene.units_shown > 0 and again.problems == []
    finally:
        again.server.stop()


def test_a_corrupted_saved_model_is_reported_and_the_demonstration_kept(data_dir):
    first = start(port=0, data_dir=data_dir)
    try:
        train_quickly(first)
    finally:
        first.server.stop()
    (data_dir / "model.npz").write_bytes(b"this is no model")
    again = start(port=0, data_dir=data_dir)
    try:
        assert again.state.learned is None and again.state.active_demo.name == "Square"
        assert len(again.problems) == 1 and "saved model could not be read" in \
            again.problems[0]
    finally:
        again.server.stop()


def test_training_shows_its_verification(studio):
    train_quickly(studio)
    assert "Verified: follows the demonstration forward and reversed" in \
        studio.panel.train.train_status.content
    assert studio.state.learned.model.metadata.verified is True


@pytest.mark.slow
def test_an_unverified_model_is_shown_with_a_warning(studio):
    studio.panel.train.preprocess.value = False  # the paper's raw pairs stand still (README)
    studio.panel.train.window.value = 2
    studio.panel.train.sigma_floor.value = 0.0
    train_quickly(studio)
    assert "Unverified" in studio.panel.train.train_status.content
    assert studio.state.learned.model.metadata.verified is False
    assert studio.session.model_file.exists()  # saved all the same


def test_stopping_the_work_waits_for_the_training_and_its_model(studio):
    # the server stops, or the scene is cleared for another arm, right after stop_work:
    # nothing may still draw then
    studio.panel.train.iterations.value = 2_000_000
    studio.training.start(studio.panel.train.training_setup())
    wait_until(lambda: studio.panel.train.progress.value > 0.2, what="some training progress")
    studio.stop_work()
    assert not studio.training.running
    assert studio.state.learned is not None and studio.state.learned.model.estimator.n_iter_ > 0


def test_stop_training_leaves_a_usable_model(studio):
    studio.panel.train.iterations.value = 2_000_000
    studio.training.start(studio.panel.train.training_setup())
    wait_until(lambda: studio.panel.train.progress.value > 0.5, what="some training progress")
    studio.training.stop()
    wait_trained(studio)
    model = studio.state.learned.model.estimator
    assert 0 < model.n_iter_ < 2_000_000
    assert studio.session.model_file.exists()
    studio.playback.step()
    assert studio.playback.player.steps == 1 and np.isfinite(studio.playback.player.distance)
    assert studio.scene.winner is not None  # the winning unit is highlighted


def test_play_and_pause(studio):
    train_quickly(studio)
    studio.playback.play()
    wait_until(lambda: studio.playback.player.steps >= 5, what="playing")
    studio.playback.pause()
    steps = studio.playback.player.steps
    time.sleep(0.3)
    assert studio.playback.player.steps == steps
    studio.playback.reset()
    assert studio.playback.player.steps == 0


def test_bad_uploads_keep_the_demonstration_and_the_model(studio):
    train_quickly(studio)
    demos, learned = list(studio.state.demos), studio.state.learned
    t = np.arange(20) * 0.08
    far = np.c_[np.full(20, 2.0), np.linspace(0, 0.1, 20), np.full(20, 0.2)]
    for content in (b"\x89PNG\r\n\x1a\n\x00", b"a,b\n1,2\n", demo_to_csv(t, far).encode()):
        studio.files.upload_demo("bad.csv", content)
    studio.files.upload_model("bad.npz", b"not a model")
    assert studio.state.demos == demos and studio.state.learned is learned


def test_uploads_that_are_fine_are_used(studio, tmp_path):
    train_quickly(studio)
    square = studio.state.active_demo
    model_bytes = studio.state.learned.model.to_bytes()
    own_path = studio.state.learned.paths[0]
    X = studio.state.active_demo.X[:300] + np.array([0.0, 0.02, 0.0])
    studio.files.upload_demo("mine.csv", demo_to_csv(np.arange(300) * 0.08, X).encode())
    assert studio.state.active_demo.name == "mine.csv"
    studio.files.upload_model("model.npz", model_bytes)
    # the model keeps its own path, not the selected demonstration's
    learned = studio.state.learned
    assert learned.trained_on == [square.key]
    np.testing.assert_allclose(learned.paths[0], own_path)
    np.testing.assert_allclose(studio.playback.reference_path(), own_path)


def test_concurrent_clicks_keep_the_state_consistent(studio):
    train_quickly(studio)
    errors = []

    def clicks(k: int) -> None:
        try:
            for i in range(15):
                studio.demos.load_sample(("circle", "figure_eight", "square")[(i + k) % 3])
                studio.demos.select(0)
                studio.playback.step()
                studio.playback.set_noise(0.01 * k)
                studio.demos.undo_recording()
        except Exception as exc:  # noqa: BLE001 - collected and reported below
            errors.append(exc)

    threads = [threading.Thread(target=clicks, args=(k,)) for k in range(4)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert errors == []
    names = [d.name for d in studio.state.demos]
    assert sorted(names) == ["Circle", "Figure eight", "Square"]
    restored = studio.session.restore()
    assert [d.key for d in restored.demos] == [d.key for d in studio.state.demos]


def test_a_busy_port_is_an_error_not_another_port(data_dir):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        with pytest.raises(PortBusyError, match=f"port {port}"):
            start(port=port, data_dir=data_dir)


def test_demo_option_loads_and_selects_a_csv(data_dir, tmp_path):
    t = np.arange(50) * 0.08
    X = np.c_[np.full(50, 0.25), np.linspace(-0.05, 0.05, 50), np.full(50, 0.2)]
    path = tmp_path / "line.csv"
    path.write_text(demo_to_csv(t, X))
    for _ in range(2):  # opened twice, kept once
        studio = start(port=0, data_dir=data_dir, demo=path)
        try:
            assert studio.state.active_demo.name == "line.csv"
            assert studio.state.active_demo.kind == "file"
            assert [d.name for d in studio.state.demos] == ["line.csv"]
        finally:
            studio.server.stop()
    path.write_text("t,x\n0,1\n")
    with pytest.raises(ValueError, match="lacks the column"):
        start(port=0, data_dir=data_dir, demo=path)


def test_sweeps_run_in_the_background_and_can_be_stopped(studio):
    studio.experiments.start("noise")
    assert studio.experiments.csv is None  # no model: refused
    train_quickly(studio)
    studio.experiments.start("noise")
    wait_until(lambda: not studio.experiments.running, what="the noise sweep")
    header = studio.experiments.csv.decode().splitlines()[0]
    assert header.startswith("noise,direction,mean_dist_m")
    assert "coverage" in studio.panel.experiments.experiment_status.content
    studio.experiments.start("ddr")
    wait_until(lambda: studio.panel.experiments.experiment_progress.value > 0, what="DDR progress")
    studio.experiments.stop()
    wait_until(lambda: not studio.experiments.running, what="the sweep to stop")
    assert studio.panel.experiments.experiment_status.content == "DDR sweep stopped."
    assert studio.experiments.kind == "noise"


def test_a_data_dir_that_is_a_file_is_a_clear_error(tmp_path):
    occupied = tmp_path / "a_file"
    occupied.write_text("not a directory")
    with pytest.raises(ValueError, match="cannot use .* as the data directory"):
        start(port=0, data_dir=occupied)


def test_a_failed_save_is_reported_and_the_studio_goes_on(studio, monkeypatch):
    told = []
    monkeypatch.setattr(studio.ctx, "notify", lambda client, title, body, error=False:
                        told.append(title))

    def full_disk(*args):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(studio.session, "save", full_disk)
    studio.demos.load_sample("circle")
    assert told == ["Could not save your work"]
    assert studio.state.active_demo.name == "Circle"


def test_recording_samples_the_tip_every_dt_and_a_second_record_does_not_restart(studio):
    studio.recording.start(0.02)
    for k in range(30):
        with studio.state.lock:
            q = studio.q.copy()
            q[0] += 0.01 * k
            studio.plant.arm_plant.reset(q)
        time.sleep(0.01)
        if k == 15:
            studio.recording.start(0.02)
    time.sleep(0.3)
    studio.recording.stop()
    recording = studio.state.active_demo
    assert recording.kind == "recording" and len(recording.X) >= 10
    np.testing.assert_allclose(np.diff(recording.t), 0.02)
    assert recording.X[:, 1].max() - recording.X[:, 1].min() > 0.05
    studio.demos.undo_recording()
    assert studio.state.active_demo.name == "Square"


def test_the_played_trajectory_downloads_as_joint_values_a_driver_can_take(studio, monkeypatch):
    import yourdfpy

    sent = {}
    monkeypatch.setattr(studio.ctx, "send_file",
                        lambda client, name, data: sent.update(name=name, data=data))
    studio.files.download_trajectory(None)
    assert not sent  # nothing played yet
    train_quickly(studio)
    studio.playback.set_start(0.0, (1.0, 0.0, 1.0), reverse=False)  # the path's centre
    studio.playback.reset()
    for _ in range(12):
        studio.playback.step()
    studio.files.download_trajectory(None)
    header, *rows = sent["data"].decode().splitlines()
    arm = studio.arm
    assert header.split(",") == ["t", "x", "y", "z", *arm.joint_names]
    table = np.array([[float(v) for v in row.split(",")] for row in rows])
    assert len(table) == 13  # the start and every step
    steps = np.diff(table[:, 0])  # real time: each step as long as demonstrated there
    assert np.all(steps > 0) and abs(steps.mean() - 0.08) > 1e-6
    urdf = yourdfpy.URDF.load(str(arm.path), load_meshes=False)
    for row in table:
        urdf.update_cfg(dict(zip(arm.joint_names, row[4:], strict=True)))
        tip = urdf.get_transform(arm.ee_link, urdf.base_link)[:3, 3]
        np.testing.assert_allclose(row[1:4], tip, atol=1e-6)
    # the arm went where the reproduction commanded (all within reach here)
    commanded = np.array(studio.playback.player.positions)
    np.testing.assert_allclose(table[:, 1:4], commanded, atol=1e-3)
    assert np.all(table[:, 4:] >= arm.lower - 1e-12) and np.all(table[:, 4:] <= arm.upper + 1e-12)


def test_the_played_trajectory_downloads_as_a_ros_bag_with_the_csv_values(studio, monkeypatch,
                                                                          tmp_path):
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    sent = {}
    monkeypatch.setattr(studio.ctx, "send_file", lambda client, name, data: sent.update(
        {name: data}))
    told = []
    monkeypatch.setattr(studio.ctx, "notify", lambda client, title, body, error=False:
                        told.append(body))
    studio.files.download_trajectory_bag(None)
    assert not sent and told == ["Press Play or Step first."]  # nothing played yet
    train_quickly(studio)
    studio.playback.reset()  # the default start, far from the path: the first step back
    studio.playback.step()   # turns a joint further than a robot may in one step
    studio.files.download_trajectory_bag(None)
    assert not sent and "step 1 moves joint" in told[-1] and "Start from" in told[-1]
    studio.playback.set_start(0.0, (1.0, 0.0, 1.0), reverse=False)
    studio.playback.reset()
    for _ in range(12):
        studio.playback.step()
    studio.files.download_trajectory(None)
    studio.files.download_trajectory_bag(None)
    bag = tmp_path / "played.mcap"
    bag.write_bytes(sent["ngpca_trajectory.mcap"])
    _, *rows = sent["ngpca_trajectory.csv"].decode().splitlines()
    table = np.array([[float(v) for v in row.split(",")] for row in rows])
    types = get_typestore(Stores.ROS2_JAZZY)
    with Reader(bag) as reader:
        trajectory = [types.deserialize_cdr(raw, c.msgtype) for c, _, raw in reader.messages()
                      if c.topic == "/joint_trajectory"][0]
        units = [types.deserialize_cdr(raw, c.msgtype) for c, _, raw in reader.messages()
                 if c.topic == "/ngpca/units"][0]
    assert list(trajectory.joint_names) == studio.arm.joint_names
    np.testing.assert_allclose([p.positions for p in trajectory.points], table[:, 4:],
                               rtol=1e-9, atol=1e-12)
    assert len(units.markers) == studio.state.learned.model.estimator.n_units


def _zip(files: dict[str, bytes]) -> bytes:
    import io
    import zipfile

    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        for name, data in files.items():
            archive.writestr(name, data)
    return buffer.getvalue()


def test_an_uploaded_arm_is_kept_and_the_studio_switches_to_it_and_back(tmp_path):
    import viser

    from app.arm.kinematics import Arm
    from app.resources import miniarm_urdf
    from app.studio.server import StudioHost

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    host = StudioHost(server, tmp_path / "data", fast_render=True)
    try:
        first = host.open(Arm.load())
        told = []
        first.ctx.notify = lambda client, title, body, error=False: told.append((title, body))
        # a robot package: the MiniARM's URDF, renamed, in a folder as a ROS package lays it
        urdf = miniarm_urdf().read_bytes().replace(b'name="miniarm"', b'name="my_arm"')
        first.robots.upload("my_arm.zip", _zip({"my_arm/urdf/my_arm.urdf": urdf}))
        assert told[-1][0] == "Robot kept", told
        assert "my_arm/my_arm/urdf/my_arm.urdf" in first.robots.choices()
        first.robots.use("my_arm/my_arm/urdf/my_arm.urdf")
        wait_until(lambda: host.studio is not first, what="the studio on the new arm")
        second = host.studio
        assert second.arm.path.name == "my_arm.urdf"
        assert second.session.data_dir == tmp_path / "data" / "arms" / "my_arm"
        assert second.state.active_demo.name == "Square"  # a fresh folder starts on a sample
        assert second.robots.current() == "my_arm/my_arm/urdf/my_arm.urdf"
        second.robots.use("MiniARM (built in)")
        wait_until(lambda: host.studio is not second, what="the studio back on the MiniARM")
        assert host.studio.arm.is_miniarm and host.studio.session.data_dir == tmp_path / "data"
    finally:
        host.studio.stop()


@pytest.mark.parametrize("files, problem", [
    ({"../evil.urdf": b"<robot/>"}, "outside its folder"),
    ({"/abs/evil.urdf": b"<robot/>"}, "outside its folder"),
    ({"meshes/link.stl": b"solid"}, "holds no .urdf"),
    ({"bad.urdf": b"<robot name='x'><link name='a'/></robot>"}, "actuated"),
])
def test_a_bad_robot_package_is_refused_and_leaves_nothing(studio, files, problem):
    from app.studio.robot_files import robots_dir

    told = []
    studio.ctx.notify = lambda client, title, body, error=False: told.append((title, body))
    studio.robots.upload("pkg.zip", _zip(files))
    assert told and told[-1][0] == "Robot refused" and problem in told[-1][1], told
    folder = robots_dir(studio.robots.data_dir)
    assert not folder.exists() or list(folder.iterdir()) == []
    assert studio.robots.choices() == ["MiniARM (built in)"]


def _damaged(field: str) -> bytes:
    """A zip of one URDF with one header field set to what Python's zipfile cannot read."""
    raw = bytearray(_zip({"arm.urdf": b"<robot name='x'/>"}))
    central, local = raw.find(b"PK\x01\x02"), raw.find(b"PK\x03\x04")
    if field == "version":  # "needs zip version 9.9"
        raw[central + 6 : central + 8] = (99).to_bytes(2, "little")
    elif field == "method":  # compression method 99
        raw[central + 10 : central + 12] = raw[local + 8 : local + 10] = b"c\x00"
    else:  # encrypted
        raw[central + 8 : central + 10] = raw[local + 6 : local + 8] = b"\x01\x00"
    return bytes(raw)


@pytest.mark.parametrize("field, problem", [
    ("version", "zip file version 9.9"), ("method", "compression method"),
    ("encrypted", "encrypted")])
def test_a_zip_python_cannot_unpack_is_refused_with_a_reason(studio, field, problem):
    told = []
    studio.ctx.notify = lambda client, title, body, error=False: told.append((title, body))
    studio.robots.upload("pkg.zip", _damaged(field))
    assert told and told[-1][0] == "Robot refused" and problem in told[-1][1], told
    assert studio.robots.choices() == ["MiniARM (built in)"]


def test_a_reproduction_started_on_the_selected_demonstration_follows_it(studio, tmp_path):
    studio.demos.remove_selected()  # the shipped square
    files = six_demonstrations(tmp_path)[:3:2]  # a square and a figure eight, 13 cm apart
    for path in files:
        studio.demos.open_file(path)
    studio.panel.train.train_all.value = True
    train_quickly(studio, iterations=0)  # 0: the capacity of both paths
    learned = studio.state.learned
    assert learned.trained_on == [d.key for d in studio.state.demos]
    for index, reverse in ((0, False), (1, True)):
        studio.demos.select(index)
        studio.playback.set_start(2.0, (1.0, 0.0, 1.0), reverse, on_path=True)
        studio.playback.reset()
        player = studio.playback.player
        np.testing.assert_array_equal(player.positions[0],
                                      learned.paths[index][-1 if reverse else 0])
        for _ in range(40):
            studio.playback.step()
        assert player.nearest == index and player.distance < 2e-3
        status = studio.panel.reproduce.play_status.content
        where = "its last point" if reverse else "its first point"
        assert f"start at {where}" in status and f"on **{files[index].name}**" in status
    studio.playback.set_start(2.0, (1.0, 0.0, 1.0), False)  # back to the start DDR
    studio.playback.reset()
    assert "start DDR 2" in studio.panel.reproduce.play_status.content


def test_a_retry_is_shown_under_the_progress_bar(studio):
    # six units cannot hold the figure eight: the first rung leaves the path
    studio.demos.load_sample("figure_eight")
    studio.panel.train.units.value = 6
    statuses = []
    show = studio.panel.train.show_progress
    studio.panel.train.show_progress = lambda *args: (statuses.append(args[1]), show(*args))
    studio.training.start(studio.panel.train.training_setup())
    wait_trained(studio)
    retried = [s for s in statuses if "Retrying with" in s]
    assert retried and retried[0].startswith("Training 6 units: step")
    assert "Retrying with a sigma floor of 0.825 spacings: the model did not verify: " \
        "demonstration 1 forward leaves the path" in retried[0]
    assert "Trained with a sigma floor of 0.825 spacings" in studio.panel.train.train_status.content
