"""Real-browser fixtures: an in-process studio on a free port and headless Debian Chromium.

The scene is rendered without environment map and shadows (software WebGL is slow with
them). Chromium is the system one at ``/usr/bin/chromium``, driven by Playwright.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from app.studio.server import url_of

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
def page(browser, studio):
    context = browser.new_context(viewport=VIEWPORT)
    tab = context.new_page()
    tab.goto(url_of(studio.server))
    tab.get_by_role("button", name="Train", exact=True).wait_for(timeout=30_000)
    yield tab
    context.close()
