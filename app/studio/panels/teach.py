"""The Teach folder: the samples, the kept demonstrations and recording by hand."""

from __future__ import annotations

import viser

from app.resources import LABELS, SAMPLES
from app.studio.actions import Demonstrations, Recording
from app.studio.panels.placeholders import NO_DEMO
from ngpca.sequence import SAMPLE_PERIOD

RECORD_ACTIONS = ("Record", "Stop", "Undo", "Clear")
DEMO_ACTIONS = ("Remove", "Restore")


class TeachPanel:
    """The Teach folder's widgets; :meth:`connect` forwards them to the demonstrations and
    the recording (:class:`~app.studio.views.TeachView` is its display side).

    Parameters
    ----------
    server : viser.ViserServer
        The folder is added to ``server.gui`` where the panel stands.
    """

    def __init__(self, server: viser.ViserServer):
        self.server = server
        gui = server.gui
        with gui.add_folder("Teach"):
            gui.add_markdown("Drag the arrows at the arm's tip to move it; **Record** samples "
                             "the tip every *dt* (a new motion), **Record again** shows the "
                             "selected one's motion once more; **Undo** drops the last "
                             "recording, **Clear** all demonstrations, **Remove** the "
                             "selected one; **Restore** brings back what the last of these "
                             "took.")
            self.sample = gui.add_dropdown("Sample", [LABELS[s] for s in SAMPLES],
                                           initial_value=LABELS[SAMPLES[0]])
            self.load = gui.add_button("Load sample", icon=viser.Icon.SHAPE)
            self.demo = gui.add_dropdown("Demonstration", [NO_DEMO], initial_value=NO_DEMO,
                                         hint="The kept demonstrations; the selected one is "
                                              "drawn in blue and sets the start point.")
            self.demo_actions = gui.add_button_group("Selected", DEMO_ACTIONS)
            self.motion = gui.add_dropdown("Motion", [NO_DEMO], initial_value=NO_DEMO,
                                           hint="Which motion the selected demonstration "
                                                "shows: found when training, its own, or the "
                                                "same as another (trained together as one "
                                                "skill).")
            self.demo_info = gui.add_markdown("")
            self.show_all_demos = gui.add_checkbox("Show all kept", False,
                                                   hint="Draw every kept demonstration in "
                                                        "grey, not only the selected one.")
            self.dt = gui.add_number("dt (s)", SAMPLE_PERIOD, min=0.01, max=1.0, step=0.01,
                                     hint=f"Sampling period of a recording (the paper: "
                                          f"{SAMPLE_PERIOD} s).")
            self.recording = gui.add_button_group("Recording", RECORD_ACTIONS)
            self.record_again = gui.add_button("Record again", icon=viser.Icon.REPEAT,
                                               hint="Record the selected demonstration's "
                                                    "motion once more, from another start: "
                                                    "the recordings are trained together as "
                                                    "a skill.")
            self.record_status = gui.add_markdown("")

    def connect(self, demos: Demonstrations, recording: Recording) -> None:
        """Wire the folder's widgets to ``demos`` and ``recording``."""
        label_to_shape = {LABELS[s]: s for s in SAMPLES}
        self.load.on_click(lambda e: demos.load_sample(label_to_shape[self.sample.value],
                                                       e.client))
        buttons = {
            "Record": lambda e: recording.start(float(self.dt.value), e.client),
            "Stop": lambda e: recording.stop(e.client),
            "Undo": lambda e: demos.undo_recording(e.client),
            "Clear": lambda e: demos.clear(e.client),
            "Remove": lambda e: demos.remove_selected(e.client),
            "Restore": lambda e: demos.restore(e.client),
        }
        self.recording.on_click(lambda e: buttons[e.target.value](e))
        self.demo_actions.on_click(lambda e: buttons[e.target.value](e))
        self.record_again.on_click(lambda e: recording.start(float(self.dt.value), e.client,
                                                             again=True))

        @self.motion.on_update
        def _(event: viser.GuiEvent) -> None:
            if event.client is not None and self.motion.value != NO_DEMO:
                demos.set_motion(list(self.motion.options).index(self.motion.value),
                                 event.client)

        @self.show_all_demos.on_update
        def _(event: viser.GuiEvent) -> None:
            if event.client is not None:
                demos.set_show_all(self.show_all_demos.value)

        @self.demo.on_update
        def _(event: viser.GuiEvent) -> None:
            if event.client is not None and self.demo.value != NO_DEMO:
                demos.select(list(self.demo.options).index(self.demo.value))

    def show_demos(self, names: list[str], active: int | None, info: str) -> None:
        """List the kept demonstrations and describe the active one."""
        with self.server.atomic():
            self.demo.options = names or [NO_DEMO]
            self.demo.value = names[active] if names and active is not None else NO_DEMO
            self.demo_info.content = info

    def show_motion(self, choices: list[str], current: int) -> None:
        """The motions the selected demonstration may show, ``current`` selected."""
        with self.server.atomic():
            self.motion.options = choices or [NO_DEMO]
            self.motion.value = choices[current] if choices else NO_DEMO
            self.motion.disabled = not choices

    def show_recording(self, points: int | None) -> None:
        """Say how many points the recording in progress has (None: not recording)."""
        self.record_status.content = "" if points is None else \
            f"● Recording: {points} points. Drag the gizmo, then press **Stop**."
