"""Starting the studio: a viser server on a checked port, the arm, the data directory.

``serve()`` is what ``ngpca-studio`` runs; ``start()`` gives a running studio without
blocking (tests start one in-process on ``port=0``).
"""

from __future__ import annotations

import contextlib
import errno
import io
import socket
import threading
from pathlib import Path

import viser

from app.arm.kinematics import Arm
from app.arm.spec import ArmSpec, arm_data_dir
from app.studio.app import Studio
from app.studio.data_dir import Session, default_data_dir
from app.studio.security import (
    AccessGate,
    gate_on,
    gated,
    install,
    is_loopback,
    register,
    unregister,
)


class PortBusyError(ValueError):
    """The requested port is taken; viser would silently pick another one.

    A ``ValueError`` like every bad input (the command line prints its message).
    """


def check_address(host: str, port: int, token: str | None = None) -> None:
    """Refuse an address the studio does not serve on.

    Parameters
    ----------
    host, port : str, int
    token : str or None
        The access token in force (None: a random one will be); ``""``: none.

    Raises
    ------
    ValueError
        If ``port`` is not in 0..65535, or ``host`` is not ``localhost`` or a loopback
        address (127.0.0.0/8, ::1) while no token is in force: without the token anyone on
        the network could drive the studio.
    """
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise ValueError(f"--port must be a TCP port 0..65535 (0: any free port); got {port!r}")
    if token == "" and not is_loopback(host):
        raise ValueError(f"--host must be localhost or a loopback address such as 127.0.0.1 or "
                         f"::1 when the access token is off (--no-token); got {host!r}")


def check_port(host: str, port: int) -> None:
    """Raise :class:`PortBusyError` if nothing could listen on ``host:port`` now.

    Port 0 (let the system choose) is always fine.
    """
    if port == 0:
        return
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind((host, port))
        except OSError as exc:
            if exc.errno == errno.EADDRINUSE:
                raise PortBusyError(f"port {port} on {host} is already in use; stop the "
                                    "other program or choose another --port") from None
            raise ValueError(f"cannot listen on {host}:{port}: {exc.strerror}") from None


def warm_up() -> None:
    """Compile (or load from cache) the numba kernels in the background, so the first
    Train and Play do not wait for them."""
    import numpy as np

    from ngpca.sequence import fit_sequence, rollout
    from ngpca.sequence.verify import PathTrack

    t = np.linspace(0.0, 2.0 * np.pi, 200)
    X = np.c_[np.cos(t), np.sin(t), 0.1 * t]
    rollout(fit_sequence(X, n_units=3, n_iter=200), X[0], 2)
    PathTrack(X, False, 0.1).follow(X[:2], 0.0)  # the verification's tracker


def start(host: str = "127.0.0.1", port: int = 8080, data_dir: Path | None = None,
          demo: Path | None = None, fast_render: bool = False,
          arm: ArmSpec | None = None, token: str | None = None) -> Studio:
    """Start the studio without blocking.

    Parameters
    ----------
    host, port : str, int
        Where to listen; ``port=0`` lets the system choose (read ``studio.server.get_port()``).
    data_dir : Path, optional
        Where work is saved; default :func:`~app.studio.data_dir.default_data_dir`.
    demo : Path, optional
        A demonstration CSV to load and select.
    fast_render : bool
        No environment map and no shadows (software WebGL).
    arm : ArmSpec, optional
        The robot (``--urdf`` and friends); default the MiniARM. Another robot's work is
        kept in its own folder of the data directory (:func:`arm_data_dir`).
    token : str, optional
        The access token every browser must present (:mod:`app.studio.security`); default
        a fresh random one; ``""``: none (loopback only). Open :func:`url_of`.

    Returns
    -------
    Studio

    Raises
    ------
    PortBusyError
        If ``port`` is taken.
    ValueError
        If ``data_dir`` cannot be created, the robot cannot be loaded, or ``demo`` cannot be
        read or the arm cannot follow it.
    """
    check_address(host, port, token)
    check_port(host, port)
    install()
    gate = AccessGate(host, token)
    spec = arm if arm is not None else ArmSpec()
    loaded = spec.load()
    base = Path(data_dir) if data_dir is not None else default_data_dir()
    _make_data_dir(arm_data_dir(base, loaded))
    # viser prints a banner with the address but not the token: only serve() prints it
    with contextlib.redirect_stdout(io.StringIO()):
        server = viser.ViserServer(host=host, port=port, label="NGPCA Studio", verbose=False)
    if port != 0 and server.get_port() != port:
        server.stop()
        raise PortBusyError(f"port {port} on {host} was taken while starting; choose "
                            "another --port")
    register(gate, server.get_port())
    if not gated(server.get_port()):
        unregister(server.get_port())
        server.stop()
        raise RuntimeError("the studio's access check could not be put into viser's server "
                           "(has viser changed how it serves?); not serving without it")
    try:
        studio = StudioHost(server, base, fast_render).open(loaded, demo)
    except BaseException:
        unregister(server.get_port())
        server.stop()
        raise
    threading.Thread(target=warm_up, name="numba-warm-up", daemon=True).start()
    return studio


