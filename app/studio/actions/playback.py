"""The Reproduce folder: Play, Pause, Step, Reset, the start point, noise and speed."""

from __future__ import annotations

import numpy as np
import viser

from app.studio.context import StudioContext
from app.studio.document import holding_lock
from app.studio.jobs import Worker, repeat
from app.studio.player import Player, StepResult
from app.studio.texts import playback_status
from app.studio.views import ReproduceView
from ngpca.sequence import SAMPLE_PERIOD, SUPPORT, start_at_ddr

DEFAULT_DIRECTION = np.array([1.0, 0.0, 1.0])


class Playback:
    """Reproduces the learned motion through the arm, at the panel's speed.

    Parameters
    ----------
    ctx : StudioContext
    view : ReproduceView
        Where it draws: the Reproduce folder: the readout and the start.
    """

    def __init__(self, ctx: StudioContext, view: ReproduceView):
        self.ctx = ctx
        self.view = view
        self.player: Player | None = None
        self.noise = 0.0
        self.ddr = 2.0
        self.direction = DEFAULT_DIRECTION.copy()
        self.reverse = False
        self.on_path = False
        self.at_tip = False
        self.tip: np.ndarray | None = None  # where the arm's tip was dragged to start from
        self.speed = 1.0
        self.support: float | None = SUPPORT
        self.offset = np.zeros(3)
        self._worker = Worker("playback", ctx.background_error)

    @property
    def running(self) -> bool:
        """Whether the reproduction is playing."""
        return self._worker.running

    # -- the start point --------------------------------------------------------------
    def reference_path(self) -> np.ndarray:
        """The learned path start points are measured from, moved by the offset ``P_d``.

        The active demonstration's learned path if the model learned it, else the model's
        first path, else the units' centres (a model loaded without any path).
        """
        with self.ctx.lock:
            return self._learned_reference() + self.offset

    def moved_paths(self) -> list[np.ndarray]:
        """The learned paths where the motion is reproduced (moved by ``P_d``, eq. 13)."""
        with self.ctx.lock:
            learned = self.ctx.state.learned
            return [] if learned is None else [path + self.offset for path in learned.paths]

    def _learned_reference(self) -> np.ndarray:
        with self.ctx.lock:
            state = self.ctx.state
            learned, active = state.learned, state.active_demo
            by_key = dict(zip(learned.trained_on, learned.paths, strict=False))
            if active is not None and active.key in by_key:
                return by_key[active.key]
            if learned.paths:
                return learned.paths[0]
            return learned.model.estimator.centers_[:, :3]

    def set_start(self, ddr: float, direction, reverse: bool, on_path: bool = False,
                  at_tip: bool = False) -> None:
        """Start DDR (eq. 20), direction (3,) and sense of the next reproduction (a zero or
        non-finite direction falls back to the default), or, ``on_path``, the start of the
        selected demonstration's learned path (its end when reversed) instead of the DDR
        start, or, ``at_tip``, where the arm's tip was dragged (:meth:`start_from_tip`);
        :meth:`reset` applies it."""
        direction = np.asarray(direction, dtype=float)
        if not np.isfinite(direction).all() or np.linalg.norm(direction) == 0:
            direction = DEFAULT_DIRECTION.copy()
        with self.ctx.lock:
            self.ddr, self.direction, self.reverse = float(ddr), direction, bool(reverse)
            self.on_path, self.at_tip = bool(on_path) and not at_tip, bool(at_tip)

    def start_from_tip(self, point) -> None:
        """Start the next reproduction where the arm's tip was dragged to, ``point`` (3,),
        metres (the start handle): the old reproduction is dropped, and **Play** flows from
        there."""
        point = np.asarray(point, dtype=float).reshape(3)
        if not np.isfinite(point).all():
            raise ValueError(f"a start point must be 3 finite numbers; got {point!r}")
        with self.ctx.lock:
            if self.ctx.state.learned is None:
                return
            self.tip, self.at_tip, self.on_path = point.copy(), True, False
        self.view.show_start_at_tip()
        self.discard()

    def start_point(self) -> np.ndarray:
        """Where the next reproduction starts (see :meth:`set_start`), metres."""
        with self.ctx.lock:
            if self.at_tip:
                return (self.tip if self.tip is not None else self.ctx.arm.fk(self.ctx.q)).copy()
            path = self.reference_path()
            if self.on_path:
                return path[-1 if self.reverse else 0].copy()
            return start_at_ddr(path, self.ddr, self.direction)

    def set_offset(self, offset) -> None:
        """Reproduce the motion moved by ``offset`` (3,), ``P_d`` of eq. 13; applies at once."""
        with self.ctx.lock:
            self.offset = np.asarray(offset, dtype=float).reshape(3).copy()
            self.restart()
            self._show_status()

    def set_speed(self, times_real_time: float) -> None:
        """Playback rate as a multiple of real time (1: as fast as the demonstration)."""
        self.speed = max(float(times_real_time), 1e-3)

    def _period(self) -> float:
        """Seconds to wait after a step: its demonstrated duration at the panel's speed."""
        player = self.player
        duration = player.last_duration if player is not None else SAMPLE_PERIOD
        return duration / self.speed

    def set_straight_back(self, on: bool) -> None:
        """Whether a point beyond a unit's support is completed from the support's contour
        (a far start comes straight back, the default) or by the paper's completion
        everywhere, for the next reproduction (:meth:`reset` applies it)."""
        with self.ctx.lock:
            self.support = SUPPORT if on else None

    def set_noise(self, e: float) -> None:
        """Feedback error amplitude of eq. 18 for the running and later reproductions."""
        with self.ctx.lock:
            self.noise = float(e)
            if self.player is not None:
                self.player.noise = self.noise

    # -- the buttons ------------------------------------------------------------------
    def play(self, client: viser.ClientHandle | None = None) -> None:
        """Run the reproduction at the panel's speed until Pause."""
        with self.ctx.lock:
            if self._ensure_player(client) is None:
                return
            self._worker.start(lambda stop: repeat(stop, self._period, self._tick))
            self._show_status()

    def pause(self) -> None:
        """Stop the running reproduction where it is."""
        self._worker.stop(wait=True)
        with self.ctx.lock:
            self._show_status()

    def step(self, client: viser.ClientHandle | None = None) -> None:
        """One reproduction step."""
        self.pause()
        with self.ctx.lock:
            if self._ensure_player(client) is not None:
                self._show(self.player.step())

    def reset(self, client: viser.ClientHandle | None = None,
              keep_playing: bool = False) -> None:
        """Start the reproduction again from the start point."""
        playing = self.running
        self.pause()
        with self.ctx.lock:
            self.player = self._new_player()
            self._show()
        if playing and keep_playing:
            self.play(client)

    def restart(self) -> None:
        """A new start point or model applies at once if a reproduction exists."""
        with self.ctx.lock:
            if self.player is not None:
                self.player = self._new_player()
                self._show()

    def discard(self) -> None:
        """Forget the reproduction (the model it played changed)."""
        self.pause()
        with self.ctx.lock:
            self.player = None
            self._show()

    # -- inside -------------------------------------------------------------------------
    def _tick(self) -> bool:
        with self.ctx.lock:
            if self.player is None:
                return False
            self._show(self.player.step())
        return True

    @holding_lock
    def _new_player(self) -> Player | None:
        learned = self.ctx.state.learned
        if learned is None:
            return None
        return Player(learned.model, self.moved_paths(), self.ctx.plant, self.start_point(),
                      self.reverse, self.noise, offset=self.offset, support=self.support)

    @holding_lock
    def _ensure_player(self, client: viser.ClientHandle | None) -> Player | None:
        if self.player is None:
            self.player = self._new_player()
            if self.player is None:
                self.ctx.notify(client, "No model yet", "Press Train first (Train folder).",
                                error=True)
            else:
                self._show()
        return self.player

    @holding_lock
    def _show(self, result: StepResult | None = None) -> None:
        """Arm, trail, marker, winner and readout of the reproduction."""
        scene, player = self.ctx.scene, self.player
        if player is None:
            scene.show_trail(None)
            scene.show_marker(None)
            scene.highlight(None)
        else:
            scene.show_arm(self.ctx.q)
            scene.show_trail(np.array(player.positions))
            scene.show_marker(player.positions[-1] if player.out_of_reach else None)
            scene.highlight(None if result is None else result.winner)
        self._show_status()

    @holding_lock
    def _show_status(self) -> None:
        state = self.ctx.state
        names = {demo.key: demo.name for demo in state.demos}
        learned = state.learned
        paths = [] if learned is None else [
            names.get(key, f"path {k + 1}") for k, key in
            enumerate(learned.trained_on or [""] * len(learned.paths))]
        start = "its first point" if not self.reverse else "its last point"
        start = "the arm's tip (dragged there)" if self.at_tip else \
            start if self.on_path else self.ddr
        self.view.show_playback(playback_status(
            self.player, self.running, start,
            learned is not None, self.offset, paths))
