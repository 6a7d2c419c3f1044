"""What every controller part of the studio shares: the document, the arm, the scene, the
data directory, and how to tell the user.

The parts (:mod:`app.studio.actions`) never touch each other's attributes: they call each
other's public methods. Each draws in the panel only through the display side of its own
folder (:mod:`app.studio.views`), handed to it on its own; they read no widget.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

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
    """

    server: viser.ViserServer
    arm: Arm
    plant: ReachAwarePlant
    placement: Placement
    state: StudioState
    session: Session
    scene: StudioScene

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
