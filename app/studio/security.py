"""The studio's door: only the browser that opened the printed address may drive it.

Any web page the user visits could otherwise open a WebSocket to the studio (cross-site
WebSocket hijacking) or, through DNS rebinding, read its pages. As Jupyter does, every
request, HTTP or WebSocket, must

- name a served host in its ``Host`` header (``localhost:PORT``, ``127.0.0.1:PORT``, ...);
- come from the studio's own origin when it carries an ``Origin`` (a browser always sends
  one on a WebSocket);
- carry the token printed at start-up: ``GET /?token=T`` sets an HttpOnly, SameSite=Strict
  cookie and redirects to ``/``; later requests carry the cookie (or ``?token=T``).

Everything else is answered ``403 Forbidden``. The gate sits in viser's own server, not in
front of it: :func:`install` wraps ``websockets.asyncio.server.serve`` so that the
``process_request`` hook viser passes (its HTTP file server) is called only after
:meth:`AccessGate.refusal` has let the request through. A viser server whose port has no
gate registered refuses everything (fail closed), so there is no window between binding the
port and registering the gate.
"""

from __future__ import annotations

import hmac
import http
import ipaddress
import logging
import secrets
import socket
import threading
import weakref
from http.cookies import CookieError, SimpleCookie
from urllib.parse import parse_qs, urlsplit

import websockets.asyncio.server
import websockets.exceptions
from websockets.datastructures import Headers, MultipleValuesError
from websockets.http11 import Request, Response

#: What a refused request is told (one line, no detail an attacker could use).
REFUSED = ("NGPCA Studio: forbidden. Open the address printed when the studio started "
           "(it ends in ?token=...).\n")

_gates: dict[int, AccessGate] = {}
_gated_servers: weakref.WeakSet = weakref.WeakSet()
_lock = threading.Lock()


def is_loopback(host: str) -> bool:
    """True for ``localhost`` and loopback addresses (127.0.0.0/8, ::1)."""
    try:
        return host == "localhost" or ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def _strip_brackets(name: str) -> str:
    return name[1:-1] if name.startswith("[") and name.endswith("]") else name


def _is_ip_literal(name: str) -> bool:
    try:
        ipaddress.ip_address(_strip_brackets(name))
    except ValueError:
        return False
    return True


class AccessGate:
    """The Origin, Host and token check of one studio server.

    Parameters
    ----------
    host : str
        The address the server listens on (``--host``).
    token : str or None
        The secret every browser must present; None: a fresh random one
        (``secrets.token_urlsafe(32)``, 256 bits). An empty string turns the token off,
        which only a loopback ``host`` allows.

    Raises
    ------
    ValueError
        If the token is off and ``host`` is not loopback.
    """

    def __init__(self, host: str, token: str | None = None):
        if token == "" and not is_loopback(host):
            raise ValueError(f"--host {host} serves the network: it needs the access token "
                             "(leave --no-token out)")
        self.host = host
        self.token = secrets.token_urlsafe(32) if token is None else token
        self.port: int | None = None

    @property
    def cookie_name(self) -> str:
        """Per port: browsers share a host's cookies between its ports."""
        return f"ngpca-studio-{self.port}"

    def url(self) -> str:
        """The address to open, with the token."""
        shown = "127.0.0.1" if self.host in ("0.0.0.0", "::") else self.host
        shown = f"[{shown}]" if ":" in shown else shown
        query = f"/?token={self.token}" if self.token else "/"
        return f"http://{shown}:{self.port}{query}"

    def served_names(self) -> set[str]:
        """The host names a ``Host`` header may carry (without the port)."""
        names = {"localhost", "127.0.0.1", "[::1]"}
        if not is_loopback(self.host):
            names |= {socket.gethostname().lower(), socket.getfqdn().lower()}
            if self.host not in ("0.0.0.0", "::"):
                names.add(f"[{self.host}]" if ":" in self.host else self.host.lower())
        return names

    def host_allowed(self, host_header: str) -> bool:
        """Is ``Host: host_header`` one of this server's names (and its port)?

        On a network address, any IP literal is allowed too (DNS rebinding needs a name).
        """
        name, sep, port = host_header.strip().lower().rpartition(":")
        if not sep or "]" in port or port != str(self.port):
            return False
        if name in self.served_names():
            return True
        return not is_loopback(self.host) and _is_ip_literal(name)

    def origin_allowed(self, origin: str, host_header: str) -> bool:
        """The studio's own origin only: ``http://`` plus the request's (allowed) Host."""
        return origin.strip().lower() in (f"http://{host_header.strip().lower()}",
                                          f"https://{host_header.strip().lower()}")

    def _presented(self, request: Request) -> tuple[str | None, str | None]:
        """The token in the query and the one in this port's cookie (None if absent)."""
        query = parse_qs(urlsplit(request.path).query).get("token")
        cookie_value = None
        for header in request.headers.get_all("Cookie"):
            jar = SimpleCookie()
            try:
                jar.load(header)
            except CookieError:
                continue
            if self.cookie_name in jar:
                cookie_value = jar[self.cookie_name].value
        return (query[-1] if query else None), cookie_value

    def _matches(self, presented: str | None) -> bool:
        return presented is not None and hmac.compare_digest(presented.encode(),
                                                             self.token.encode())

    def refusal(self, connection, request: Request) -> Response | None:
        """None to let ``request`` through; else the response that refuses it (403), or the
        redirect that turns ``?token=T`` into the session cookie."""
        try:
            host = request.headers.get("Host")
            origin = request.headers.get("Origin")
        except MultipleValuesError:
            return connection.respond(http.HTTPStatus.FORBIDDEN, REFUSED)
        if host is None or not self.host_allowed(host):
            return connection.respond(http.HTTPStatus.FORBIDDEN, REFUSED)
        if origin is not None and not self.origin_allowed(origin, host):
            return connection.respond(http.HTTPStatus.FORBIDDEN, REFUSED)
        if not self.token:
            return None
        in_query, in_cookie = self._presented(request)
        if self._matches(in_cookie):
            return None
        if not self._matches(in_query):
            return connection.respond(http.HTTPStatus.FORBIDDEN, REFUSED)
        if request.headers.get("Upgrade", "").lower() == "websocket":
            return None
        return self._set_cookie_and_redirect(request)

    def _set_cookie_and_redirect(self, request: Request) -> Response:
        path = urlsplit(request.path).path or "/"
        headers = Headers([
            ("Location", path),
            ("Set-Cookie", f"{self.cookie_name}={self.token}; Path=/; HttpOnly; "
                           "SameSite=Strict"),
            ("Cache-Control", "no-store"),
            ("Content-Length", "0"),
        ])
        return Response(http.HTTPStatus.SEE_OTHER.value, "See Other", headers, b"")


