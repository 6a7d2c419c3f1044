"""What every controller part of the studio shares: the document, the arm, the scene, the
panel's display side, the data directory, and how to tell the user.

The parts (:mod:`app.studio.actions`) never touch each other's attributes: they call each
other's public methods, and they reach the panel only through :class:`View`, the display
methods it offers. They read no widget: the panel passes values in its calls.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import viser

from app.arm.kinematics import Arm
from app.arm.plant import ReachAwarePlant
from app.arm.workspace import Placement
from app.studio.data_dir import Session
from app.studio.document import OwnedLock, StudioState
from app.studio.scene import StudioScene
from app.studio.upload_toasts import UploadToasts
from ngpca.messages import short_numbers


class View(Protocol):
    """The panel's display side, as the controller parts use it."""

    def show_demos(self, names: list[str], active: int | None, info: str) -> None:
        """The kept demonstrations' names, the selected one and a line about it."""
    def show_motion(self, choices: list[str], current: int) -> None:
        """The motions a demonstration may belong to, and the selected one's."""
    def show_recording(self, points: int | None) -> None:
        """Recording on (with the points so far) or off (None)."""
    def show_training(self, running: bool) -> None:
        """Whether training runs (the Train and Stop buttons follow)."""
    def show_progress(self, fraction: float, status: str, history: np.ndarray) -> None:
        """Training's progress: the fraction done, a status line, the error plot."""
    def show_report(self, text: str) -> None:
        """The verification's detail (the fold-out under the status line)."""
    def show_replay(self, index: int, count: int, step: int | None) -> None:
        """The replay of training at snapshot ``index`` of ``count`` (its step)."""
    def show_playback(self, status: str) -> None:
        """The reproduction's readout."""
    def show_start_at_tip(self) -> None:
        """The start is where the arm's tip is now (it was dragged there)."""
    def show_placement(self, status: str) -> None:
        """Where the motion is played (eq. 13's P_d): a status line."""
    def show_files_info(self, text: str) -> None:
        """The Files folder's line about the model and the data directory."""
    def show_robots(self, choices: list[str], current: str) -> None:
        """The arms to choose from and the current one."""
    def show_experiment(self, running: bool, fraction: float, status: str) -> None:
        """An experiment's progress: running, the fraction done, a status line."""
    def show_experiment_plot(self, title: str, x: np.ndarray, series: dict,
                             x_label: str, log_x: bool) -> None:
        """An experiment's result as a plot (one line per series)."""


@dataclass
class StudioContext:
    """The studio's shared services.

    Attributes
    ----------
    server : viser.ViserServer
    arm : Arm
    plant : ReachAwarePlant
        The arm's closed loop; its configuration is the pose on screen.
    placement : Placement
        Where the shipped samples are drawn for this arm.
    state : StudioState
        The document; every read or change holds ``state.lock``.
    session : Session
        The data directory.
    scene : StudioScene
    view : View
        The panel's display methods.
    """

    server: viser.ViserServer
    arm: Arm
    plant: ReachAwarePlant
    placement: Placement
    state: StudioState
    session: Session
    scene: StudioScene
    view: View

    def __post_init__(self):
        self._upload_toasts = UploadToasts(self.server)

    def refuse_upload(self, client: viser.ClientHandle | None, reason: str) -> None:
        """Say why an upload was refused, in place of viser's "uploaded successfully"."""
        self._upload_toasts.dismiss(client)
        self.notify(client, "Upload refused", reason, error=True)

    @property
    def lock(self) -> OwnedLock:
        """The document's lock."""
        return self.state.lock

    @property
    def q(self) -> np.ndarray:
        """The arm's joint values as shown."""
        return self.plant.arm_plant.q

    def notify(self, client: viser.ClientHandle | None, title: str, body: str,
               error: bool = False) -> None:
        """Tell one tab (or every tab, for ``client=None``) what happened."""
        clients = [client] if client is not None else list(self.server.get_clients().values())
        for c in clients:
            c.add_notification(title, short_numbers(body), color="red" if error else "blue",
                               auto_close_seconds=12.0 if error else 5.0)

    def saving(self, write: Callable, *args) -> None:
        """Run a data-directory write; a failure is told to every tab, not raised."""
        try:
            write(*args)
        except (OSError, ValueError) as exc:
            self.notify(None, "Could not save your work",
                        f"Writing to {self.session.data_dir} failed: {exc}", error=True)

    def background_error(self, exc: BaseException) -> None:
        """A background job failed: tell every tab."""
        self.notify(None, "Something went wrong", f"{type(exc).__name__}: {exc}", error=True)

    def send_file(self, client: viser.ClientHandle | None, name: str, data: bytes) -> None:
        """Have the tab that asked save ``data`` as ``name``."""
        if client is not None:
            client.send_file_download(name, data, save_immediately=True)
