"""The control panel: Teach, Train, Reproduce, Experiments and Files.

Widgets live on ``server.gui`` (shared by every tab). The panel is built first, then
:meth:`StudioPanel.connect` wires it to the controller parts (:class:`StudioActions`).
Callbacks are thin: they read the widgets and pass the values to one method of one part, which
does the work under the document's lock; the parts never read a widget. Value callbacks fired
by the server itself (``event.client is None``, viser calls them when a value is set in code)
are ignored, so the studio can update widgets freely.
"""

from __future__ import annotations

import math

import numpy as np
import viser
import viser.uplot as uplot

from app.resources import LABELS, SAMPLES
from app.studio.actions import StudioActions
from app.studio.actions.training import TrainingSetup
from ngpca import NGPCA
from ngpca.preprocess import Preprocessing
from ngpca.sequence import SAMPLE_PERIOD, SEQUENCE_DEFAULTS, SequenceSettings
from ngpca.sequence.fitting import POINTS_PER_UNIT

DIRECTIONS = ("forward", "reverse")
#: Where a reproduction starts: the start DDR from the path's centre (eq. 20), or on the
#: selected demonstration's learned path (the one to follow when a model learned several), or
#: wherever the arm's tip was dragged (the start handle).
START_FROM = ("the start DDR", "the demonstration's start", "the arm's tip (drag it)")
DDR_LOG_RANGE = (-1.0, 3.0)  # the DDR slider spans DDR 0.1 to 1000 (eq. 20)
DDR_MARKS = ((-1.0, "0.1"), (0.0, "1"), (1.0, "10"), (2.0, "100"), (3.0, "1000"))
DEFAULT_DDR = 2.0
DDR_MAX = 1000.0
NO_DEMO = "(none)"
RECORD_ACTIONS = ("Record", "Stop", "Undo", "Clear")
DEMO_ACTIONS = ("Remove", "Restore")
PLAY_ACTIONS = ("Play", "Pause", "Step", "Reset")
# viser 1.1.1's client never draws a plot that was created with no points, even after its
# data is set: start with one missing value instead
EMPTY_PLOT = (np.array([0.0]), np.array([np.nan]))
PLOT_PADDING = (18, 34, 0, 6)  # top, right, bottom, left px: room for the top tick, last label


def ddr_from_slider(v: float) -> float:
    """The DDR slider's position (log10 of the DDR) -> DDR."""
    return float(10.0 ** np.clip(v, DDR_LOG_RANGE[0], DDR_LOG_RANGE[1]))


def slider_from_ddr(ddr: float) -> float:
    """Inverse of :func:`ddr_from_slider`, clipped to the slider's range (2 decimals)."""
    return round(float(np.clip(math.log10(max(ddr, 1e-12)), *DDR_LOG_RANGE)), 2)


