"""Take the README's screenshot during playback: ellipsoids, the winner and the trail.

Starts the studio in-process on a free port (fast rendering: software WebGL), opens it in
Debian's headless Chromium through Playwright, trains on the square sample, plays for a few
seconds from a start at DDR 2 and screenshots the page.
Run from the checkout root: ``python -m scripts.screenshot [OUT.png]`` (default
``static/screenshot.png``).
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from playwright.sync_api import sync_playwright

from app.studio.server import start, url_of

CHROMIUM = "/usr/bin/chromium"
LAUNCH_ARGS = ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic",
               "--no-first-run", "--disable-background-networking",
               "--disable-component-update", "--disable-sync"]
CAMERA = {"position": (0.645, -0.085, 0.315), "look_at": (0.22, 0.035, 0.19)}
PLAY_SECONDS = 4.0
SIDE_EDGE = 0.04  # metres: the square sample's right-hand edge (seen from here) at y = 0.05


def wait(condition, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise SystemExit("timed out")
        time.sleep(0.05)


def main(out: Path) -> None:
    with tempfile.TemporaryDirectory() as data:
        studio = start(port=0, data_dir=Path(data), fast_render=True)
        try:
            with sync_playwright() as playwright:
                browser = playwright.chromium.launch(executable_path=CHROMIUM, args=LAUNCH_ARGS)
                page = browser.new_page(viewport={"width": 1400, "height": 860})
                page.goto(url_of(studio.server))
                page.get_by_role("button", name="Train", exact=True).wait_for(timeout=30_000)
                page.get_by_role("button", name="Train", exact=True).click()
                wait(lambda: studio.state.learned is not None and not studio.training.running)
                client = next(iter(studio.server.get_clients().values()))
                client.camera.position, client.camera.look_at = (CAMERA["position"],
                                                                 CAMERA["look_at"])
                page.get_by_role("button", name="Play", exact=True).click()
                time.sleep(PLAY_SECONDS)
                notice = page.get_by_text("Software WebGL rendering detected")
                if notice.count():  # the software renderer's notice hides part of the view
                    notice.locator("xpath=../..").get_by_role("button").first.click()
                page.get_by_text("Reproduce", exact=True).scroll_into_view_if_needed()
                # the tip on the right-hand edge: the arm hides neither the winner nor the path
                wait(lambda: studio.playback.player.positions[-1][1] > SIDE_EDGE)
                page.screenshot(path=str(out))
                browser.close()
        finally:
            studio.stop()
    print(f"wrote {out}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else
         Path(__file__).resolve().parents[1] / "static" / "screenshot.png")
