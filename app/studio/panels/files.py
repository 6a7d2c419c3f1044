"""The Files folder: demonstrations, models and played trajectories in and out, and the arm."""

from __future__ import annotations

import viser

from app.studio.actions import Files, Robots
from app.studio.panels.placeholders import NO_DEMO


class FilesPanel:
    """The Files folder's widgets; :meth:`connect` forwards them to the file transfers and
    the arms (:class:`~app.studio.views.FilesView` is its display side).

    Parameters
    ----------
    server : viser.ViserServer
        The folder is added to ``server.gui`` where the panel stands, folded.
    """

    def __init__(self, server: viser.ViserServer):
        self.server = server
        gui = server.gui
        with gui.add_folder("Files", expand_by_default=False):
            self._build_files(gui)
            self._build_arms(gui)

    def _build_files(self, gui: viser.GuiApi) -> None:
        self.upload_demo = gui.add_upload_button("Upload demonstration (CSV)",
                                                 icon=viser.Icon.UPLOAD,
                                                 mime_type="text/csv,.csv,text/plain")
        self.upload_model = gui.add_upload_button("Upload model (.npz)", icon=viser.Icon.UPLOAD,
                                                  mime_type=".npz,application/octet-stream")
        self.download_demo = gui.add_button("Download demonstration", icon=viser.Icon.DOWNLOAD)
        self.download_model = gui.add_button("Download model", icon=viser.Icon.DOWNLOAD)
        self.download_trajectory = gui.add_button(
            "Download played trajectory", icon=viser.Icon.DOWNLOAD,
            hint="t,x,y,z and one column per joint (radians), for a robot driver.")
        self.download_trajectory_bag = gui.add_button(
            "Download played trajectory (ROS 2 bag)", icon=viser.Icon.DOWNLOAD,
            hint="MCAP: joint trajectory, joint states, tf, URDF, path and units, for "
                 "ros2 bag play or Foxglove.")
        self.files_info = gui.add_markdown("")

    def _build_arms(self, gui: viser.GuiApi) -> None:
        gui.add_markdown("**Arm**: the MiniARM or your own. Upload a `.urdf`, or a `.zip` of "
                         "a URDF with its mesh folders; each arm keeps its own work.")
        self.arm_choice = gui.add_dropdown("Arm", [NO_DEMO], initial_value=NO_DEMO)
        self.use_arm = gui.add_button("Use this arm", icon=viser.Icon.ROBOT)
        self.upload_arm = gui.add_upload_button("Upload arm (.urdf or .zip)",
                                                icon=viser.Icon.UPLOAD,
                                                mime_type=".urdf,.zip,application/zip")

    def connect(self, files: Files, robots: Robots) -> None:
        """Wire the folder's widgets to ``files`` and ``robots``, and list the arms."""
        @self.upload_demo.on_upload
        def _(event: viser.GuiEvent) -> None:
            file = self.upload_demo.value
            files.upload_demo(file.name, file.content, event.client)

        @self.upload_model.on_upload
        def _(event: viser.GuiEvent) -> None:
            file = self.upload_model.value
            files.upload_model(file.name, file.content, event.client)

        self.download_demo.on_click(lambda e: files.download_demo(e.client))
        self.download_model.on_click(lambda e: files.download_model(e.client))
        self.download_trajectory.on_click(lambda e: files.download_trajectory(e.client))
        self.download_trajectory_bag.on_click(
            lambda e: files.download_trajectory_bag(e.client))
        self.use_arm.on_click(lambda e: robots.use(self.arm_choice.value, e.client))

        @self.upload_arm.on_upload
        def _(event: viser.GuiEvent) -> None:
            file = self.upload_arm.value
            robots.upload(file.name, file.content, event.client)

        self.show_robots(robots.choices(), robots.current())

    def show_robots(self, choices: list[str], current: str) -> None:
        """The arms to choose from, the one in use selected."""
        with self.server.atomic():
            self.arm_choice.options = choices if current in choices else [*choices, current]
            self.arm_choice.value = current

    def show_files_info(self, text: str) -> None:
        """The Files folder's note (where work is saved)."""
        self.files_info.content = text
