"""The Reproduce folder: Play, Pause, Step, Reset, where the reproduction starts, noise,
speed and where the motion is played."""

from __future__ import annotations

import math

import numpy as np
import viser

from app.studio.actions import Playback, Relocation, Replay

DIRECTIONS = ("forward", "reverse")
#: Where a reproduction starts: the start DDR from the path's centre (eq. 20), or on the
#: selected demonstration's learned path (the one to follow when a model learned several), or
#: wherever the arm's tip was dragged (the start handle).
START_FROM = ("the start DDR", "the demonstration's start", "the arm's tip (drag it)")
DDR_LOG_RANGE = (-1.0, 3.0)  # the DDR slider spans DDR 0.1 to 1000 (eq. 20)
DDR_MARKS = ((-1.0, "0.1"), (0.0, "1"), (1.0, "10"), (2.0, "100"), (3.0, "1000"))
DEFAULT_DDR = 2.0
DDR_MAX = 1000.0
PLAY_ACTIONS = ("Play", "Pause", "Step", "Reset")


def ddr_from_slider(v: float) -> float:
    """The DDR slider's position (log10 of the DDR) -> DDR."""
    return float(10.0 ** np.clip(v, DDR_LOG_RANGE[0], DDR_LOG_RANGE[1]))


def slider_from_ddr(ddr: float) -> float:
    """Inverse of :func:`ddr_from_slider`, clipped to the slider's range (2 decimals)."""
    return round(float(np.clip(math.log10(max(ddr, 1e-12)), *DDR_LOG_RANGE)), 2)


class ReproducePanel:
    """The Reproduce folder's widgets; :meth:`connect` forwards them to the playback and the
    placement (:class:`~app.studio.views.ReproduceView` is its display side).

    Parameters
    ----------
    server : viser.ViserServer
        The folder is added to ``server.gui`` where the panel stands.
    """

    def __init__(self, server: viser.ViserServer):
        self.server = server
        gui = server.gui
        with gui.add_folder("Reproduce"):
            self._build(gui)

    def _build(self, gui: viser.GuiApi) -> None:
        self.playback = gui.add_button_group("Playback", PLAY_ACTIONS)
        self.direction = gui.add_dropdown("Direction", DIRECTIONS, initial_value="forward",
                                          hint="Reverse completes the previous point (eq. 21).")
        self.noise = gui.add_slider("Noise e", 0.0, 0.3, 0.01, 0.0,
                                    hint="Feedback error θ = θ̂ (1 + e (rand − ½)), eq. 18.")
        self.start_from = gui.add_dropdown(
            "Start from", START_FROM, initial_value=START_FROM[0],
            hint="The start DDR: a start away from the path (eq. 20), which comes back to "
                 "the nearest learned path. The demonstration's start: its first point (its "
                 "last when reversed), to play the selected one of several. The arm's tip: "
                 "drag the arrows at the tip anywhere, then press Play.")
        self.ddr = gui.add_number("Start DDR", DEFAULT_DDR, min=0.0, max=DDR_MAX, step=0.1,
                                  hint="Start distance from the path's centre over its size "
                                       "(eq. 20); type any DDR from 0 to 1000.")
        self.ddr_slider = gui.add_slider("log₁₀ DDR", *DDR_LOG_RANGE, 0.05,
                                         slider_from_ddr(DEFAULT_DDR), marks=DDR_MARKS,
                                         hint="The start DDR on a log scale (moves the box "
                                              "above).")
        self.start_dir = gui.add_vector3("Start direction", (1.0, 0.0, 1.0), step=0.1)
        self.straight_back = gui.add_checkbox(
            "Come straight back", True,
            hint="On: a point beyond a unit's 99.9 % region is completed from the region's "
                 "edge, so a far start comes back in a step or two. Off: the paper's "
                 "completion everywhere (its Table 2: 13 to 36 steps from DDR 2 to 1000).")
        self.speed = gui.add_slider("Speed (× real time)", 0.25, 4.0, 0.25, 1.0,
                                    hint="1: each step moves at the speed the "
                                         "demonstration had there.")
        self.play_status = gui.add_markdown("")
        self.place_status = gui.add_markdown("")
        self.reset_place = gui.add_button("Play in its own place", icon=viser.Icon.ARROW_BACK_UP,
                                          hint="Undo the move of the placement handle (P_d = 0).")

    def connect(self, playback: Playback, relocation: Relocation, replay: Replay) -> None:
        """Wire the folder's widgets to ``playback`` and ``relocation``; Play first shows the
        trained units again if ``replay`` showed a snapshot."""
        buttons = {
            "Play": lambda e: (replay.show_trained(), playback.play(e.client)),
            "Pause": lambda e: playback.pause(),
            "Step": lambda e: playback.step(e.client),
            "Reset": lambda e: playback.reset(e.client),
        }
        self.playback.on_click(lambda e: buttons[e.target.value](e))
        self.reset_place.on_click(lambda e: relocation.move_to(np.zeros(3)))

        @self.noise.on_update
        def _(event: viser.GuiEvent) -> None:
            if event.client is not None:
                playback.set_noise(float(self.noise.value))

        @self.speed.on_update
        def _(event: viser.GuiEvent) -> None:
            playback.set_speed(float(self.speed.value))

        def start_changed(event: viser.GuiEvent) -> None:
            if event.client is not None:
                playback.set_start(*self.start)
                playback.reset(event.client, keep_playing=True)

        @self.ddr_slider.on_update
        def _(event: viser.GuiEvent) -> None:
            if event.client is not None:
                self.ddr.value = round(ddr_from_slider(self.ddr_slider.value), 3)
                start_changed(event)

        @self.ddr.on_update
        def _(event: viser.GuiEvent) -> None:
            if event.client is not None:
                self.ddr_slider.value = slider_from_ddr(self.start[0])
                start_changed(event)

        @self.start_from.on_update
        def _(event: viser.GuiEvent) -> None:
            far = self.start_from.value == START_FROM[0]
            self.ddr.disabled = self.ddr_slider.disabled = self.start_dir.disabled = not far
            start_changed(event)

        @self.straight_back.on_update
        def _(event: viser.GuiEvent) -> None:
            if event.client is not None:
                playback.set_straight_back(bool(self.straight_back.value))
                playback.reset(event.client, keep_playing=True)

        for handle in (self.direction, self.start_dir):
            handle.on_update(start_changed)
        playback.set_start(*self.start)
        playback.set_speed(float(self.speed.value))

    @property
    def start(self) -> tuple[float, np.ndarray, bool, bool, bool]:
        """The start DDR, start direction (3,), whether to reproduce in reverse, whether
        to start on the demonstration's path instead and whether at the arm's tip (see
        :data:`START_FROM`)."""
        ddr = float(self.ddr.value)
        ddr = DEFAULT_DDR if not math.isfinite(ddr) else float(np.clip(ddr, 0.0, DDR_MAX))
        return (ddr, np.asarray(self.start_dir.value, float),
                self.direction.value == "reverse", self.start_from.value == START_FROM[1],
                self.start_from.value == START_FROM[2])

    def show_playback(self, status: str) -> None:
        """The live reproduction readout."""
        self.play_status.content = status

    def show_start_at_tip(self) -> None:
        """Start from wherever the arm's tip was dragged (the start handle)."""
        self.start_from.value = START_FROM[2]

    def show_placement(self, status: str) -> None:
        """Where the motion is played (P_d, eq. 13) and whether the arm reaches it there."""
        self.place_status.content = status
