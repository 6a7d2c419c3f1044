"""What the controller parts may draw in the panel: one protocol per folder.

Each part of :mod:`app.studio.actions` is handed the display side of the one folder it
draws in (the folder classes of :mod:`app.studio.panels` have these methods), so a part can
change no other folder and reads no widget: the panel passes values in its calls.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np


class TeachView(Protocol):
    """The Teach folder, as :class:`~app.studio.actions.Demonstrations` and
    :class:`~app.studio.actions.Recording` draw in it."""

    def show_demos(self, names: list[str], active: int | None, info: str) -> None:
        """The kept demonstrations' names, the selected one and a line about it."""
    def show_motion(self, choices: list[str], current: int) -> None:
        """The motions a demonstration may belong to, and the selected one's."""
    def show_recording(self, points: int | None) -> None:
        """Recording on (with the points so far) or off (None)."""


class TrainView(Protocol):
    """The Train folder, as :class:`~app.studio.actions.Training` and
    :class:`~app.studio.actions.Replay` draw in it."""

    def show_training(self, running: bool) -> None:
        """Whether training runs (the Train and Stop buttons follow)."""
    def show_progress(self, fraction: float, status: str, history: np.ndarray) -> None:
        """Training's progress: the fraction done, a status line, the error plot."""
    def show_report(self, text: str) -> None:
        """The verification's detail (the fold-out under the status line)."""
    def show_replay(self, index: int, count: int, step: int | None) -> None:
        """The replay of training at snapshot ``index`` of ``count`` (its step)."""


class ReproduceView(Protocol):
    """The Reproduce folder, as :class:`~app.studio.actions.Playback` and
    :class:`~app.studio.actions.Relocation` draw in it."""

    def show_playback(self, status: str) -> None:
        """The reproduction's readout."""
    def show_start_at_tip(self) -> None:
        """The start is where the arm's tip is now (it was dragged there)."""
    def show_placement(self, status: str) -> None:
        """Where the motion is played (eq. 13's P_d): a status line."""


class ExperimentsView(Protocol):
    """The Experiments folder, as :class:`~app.studio.actions.Experiments` draws in it."""

    def show_experiment(self, running: bool, fraction: float, status: str) -> None:
        """An experiment's progress: running, the fraction done, a status line."""
    def show_experiment_plot(self, title: str, x: np.ndarray, series: dict,
                             x_label: str, log_x: bool) -> None:
        """An experiment's result as a plot (one line per series)."""


class FilesView(Protocol):
    """The Files folder, as :class:`~app.studio.actions.Robots` and the studio draw in it."""

    def show_files_info(self, text: str) -> None:
        """The Files folder's line about the model and the data directory."""
    def show_robots(self, choices: list[str], current: str) -> None:
        """The arms to choose from and the current one."""
