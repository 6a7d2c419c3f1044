"""The training replay: scrub or play through the snapshots a model keeps of its training."""

from __future__ import annotations

import viser

from app.studio.actions.playback import Playback
from app.studio.context import StudioContext
from app.studio.geometry import unit_geometry
from app.studio.jobs import Worker, repeat
from app.studio.views import TrainView
from ngpca.sequence import Snapshots

REPLAY_RATE = 12.0  # snapshots per second when the replay plays


class Replay:
    """Shows the units as they were at one training snapshot
    (:attr:`~ngpca.sequence.SequenceModel.snapshots`), with the error plot marked there.

    Parameters
    ----------
    ctx : StudioContext
    view : TrainView
        Where it draws: the Train folder: the replay slider and the error plot's dot.
    playback : Playback
        Paused while the replay plays (its winner refers to the trained units).
    """

    def __init__(self, ctx: StudioContext, view: TrainView, playback: Playback):
        self.ctx = ctx
        self.view = view
        self.playback = playback
        self.index = 0
        self._worker = Worker("replay", ctx.background_error)

    @property
    def running(self) -> bool:
        """Whether the replay is playing."""
        return self._worker.running

    def snapshots(self) -> Snapshots | None:
        """The learned model's training snapshots (None without a model or snapshots)."""
        learned = self.ctx.state.learned
        return None if learned is None else learned.model.snapshots

    def model_changed(self) -> None:
        """A new model (or none): the replay stands at its last snapshot, the trained units."""
        self._worker.stop()
        with self.ctx.lock:
            snapshots = self.snapshots()
            count = 0 if snapshots is None else len(snapshots)
            self.index = max(count - 1, 0)
            step = None if snapshots is None else int(snapshots.step[-1])
        self.view.show_replay(self.index, count, step)

    def show(self, index: int) -> None:
        """Draw the units of snapshot ``index`` (clipped to the snapshots kept)."""
        with self.ctx.lock:
            snapshots = self.snapshots()
            if snapshots is None:
                return
            self.index = min(max(int(index), 0), len(snapshots) - 1)
            model = snapshots.model_at(self.ctx.state.learned.model.estimator, self.index)
            self.ctx.scene.show_units(unit_geometry(model))
            count, step = len(snapshots), int(snapshots.step[self.index])
        self.view.show_replay(self.index, count, step)

    def play(self, client: viser.ClientHandle | None = None) -> None:
        """Play the snapshots from the first (or from here, if paused midway) to the last."""
        with self.ctx.lock:
            snapshots = self.snapshots()
            if snapshots is None:
                self.ctx.notify(client, "Nothing to replay", "Train a model first; models "
                                "saved before replays existed keep no snapshots.", error=True)
                return
            start = 0 if self.index >= len(snapshots) - 1 else self.index
        self.playback.pause()
        self.show(start)
        self._worker.start(lambda stop: repeat(stop, lambda: 1.0 / REPLAY_RATE, self._tick))

    def stop(self) -> None:
        """Stop the replay where it is."""
        self._worker.stop(wait=True)

    def show_trained(self) -> None:
        """Stop the replay and draw the trained units again (before a reproduction)."""
        self.stop()
        with self.ctx.lock:
            snapshots = self.snapshots()
            at_end = snapshots is None or self.index == len(snapshots) - 1
        if not at_end:
            self.show(len(snapshots) - 1)

    def _tick(self) -> bool:
        with self.ctx.lock:
            snapshots = self.snapshots()
            if snapshots is None or self.index >= len(snapshots) - 1:
                return False
            following = self.index + 1
        self.show(following)
        return following < len(snapshots) - 1
