"""Moving the arm by hand (the gizmo) and recording its tip as a demonstration."""

from __future__ import annotations

import numpy as np
import viser

from app.studio.actions.demos import Demonstrations
from app.studio.actions.playback import Playback
from app.studio.context import StudioContext
from app.studio.document import AUTO, Demonstration
from app.studio.jobs import Worker, repeat
from app.studio.uploads import check_path
from app.studio.views import TeachView
from ngpca.sequence import SAMPLE_PERIOD

DT_RANGE = (0.005, 5.0)  # accepted sampling periods, seconds


class Recording:
    """Follows the gizmo with IK and samples the tip every ``dt`` while recording.

    Parameters
    ----------
    ctx : StudioContext
    view : TeachView
        Where it draws: the Teach folder: the recording's point count.
    demos : Demonstrations
        Where a finished recording is kept.
    playback : Playback
        Its reproduction is dropped when the user takes the arm by hand or records: its
        trail, marker and readout no longer describe where the arm is.
    """

    def __init__(self, ctx: StudioContext, view: TeachView, demos: Demonstrations,
                 playback: Playback):
        self.ctx = ctx
        self.view = view
        self.demos = demos
        self.playback = playback
        self._points: list[np.ndarray] = []
        self._dt = SAMPLE_PERIOD
        self._motion = AUTO  # the motion the recording in progress shows
        self._worker = Worker("recording", ctx.background_error)

    @property
    def running(self) -> bool:
        """Whether a recording is in progress."""
        return self._worker.running

    def gizmo_moved(self, event: viser.TransformControlsEvent) -> None:
        """The gizmo was dragged: follow it with IK, warm-started for smooth motion."""
        if self.playback.running or self.playback.player is not None:
            self.playback.discard()
        ctx = self.ctx
        with ctx.lock:
            target = np.asarray(ctx.scene.gizmo.position, dtype=float)
            result = ctx.arm.ik(target, ctx.q)
            ctx.plant.arm_plant.reset(result.q)
            ctx.scene.show_arm(result.q, move_gizmo=event.phase == "end")
            tip = ctx.arm.fk(result.q)
        if event.phase == "end" and not self.running:  # the tip is the start handle
            self.playback.start_from_tip(tip)

    def start(self, dt: float, client: viser.ClientHandle | None = None,
              again: bool = False) -> None:
        """Sample the end effector every ``dt`` seconds until :meth:`stop`; ``again``: the
        recording shows the selected demonstration's motion once more (Record again)."""
        low, high = DT_RANGE
        if not low <= dt <= high:
            self.ctx.notify(client, "Bad sampling period",
                            f"dt must lie in [{low}, {high}] s; got {dt}", error=True)
            return
        with self.ctx.lock:
            if self.running:
                self.ctx.notify(client, "Already recording", "Press Stop to keep the recording.")
                return
            shown = self.ctx.state.active_demo
            if again and shown is None:
                self.ctx.notify(client, "Nothing to record again", "Select the demonstration "
                                "whose motion you show once more, or press Record.", error=True)
                return
            self._motion = shown.key if again else AUTO
            self._points, self._dt = [], dt
            self.playback.discard()
            self._worker.start(lambda stop: repeat(stop, lambda: dt, self._sample))
        self.view.show_recording(0)

    def _sample(self) -> bool:
        with self.ctx.lock:
            self._points.append(self.ctx.arm.fk(self.ctx.q))
            points = np.array(self._points)
        self.ctx.scene.show_recording(points)
        self.view.show_recording(len(points))
        return True

    def stop(self, client: viser.ClientHandle | None = None) -> None:
        """Stop sampling; keep the recording if it is a usable demonstration."""
        if not self.running:
            return
        self._worker.stop(wait=True)
        ctx = self.ctx
        self.view.show_recording(None)
        with ctx.lock:
            X = np.array(self._points).reshape(-1, 3)
            self._points = []
            ctx.scene.show_recording(None)
            n = sum(d.kind == "recording" for d in ctx.state.demos) + 1
            name = f"Recording {n}"
            try:
                check_path(X, name, ctx.arm)
            except ValueError as exc:
                ctx.notify(client, "Recording not kept", str(exc), error=True)
                return
            t = np.arange(len(X)) * self._dt
            self.demos.keep(Demonstration(name=name, t=t, X=X, kind="recording",
                                          motion=self._motion))
        ctx.notify(client, "Recording kept", f"{name}: {len(X)} points.")