class StudioPanel:
    """Builds the GUI; :meth:`connect` forwards user actions to the controller parts.

    Parameters
    ----------
    server : viser.ViserServer
    """

    def __init__(self, server: viser.ViserServer):
        self.server = server
        gui = server.gui
        gui.configure_theme(control_width="large", dark_mode=False, show_logo=False)
        gui.add_markdown("**NGPCA Studio** — teach the arm a motion, learn it with Neural "
                         "Gas + local PCA, play it back.")
        with gui.add_folder("Teach"):
            self._build_teach(gui)
        with gui.add_folder("Train"):
            self._build_train(gui)
        with gui.add_folder("Reproduce"):
            self._build_reproduce(gui)
        self.experiments_folder = gui.add_folder("Experiments", expand_by_default=False)
        with self.experiments_folder:
            self._build_experiments(gui)
        with gui.add_folder("Files", expand_by_default=False):
            self._build_files(gui)

    def connect(self, actions: StudioActions) -> None:
        """Wire every widget to the controller part that does its work."""
        self._connect_teach(actions)
        self._connect_train(actions)
        self._connect_reproduce(actions)
        self._connect_experiments(actions)
        self._connect_files(actions)
        self._connect_robots(actions)

    # -- Teach --------------------------------------------------------------------------
    def _build_teach(self, gui: viser.GuiApi) -> None:
        gui.add_markdown("Drag the arrows at the arm's tip to move it; **Record** samples "
                         "the tip every *dt* (a new motion), **Record again** shows the "
                         "selected one's motion once more; **Undo** drops the last "
                         "recording, **Clear** all demonstrations, **Remove** the selected "
                         "one; **Restore** brings back what the last of these took.")
        self.sample = gui.add_dropdown("Sample", [LABELS[s] for s in SAMPLES],
                                       initial_value=LABELS[SAMPLES[0]])
        self.load = gui.add_button("Load sample", icon=viser.Icon.SHAPE)
        self.demo = gui.add_dropdown("Demonstration", [NO_DEMO], initial_value=NO_DEMO,
                                     hint="The kept demonstrations; the selected one is "
                                          "drawn in blue and sets the start point.")
        self.demo_actions = gui.add_button_group("Selected", DEMO_ACTIONS)
        self.motion = gui.add_dropdown("Motion", [NO_DEMO], initial_value=NO_DEMO,
                                       hint="Which motion the selected demonstration shows: "
                                            "found when training, its own, or the same as "
                                            "another (trained together as one skill).")
        self.demo_info = gui.add_markdown("")
        self.show_all_demos = gui.add_checkbox("Show all kept", False,
                                               hint="Draw every kept demonstration in grey, "
                                                    "not only the selected one.")
        self.dt = gui.add_number("dt (s)", SAMPLE_PERIOD, min=0.01, max=1.0, step=0.01,
                                 hint=f"Sampling period of a recording (the paper: "
                                      f"{SAMPLE_PERIOD} s).")
        self.recording = gui.add_button_group("Recording", RECORD_ACTIONS)
        self.record_again = gui.add_button("Record again", icon=viser.Icon.REPEAT,
                                           hint="Record the selected demonstration's motion "
                                                "once more, from another start: the "
                                                "recordings are trained together as a skill.")
        self.record_status = gui.add_markdown("")

    def _connect_teach(self, actions: StudioActions) -> None:
        demos, recording = actions.demos, actions.recording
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

    # -- Train --------------------------------------------------------------------------
    def _build_train(self, gui: viser.GuiApi) -> None:
        self.train = gui.add_button("Train", color="blue", icon=viser.Icon.BRAIN,
                                    hint="Learn the selected demonstration's motion: it and "
                                         "the ones shown again with it (a skill).")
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
        self.replay_slider = gui.add_slider("Replay", 1, 2, 1, 1, disabled=True,
                                            hint="The units at each snapshot kept during "
                                                 "training: drag to watch them spread, "
                                                 "orient and settle.")
        self.replay = gui.add_button("Replay training", icon=viser.Icon.PLAYER_PLAY,
                                     disabled=True)
        self.replay_status = gui.add_markdown("")
        defaults, settings = {**NGPCA().get_params(), **SEQUENCE_DEFAULTS}, SequenceSettings()
        prep = settings.preprocessing or Preprocessing()
        with gui.add_folder("Parameters", expand_by_default=False):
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

    def _connect_train(self, actions: StudioActions) -> None:
        training = actions.training
        self.train.on_click(lambda e: self.start_training(training, e.client))
        self.stop_train.on_click(lambda e: training.stop())
        replay = actions.replay
        self.replay.on_click(lambda e: replay.play(e.client))

        @self.replay_slider.on_update
        def _(event: viser.GuiEvent) -> None:
            if event.client is not None:
                replay.stop()
                replay.show(int(self.replay_slider.value) - 1)

    def start_training(self, training, client: viser.ClientHandle | None = None) -> None:
        """Pass the Train folder's values to ``training``, or have it say which value is
        beyond its limit."""
        try:
            setup = self.training_setup()
        except ValueError as exc:
            training.refuse(str(exc), client)
            return
        training.start(setup, client)

    def training_setup(self) -> TrainingSetup:
        """The Train folder's values."""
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
        self.train.disabled = running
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

    # -- Reproduce ----------------------------------------------------------------------
    def _build_reproduce(self, gui: viser.GuiApi) -> None:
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

    def _connect_reproduce(self, actions: StudioActions) -> None:
        playback = actions.playback
        buttons = {
            "Play": lambda e: (actions.replay.show_trained(), playback.play(e.client)),
            "Pause": lambda e: playback.pause(),
            "Step": lambda e: playback.step(e.client),
            "Reset": lambda e: playback.reset(e.client),
        }
        self.playback.on_click(lambda e: buttons[e.target.value](e))
        self.reset_place.on_click(lambda e: actions.relocation.move_to(np.zeros(3)))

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
    def start(self) -> tuple[float, np.ndarray, bool, bool]:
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

    # -- Experiments --------------------------------------------------------------------
    def _build_experiments(self, gui: viser.GuiApi) -> None:
        gui.add_markdown("Sweeps of the paper's section 5 on the current model, through "
                         "the arm.")
        self.ddr_sweep = gui.add_button("DDR sweep (Table 2)", icon=viser.Icon.CHART_DOTS)
        self.noise_sweep = gui.add_button("Noise sweep (Fig. 7)", icon=viser.Icon.CHART_LINE)
        self.stop_experiment = gui.add_button("Stop sweep", disabled=True,
                                              icon=viser.Icon.PLAYER_STOP)
        self.experiment_progress = gui.add_progress_bar(0.0)
        self.experiment_status = gui.add_markdown("")
        self.experiment_plot = gui.add_uplot(
            data=EMPTY_PLOT,
            series=(uplot.Series(label="x"), uplot.Series(label="y", stroke="#14aa46")),
            title="", aspect=1.6, visible=False)
        self.download_results = gui.add_button("Download results (CSV)",
                                               icon=viser.Icon.DOWNLOAD)

    def _connect_experiments(self, actions: StudioActions) -> None:
        experiments = actions.experiments
        self.ddr_sweep.on_click(lambda e: experiments.start("ddr", e.client))
        self.noise_sweep.on_click(lambda e: experiments.start("noise", e.client))
        self.stop_experiment.on_click(lambda e: experiments.stop())
        self.download_results.on_click(lambda e: experiments.download(e.client))

    def show_experiment(self, running: bool, fraction: float, status: str) -> None:
        """Progress and status of a sweep."""
        with self.server.atomic():
            self.stop_experiment.disabled = not running
            self.experiment_progress.value = float(np.clip(100.0 * fraction, 0.0, 100.0))
            self.experiment_status.content = status

    def show_experiment_plot(self, title: str, x: np.ndarray, series: dict[str, np.ndarray],
                             x_label: str, log_x: bool) -> None:
        """Plot sweep results: one line per entry of ``series`` against ``x``."""
        colors = ("#1e6ee6", "#e6501e", "#14aa46", "#a03cc8")
        self.experiment_plot.remove()
        with self.experiments_folder:
            self.experiment_plot = self.server.gui.add_uplot(
                data=(np.asarray(x, float), *(np.asarray(v, float) for v in series.values())),
                series=(uplot.Series(label=x_label),
                        *(uplot.Series(label=name, stroke=colors[i % len(colors)], width=2)
                          for i, name in enumerate(series))),
                title=title, scales={"x": {"time": False, "distr": 3 if log_x else 1}},
                aspect=1.6, order=self.experiment_status.order + 0.5)

    # -- Files --------------------------------------------------------------------------
    def _build_files(self, gui: viser.GuiApi) -> None:
        self.upload_demo = gui.add_upload_button("Upload demonstration (CSV)",
                                                 icon=viser.Icon.UPLOAD,
                                                 mime_type="text/csv,.csv,text/plain")
        self.upload_model = gui.add_upload_button("Upload model (.npz)", icon=viser.Icon.UPLOAD,
                                                  mime_type=".npz,application/octet-stream")
        self.download_demo = gui.add_button("Download demonstration", icon=viser.Icon.DOWNLOAD)
        self.download_model = gui.add_button("Download model", icon=viser.Icon.DOWNLOAD)
        self.download_trajectory = gui.add_button(
            "Download played trajectory", icon=viser.Icon.DOWNLOAD,
            hint="t,x,y,z and one column per joint (radians), for a robot driver.")
        self.download_trajectory_bag = gui.add_button(
            "Download played trajectory (ROS 2 bag)", icon=viser.Icon.DOWNLOAD,
            hint="MCAP: joint trajectory, joint states, tf, URDF, path and units, for "
                 "ros2 bag play or Foxglove.")
        self.files_info = gui.add_markdown("")
        gui.add_markdown("**Arm**: the MiniARM or your own. Upload a `.urdf`, or a `.zip` of "
                         "a URDF with its mesh folders; each arm keeps its own work.")
        self.arm_choice = gui.add_dropdown("Arm", [NO_DEMO], initial_value=NO_DEMO)
        self.use_arm = gui.add_button("Use this arm", icon=viser.Icon.ROBOT)
        self.upload_arm = gui.add_upload_button("Upload arm (.urdf or .zip)",
                                                icon=viser.Icon.UPLOAD,
                                                mime_type=".urdf,.zip,application/zip")

    def _connect_files(self, actions: StudioActions) -> None:
        files = actions.files

        @self.upload_demo.on_upload
        def _(event: viser.GuiEvent) -> None:
            file = self.upload_demo.value
            files.upload_demo(file.name, file.content, event.client)

        @self.upload_model.on_upload
        def _(event: viser.GuiEvent) -> None:
            file = self.upload_model.value
            files.upload_model(file.name, file.content, event.client)

        self.download_demo.on_click(lambda e: files.download_demo(e.client))
        self.download_model.on_click(lambda e: files.download_model(e.client))
        self.download_trajectory.on_click(lambda e: files.download_trajectory(e.client))
        self.download_trajectory_bag.on_click(
            lambda e: files.download_trajectory_bag(e.client))

    def _connect_robots(self, actions: StudioActions) -> None:
        robots = actions.robots
        self.use_arm.on_click(lambda e: robots.use(self.arm_choice.value, e.client))

        @self.upload_arm.on_upload
        def _(event: viser.GuiEvent) -> None:
            file = self.upload_arm.value
            robots.upload(file.name, file.content, event.client)

        self.show_robots(robots.choices(), robots.current())

    def show_robots(self, choices: list[str], current: str) -> None:
        """The arms to choose from, the one in use selected."""
        with self.server.atomic():
            self.arm_choice.options = choices if current in choices else [*choices, current]
            self.arm_choice.value = current

    def show_files_info(self, text: str) -> None:
        """The Files folder's note (where work is saved)."""
        self.files_info.content = text
