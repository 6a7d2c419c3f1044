"""Real-browser fixtures: an in-process studio on a free port and headless Debian Chromium.

The scene is rendered without environment map and shadows (software WebGL is slow with
them). Chromium is the system one at ``/usr/bin/chromium``, driven by Playwright.
"""

from __future__ import annotations

import io
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import viser.transforms as vtf

from app.studio.app import Studio
from app.studio.server import start, url_of
from tests.helpers import wait_until

CHROMIUM = Path("/usr/bin/chromium")
LAUNCH_ARGS = ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic",
               "--no-first-run", "--disable-background-networking",
               "--disable-component-update", "--disable-sync"]
VIEWPORT = {"width": 1280, "height": 800}

@pytest.fixture(scope="session")
def browser():
    if not CHROMIUM.exists():
        pytest.fail("the browser tests need Debian's Chromium at /usr/bin/chromium: run "
                    "`bash scripts/test.sh`, which installs it")
    from playwright import sync_api
    with sync_api.sync_playwright() as playwright:
        chromium = playwright.chromium.launch(executable_path=str(CHROMIUM), args=LAUNCH_ARGS)
        yield chromium
        chromium.close()


@pytest.fixture
def studio(tmp_path) -> Iterator[Studio]:
    running = start(port=0, data_dir=tmp_path / "data", fast_render=True)
    yield running
    running.stop()


@pytest.fixture
def page(browser, studio):
    context = browser.new_context(viewport=VIEWPORT)
    tab = context.new_page()
    tab.goto(url_of(studio.server))
    tab.get_by_role("button", name="Train", exact=True).wait_for(timeout=30_000)
    yield tab
    context.close()


def client_of(studio: Studio):
    """The one connected browser tab's client handle."""
    return wait_until(lambda: next(iter(studio.server.get_clients().values()), None),
                      what="the browser to connect")


def settled_camera(studio: Studio):
    """The tab's camera once it has stopped moving (the initial camera has arrived)."""
    camera = client_of(studio).camera
    previous = None
    deadline = time.monotonic() + 15.0
    while time.monotonic() < deadline:
        now = (tuple(np.round(camera.position, 5)), tuple(np.round(camera.wxyz, 5)),
               camera.image_width)
        if now == previous and camera.image_width > 0:
            return camera
        previous = now
        time.sleep(0.3)
    raise AssertionError("the camera never settled")


def project(camera, page, point) -> tuple[float, float]:
    """Page pixel coordinates of a world point (OpenCV camera: +z forward, +y down)."""
    R = vtf.SO3(np.asarray(camera.wxyz)).as_matrix()
    x, y, z = R.T @ (np.asarray(point, float) - np.asarray(camera.position))
    assert z > 0, "the point is behind the camera"
    box = page.locator("canvas").first.bounding_box()
    f = 0.5 * box["height"] / np.tan(0.5 * camera.fov)
    return box["x"] + 0.5 * box["width"] + f * x / z, box["y"] + 0.5 * box["height"] + f * y / z


def canvas_pixels(page) -> np.ndarray:
    """Screenshot of the 3-D canvas as an (h, w, 3) uint8 array."""
    from PIL import Image

    png = page.locator("canvas").first.screenshot()
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))
