"""The studio on a published arm (the Franka Panda of example-robot-data, with its meshes) in
headless Chromium: it shows the arm, trains on the sample placed for it, and plays the motion
back through the Panda onto the learned path."""

from __future__ import annotations

import numpy as np
import pytest

from app.arm.spec import ArmSpec
from app.studio.server import start, url_of
from tests.helpers.browser import canvas_pixels, settled_camera
from tests.helpers.files import robots_dir
from tests.helpers.waiting import wait_trained, wait_until

from .conftest import VIEWPORT

pytestmark = pytest.mark.browser


@pytest.fixture
def panda_studio(tmp_path):
    urdf = robots_dir() / "panda_description" / "urdf" / "panda.urdf"
    running = start(port=0, data_dir=tmp_path / "data", fast_render=True, arm=ArmSpec(urdf))
    yield running
    running.stop()


def test_train_and_play_on_a_panda(browser, panda_studio):
    studio = panda_studio
    assert studio.arm.n_joints == 7 and studio.scene.replaced_meshes == []
    context = browser.new_context(viewport=VIEWPORT)
    page = context.new_page()
    try:
        page.goto(url_of(studio.server))
        page.get_by_role("button", name="Train", exact=True).wait_for(timeout=30_000)
        settled_camera(studio)
        pixels = canvas_pixels(page)
        # the Panda's white and grey meshes stand out of the light background
        assert (np.abs(pixels.astype(int) - pixels[5, 5].astype(int)).sum(-1) > 60).sum() > 2000
        page.get_by_role("button", name="Train", exact=True).click()
        wait_trained(studio)
        page.get_by_role("button", name="Play", exact=True).click()
        wait_until(lambda: studio.playback.player is not None
                   and studio.playback.player.reached_at is not None
                   and studio.playback.player.steps > studio.playback.player.reached_at + 20,
                   timeout=60, what="the Panda to reach the path and follow it")
        player = studio.playback.player
        assert player.distance < 2e-3
        assert studio.ctx.plant.arm_plant.last_ik.error < 1e-3  # the Panda went there
        page.get_by_text("Reached the path").wait_for(timeout=10_000)
    finally:
        context.close()
