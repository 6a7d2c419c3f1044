"""The demonstrations: the shipped samples, selecting, undoing a recording or a change of
motion, clearing."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import viser

from app.arm.workspace import placed_sample
from app.resources import LABELS
from app.studio.actions.playback import Playback
from app.studio.context import StudioContext
from app.studio.document import AUTO, OWN, Demonstration, holding_lock
from app.studio.scene import demo_color_name
from app.studio.uploads import check_path
from app.studio.views import TeachView
from ngpca.io import load_demo
from ngpca.messages import plural


class Demonstrations:
    """Keeps, selects and forgets demonstrations; every change is drawn and saved.

    Parameters
    ----------
    ctx : StudioContext
    view : TeachView
        Where it draws: the Teach folder: the list of demonstrations and the selected one's motion.
    playback : Playback
        Restarted when the selection (and so the start point) changes.
    """

    def __init__(self, ctx: StudioContext, view: TeachView, playback: Playback):
        self.ctx = ctx
        self.view = view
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
                t, X = placed_sample(shape, self.ctx.placement)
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
        """Forget the most recent recording (recoverable with :meth:`restore`)."""
        with self.ctx.lock:
            removed = self.ctx.state.undo_recording()
            if removed is None:
                self.ctx.notify(client, "Nothing to undo", "There is no recording to remove.")
                return
            self._removed(client, "Recording removed", [removed])

    def remove_selected(self, client: viser.ClientHandle | None = None) -> None:
        """Forget the selected demonstration (recoverable with :meth:`restore`)."""
        with self.ctx.lock:
            state = self.ctx.state
            if state.active is None:
                self.ctx.notify(client, "Nothing to remove", "No demonstration is selected.")
                return
            self._removed(client, "Demonstration removed", [state.remove(state.active)])
        self.playback.restart()

    def clear(self, client: viser.ClientHandle | None = None) -> None:
        """Forget every kept demonstration; the model stays (recoverable with
        :meth:`restore`)."""
        with self.ctx.lock:
            removed = self.ctx.state.clear()
            if not removed:
                self.ctx.notify(client, "Nothing to clear", "No demonstration is kept.")
                return
            self._removed(client, "Demonstrations cleared", removed)

    def restore(self, client: viser.ClientHandle | None = None) -> None:
        """Take back the last Undo, Remove, Clear or change of a demonstration's motion."""
        with self.ctx.lock:
            state = self.ctx.state
            kind = state.next_restore()
            back = state.restore_removed()
            if not back:
                self.ctx.notify(client, "Nothing to restore", "No demonstration was removed "
                                "and no motion changed in this session.")
                return
            self.changed()
            text = (f"{removed_names(back)} {_is_are(back)} back." if kind == "removal" else
                    f"{removed_names(back)} shows its motion from before again: "
                    f"{self._motion_text()}")
        self.playback.restart()
        self.ctx.notify(client, "Restored", text)

    def set_motion(self, choice: int, client: viser.ClientHandle | None = None) -> None:
        """Say which motion the selected demonstration shows: choice ``choice`` of
        :meth:`motion_choices` (found when training, its own, or the same as another)."""
        with self.ctx.lock:
            state = self.ctx.state
            choices = self.motion_choices()
            if state.active is None or not 0 <= choice < len(choices):
                self.ctx.notify(client, "Motion not changed", "Select a demonstration and "
                                "one of the motions offered.", error=True)
                self.changed()
                return
            before = state.active_demo.motion
            try:
                changed = state.set_motion(state.active, choices[choice][1])
            except ValueError as exc:
                self.ctx.notify(client, "Motion not changed", str(exc), error=True)
                self.changed()
                return
            self.changed()
            if changed.motion != before:
                self.ctx.notify(client, "Motion changed", f"{self._motion_text()} "
                                "**Restore** takes the change back.")

    @holding_lock
    def motion_choices(self) -> list[tuple[str, str]]:
        """What the selected demonstration may show, as (label, motion) pairs: found when
        training, a motion of its own, or the same motion as each other kept one."""
        state = self.ctx.state
        names = state.names()
        return [("found when training", AUTO), ("its own", OWN)] + [
            (f"same as {names[i]}", d.key) for i, d in enumerate(state.demos)
            if i != state.active]

    @holding_lock
    def _motion_text(self) -> str:
        """One line: what motion the selected demonstration shows, with which others."""
        state = self.ctx.state
        active = state.active
        mates = [i for i in state.motion_of(active) if i != active]
        if mates:
            return (f"One motion with {', '.join(state.names()[i] for i in mates)} "
                    "(trained together as one skill).")
        if state.demos[active].motion == OWN:
            return "A motion of its own."
        return "Grouped with the others that show its motion when training."

    @holding_lock
    def _removed(self, client, title: str, removed: list[Demonstration]) -> None:
        """Save and tell what went, whether the model learned from it, and how to undo."""
        self.changed()
        learned = self.ctx.state.learned
        used = [d for d in removed if learned is not None and d.key in learned.trained_on]
        lines = [f"{removed_names(removed)} {_is_are(removed)} gone; **Restore** brings "
                 f"{'it' if len(removed) == 1 else 'them'} back."]
        if used:
            lines.append(f"The current model was trained on {removed_names(used)}; it keeps "
                         "what it learned, but cannot be measured against "
                         f"{'it' if len(used) == 1 else 'them'} any more.")
        self.ctx.notify(client, title, " ".join(lines))

    @holding_lock
    def changed(self) -> None:
        """Redraw and list the demonstrations, and save them."""
        ctx, state = self.ctx, self.ctx.state
        active = state.active_demo
        info = "No demonstration: load a sample or record."
        if active is not None:
            info = (f"{active.summary()}, drawn in {demo_color_name(state.active)}.  \n"
                    f"{self._motion_text()}")
        forgotten = state.forgotten_sources()
        if forgotten:
            info += (f"  \n⚠ The model was trained on {plural(len(forgotten), 'demonstration')} "
                     "no longer kept (**Restore** brings back the last removed).")
        self.view.show_demos(state.names(), state.active, info)
        choices = self.motion_choices() if active is not None else []
        current = next((k for k, (_, motion) in enumerate(choices)
                        if active is not None and motion == active.motion), 0)
        self.view.show_motion([label for label, _ in choices], current)
        together = set() if state.active is None else set(state.motion_of(state.active))
        shown = [d.X if self.show_all or i in together else None
                 for i, d in enumerate(state.demos)]
        ctx.scene.show_demos(shown, state.active)
        trained_on = state.learned.trained_on if state.learned else []
        ctx.saving(ctx.session.save, state.demos, state.active, trained_on)


def removed_names(demos: list[Demonstration]) -> str:
    """``'a'``, ``'a' and 'b'``, ``3 demonstrations``: what a message names."""
    if len(demos) > 2:
        return f"{len(demos)} demonstrations"
    return " and ".join(repr(d.name) for d in demos)


def _is_are(demos: list) -> str:
    return "is" if len(demos) == 1 else "are"
