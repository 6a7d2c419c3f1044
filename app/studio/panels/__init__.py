"""The control panel: one class per folder, Teach, Train, Reproduce, Experiments and Files.

Widgets live on ``server.gui`` (shared by every tab). :class:`StudioPanel` builds the folders
in their order, then :meth:`StudioPanel.connect` has each wire its widgets to the controller
parts it talks to (:class:`~app.studio.actions.StudioActions`); each part draws back into
the one folder it is handed (:mod:`app.studio.views`). Callbacks are thin: they read the
widgets and pass the values to one method of one part, which does the work under the
document's lock; the parts never read a widget. Value callbacks fired by the server itself
(``event.client is None``, viser calls them when a value is set in code) are ignored, so the
studio can update widgets freely.
"""

from __future__ import annotations

import viser

from app.studio.actions import StudioActions
from app.studio.panels.experiments import ExperimentsPanel
from app.studio.panels.files import FilesPanel
from app.studio.panels.reproduce import ReproducePanel
from app.studio.panels.teach import TeachPanel
from app.studio.panels.train import TrainPanel


class StudioPanel:
    """The panel's title and its five folders, top to bottom.

    Parameters
    ----------
    server : viser.ViserServer

    Attributes
    ----------
    teach : TeachPanel
    train : TrainPanel
    reproduce : ReproducePanel
    experiments : ExperimentsPanel
    files : FilesPanel
        The folders; each is the display side (:mod:`app.studio.views`) handed to the
        controller parts that draw in it.
    """

    def __init__(self, server: viser.ViserServer):
        gui = server.gui
        gui.configure_theme(control_width="large", dark_mode=False, show_logo=False)
        gui.add_markdown("**NGPCA Studio** — teach the arm a motion, learn it with Neural "
                         "Gas + local PCA, play it back.")
        self.teach = TeachPanel(server)
        self.train = TrainPanel(server)
        self.reproduce = ReproducePanel(server)
        self.experiments = ExperimentsPanel(server)
        self.files = FilesPanel(server)

    def connect(self, actions: StudioActions) -> None:
        """Wire every folder to the controller parts that do its work."""
        self.teach.connect(actions.demos, actions.recording)
        self.train.connect(actions.training, actions.replay)
        self.reproduce.connect(actions.playback, actions.relocation, actions.replay)
        self.experiments.connect(actions.experiments)
        self.files.connect(actions.files, actions.robots)


__all__ = ["ExperimentsPanel", "FilesPanel", "ReproducePanel", "StudioPanel", "TeachPanel",
           "TrainPanel"]
