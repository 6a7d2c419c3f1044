"""A web page from another origin cannot drive the studio (issue 28, security 1).

The hard case: the user has the studio open (its cookie is in the browser) and visits a
page served by another local server on another port of the same host, which is the same
*site*, so a SameSite=Strict cookie is still sent. The page opens a WebSocket to the studio
as viser's client does; only the Origin check stands in its way.
"""

from __future__ import annotations

import http.server
import threading
from collections.abc import Iterator

import pytest
import viser

from app.studio.server import url_of
from tests.helpers.waiting import wait_until

from .conftest import VIEWPORT

pytestmark = pytest.mark.browser

EVIL_PAGE = """<!doctype html><title>evil</title><script>
window.verdict = new Promise(resolve => {{
  const ws = new WebSocket("ws://127.0.0.1:{port}/", ["viser-v{version}"]);
  ws.binaryType = "arraybuffer";
  let received = 0;
  ws.onmessage = () => {{ received += 1; }};
  ws.onopen = () => setTimeout(() => resolve("open, " + received + " messages"), 1500);
  ws.onclose = () => resolve("closed, " + received + " messages");
}});
window.page = fetch("http://127.0.0.1:{port}/", {{credentials: "include"}})
  .then(r => r.text().then(t => "read " + t.length + " bytes"), e => "refused");
</script>"""


@pytest.fixture
def evil_origin(studio) -> Iterator[str]:
    body = EVIL_PAGE.format(port=studio.server.get_port(), version=viser.__version__).encode()

    class Handler(http.server.BaseHTTPRequestHandler):
        def do_GET(self):
            self.send_response(200)
            self.send_header("Content-Type", "text/html")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

        def log_message(self, *args):
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    yield f"http://127.0.0.1:{server.server_address[1]}/"
    server.shutdown()
    server.server_close()


def test_a_page_of_another_origin_cannot_open_the_studios_websocket(browser, studio,
                                                                      evil_origin):
    context = browser.new_context(viewport=VIEWPORT)
    try:
        own = context.new_page()
        own.goto(url_of(studio.server))  # the user's studio tab: the cookie is set
        own.get_by_role("button", name="Train", exact=True).wait_for(timeout=30_000)
        assert any(c["name"].startswith("ngpca-studio-") for c in context.cookies())
        assert "token=" not in own.url  # the redirect took it out of the address bar
        wait_until(lambda: len(studio.server.get_clients()) == 1, what="the studio tab")

        evil = context.new_page()
        evil.goto(evil_origin)
        assert evil.evaluate("window.verdict") == "closed, 0 messages"
        assert evil.evaluate("window.page") == "refused"  # no CORS: the page reads nothing
        assert len(studio.server.get_clients()) == 1  # only the user's own tab
    finally:
        context.close()


def test_the_address_without_the_token_shows_only_the_refusal(browser, studio):
    context = browser.new_context(viewport=VIEWPORT)
    try:
        page = context.new_page()
        response = page.goto(f"http://127.0.0.1:{studio.server.get_port()}/")
        assert response.status == 403
        assert "printed when the studio started" in page.content()
        assert studio.server.get_clients() == {}
    finally:
        context.close()