def url_of(server: viser.ViserServer) -> str:
    """The address to open for the studio on ``server``, with its access token."""
    gate = gate_on(server.get_port())
    if gate is None:
        raise ValueError(f"no studio is served on port {server.get_port()}")
    return gate.url()


def _make_data_dir(data_dir: Path) -> None:
    try:
        data_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"cannot use {data_dir} as the data directory: "
                         f"{exc.strerror or exc}; choose another with --data-dir") from None


class StudioHost:
    """One viser server and the studio on it, rebuilt when the user picks another arm.

    Parameters
    ----------
    server : viser.ViserServer
    data_dir : Path
        The data directory; each arm other than the MiniARM works in its own folder of it
        (:func:`~app.arm.spec.arm_data_dir`), and uploaded robots are kept in it.
    fast_render : bool

    Attributes
    ----------
    studio : Studio or None
        The studio being served.
    """

    def __init__(self, server: viser.ViserServer, data_dir: Path, fast_render: bool = False):
        self.server = server
        self.data_dir = Path(data_dir)
        self.fast_render = fast_render
        self.studio: Studio | None = None
        self._lock = threading.Lock()
        server.on_client_connect(self._client_connected)

    def open(self, arm: Arm, demo: Path | None = None) -> Studio:
        """Serve a studio on ``arm``; the one served before is stopped and its panel and
        scene cleared (its work is saved as it is made)."""
        with self._lock:
            data_dir = arm_data_dir(self.data_dir, arm)
            _make_data_dir(data_dir)
            if self.studio is not None:
                self.studio.stop_work()
                self.server.gui.reset()
                self.server.scene.reset()
            self.studio = Studio(self.server, arm, Session(data_dir), demo=demo,
                                 fast_render=self.fast_render, robots_in=self.data_dir,
                                 switch_arm=self.switch)
            camera = self.server.initial_camera
            for client in self.server.get_clients().values():  # frame the new arm
                client.camera.look_at, client.camera.position = camera.look_at, camera.position
            return self.studio

    def switch(self, spec: ArmSpec) -> Studio:
        """Load the arm ``spec`` (a ValueError leaves the current studio as it is) and serve
        a studio on it."""
        return self.open(spec.load())

    def _client_connected(self, client: viser.ClientHandle) -> None:
        if self.studio is not None:
            self.studio.client_connected(client)


def serve(host: str = "127.0.0.1", port: int = 8080, data_dir: Path | None = None,
          demo: Path | None = None, arm: ArmSpec | None = None,
          token: str | None = None) -> None:
    """Run NGPCA Studio until interrupted; prints the address to open (with the token).

    Raises
    ------
    PortBusyError
        If ``port`` is taken (instead of viser's silent move to another port).
    ValueError
        If ``demo`` cannot be read or the arm cannot follow it.
    """
    studio = start(host, port, data_dir, demo, arm=arm, token=token)
    print(f"NGPCA Studio: open {url_of(studio.server)} "
          f"(data in {studio.session.data_dir})", flush=True)
    print(f"arm: {studio.arm.path.name}, end effector {studio.arm.ee_link!r}, "
          f"{studio.arm.n_joints} joints", flush=True)
    for problem in studio.problems:
        print(f"warning: {problem}", flush=True)
    try:
        threading.Event().wait()
    except KeyboardInterrupt:
        pass
    finally:
        unregister(studio.server.get_port())
        studio.server.stop()
