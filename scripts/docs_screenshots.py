"""Take the user guide's screenshots of the studio's panel, one per folder (Teach, Train,
Reproduce, Experiments, Files); ``scripts/screenshot.py`` takes the whole window.

Starts the studio in-process (software WebGL), drives Debian's headless Chromium through
Playwright, trains on the square sample, plays a few seconds, opens the closed folders and
clips the panel folder by folder. Run from the checkout root:
``python -m scripts.docs_screenshots [OUT_DIR]`` (default ``docs/_static``).
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from playwright.sync_api import sync_playwright

from app.studio.server import start, url_of
from scripts.screenshot import CHROMIUM, LAUNCH_ARGS, wait

FOLDERS = ("Teach", "Train", "Reproduce", "Experiments", "Files")
WIDTH, HEIGHT = 1400, 2400  # tall: the whole panel, every folder open, without scrolling


def folder_clip(page, name: str, following: str | None) -> dict:
    """The panel's rectangle from the title of folder ``name`` to the next folder's title."""
    top = page.get_by_text(name, exact=True).first.bounding_box()
    bottom = (page.get_by_text(following, exact=True).first.bounding_box()["y"]
              if following else top["y"] + 400)
    left = max(top["x"] - 24, 0)
    return {"x": left, "y": top["y"] - 10, "width": WIDTH - left, "height": bottom - top["y"]}


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as data:
        studio = start(port=0, data_dir=Path(data), fast_render=True)
        try:
            with sync_playwright() as playwright:
                browser = playwright.chromium.launch(executable_path=CHROMIUM, args=LAUNCH_ARGS)
                page = browser.new_page(viewport={"width": WIDTH, "height": 860})
                page.goto(url_of(studio.server))
                train = page.get_by_role("button", name="Train", exact=True)
                train.wait_for(timeout=60_000)
                train.click()
                wait(lambda: studio.state.learned is not None and not studio.training.running,
                     timeout=300)
                page.get_by_role("button", name="Play", exact=True).click()
                time.sleep(3.0)
                page.get_by_role("button", name="Pause", exact=True).click()
                page.set_viewport_size({"width": WIDTH, "height": HEIGHT})
                for name in ("Experiments", "Files"):  # closed by default
                    page.get_by_text(name, exact=True).first.click()
                time.sleep(1.0)
                for name, following in zip(FOLDERS, [*FOLDERS[1:], None], strict=True):
                    page.screenshot(path=str(out / f"panel-{name.lower()}.png"),
                                    clip=folder_clip(page, name, following))
                browser.close()
        finally:
            studio.stop()
    print(f"wrote {out}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else
         Path(__file__).resolve().parents[1] / "docs" / "_static")