def register(gate: AccessGate, port: int) -> None:
    """Put ``gate`` in force on the viser server listening on ``port``."""
    gate.port = port
    with _lock:
        _gates[port] = gate


def unregister(port: int) -> None:
    """Forget the gate of ``port`` (its server stopped): the port refuses everything."""
    with _lock:
        _gates.pop(port, None)


def gate_on(port: int) -> AccessGate | None:
    """The gate registered for ``port``, if any."""
    with _lock:
        return _gates.get(port)


def gated(port: int) -> bool:
    """Is a gated viser server listening on ``port``? (False: viser no longer serves through
    the hook :func:`install` wraps, and the studio must not start.)"""
    with _lock:
        servers = list(_gated_servers)
    return any(sock.getsockname()[1] == port for server in servers
               for sock in (server.sockets or ()))


def _gate_of(connection) -> AccessGate | None:
    try:
        port = connection.local_address[1]
    except (OSError, TypeError, IndexError):
        return None
    with _lock:
        return _gates.get(port)


def _guarded(process_request):
    """``process_request`` (viser's HTTP server) behind the gate of the connection's port."""

    def guarded(connection, request: Request):
        gate = _gate_of(connection)
        if gate is None:
            return connection.respond(http.HTTPStatus.FORBIDDEN, REFUSED)
        refused = gate.refusal(connection, request)
        if refused is not None:
            return refused
        return process_request(connection, request) if process_request else None

    return guarded


class _QuietHandshakeFailures(logging.Filter):
    """Drop the traceback websockets logs when a peer connects and closes without a request
    (port scans, health checks: ``InvalidMessage``) or sends no valid handshake."""

    def filter(self, record: logging.LogRecord) -> bool:
        if record.getMessage() != "opening handshake failed" or not record.exc_info:
            return True
        peer_failures = (websockets.exceptions.InvalidMessage,
                         websockets.exceptions.InvalidHandshake, EOFError, OSError)
        return not isinstance(record.exc_info[1], peer_failures)


_original_serve = websockets.asyncio.server.serve


class _GatedServe(_original_serve):
    """``websockets.asyncio.server.serve`` with viser's ``process_request`` behind the gate."""

    def __init__(self, handler, *args, process_request=None, **kwargs):
        if getattr(handler, "__module__", "").startswith("viser."):
            process_request = _guarded(process_request)
            super().__init__(handler, *args, process_request=process_request, **kwargs)
            with _lock:
                _gated_servers.add(self.server)
        else:
            super().__init__(handler, *args, process_request=process_request, **kwargs)


def install() -> None:
    """Put every viser server of this process behind its gate (idempotent)."""
    websockets.asyncio.server.serve = _GatedServe
    quiet = logging.getLogger("websockets.server")
    if not any(isinstance(f, _QuietHandshakeFailures) for f in quiet.filters):
        quiet.addFilter(_QuietHandshakeFailures())
