"""NGPCA Studio in a real headless Chromium, used the way a person would use it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from app.studio.server import url_of
from tests.helpers.browser import canvas_pixels, click, project, settled_camera, train_in_browser
from tests.helpers.files import six_demonstrations
from tests.helpers.waiting import wait_until

pytestmark = pytest.mark.browser

ORANGE = np.array([245, 120, 31])  # the arm's orange links (robot/miniarm.urdf)


def near_color(pixels: np.ndarray, color: np.ndarray, tol: float = 60.0) -> np.ndarray:
    return np.linalg.norm(pixels.astype(float) - color, axis=-1) < tol


def test_the_canvas_shows_the_arm(page, studio):
    settled_camera(studio)
    wait_until(lambda: near_color(canvas_pixels(page), ORANGE).sum() > 300,
               what="the arm's orange pixels on the canvas")


def test_dragging_the_gizmo_moves_the_arm(page, studio):
    camera = settled_camera(studio)
    before = studio.arm.fk(studio.q)
    grab = project(camera, page, before + np.array([0.0, 0.0, 0.045]))
    page.mouse.move(*grab)
    page.mouse.down()
    page.mouse.move(grab[0], grab[1] - 60, steps=8)
    page.mouse.up()
    wait_until(lambda: studio.arm.fk(studio.q)[2] > before[2] + 0.01,
               what="the arm to rise")
    after = studio.arm.fk(studio.q)
    assert abs(after[0] - before[0]) < 0.01 and abs(after[1] - before[1]) < 0.01
    np.testing.assert_allclose(studio.scene.gizmo.position, after, atol=2e-3)




def test_recording_a_short_demonstration(page, studio):
    camera = settled_camera(studio)
    start = studio.arm.fk(studio.q)
    x, y = project(camera, page, start + np.array([0.0, 0.0, 0.045]))
    click(page, "Record")
    page.mouse.move(x, y)
    page.mouse.down()
    for i in range(1, 16):
        page.mouse.move(x, y - 4 * i)
        page.wait_for_timeout(60)
    page.mouse.up()
    page.wait_for_timeout(500)
    click(page, "Stop")
    wait_until(lambda: len(studio.state.demos) == 2, what="the recording to be kept")
    recording = studio.state.active_demo
    assert recording.kind == "recording" and len(recording.X) >= 10
    assert recording.X[:, 2].max() - recording.X[:, 2].min() > 0.01
    assert page.get_by_label("Demonstration", exact=True).input_value() == "2. Recording 1"
    assert (studio.session.demo_dir / f"{recording.key}.csv").exists()


def test_load_a_sample_train_and_see_the_ellipsoids(page, studio):
    page.get_by_label("Sample", exact=True).click()
    page.get_by_role("option", name="Circle").click()
    click(page, "Load sample")
    wait_until(lambda: studio.state.active_demo.name == "Circle", what="the circle sample")
    camera = settled_camera(studio)
    before = canvas_pixels(page)
    train_in_browser(page, studio)
    model = studio.state.learned.model.estimator
    assert model.n_iter_ == model.n_iter and studio.session.model_file.exists()
    # the units' ellipsoids change the pixels round the learned path
    corners = np.array([project(camera, page, c) for c in model.centers_[:, :3]])
    box = page.locator("canvas").first.bounding_box()
    (x0, y0), (x1, y1) = corners.min(0) - box["x"] - 10, corners.max(0) - box["x"] + 10

    def changed() -> int:
        after = canvas_pixels(page)
        region = (slice(int(y0), int(y1)), slice(int(x0), int(x1)))
        diff = np.abs(after[region].astype(int) - before[region].astype(int)).sum(-1)
        return int((diff > 40).sum())

    wait_until(lambda: changed() > 300, what="ellipsoids on the canvas")
    assert page.get_by_text("Trained after").is_visible()


def test_play_forward_then_reverse(page, studio):
    train_in_browser(page, studio)
    q_before = studio.q.copy()
    click(page, "Play")
    wait_until(lambda: studio.playback.player is not None and studio.playback.player.steps > 15,
               what="the reproduction to run")
    assert not studio.playback.player.reverse
    assert np.abs(studio.q - q_before).max() > 1e-3
    assert page.get_by_text("Playing").is_visible()
    page.get_by_label("Direction", exact=True).click()
    page.get_by_role("option", name="reverse").click()
    wait_until(lambda: studio.playback.player.reverse and studio.playback.player.steps > 10,
               what="the reverse reproduction to run")
    click(page, "Pause")
    wait_until(lambda: not studio.playback.running, what="the reproduction to pause")
    steps = studio.playback.player.steps
    click(page, "Step")
    wait_until(lambda: studio.playback.player.steps == steps + 1, what="one more step")
    assert page.get_by_text("Paused").is_visible()
    # a run from the demonstration's start (the first step back from the far start turns a
    # joint 1.4 rad, which a bag refuses), as CSV and as a ROS 2 bag rosbags' reader opens
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    page.get_by_label("Start from", exact=True).click()
    page.get_by_role("option", name="the demonstration's start").click()
    wait_until(lambda: studio.playback.on_path, what="the start on the path")
    for k in range(1, 6):
        click(page, "Step")
        wait_until(lambda k=k: studio.playback.player.steps == k, what=f"step {k}")
    page.get_by_text("Files", exact=True).click()
    with page.expect_download() as download:
        click(page, "Download played trajectory")
    rows = Path(download.value.path()).read_text().splitlines()[1:]
    with page.expect_download() as download:
        click(page, "Download played trajectory (ROS 2 bag)")
    assert download.value.suggested_filename == "ngpca_trajectory.mcap"
    bag = Path(download.value.path()).with_suffix(".mcap")
    bag.write_bytes(Path(download.value.path()).read_bytes())
    types = get_typestore(Stores.ROS2_JAZZY)
    with Reader(bag) as reader:
        states = [types.deserialize_cdr(raw, c.msgtype) for c, _, raw in reader.messages()
                  if c.topic == "/joint_states"]
    assert len(states) == len(rows) == 6  # the start and five steps
    np.testing.assert_allclose(states[-1].position, [float(v) for v in rows[-1].split(",")[4:]],
                               rtol=1e-9, atol=1e-12)


def test_noise_and_ddr_sliders(page, studio):
    train_in_browser(page, studio)
    noise, ddr = page.get_by_role("slider").nth(1), page.get_by_role("slider").nth(2)
    noise.focus()
    for _ in range(5):
        page.keyboard.press("ArrowRight")
    wait_until(lambda: abs(studio.playback.noise - 0.05) < 1e-9, what="the noise e = 0.05")
    ddr.focus()
    page.keyboard.press("End")
    wait_until(lambda: studio.panel.reproduce.start[0] == pytest.approx(1000.0), what="DDR 1000")
    click(page, "Step")
    wait_until(lambda: studio.playback.player is not None and studio.playback.player.steps == 1,
               what="a step from DDR 1000")
    player = studio.playback.player
    assert np.linalg.norm(player.positions[0] - player.positions[1]) > 10.0  # 100 m away
    # come straight back (the default): the first step lands by the path, in reach
    assert player.noise == pytest.approx(0.05)
    # the step count goes up before the step's distance and reach are set
    wait_until(lambda: player.distance < 0.02 and not player.out_of_reach,
               what="the first step by the path, in reach")
    wait_until(lambda: not studio.scene.marker_shown, what="no out-of-reach marker")


def test_a_bad_upload_is_refused_with_a_reason(page, studio, tmp_path):
    bad = tmp_path / "broken.csv"
    bad.write_text("t,x,y,z\n" + "".join(f"{i * 0.08},0.25,0.0,0.2\n" for i in range(11))
                   + "0.96,0.25,nan,0.2\n")
    kept = [d.key for d in studio.state.demos]
    page.get_by_text("Files", exact=True).click()
    with page.expect_file_chooser() as chooser:
        page.get_by_role("button", name="Upload demonstration (CSV)").click()
    chooser.value.set_files(str(bad))
    page.get_by_text("Upload refused").wait_for()
    page.get_by_text("'nan' is not a number in plain decimal notation").wait_for()
    # viser's own "File uploaded successfully." toast is taken back (issue 10)
    page.get_by_text("File uploaded successfully").wait_for(state="hidden", timeout=1000)
    assert [d.key for d in studio.state.demos] == kept


def test_noise_sweep_plots_and_downloads_its_results(page, studio):
    train_in_browser(page, studio)
    page.get_by_text("Experiments", exact=True).click()
    click(page, "Noise sweep (Fig. 7)")
    page.get_by_text("Mean distance to the path (Fig. 7)").wait_for(timeout=60_000)
    page.get_by_role("columnheader", name="coverage").wait_for()
    with page.expect_download() as download:
        click(page, "Download results (CSV)")
    header = Path(download.value.path()).read_text().splitlines()[0]
    assert header.startswith("noise,direction,mean_dist_m")
    page.get_by_text("Files", exact=True).click()
    with page.expect_download() as download:
        click(page, "Download model")
    assert download.value.suggested_filename == "ngpca_model.npz"


def test_two_tabs_share_one_studio(browser, page, studio):
    other = browser.new_page(viewport={"width": 1280, "height": 800})
    try:
        other.goto(url_of(studio.server))  # its own browser context: no cookie yet
        other.get_by_role("button", name="Train", exact=True).wait_for(timeout=30_000)
        page.get_by_label("Sample", exact=True).click()
        page.get_by_role("option", name="Figure eight").click()
        click(page, "Load sample")
        wait_until(lambda: other.get_by_label("Demonstration", exact=True).input_value()
                   == "2. Figure eight", what="the other tab to see the new demonstration")
        # both tabs press Train at once: one training runs, the state stays whole
        page.get_by_role("button", name="Train", exact=True).click(no_wait_after=True)
        other.get_by_role("button", name="Train", exact=True).click(no_wait_after=True)
        bar = other.get_by_role("progressbar").first
        wait_until(lambda: bar.get_attribute("aria-valuenow") == "100" and
                   studio.state.learned is not None and not studio.training.running,
                   timeout=60, what="training seen from the other tab")
        assert studio.state.learned.trained_on == [studio.state.active_demo.key]
    finally:
        other.close()


def test_six_demonstrations_trained_together_each_play_from_their_start(page, studio, tmp_path):
    from scipy.spatial import cKDTree

    from ngpca.sequence.loops import first_loop

    page.get_by_role("button", name="Remove", exact=True).click()  # the shipped square
    wait_until(lambda: not studio.state.demos, what="the square to be removed")
    files = six_demonstrations(tmp_path)
    page.get_by_text("Files", exact=True).click()
    for k, path in enumerate(files):
        with page.expect_file_chooser() as chooser:
            page.get_by_role("button", name="Upload demonstration (CSV)").click()
        chooser.value.set_files(str(path))
        wait_until(lambda k=k: len(studio.state.demos) == k + 1, what=f"upload {k + 1}")
    page.get_by_label("Train on all kept").check()
    train_in_browser(page, studio)
    learned = studio.state.learned
    assert len(learned.paths) == 6  # one model of all six, its capacity from their length
    assert learned.model.estimator.n_units > 30
    page.get_by_text("Verified: follows each of the 6 demonstrations").first.wait_for()

    page.get_by_label("Start from", exact=True).click()
    page.get_by_role("option", name="the demonstration's start").click()
    studio.panel.reproduce.speed.value = 4.0  # what is judged is where the steps go, not their pace
    wait_until(lambda: studio.playback.speed == 4.0, what="4x playback")
    trees = [cKDTree(path) for path in learned.paths]
    spacing = learned.model.metadata.spacing
    laps = [first_loop(path, spacing)[0] for path in learned.paths]  # one lap: no lap jumps
    for index, reverse in ((0, False), (3, False), (5, True)):  # one shown the other way
        page.get_by_label("Demonstration", exact=True).click()
        page.get_by_role("option", name=f"{index + 1}. {files[index].name}").click()
        page.get_by_label("Direction", exact=True).click()
        page.get_by_role("option", name="reverse" if reverse else "forward").click()
        wait_until(lambda index=index, reverse=reverse: studio.playback.on_path and
                   studio.playback.reverse == reverse and
                   studio.state.active == index, what="the start to be set")
        click(page, "Reset")
        click(page, "Play")
        wait_until(lambda: studio.playback.player is not None and
                   studio.playback.player.steps > 60, timeout=60, what="60 steps")
        click(page, "Pause")
        played = np.array(studio.playback.player.positions)
        own = trees[index].query(played)[0]
        others = min(tree.query(played)[0].min() for k, tree in enumerate(trees)
                     if k != index)
        assert np.median(own) < 1e-3 and own.max() < 3e-3 and others > 0.01
        # the demonstrated way round: along the lap forward, against it reversed (places on
        # the lap, their steps wrapped across its seam)
        n = len(laps[index])
        ahead = (np.diff(cKDTree(laps[index]).query(played)[1]) + n // 2) % n - n // 2
        assert (np.median(ahead) < 0) == reverse and np.median(ahead) != 0
        page.get_by_text(f"on {files[index].name}").first.wait_for()
