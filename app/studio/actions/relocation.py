"""Reproducing the motion elsewhere: a second handle drags a ghost copy of the learned path
(the paper's reference ``P_d``, eq. 13)."""

from __future__ import annotations

import numpy as np
import viser

from app.arm.reach import reach_mask
from app.studio.actions.playback import Playback
from app.studio.context import StudioContext
from app.studio.texts import placement_status
from app.studio.views import ReproduceView


class Relocation:
    """The placement handle on the learned path (its highest point, away from the arm's
    gizmo at the path's centre), and the offset it sets.

    Dragging the handle moves a ghost copy of the learned paths; on release the parts of the
    moved paths the arm cannot reach are marked and the reproduction is moved there
    (:meth:`Playback.set_offset`).

    Parameters
    ----------
    ctx : StudioContext
    view : ReproduceView
        Where it draws: the Reproduce folder: the placement line.
    playback : Playback
        Reproduces around the moved paths.
    """

    def __init__(self, ctx: StudioContext, view: ReproduceView, playback: Playback):
        self.ctx = ctx
        self.view = view
        self.playback = playback
        self._anchor: np.ndarray | None = None

    def model_changed(self) -> None:
        """A new model (or none): the motion goes back to its own place, the handle onto the
        path start points are measured from."""
        with self.ctx.lock:
            learned = self.ctx.state.learned
            self.playback.set_offset(np.zeros(3))
            if learned is None:
                self._anchor = None
            else:
                path = self.playback.reference_path()
                self._anchor = path[np.argmax(path[:, 2])].copy()
            self.ctx.scene.show_place(self._anchor)
            self.ctx.scene.show_ghost([])
        self.view.show_placement(placement_status(np.zeros(3), 0.0))

    def handle_moved(self, event: viser.TransformControlsEvent) -> None:
        """The handle was dragged: the ghost follows; on release the motion moves there."""
        with self.ctx.lock:
            if self._anchor is None:
                return
            offset = np.asarray(self.ctx.scene.place_handle.position, float) - self._anchor
        if event.phase == "end":
            self.move_to(offset)
        else:
            self.ctx.scene.show_ghost([path + offset - self.playback.offset
                                       for path in self.playback.moved_paths()])

    def move_to(self, offset) -> None:
        """Reproduce the motion moved by ``offset`` (3,), metres; zero puts it back."""
        offset = np.asarray(offset, dtype=float).reshape(3)
        if not np.isfinite(offset).all():
            raise ValueError(f"offset P_d must be 3 finite numbers; got {offset!r}")
        with self.ctx.lock:
            if self._anchor is None:
                return
            self.playback.set_offset(offset)
            paths = self.playback.moved_paths() if np.any(offset) else []
        masks = [reach_mask(self.ctx.arm, path) for path in paths]  # slow: outside the lock
        outside = 0.0 if not masks else float(1.0 - np.concatenate(masks).mean())
        with self.ctx.lock:
            self.ctx.scene.show_place(self._anchor + offset)
            self.ctx.scene.show_ghost(paths, masks)
        self.view.show_placement(placement_status(offset, outside))
