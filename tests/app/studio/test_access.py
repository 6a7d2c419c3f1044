"""The studio's door (issue 28, security 1): cross-site WebSocket hijacking and DNS rebinding.

Raw HTTP and WebSocket handshakes against a studio started in-process: a foreign Origin, a
foreign Host, a missing or wrong token are refused (403, no state sent); the studio's own
origin with the token printed at start-up is served. The independent truth is the HTTP
status line the server answers on the wire.
"""

from __future__ import annotations

import logging
import socket
import string
import time

import pytest
import viser
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from app.studio.security import AccessGate, gate_on, install
from app.studio.server import check_address, start, url_of

WS_HEADERS = ("Upgrade: websocket\r\nConnection: Upgrade\r\n"
              "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n"
              f"Sec-WebSocket-Protocol: viser-v{viser.__version__}\r\n")


@pytest.fixture(scope="module")
def studio(tmp_path_factory):
    running = start(port=0, data_dir=tmp_path_factory.mktemp("access") / "data",
                    fast_render=True)
    yield running
    running.stop()


def answer(port: int, request: str) -> bytes:
    """The first bytes the studio answers to the raw ``request``."""
    with socket.create_connection(("127.0.0.1", port), timeout=10) as conn:
        conn.sendall(request.encode("latin-1"))
        data = b""
        while b"\r\n\r\n" not in data:
            chunk = conn.recv(4096)
            if not chunk:
                break
            data += chunk
    return data


def status(port: int, *, path: str = "/", host: str | None = None, origin: str | None = None,
           cookie: str | None = None, websocket: bool = False) -> int:
    """The HTTP status of one request (a WebSocket upgrade with ``websocket``)."""
    lines = f"GET {path} HTTP/1.1\r\n"
    lines += f"Host: {host if host is not None else f'127.0.0.1:{port}'}\r\n"
    if origin is not None:
        lines += f"Origin: {origin}\r\n"
    if cookie is not None:
        lines += f"Cookie: {cookie}\r\n"
    if websocket:
        lines += WS_HEADERS
    first = answer(port, lines + "\r\n").split(b"\r\n", 1)[0]
    return int(first.split()[1])


def token_of(studio) -> str:
    return url_of(studio.server).rsplit("token=", 1)[1]


def cookie_of(studio) -> str:
    return f"ngpca-studio-{studio.server.get_port()}={token_of(studio)}"


def test_the_printed_address_carries_a_long_random_token(studio):
    url = url_of(studio.server)
    assert url.startswith(f"http://127.0.0.1:{studio.server.get_port()}/?token=")
    assert len(token_of(studio)) >= 40  # 256 bits in base64


def test_the_token_in_the_address_sets_a_strict_http_only_cookie(studio):
    port = studio.server.get_port()
    reply = answer(port, f"GET /?token={token_of(studio)} HTTP/1.1\r\n"
                         f"Host: 127.0.0.1:{port}\r\n\r\n").decode("latin-1")
    assert reply.startswith("HTTP/1.1 303")
    cookie = next(line for line in reply.split("\r\n") if line.startswith("Set-Cookie:"))
    assert f"ngpca-studio-{port}={token_of(studio)}" in cookie
    assert "HttpOnly" in cookie and "SameSite=Strict" in cookie
    assert "Location: /\r\n" in reply  # the token leaves the address bar


@pytest.mark.parametrize("websocket", [False, True])
def test_the_studios_own_tab_is_served(studio, websocket):
    port = studio.server.get_port()
    own = f"http://127.0.0.1:{port}"
    assert status(port, origin=own, cookie=cookie_of(studio),
                  websocket=websocket) == (101 if websocket else 200)
    assert status(port, host=f"localhost:{port}", origin=f"http://localhost:{port}",
                  cookie=cookie_of(studio), websocket=websocket) == (101 if websocket else 200)
    assert status(port, path=f"/?token={token_of(studio)}", origin=own,
                  websocket=websocket) == (101 if websocket else 303)


@pytest.mark.parametrize("websocket", [False, True])
@pytest.mark.parametrize("case", ["foreign origin", "foreign host", "no token", "wrong token",
                                  "wrong cookie", "another port's cookie", "null origin",
                                  "no host"])
def test_hostile_requests_are_refused(studio, websocket, case):
    port = studio.server.get_port()
    own, cookie = f"http://127.0.0.1:{port}", cookie_of(studio)
    request = {
        "foreign origin": dict(origin="http://evil.example", cookie=cookie),
        "foreign host": dict(host=f"evil.example:{port}", origin=f"http://evil.example:{port}",
                             cookie=cookie),
        "no token": dict(origin=own),
        "wrong token": dict(origin=own, path="/?token=" + "A" * 43),
        "wrong cookie": dict(origin=own, cookie=f"ngpca-studio-{port}=" + "A" * 43),
        "another port's cookie": dict(origin=own, cookie=f"ngpca-studio-{port + 1}="
                                                         f"{token_of(studio)}"),
        "null origin": dict(origin="null", cookie=cookie),
        "no host": dict(host="", origin=own, cookie=cookie),
    }[case]
    assert status(port, websocket=websocket, **request) in (400, 403)


SHARED_FIXTURE = [HealthCheck.function_scoped_fixture]
ORIGIN_PART = st.text(string.ascii_lowercase + string.digits + ".-", min_size=1, max_size=20)


