"""Starting the studio: a viser server on a checked port, the arm, the data directory.

``serve()`` is what ``ngpca-studio`` runs; ``start()`` gives a running studio without
blocking (tests start one in-process on ``port=0``).
"""

from __future__ import annotations

import errno
import ipaddress
import socket
import threading
from pathlib import Path

import viser

from app.arm.kinematics import Arm
from app.studio.app import Studio
from app.studio.data_dir import Session, default_data_dir


class PortBusyError(ValueError):
    """The requested port is taken; viser would silently pick another one.

    A ``ValueError`` like every bad input (the command line prints its message).
    """


def check_address(host: str, port: int) -> None:
    """Refuse an address the studio does not serve on: it binds to this machine only.

    Raises
    ------
    ValueError
        If ``port`` is not in 0..65535 or ``host`` is not ``localhost`` or a loopback
        address (127.0.0.0/8, ::1): the studio has no login, so it never listens on a
        network.
    """
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise ValueError(f"--port must be a TCP port 0..65535 (0: any free port); got {port!r}")
    try:
        loopback = host == "localhost" or ipaddress.ip_address(host).is_loopback
    except ValueError:
        loopback = False
    if not loopback:
        raise ValueError(f"--host must be localhost or a loopback address such as 127.0.0.1 or "
                         f"::1 (the studio has no login and serves this machine only); got "
                         f"{host!r}")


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

    t = np.linspace(0.0, 2.0 * np.pi, 200)
    X = np.c_[np.cos(t), np.sin(t), 0.1 * t]
    rollout(fit_sequence(X, n_units=3, n_iter=200), X[0], 2)


def start(host: str = "127.0.0.1", port: int = 8080, data_dir: Path | None = None,
          demo: Path | None = None, fast_render: bool = False) -> Studio:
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

    Returns
    -------
    Studio

    Raises
    ------
    PortBusyError
        If ``port`` is taken.
    ValueError
        If ``data_dir`` cannot be created, or ``demo`` cannot be read or the arm cannot
        follow it.
    """
    check_address(host, port)
    check_port(host, port)
    data_dir = Path(data_dir) if data_dir is not None else default_data_dir()
    try:
        data_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"cannot use {data_dir} as the data directory: "
                         f"{exc.strerror or exc}; choose another with --data-dir") from None
    arm = Arm.load()
    session = Session(data_dir)
    server = viser.ViserServer(host=host, port=port, label="NGPCA Studio", verbose=False)
    if port != 0 and server.get_port() != port:
        server.stop()
        raise PortBusyError(f"port {port} on {host} was taken while starting; choose "
                            "another --port")
    try:
        studio = Studio(server, arm, session, demo=demo, fast_render=fast_render)
    except BaseException:
        server.stop()
        raise
    threading.Thread(target=warm_up, name="numba-warm-up", daemon=True).start()
    return studio


def serve(host: str = "127.0.0.1", port: int = 8080, data_dir: Path | None = None,
          demo: Path | None = None) -> None:
    """Run NGPCA Studio until interrupted; prints the address to open.

    Raises
    ------
    PortBusyError
        If ``port`` is taken (instead of viser's silent move to another port).
    ValueError
        If ``demo`` cannot be read or the arm cannot follow it.
    """
    studio = start(host, port, data_dir, demo)
    shown = f"[{host}]" if ":" in host else host
    print(f"NGPCA Studio: open http://{shown}:{studio.server.get_port()} "
          f"(data in {studio.session.data_dir})", flush=True)
    for problem in studio.problems:
        print(f"warning: {problem}", flush=True)
    try:
        threading.Event().wait()
    except KeyboardInterrupt:
        pass
    finally:
        studio.server.stop()
