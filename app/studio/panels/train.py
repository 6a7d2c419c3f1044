"""The Train folder: Train and Stop, the progress and error plot, the replay of training and
the parameters."""

from __future__ import annotations

import numpy as np
import viser
import viser.uplot as uplot

from app.studio.actions import Replay, Training
from app.studio.actions.training import TrainingSetup
from app.studio.panels.placeholders import EMPTY_PLOT
from ngpca import NGPCA
from ngpca.preprocess import Preprocessing
from ngpca.sequence import SEQUENCE_DEFAULTS, SequenceSettings
from ngpca.sequence.fitting import POINTS_PER_UNIT

PLOT_PADDING = (18, 34, 0, 6)  # top, right, bottom, left px: room for the top tick, last label


class TrainPanel:
    """The Train folder's widgets; :meth:`connect` forwards them to training and its replay
    (:class:`~app.studio.views.TrainView` is its display side).

    Parameters
    ----------
    server : viser.ViserServer
        The folder is added to ``server.gui`` where the panel stands.
    """

    def __init__(self, server: viser.ViserServer):
        self.server = server
        gui = server.gui
        with gui.add_folder("Train"):
            self._build_training(gui)
            self._build_replay(gui)
            with gui.add_folder("Parameters", expand_by_default=False):
                self._build_parameters(gui)

    def _build_training(self, gui: viser.GuiApi) -> None:
        self.train_button = gui.add_button("Train", color="blue", icon=viser.Icon.BRAIN,
                                           hint="Learn the selected demonstration's motion: "
                                                "it and the ones shown again with it (a "
                                                "skill).")
        self.stop_train = gui.add_button("Stop training", disabled=True,
                                         icon=viser.Icon.PLAYER_STOP)
        self.train_all = gui.add_checkbox("Train on all kept", False,
                                          hint="Learn every kept demonstration in one "
                                               "model, as the motions each shows (its "
                                               "Motion, else found when training); the "
                                               "start point then picks the motion.")
        self.progress = gui.add_progress_bar(0.0, animated=False)
        self.train_status = gui.add_markdown("Not trained yet.")
        with gui.add_folder("Verification in detail", expand_by_default=False):
            self.report = gui.add_markdown("Not trained yet.")
        self.error_plot = gui.add_uplot(
            data=(*EMPTY_PLOT, np.array([np.nan])),
            series=(uplot.Series(label="step"),
                    uplot.Series(label="RMS residual (mm)", stroke="#1e6ee6", width=2),
                    uplot.Series(label="replay", stroke="#e6501e", width=0,
                                 points=uplot.Series_Points(show=True, size=11,
                                                            fill="#e6501e"))),
            title="Training error (winner's RMS residual, mm)",
            scales={"x": {"time": False}, "y": {"distr": 3}}, legend={"show": False},
            aspect=2.4, padding=PLOT_PADDING, visible=False)
        self._history = np.zeros((0, 2))
        self._mark_step: int | None = None

    def _build_replay(self, gui: viser.GuiApi) -> None:
        self.replay_slider = gui.add_slider("Replay", 1, 2, 1, 1, disabled=True,
                                            hint="The units at each snapshot kept during "
                                                 "training: drag to watch them spread, "
                                                 "orient and settle.")
        self.replay = gui.add_button("Replay training", icon=viser.Icon.PLAYER_PLAY,
                                     disabled=True)
        self.replay_status = gui.add_markdown("")

    def _build_parameters(self, gui: viser.GuiApi) -> None:
        defaults, settings = {**NGPCA().get_params(), **SEQUENCE_DEFAULTS}, SequenceSettings()
        prep = settings.preprocessing or Preprocessing()
        self.units = gui.add_number("Units m", 0, min=0, max=2000, step=1,
                                    hint="0: follow the path length (one unit per "
                                         f"{POINTS_PER_UNIT:g} resampled points of the "
                                         f"distinct motion, at least "
                                         f"{defaults['n_units']}).")
        self.components = gui.add_number("Components q", defaults["n_components"],
                                         min=1, max=5, step=1)
        self.iterations = gui.add_number("Iterations", 0, min=0, max=2_000_000, step=100,
                                         hint=f"0: {defaults['n_iter']:,} per "
                                              f"{defaults['n_units']} units.")
        self.eps = gui.add_vector2("ε start, end", tuple(defaults["eps"]), step=0.0001,
                                   hint="Learning rate, decays exponentially (eq. 1).")
        self.rho = gui.add_vector2("ϱ start, end", tuple(defaults["rho"]), step=0.001,
                                   hint="Neighbourhood range, decays exponentially.")
        self.seed = gui.add_number("Seed", defaults["seed"] or 0, min=0, step=1)
        self.preprocess = gui.add_checkbox("Smooth and resample",
                                           settings.preprocessing is not None)
        self.smoothing = gui.add_number("Smoothing (samples)", prep.smoothing, min=0.0,
                                        step=0.5)
        self.points_per_extent = gui.add_number(
            "Points per extent", prep.points_per_extent, min=2.0, step=1.0,
            hint="Resampled points per largest dimension; fewer on a noisy demonstration, "
                 "whose steps stay 3 times the noise its smoothed points keep.")
        self.window = gui.add_number("Window k", settings.window, min=2, max=6, step=1,
                                     hint="Points per pattern; 2 is the paper's pairs.")
        self.sigma_floor = gui.add_number("σ floor (× spacing)", settings.sigma_floor,
                                          min=0.0, step=0.1)

    def connect(self, training: Training, replay: Replay) -> None:
        """Wire the folder's widgets to ``training`` and ``replay``."""
        self.train_button.on_click(lambda e: self.start_training(training, e.client))
        self.stop_train.on_click(lambda e: training.stop())
        self.replay.on_click(lambda e: replay.play(e.client))

        @self.replay_slider.on_update
        def _(event: viser.GuiEvent) -> None:
            if event.client is not None:
                replay.stop()
                replay.show(int(self.replay_slider.value) - 1)

    def start_training(self, training: Training,
                       client: viser.ClientHandle | None = None) -> None:
        """Pass the folder's values to ``training``, or have it say which value is beyond
        its limit."""
        try:
            setup = self.training_setup()
        except ValueError as exc:
            training.refuse(str(exc), client)
            return
        training.start(setup, client)

    def training_setup(self) -> TrainingSetup:
        """The folder's values."""
        preprocessing = Preprocessing(smoothing=float(self.smoothing.value),
                                      points_per_extent=float(self.points_per_extent.value)) \
            if self.preprocess.value else None
        settings = SequenceSettings(preprocessing=preprocessing, window=int(self.window.value),
                                    sigma_floor=float(self.sigma_floor.value))
        params = {
            "n_components": int(self.components.value),
            "eps": tuple(float(v) for v in self.eps.value),
            "rho": tuple(float(v) for v in self.rho.value),
            "seed": int(self.seed.value),
        }
        # 0 units or iterations: the capacity follows the path length (fit_demonstrations)
        params.update({name: int(widget.value) for name, widget in
                       (("n_units", self.units), ("n_iter", self.iterations))
                       if int(widget.value) > 0})
        return TrainingSetup(settings=settings, params=params, all_demos=self.train_all.value)

    def show_report(self, text: str) -> None:
        """The verification in full (the fold-out under the status line)."""
        self.report.content = text

    def show_training(self, running: bool) -> None:
        """Enable Train or Stop training."""
        self.train_button.disabled = running
        self.stop_train.disabled = not running

    def show_progress(self, fraction: float, status: str, history: np.ndarray) -> None:
        """Progress bar (0-1), status line and the training error curve (k, 2)."""
        with self.server.atomic():
            self.progress.value = float(np.clip(100.0 * fraction, 0.0, 100.0))
            self.train_status.content = status
            self._history = np.asarray(history, float).reshape(-1, 2)
            self._plot_error(self._mark_step)

    def _plot_error(self, mark_step: int | None) -> None:
        """The error curve, with a dot at training step ``mark_step`` (None: no dot)."""
        history = self._history
        if not len(history):
            return
        rms = 1000.0 * np.sqrt(history[:, 1])
        mark = np.where(history[:, 0] == mark_step, rms, np.nan)
        self.error_plot.data = (history[:, 0], rms, mark)
        self.error_plot.visible = True

    def show_replay(self, index: int, count: int, step: int | None) -> None:
        """The replay slider at snapshot ``index`` of ``count`` (training step ``step``)."""
        self._mark_step = step if count >= 2 else None
        with self.server.atomic():
            self.replay_slider.max = max(count, 2)
            self.replay_slider.value = index + 1
            self.replay_slider.disabled = self.replay.disabled = count < 2
            self.replay_status.content = "" if count < 2 else \
                f"Snapshot {index + 1} of {count} · step {step:,} (dot on the error plot)"
            self._plot_error(self._mark_step)
