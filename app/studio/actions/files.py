"""The Files folder: upload and download demonstrations and models."""

from __future__ import annotations

import numpy as np
import viser

from app.arm.joint_trajectory import joint_trajectory_csv
from app.studio.actions.demos import Demonstrations
from app.studio.actions.playback import Playback
from app.studio.actions.training import Training
from app.studio.context import StudioContext
from app.studio.document import Demonstration
from app.studio.texts import model_summary
from app.studio.uploads import demonstration_from_bytes, model_from_upload
from ngpca.io import demo_to_csv


class Files:
    """Checks uploads before anything changes; sends downloads to the tab that asked.

    Parameters
    ----------
    ctx : StudioContext
    demos : Demonstrations
    training : Training
        Adopts an uploaded model.
    playback : Playback
        Restarted from the new demonstration's start point.
    """

    def __init__(self, ctx: StudioContext, demos: Demonstrations, training: Training,
                 playback: Playback):
        self.ctx = ctx
        self.demos = demos
        self.training = training
        self.playback = playback

    def upload_demo(self, name: str, content: bytes,
                    client: viser.ClientHandle | None = None) -> None:
        """Keep an uploaded demonstration CSV if it is valid; otherwise say why not."""
        try:
            t, X = demonstration_from_bytes(content, name, self.ctx.arm)
        except ValueError as exc:
            self.ctx.refuse_upload(client, str(exc))
            return
        self.demos.keep(Demonstration(name=name, t=t, X=X, kind="upload"))
        self.playback.restart()
        self.ctx.notify(client, "Demonstration loaded", f"{name}: {len(X)} points.")

    def upload_model(self, name: str, content: bytes,
                     client: viser.ClientHandle | None = None) -> None:
        """Use an uploaded model if it is a valid sequence model; otherwise say why not."""
        try:
            model = model_from_upload(content, name)
        except ValueError as exc:
            self.ctx.refuse_upload(client, str(exc))
            return
        self.training.adopt(model, [])
        self.ctx.notify(client, "Model loaded", f"{name}: {model_summary(model)}.")

    def download_demo(self, client: viser.ClientHandle | None) -> None:
        """Send the active demonstration as CSV to the tab that asked."""
        with self.ctx.lock:
            demo = self.ctx.state.active_demo
            if demo is None:
                self.ctx.notify(client, "No demonstration", "There is nothing to download.",
                                error=True)
                return
            data = demo_to_csv(demo.t, demo.X).encode()
        name = demo.name if demo.name.endswith(".csv") else f"{demo.name}.csv"
        self.ctx.send_file(client, name.replace(" ", "_").lower(), data)

    def _played(self, client: viser.ClientHandle | None):
        """The player of the reproduction just played, or None (the tab is told: nothing
        was played yet). Call with the studio's lock held."""
        player = self.playback.player
        if player is None or player.steps == 0:
            self.ctx.notify(client, "Nothing played yet", "Press Play or Step first.",
                            error=True)
            return None
        return player

    def download_trajectory(self, client: viser.ClientHandle | None) -> None:
        """Send the reproduction just played as ``t,x,y,z,<joints>`` CSV (the format of
        ``ngpca-studio reproduce --through-arm``): the commanded joint values, radians (metres
        for a prismatic joint), with ``x,y,z`` their forward kinematics."""
        with self.ctx.lock:
            player = self._played(client)
            if player is None:
                return
            Q = np.array(player.joints)
            arm = self.ctx.arm
            data = joint_trajectory_csv(np.array(player.times), arm.fk(Q), Q,
                                        arm.joint_names).encode()
        self.ctx.send_file(client, "ngpca_trajectory.csv", data)

    def download_trajectory_bag(self, client: viser.ClientHandle | None) -> None:
        """Send the reproduction just played as a ROS 2 bag in MCAP storage
        (:mod:`app.arm.ros_bag`: joint trajectory, joint states, tf, the URDF, the path, the
        demonstrations and the units), for ``ros2 bag play`` or Foxglove."""
        with self.ctx.lock:
            player = self._played(client)
            if player is None:
                return
            played = (np.array(player.times), np.array(player.joints), self.ctx.arm,
                      player.model, player.paths, player.noise, player.positions[0].copy(),
                      player.reverse)
            offset = self.playback.offset.copy()
        from app.arm.ros_bag import ArmRun, bag_bytes  # rosbags only when a bag is asked for

        try:
            run = ArmRun(*played, offset=offset)
        except ValueError as exc:  # a run a robot could not follow
            self.ctx.notify(client, "Cannot write a ROS bag",
                            f"{exc}. In Playback, set Start from to the demonstration's start "
                            "(or a smaller DDR), Reset and play again.", error=True)
            return
        try:
            data = bag_bytes(run)
        except ValueError as exc:  # names ROS would refuse
            self.ctx.notify(client, "Cannot write a ROS bag", str(exc), error=True)
            return
        self.ctx.send_file(client, "ngpca_trajectory.mcap", data)

    def download_model(self, client: viser.ClientHandle | None) -> None:
        """Send the trained model as ``.npz`` to the tab that asked."""
        with self.ctx.lock:
            learned = self.ctx.state.learned
            if learned is None:
                self.ctx.notify(client, "No model", "Train a model first.", error=True)
                return
            data = learned.model.to_bytes()
        self.ctx.send_file(client, "ngpca_model.npz", data)
