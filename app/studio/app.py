"""The running studio: the composition of document, scene, panel and controller parts.

:class:`Studio` builds the panel (:mod:`app.studio.panels`, one class per folder), the shared
:class:`~app.studio.context.StudioContext` and one controller part per thing the user does
(:mod:`app.studio.actions`), each handed the folder it draws in, and wires the panel to them;
then it reopens the data directory. A click travels: a folder's callback → one part's public
method (which takes the document's lock) → the document and the model → the scene and that
part's folder's display methods.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import viser

from app.arm.kinematics import Arm
from app.arm.plant import ReachAwarePlant
from app.arm.spec import ArmSpec
from app.arm.workspace import sample_placement
from app.studio.actions import (
    Demonstrations,
    Experiments,
    Files,
    Playback,
    Recording,
    Relocation,
    Replay,
    Robots,
    StudioActions,
    Training,
)
from app.studio.context import StudioContext
from app.studio.data_dir import Session
from app.studio.document import StudioState
from app.studio.panels import StudioPanel
from app.studio.scene import StudioScene, keep_camera_above_floor
from app.studio.security import unregister


class Studio:
    """The app behind the panel.

    Parameters
    ----------
    server : viser.ViserServer
    arm : Arm
    session : Session
        The data directory: restored on start, written as work is made.
    demo : Path, optional
        A demonstration CSV to load and select on start.
    fast_render : bool
        Scene without environment map and shadows (for software WebGL).
    robots_in : Path, optional
        The data directory uploaded robots are kept in (default: ``session.data_dir``).
    switch_arm : callable, optional
        ``switch_arm(spec)`` rebuilds the studio on another arm (the Files panel's Arm);
        None: the arm cannot be changed from the panel.

    Attributes
    ----------
    demos, recording, training, playback, relocation, replay, files, experiments, robots
        The controller parts (:class:`~app.studio.actions.StudioActions`).
    placement : Placement
        Where the samples are drawn for this arm.
    problems : list of str
        What could not be restored from the data directory (told to every new tab).
    """

    def __init__(self, server: viser.ViserServer, arm: Arm, session: Session,
                 demo: Path | None = None, fast_render: bool = False,
                 robots_in: Path | None = None,
                 switch_arm: Callable[[ArmSpec], object] | None = None):
        self.server = server
        self.arm = arm
        self.session = session
        self.state = StudioState()
        self.plant = ReachAwarePlant(arm)
        self.placement = sample_placement(arm)
        self.scene = StudioScene(server, arm, self.placement, fast_render=fast_render)
        self.panel = StudioPanel(server)
        self.ctx = StudioContext(server, arm, self.plant, self.placement, self.state, session,
                                 self.scene)
        # each part draws in its own folder of the panel
        panel = self.panel
        self.playback = Playback(self.ctx, panel.reproduce)
        self.relocation = Relocation(self.ctx, panel.reproduce, self.playback)
        self.replay = Replay(self.ctx, panel.train, self.playback)
        self.demos = Demonstrations(self.ctx, panel.teach, self.playback)
        self.recording = Recording(self.ctx, panel.teach, self.demos, self.playback)
        self.training = Training(self.ctx, panel.train, self.demos, self.playback,
                                 self.relocation, self.replay)
        self.files = Files(self.ctx, self.demos, self.training, self.playback)
        self.experiments = Experiments(self.ctx, panel.experiments, self.playback)
        self.robots = Robots(self.ctx, panel.files, robots_in or session.data_dir, switch_arm)
        self.actions = StudioActions(self.demos, self.recording, self.training, self.playback,
                                     self.relocation, self.replay, self.files,
                                     self.experiments, self.robots)
        self.panel.connect(self.actions)
        self.problems: list[str] = []
        self._restore(demo)
        self.scene.gizmo.on_update(self.recording.gizmo_moved)
        self.scene.place_handle.on_update(self.relocation.handle_moved)

    @property
    def q(self) -> np.ndarray:
        """The arm's joint values as shown."""
        return self.ctx.q

    def stop_work(self) -> None:
        """Stop playback, recording and training (the model so far is kept), and wait for
        them: nothing draws into the scene after this returns (the server may then stop or
        the scene be cleared for another arm)."""
        self.playback.pause()
        self.recording.stop()
        self.replay.stop()
        self.training.stop(wait=True)

    def stop(self) -> None:
        """Stop the work, then the server (and forget its access gate)."""
        self.stop_work()
        unregister(self.server.get_port())
        self.server.stop()

    def _restore(self, demo: Path | None) -> None:
        """Reopen the data directory's demonstrations and model; load ``demo`` or a sample."""
        restored = self.session.restore()
        self.problems.extend(restored.problems)
        with self.state.lock:
            self.state.reopen(restored.demos, restored.active)
            if demo is not None:
                self.demos.open_file(Path(demo))
            elif not self.state.demos:
                self.demos.load_sample("square")
            if restored.model is not None:
                self.training.adopt(restored.model, restored.trained_on)
            self.demos.changed()
        self.playback.pause()  # shows the readout
        self.panel.files.show_files_info(f"Demonstrations and the model are saved as they are made "
                                   f"in `{self.session.data_dir}`.")

    def client_connected(self, client: viser.ClientHandle) -> None:
        """Keep a new tab's camera above the floor; tell it what could not be restored."""
        keep_camera_above_floor(client)
        for problem in self.problems:
            client.add_notification("Could not restore everything", problem, color="yellow",
                                    auto_close_seconds=15.0)
