"""Driving the studio in a real browser: its tab's client and camera, pixels, clicks."""

from __future__ import annotations

import io
import time

import numpy as np
import viser.transforms as vtf

from app.studio.app import Studio
from tests.helpers.waiting import wait_until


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


def click(page, name: str) -> None:
    page.get_by_role("button", name=name, exact=True).click()


def train_in_browser(page, studio) -> None:
    click(page, "Train")
    bar = page.get_by_role("progressbar").first
    # the progress bar fills once per rung of the verification ladder: wait for the last
    wait_until(lambda: bar.get_attribute("aria-valuenow") == "100" and
               studio.state.learned is not None and not studio.training.running,
               timeout=90, what="training to finish")
