"""What a person sees in the studio: ellipsoids while playing, the DDR box, stale state
cleared, a model's own paths, and the motion moved elsewhere (P_d, eq. 13)."""

from __future__ import annotations

import numpy as np
import pytest

from app.resources import load_sample
from ngpca.sequence import distance_to_path, fit_demonstrations
from tests.helpers.browser import (
    canvas_pixels,
    click,
    client_of,
    project,
    settled_camera,
    train_in_browser,
)
from tests.helpers.waiting import wait_until

pytestmark = pytest.mark.browser

# looking at the square sample (the plane x = 0.25) from the front, close up
CLOSE_UP = {"position": (0.47, -0.02, 0.24), "look_at": (0.25, 0.0, 0.2)}


def unit_pixels(pixels: np.ndarray) -> int:
    """Pixels of the 3-D view tinted like the translucent unit ellipsoids: light, softly
    saturated, and not of the hues of the demonstration (blue), the trail (green) or the
    arm (orange). Without ellipsoids a close-up view has a few hundred."""
    import matplotlib.colors as mc

    view = pixels[160:, :860].astype(float) / 255.0  # below the WebGL notice, left of the panel
    hsv = mc.rgb_to_hsv(view)
    hue, sat, val = hsv[..., 0] * 360.0, hsv[..., 1], hsv[..., 2]
    other = ((hue > 185) & (hue < 245)) | ((hue > 125) & (hue < 165)) | ((hue > 10) & (hue < 45))
    return int(((sat > 0.08) & (sat < 0.45) & (val > 0.6) & ~other).sum())


def close_up(studio) -> None:
    camera = client_of(studio).camera
    camera.position, camera.look_at = CLOSE_UP["position"], CLOSE_UP["look_at"]
    settled_camera(studio)


def test_ellipsoids_and_the_winner_stay_on_screen_while_playing(page, studio):
    train_in_browser(page, studio)
    close_up(studio)
    click(page, "Play")
    wait_until(lambda: studio.playback.player is not None and studio.playback.player.steps > 5,
               what="the reproduction to run")
    winners = set()
    for _ in range(5):  # at the default 12.5 steps/s
        page.wait_for_timeout(400)
        assert studio.playback.running and studio.scene.units_shown == 30
        assert studio.scene.winner_shown
        winners.add(studio.scene.winner)
        count = unit_pixels(canvas_pixels(page))
        assert count > 3000, f"only {count} ellipsoid pixels while playing"
    assert len(winners) > 1  # the highlight moves from unit to unit


def test_the_ddr_box_shows_and_takes_the_ddr(page, studio):
    train_in_browser(page, studio)
    box = page.get_by_label("Start DDR", exact=True)
    assert box.input_value() == "2"
    box.fill("10")
    box.press("Enter")
    wait_until(lambda: studio.playback.ddr == pytest.approx(10.0), what="DDR 10")
    assert studio.panel.reproduce.ddr_slider.value == pytest.approx(1.0)  # log10 of the DDR
    click(page, "Step")
    page.get_by_text("start DDR 10 ·").wait_for()
    # the log slider moves the box: End is DDR 1000, shown as such
    page.get_by_role("slider").nth(2).focus()  # after the replay and noise sliders
    page.keyboard.press("End")
    wait_until(lambda: box.input_value() == "1000", what="the box to show DDR 1000")
    assert studio.playback.ddr == pytest.approx(1000.0)
    page.get_by_text("start DDR 1000 ·").wait_for()
    # the distance of a start 1000 path sizes away reads in metres
    click(page, "Reset")
    wait_until(lambda: " m**" in studio.panel.reproduce.play_status.content, what="metres")


