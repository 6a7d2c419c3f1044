"""The arm the studio teaches: the MiniARM, or a robot uploaded into the data directory."""

from __future__ import annotations

import threading
from collections.abc import Callable
from pathlib import Path

import viser

from app.arm.spec import ArmSpec
from app.studio.context import StudioContext
from app.studio.robot_files import (
    find_urdfs,
    install_robot,
    package_folder,
    remove_robot,
    robots_dir,
)
from app.studio.views import FilesView

MINIARM = "MiniARM (built in)"


class Robots:
    """Lists the robots kept in the data directory, keeps uploads, and switches arms.

    Parameters
    ----------
    ctx : StudioContext
    view : FilesView
        Where it draws: the Files folder: the arms to choose from.
    data_dir : Path
        The data directory the robots are kept in (shared by every arm).
    switch : callable, optional
        ``switch(spec)`` rebuilds the studio on the arm ``spec`` (raising ``ValueError`` if
        it cannot be loaded, leaving the current one); None where switching is not offered.
    """

    def __init__(self, ctx: StudioContext, view: FilesView, data_dir: Path,
                 switch: Callable[[ArmSpec], object] | None):
        self.ctx = ctx
        self.view = view
        self.data_dir = Path(data_dir)
        self._switch = switch

    def choices(self) -> list[str]:
        """The built-in MiniARM, then the kept URDFs relative to the robot folder."""
        folder = robots_dir(self.data_dir)
        return [MINIARM, *(str(p.relative_to(folder)) for p in find_urdfs(self.data_dir))]

    def current(self) -> str:
        """The choice naming the arm in use."""
        path = self.ctx.arm.path
        if path is None or self.ctx.arm.is_miniarm:
            return MINIARM
        try:
            return str(path.resolve().relative_to(robots_dir(self.data_dir).resolve()))
        except ValueError:  # given with --urdf from elsewhere
            return str(path)

    def upload(self, name: str, content: bytes,
               client: viser.ClientHandle | None = None) -> None:
        """Keep an uploaded ``.urdf`` or ``.zip`` (URDF and meshes) if it loads as an arm."""
        try:
            urdf = install_robot(self.data_dir, name, content)
        except ValueError as exc:
            self.ctx.notify(client, "Robot refused", str(exc), error=True)
            return
        except OSError as exc:
            self.ctx.notify(client, "Robot not kept", f"Writing to {self.data_dir} failed: "
                            f"{exc}", error=True)
            return
        try:
            self.uploaded(urdf).load()
        except BaseException as exc:  # whatever the failure, a robot that does not load goes
            remove_robot(urdf, self.data_dir)
            if not isinstance(exc, ValueError):
                raise
            self.ctx.notify(client, "Robot refused", str(exc), error=True)
            return
        self.view.show_robots(self.choices(), self.current())
        self.ctx.notify(client, "Robot kept", f"{urdf.name}: choose it under Arm and press "
                        f"Use this arm.")

    def uploaded(self, urdf: Path) -> ArmSpec:
        """The arm of a kept robot: its meshes only from its own folder."""
        return ArmSpec(urdf=urdf, mesh_folder=package_folder(urdf, self.data_dir))

    def use(self, choice: str, client: viser.ClientHandle | None = None) -> None:
        """Rebuild the studio on the chosen arm (its work is kept in its own folder)."""
        if self._switch is None or choice == self.current():
            return
        spec = ArmSpec() if choice == MINIARM else self.uploaded(robots_dir(self.data_dir)
                                                                 / choice)

        def switch() -> None:
            try:
                self._switch(spec)
            except ValueError as exc:
                self.ctx.notify(client, "Could not use that arm", str(exc), error=True)

        # the panel this callback came from is rebuilt: do it off the callback's thread
        threading.Thread(target=switch, name="switch-arm", daemon=True).start()
