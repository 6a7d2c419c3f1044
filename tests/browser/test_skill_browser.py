"""One motion shown three times, in a real headless Chromium: upload the demonstrations, say
they show one motion, train the skill, see its tube, drag the start handle (the arm's tip)
off the demonstrations, press Play: the arm flows to the goal and rests there."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from ngpca.io import load_demo
from tests.helpers.browser import canvas_pixels, click, project, settled_camera, train_in_browser
from tests.helpers.files import skill_demonstrations
from tests.helpers.waiting import wait_until

pytestmark = [pytest.mark.browser, pytest.mark.slow]

#: The arm's tip is the start handle: dragged this far down the screen from a
#: demonstration's start it leaves the demonstrations (which rise from their starts) by
#: centimetres (the camera frames the 25 cm drawing square in about 500 px).
DRAG_PX = 60


def upload(page, studio, path, count: int) -> None:
    with page.expect_file_chooser() as chooser:
        page.get_by_role("button", name="Upload demonstration (CSV)").click()
    chooser.value.set_files(str(path))
    wait_until(lambda: len(studio.state.demos) == count, what=f"upload {count}")


def choose(page, label: str, option: str) -> None:
    page.get_by_label(label, exact=True).click()
    page.get_by_role("option", name=option, exact=True).click()


def test_three_demonstrations_of_one_motion_train_a_skill_that_flows_to_its_goal(
        page, studio, tmp_path):
    files = skill_demonstrations(tmp_path, k=3)
    demos = [load_demo(path) for path in files]
    fastest = max(float(np.max(np.linalg.norm(np.diff(X, axis=0), axis=1) / np.diff(t)))
                  for t, X in demos)

    click(page, "Remove")  # the shipped square the studio starts with
    wait_until(lambda: not studio.state.demos, what="the square to be removed")
    page.get_by_text("Files", exact=True).click()
    upload(page, studio, files[0], 1)
    for k, path in enumerate(files[1:], start=2):
        upload(page, studio, path, k)  # the same motion shown once more: say so
        choose(page, "Motion", f"same as 1. {files[0].name}")
        wait_until(lambda k=k: studio.state.motion_of(k - 1) == list(range(k)),
                   what=f"demonstration {k} grouped with the first")
    # each demonstration in its own colour
    wait_until(lambda: len(studio.scene.demo_colors_shown) == 3, what="three colours")

    camera = settled_camera(studio)
    before = canvas_pixels(page)
    train_in_browser(page, studio)  # the active one's motion: all three
    model = studio.state.learned.model
    skills = [m for m in model.motions if m.kind == "skill"]
    assert len(model.motions) == 1 and len(skills) == 1 and len(skills[0].paths) == 3
    goal = skills[0].goal
    # the verdict on the status line: each demonstration left out is reproduced
    assert model.verified
    page.get_by_text("Verified: each of 3 demonstrations left out", exact=False).first.wait_for()

    # the tube: the skill's units drawn round the demonstrations, changing the pixels there
    assert studio.scene.units_shown == len(model.estimator.centers_)
    centres = np.array([project(camera, page, c) for c in studio.scene.unit_centers])
    box = page.locator("canvas").first.bounding_box()
    (x0, y0) = (centres.min(0) - (box["x"], box["y"]) - 10).astype(int).clip(0)
    (x1, y1) = (centres.max(0) - (box["x"], box["y"]) + 10).astype(int)

    def changed() -> int:
        region = (slice(y0, y1), slice(x0, x1))
        diff = np.abs(canvas_pixels(page)[region].astype(int) - before[region].astype(int))
        return int((diff.sum(-1) > 40).sum())

    wait_until(lambda: changed() > 300, what="the tube's ellipsoids on the canvas")
    page.get_by_text("Verification in detail", exact=True).click()
    page.get_by_text("left out", exact=False).first.wait_for()

    # the arm to the second demonstration's start, then the handle dragged off it
    studio.playback.set_start(2.0, (1.0, 0.0, 1.0), False, on_path=True)
    studio.demos.select(1)
    studio.playback.reset()
    start = studio.arm.fk(studio.q)
    wait_until(lambda: np.allclose(studio.scene.gizmo.position, start, atol=1e-4),
               what="the gizmo at the arm's tip")
    camera = settled_camera(studio)
    grab = project(camera, page, start + np.array([0.0, 0.0, 0.045]))  # its vertical arrow
    page.mouse.move(*grab)
    page.mouse.down()
    page.mouse.move(grab[0], grab[1] + DRAG_PX, steps=8)
    page.mouse.up()
    wait_until(lambda: studio.playback.at_tip and studio.playback.player is None,
               what="the start to be where the tip was dragged")
    wait_until(lambda: page.get_by_label("Start from", exact=True).input_value() ==
               "the arm's tip (drag it)", what="the panel to say where the start is")
    dragged = studio.playback.start_point()
    tree = cKDTree(np.vstack([X for _, X in demos]))
    assert tree.query(dragged)[0] > 0.01, "the start is off the demonstrations"
    np.testing.assert_allclose(studio.arm.fk(studio.q), dragged, atol=2e-3)

    click(page, "Play")

    def at_rest() -> bool:
        player = studio.playback.player
        if player is None or player.steps < 20:
            return False
        last = np.array(list(player.positions)[-5:])
        return bool(np.linalg.norm(last[-1] - goal) < 1e-3 and
                    np.linalg.norm(np.diff(last, axis=0), axis=1).max() < 1e-4)

    wait_until(at_rest, timeout=90, what="the arm to come to rest at the goal")
    click(page, "Pause")
    tip = studio.arm.fk(studio.q)
    assert np.linalg.norm(tip - goal) < 1e-3, "the arm's end effector rests at the goal"
    player = studio.playback.player
    played, seconds = np.array(player.positions), np.diff(np.array(player.times))
    speeds = np.linalg.norm(np.diff(played, axis=0), axis=1) / seconds
    assert speeds.max() <= 2.0 * fastest, (
        f"a step ran at {speeds.max():.3f} m/s; the fastest demonstrated is {fastest:.3f}")
    # it flowed along the motion, not straight at the goal: the run passes the tube
    assert np.median(tree.query(played)[0]) < 0.01
    page.screenshot(path=tmp_path / "skill_played.png")  # for a person to look at