def test_dragging_the_arm_and_retraining_clear_the_old_reproduction(page, studio):
    train_in_browser(page, studio)
    # the paper's completion: the far start stays out of reach for many steps
    page.get_by_label("Come straight back", exact=True).uncheck()
    wait_until(lambda: studio.playback.support is None, what="the paper's completion")
    box = page.get_by_label("Start DDR", exact=True)
    box.fill("5")  # beyond the arm's reach, but the stretched arm stays in view
    box.press("Enter")
    wait_until(lambda: studio.playback.ddr == pytest.approx(5.0), what="DDR 5")
    click(page, "Step")
    wait_until(lambda: studio.playback.player is not None and studio.playback.player.steps == 1,
               what="one step")
    page.get_by_text("Open loop").wait_for()
    assert studio.scene.marker_shown
    # the user takes the arm by hand: marker, trail and readout of the old motion go
    far = client_of(studio).camera
    far.position, far.look_at = (1.5, -0.55, 0.75), (0.2, 0.0, 0.35)  # the stretched arm
    camera = settled_camera(studio)
    tip = studio.arm.fk(studio.q)
    grab = project(camera, page, studio.scene.gizmo.position + np.array([0.0, 0.0, 0.045]))
    page.mouse.move(*grab)
    page.mouse.down()
    page.mouse.move(grab[0], grab[1] - 40, steps=6)
    page.mouse.up()
    wait_until(lambda: not studio.scene.marker_shown and studio.playback.player is None,
               what="the marker to go")
    assert np.linalg.norm(studio.arm.fk(studio.q) - tip) > 1e-3
    page.get_by_text("Press Play.").wait_for()
    assert page.get_by_text("Open loop").count() == 0
    # the tip dragged is where the next Play starts: back to a start DDR
    wait_until(lambda: page.get_by_label("Start from", exact=True).input_value() ==
               "the arm's tip (drag it)", what="the start at the tip")
    page.get_by_label("Start from", exact=True).click()
    page.get_by_role("option", name="the start DDR", exact=True).click()
    wait_until(lambda: not studio.playback.at_tip, what="the start DDR")
    # a trail, then Train again: the trail goes at once
    box.fill("2")
    box.press("Enter")
    click(page, "Play")
    wait_until(lambda: studio.scene.trail_shown, what="a trail")
    click(page, "Train")
    wait_until(lambda: not studio.scene.trail_shown, what="the trail to go")
    wait_until(lambda: not studio.training.running and studio.state.learned is not None,
               timeout=60, what="training")
    assert not studio.scene.trail_shown and studio.playback.player is None


def test_an_uploaded_model_reports_its_own_paths_distance(page, studio, tmp_path):
    square = load_sample("square")[1]
    model = fit_demonstrations([square], names=["square.csv"])
    path = tmp_path / "square.npz"
    model.save(path)
    page.get_by_label("Sample", exact=True).click()
    page.get_by_role("option", name="Circle").click()
    click(page, "Load sample")
    wait_until(lambda: studio.state.active_demo.name == "Circle", what="the circle selected")
    page.get_by_text("Files", exact=True).click()
    with page.expect_file_chooser() as chooser:
        page.get_by_role("button", name="Upload model (.npz)").click()
    chooser.value.set_files(str(path))
    page.get_by_text("Model loaded").wait_for()
    learned = studio.state.learned
    assert len(learned.paths) == 1 and distance_to_path(learned.paths[0], square).max() < 3e-3
    click(page, "Play")
    page.get_by_text("Reached the path").wait_for(timeout=20_000)
    click(page, "Pause")
    wait_until(lambda: not studio.playback.running, what="pause")
    player = studio.playback.player
    assert player.distance < 1e-3 and player.reached_at is not None
    assert "Not within" not in studio.panel.reproduce.play_status.content


