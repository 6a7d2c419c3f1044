"""The demonstrations: the shipped samples, selecting, undoing a recording, clearing."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import viser

from app.resources import LABELS, load_sample
from app.studio.actions.playback import Playback
from app.studio.context import StudioContext
from app.studio.document import Demonstration, holding_lock
from app.studio.uploads import check_path
from ngpca.io import load_demo


class Demonstrations:
    """Keeps, selects and forgets demonstrations; every change is drawn and saved.

    Parameters
    ----------
    ctx : StudioContext
    playback : Playback
        Restarted when the selection (and so the start point) changes.
    """

    def __init__(self, ctx: StudioContext, playback: Playback):
        self.ctx = ctx
        self.playback = playback
        self.show_all = False

    def set_show_all(self, show_all: bool) -> None:
        """Draw every kept demonstration (True) or only the active one."""
        with self.ctx.lock:
            self.show_all = bool(show_all)
            self.changed()

    def keep(self, demo: Demonstration) -> None:
        """Keep ``demo``, select it, draw and save."""
        with self.ctx.lock:
            self.ctx.state.add(demo)
            self.changed()

    def open_file(self, path: Path) -> None:
        """Select the demonstration file ``path``, kept once however often it is opened."""
        t, X = load_demo(path)
        check_path(X, str(path), self.ctx.arm)
        with self.ctx.lock:
            state = self.ctx.state
            index = state.find(path.name, "file")
            if index is not None and np.array_equal(state.demos[index].X, X):
                state.select(index)
                self.changed()
            else:
                self.keep(Demonstration(name=path.name, t=t, X=X, kind="file"))

    def load_sample(self, shape: str, client: viser.ClientHandle | None = None) -> None:
        """Keep the shipped sample ``shape`` (once) and select it."""
        with self.ctx.lock:
            index = self.ctx.state.find(LABELS[shape], "sample")
            if index is None:
                t, X = load_sample(shape)
                self.keep(Demonstration(name=LABELS[shape], t=t, X=X, kind="sample"))
            else:
                self.ctx.state.select(index)
                self.changed()
        self.playback.restart()

    def select(self, index: int) -> None:
        """Select a kept demonstration (it sets the start point of reproductions)."""
        with self.ctx.lock:
            self.ctx.state.select(index)
            self.changed()
        self.playback.restart()

    def undo_recording(self, client: viser.ClientHandle | None = None) -> None:
        """Forget the most recent recording."""
        with self.ctx.lock:
            removed = self.ctx.state.undo_recording()
            if removed is None:
                self.ctx.notify(client, "Nothing to undo", "There is no recording to remove.")
                return
            self.changed()
        self.ctx.notify(client, "Recording removed", f"{removed.name} is gone.")

    def clear(self, client: viser.ClientHandle | None = None) -> None:
        """Forget every kept demonstration; the model stays."""
        with self.ctx.lock:
            self.ctx.state.clear()
            self.changed()

    @holding_lock
    def changed(self) -> None:
        """Redraw and list the demonstrations, and save them."""
        ctx, state = self.ctx, self.ctx.state
        active = state.active_demo
        info = active.summary() if active else "No demonstration: load a sample or record."
        ctx.view.show_demos(state.names(), state.active, info)
        shown = [d.X if self.show_all or i == state.active else None
                 for i, d in enumerate(state.demos)]
        ctx.scene.show_demos(shown, state.active)
        trained_on = state.learned.trained_on if state.learned else []
        ctx.saving(ctx.session.save, state.demos, state.active, trained_on)