@settings(max_examples=60, deadline=None, suppress_health_check=SHARED_FIXTURE)
@given(scheme=st.sampled_from(["http", "https", "ws", "file", "chrome-extension"]),
       name=st.one_of(ORIGIN_PART, st.sampled_from(["127.0.0.1", "localhost", "[::1]",
                                                    "127.0.0.2", "0.0.0.0"])),
       port_shift=st.integers(-3, 3))
def test_every_other_origin_is_refused_on_the_websocket(studio, scheme, name, port_shift):
    port = studio.server.get_port()
    origin = f"{scheme}://{name}:{port + port_shift}"
    own = {f"{s}://{n}:{port}" for s in ("http", "https") for n in ("127.0.0.1",)}
    expected = 101 if origin in own else 403
    assert status(port, origin=origin, cookie=cookie_of(studio), websocket=True) == expected


@settings(max_examples=60, deadline=None, suppress_health_check=SHARED_FIXTURE)
@given(name=st.one_of(ORIGIN_PART, st.sampled_from(["127.0.0.1", "localhost", "[::1]",
                                                    "127.0.0.2", "10.0.0.1", "localhost."])),
       port_shift=st.integers(-2, 2))
def test_every_other_host_is_refused(studio, name, port_shift):
    port = studio.server.get_port()
    host = f"{name}:{port + port_shift}"
    served = port_shift == 0 and name in ("127.0.0.1", "localhost", "[::1]")
    got = status(port, host=host, cookie=cookie_of(studio))
    assert got == 200 if served else got == 403


@settings(max_examples=40, deadline=None, suppress_health_check=SHARED_FIXTURE)
@given(token=st.text(string.ascii_letters + string.digits + "-_", min_size=0, max_size=60))
def test_a_guessed_token_is_refused(studio, token):
    port = studio.server.get_port()
    if token == token_of(studio):
        return
    assert status(port, path=f"/?token={token}") == 403
    assert status(port, cookie=f"ngpca-studio-{port}={token}", websocket=True,
                  origin=f"http://127.0.0.1:{port}") == 403


def test_a_viser_server_without_a_gate_refuses_everything():
    install()
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        port = server.get_port()
        assert gate_on(port) is None
        assert status(port) == 403
        assert status(port, origin=f"http://127.0.0.1:{port}", websocket=True) == 403
    finally:
        server.stop()


def test_a_bare_connect_and_close_logs_no_traceback(studio, capfd):
    records: list[logging.LogRecord] = []
    handler = logging.Handler(logging.DEBUG)
    handler.emit = records.append
    log = logging.getLogger("websockets.server")
    log.addHandler(handler)
    try:
        for _ in range(3):
            socket.create_connection(("127.0.0.1", studio.server.get_port())).close()
        with socket.create_connection(("127.0.0.1", studio.server.get_port())) as conn:
            conn.sendall(b"NOT HTTP\r\n\r\n")
        time.sleep(1.0)
    finally:
        log.removeHandler(handler)
    assert not [r for r in records if r.exc_info]
    err = capfd.readouterr().err
    assert "Traceback" not in err and "InvalidMessage" not in err


def test_a_network_address_needs_the_token():
    check_address("0.0.0.0", 8080)  # the token is on by default
    check_address("192.168.1.5", 8080, token="secret")
    with pytest.raises(ValueError, match="when the access token is off"):
        check_address("0.0.0.0", 8080, token="")
    with pytest.raises(ValueError, match="needs the access token"):
        AccessGate("192.168.1.5", token="")


def test_on_a_network_address_ip_literals_and_the_machines_names_are_served():
    gate = AccessGate("0.0.0.0")
    gate.port = 8080
    assert gate.host_allowed("192.168.1.5:8080")
    assert gate.host_allowed(f"{socket.gethostname()}:8080")
    assert not gate.host_allowed("rebind.evil.example:8080")
    assert not gate.host_allowed("192.168.1.5:8081")
    assert gate.url().startswith("http://127.0.0.1:8080/?token=")


def test_without_the_token_origin_and_host_are_still_checked(tmp_path):
    studio = start(port=0, data_dir=tmp_path / "data", fast_render=True, token="")
    try:
        port = studio.server.get_port()
        assert url_of(studio.server) == f"http://127.0.0.1:{port}/"
        assert status(port) == 200
        assert status(port, origin=f"http://127.0.0.1:{port}", websocket=True) == 101
        assert status(port, origin="http://evil.example", websocket=True) == 403
        assert status(port, host=f"rebind.evil.example:{port}") == 403
    finally:
        studio.stop()


def test_the_studio_does_not_serve_if_its_gate_cannot_be_put_into_viser(tmp_path, monkeypatch):
    import websockets.asyncio.server

    from app.studio import security, server

    monkeypatch.setattr(websockets.asyncio.server, "serve", security._original_serve)
    monkeypatch.setattr(server, "install", lambda: None)  # as if viser served another way
    with pytest.raises(RuntimeError, match="not serving without it"):
        start(port=0, data_dir=tmp_path / "data", fast_render=True)


HEADER_TEXT = st.text(st.characters(min_codepoint=0x20, max_codepoint=0x7e), max_size=80)


@settings(max_examples=60, deadline=None, suppress_health_check=SHARED_FIXTURE)
@given(host=HEADER_TEXT, origin=HEADER_TEXT, cookie=HEADER_TEXT, websocket=st.booleans())
def test_garbage_headers_are_refused_and_the_studio_keeps_serving(studio, host, origin, cookie,
                                                                  websocket):
    port = studio.server.get_port()
    assert status(port, host=host, origin=origin, cookie=cookie,
                  websocket=websocket) in (400, 403)
    assert status(port, cookie=cookie_of(studio)) == 200