def test_the_motion_moved_by_its_handle_is_played_there_through_the_arm(page, studio):
    train_in_browser(page, studio)
    handle = studio.scene.place_handle
    wait_until(lambda: handle.visible, what="the placement handle")
    anchor = np.asarray(handle.position, float)
    camera = settled_camera(studio)
    grab = project(camera, page, anchor + np.array([0.0, 0.0, 0.026]))
    page.mouse.move(*grab)
    page.mouse.down()
    page.mouse.move(grab[0], grab[1] - 30, steps=8)
    page.mouse.up()
    wait_until(lambda: studio.playback.offset[2] > 0.01, what="the motion to move up")
    offset = studio.playback.offset.copy()
    assert abs(offset[0]) < 2e-3 and abs(offset[1]) < 2e-3
    assert studio.scene.ghost_shown and studio.scene.unreachable_shown == 0
    page.get_by_text("The arm reaches all of it.").wait_for()
    moved = studio.state.learned.paths[0] + offset
    studio.panel.reproduce.speed.value = 4.0  # where the steps go is judged, not their pace
    wait_until(lambda: studio.playback.speed == 4.0, what="4x playback")
    click(page, "Play")
    wait_until(lambda: studio.playback.player is not None and studio.playback.player.steps > 60,
               timeout=20, what="the moved reproduction")
    click(page, "Pause")
    wait_until(lambda: not studio.playback.running, what="pause")
    player = studio.playback.player
    assert player.reached_at is not None and not player.out_of_reach
    tip = studio.arm.fk(studio.q)
    assert distance_to_path(tip[None], moved)[0] < 1e-3  # the arm's tip on the moved path
    assert distance_to_path(np.array(player.positions)[-30:], moved).max() < 1e-3


def test_the_training_replay_scrubs_through_the_snapshots(page, studio):
    train_in_browser(page, studio)
    snapshots = studio.replay.snapshots()
    assert 50 <= len(snapshots) <= 100
    wait_until(lambda: studio.replay.index == len(snapshots) - 1, what="the replay at the end")
    slider = page.get_by_role("slider").nth(0)
    slider.focus()
    page.keyboard.press("Home")
    wait_until(lambda: studio.replay.index == 0, what="the first snapshot")
    # the index is set before the scene redraws the units
    wait_until(lambda: np.allclose(studio.scene.unit_centers, snapshots.centers[0][:, :3],
                                   rtol=0, atol=1e-9), what="the first snapshot's units")
    first = studio.scene.unit_centers
    page.get_by_text(f"Snapshot 1 of {len(snapshots)}").wait_for()
    # the error plot has its dot at the snapshot's step
    rms_mark = studio.panel.train.error_plot.data[2]
    marked = studio.panel.train.error_plot.data[0][np.isfinite(rms_mark)]
    assert list(marked) == [snapshots.step[0]]
    click(page, "Replay training")
    wait_until(lambda: studio.replay.index > len(snapshots) // 2, what="the replay to run")
    wait_until(lambda: not studio.replay.running, timeout=20, what="the replay to end")
    assert studio.replay.index == len(snapshots) - 1
    # the units spread: from the first snapshot to the trained model they moved
    last = studio.scene.unit_centers
    np.testing.assert_allclose(last, studio.state.learned.model.estimator.centers_[:, :3],
                               atol=1e-5)
    assert np.abs(last - first).max() > 0.01


def test_only_the_active_demonstration_is_drawn_and_the_camera_stays_above_the_floor(
        page, studio):
    page.get_by_label("Sample", exact=True).click()
    page.get_by_role("option", name="Circle").click()
    click(page, "Load sample")
    wait_until(lambda: len(studio.state.demos) == 2, what="two demonstrations")
    circle = len(studio.state.active_demo.X) - 1
    wait_until(lambda: studio.scene.demo_segments == circle, what="only the circle drawn")
    page.get_by_label("Show all kept", exact=True).check()
    both = sum(len(d.X) - 1 for d in studio.state.demos)
    wait_until(lambda: studio.scene.demo_segments == both, what="both drawn")
    # orbit hard downwards on an empty part of the view: the camera never goes under
    camera = settled_camera(studio)
    box = page.locator("canvas").first.bounding_box()
    x, y = box["x"] + 120, box["y"] + box["height"] - 120
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x, y - 700, steps=12)
    page.mouse.up()
    page.wait_for_timeout(800)
    settled_camera(studio)
    assert camera.position[2] >= 0.02 - 1e-6
