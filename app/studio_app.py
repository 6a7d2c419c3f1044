"""The running studio: what every button does, on the shared state, under one lock.

The :class:`Studio` owns the document (:class:`~app.state.StudioState`), the arm
(:class:`~app.plant.ReachAwarePlant`, whose configuration is the pose on screen), the scene, the
panel, the data directory and the background workers. Panel callbacks call its methods;
the methods take ``state.lock`` for every read or change of shared data, hand long work to
a :class:`~app.studio_jobs.Worker`, and report problems as notifications to the tab that
asked (or to every tab for background events).
"""

from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np
import viser

from ngpca.io import demo_to_csv, load_demo, model_to_bytes
from ngpca.sequence import E_TH, SEQUENCE_DEFAULTS, start_at_ddr

from .kinematics import Arm
from .panel import StudioPanel
from .plant import ReachAwarePlant
from .scene import StudioScene
from .session import Session
from .state import Demonstration, Learned, StudioState
from .studio_experiments import ExperimentRunner
from .studio_geometry import unit_geometry
from .studio_jobs import Worker, repeat
from .studio_playback import Player, StepResult
from .studio_samples import LABELS, load_sample
from .studio_training import TrainingSetup, learned_paths, train
from .studio_uploads import check_path, demonstration_from_bytes, model_from_upload
from .workspace import sample_placement

PROGRESS_FRAMES = 100  # training callbacks (scene and plot updates) per run


class Studio:
    """The app behind the panel.

    Parameters
    ----------
    server : viser.ViserServer
    arm : Arm
    session : Session
        The data directory: restored on start, written as work is made.
    demo : Path, optional
        A demonstration CSV to load and select on start.
    fast_render : bool
        Scene without environment map and shadows (for software WebGL).
    """

    def __init__(self, server: viser.ViserServer, arm: Arm, session: Session,
                 demo: Path | None = None, fast_render: bool = False):
        self.server = server
        self.arm = arm
        self.session = session
        self.state = StudioState()
        self.plant = ReachAwarePlant(arm)
        self.player: Player | None = None
        self.noise = 0.0
        self._recording: list[np.ndarray] = []
        self._record_dt = 0.08
        self._recorder = Worker("recording", self._background_error)
        self._trainer = Worker("training", self._background_error)
        self._playback = Worker("playback", self._background_error)
        self.placement = sample_placement(arm)
        self.scene = StudioScene(server, arm, self.placement, fast_render=fast_render)
        self.panel = StudioPanel(server, self)
        self.experiments = ExperimentRunner(self)
        self.problems: list[str] = []
        self._restore(demo)
        self.scene.gizmo.on_update(self._gizmo_moved)
        server.on_client_connect(self._client_connected)

    @property
    def q(self) -> np.ndarray:
        """The arm's joint values (n,) as shown."""
        return self.plant.arm_plant.q

    # -- start-up -----------------------------------------------------------------------
    def _restore(self, demo: Path | None) -> None:
        """Reopen the data directory's demonstrations and model; load ``demo`` or a sample."""
        restored = self.session.restore()
        self.problems.extend(restored.problems)
        with self.state.lock:
            self.state.demos = restored.demos
            self.state.active = restored.active
            if demo is not None:
                self._open_demo(Path(demo))
            elif not self.state.demos:
                t, X = load_sample("square", placement=self.placement)
                self.state.add(Demonstration(name=LABELS["square"], t=t, X=X, kind="sample"))
            if restored.model is not None:
                self._adopt_model(restored.model, restored.trained_on)
            self._demos_changed()
        self.panel.show_playback(self._playback_text())
        self.panel.files_info.content = (f"Demonstrations and the model are saved as they "
                                         f"are made in `{self.session.data_dir}`.")

    def _open_demo(self, path: Path) -> None:
        """Select the demonstration file ``path``, kept once however often it is opened."""
        t, X = load_demo(path)
        check_path(X, str(path), self.arm)
        index = self.state.find(path.name, "file")
        if index is not None and np.array_equal(self.state.demos[index].X, X):
            self.state.select(index)
        else:
            self.state.add(Demonstration(name=path.name, t=t, X=X, kind="file"))

    def _adopt_model(self, model, trained_on: list[str]) -> None:
        """Make ``model`` the learned one; its paths from the demonstrations it names."""
        by_key = {d.key: d for d in self.state.demos}
        sources = [by_key[k] for k in trained_on if k in by_key]
        if not sources and self.state.active_demo is not None:
            sources = [self.state.active_demo]
        paths = learned_paths(model, [d.X for d in sources])
        self.state.set_learned(Learned(model, paths, [d.key for d in sources]))
        self.player = None
        self.scene.show_units(unit_geometry(model))
        steps = len(model.history_)
        history = model.history_ if steps else np.zeros((0, 2))
        self.panel.show_progress(1.0, self._model_text(model), history)

    def _client_connected(self, client: viser.ClientHandle) -> None:
        for problem in self.problems:
            client.add_notification("Could not restore everything", problem, color="yellow",
                                    auto_close_seconds=15.0)

    # -- notifications ------------------------------------------------------------------
    def notify(self, client: viser.ClientHandle | None, title: str, body: str,
               error: bool = False) -> None:
        """Tell one tab (or every tab, for ``client=None``) what happened."""
        clients = [client] if client is not None else list(self.server.get_clients().values())
        for c in clients:
            c.add_notification(title, body, color="red" if error else "blue",
                               auto_close_seconds=12.0 if error else 5.0)

    def _saving(self, write, *args) -> None:
        """Run a data-directory write; a failure is told to every tab, not raised."""
        try:
            write(*args)
        except OSError as exc:
            self.notify(None, "Could not save your work",
                        f"Writing to {self.session.data_dir} failed: {exc}", error=True)

    def _background_error(self, exc: BaseException) -> None:
        self.notify(None, "Something went wrong", f"{type(exc).__name__}: {exc}", error=True)

    # -- demonstrations -----------------------------------------------------------------
    def _demos_changed(self) -> None:
        """Redraw and list the demonstrations, and save them (call holding the lock)."""
        state = self.state
        active = state.active_demo
        info = f"{active.summary()}" if active else "No demonstration: load a sample or record."
        self.panel.show_demos(state.names(), state.active, info)
        self.scene.show_demos([d.X for d in state.demos], state.active)
        trained_on = state.learned.trained_on if state.learned else []
        self._saving(self.session.save, state.demos, state.active, trained_on)

    def load_sample(self, shape: str, client: viser.ClientHandle | None = None) -> None:
        """Keep the shipped sample ``shape`` (once) and select it."""
        with self.state.lock:
            index = self.state.find(LABELS[shape], "sample")
            if index is None:
                t, X = load_sample(shape, placement=self.placement)
                self.state.add(Demonstration(name=LABELS[shape], t=t, X=X, kind="sample"))
            else:
                self.state.select(index)
            self._demos_changed()
            self._restart_player()

    def select_demo(self, index: int) -> None:
        """Select a kept demonstration (it sets the start point of reproductions)."""
        with self.state.lock:
            self.state.select(index)
            self._demos_changed()
            self._restart_player()

    def undo_recording(self, client: viser.ClientHandle | None = None) -> None:
        """Forget the most recent recording."""
        with self.state.lock:
            removed = self.state.undo_recording()
            if removed is None:
                self.notify(client, "Nothing to undo", "There is no recording to remove.")
                return
            self._demos_changed()
        self.notify(client, "Recording removed", f"{removed.name} is gone.")

    def clear_demos(self, client: viser.ClientHandle | None = None) -> None:
        """Forget every kept demonstration; the model stays."""
        with self.state.lock:
            self.state.clear()
            self._demos_changed()

    # -- moving the arm by hand and recording -------------------------------------------
    def _gizmo_moved(self, event: viser.TransformControlsEvent) -> None:
        """The gizmo was dragged: follow it with IK, warm-started for smooth motion."""
        if self._playback.running:
            self.pause()
        with self.state.lock:
            target = np.asarray(self.scene.gizmo.position, dtype=float)
            result = self.arm.ik(target, self.q)
            self.plant.arm_plant.reset(result.q)
            self.scene.show_arm(result.q, move_gizmo=event.phase == "end")

    def start_recording(self, dt: float, client: viser.ClientHandle | None = None) -> None:
        """Sample the end effector every ``dt`` seconds until :meth:`stop_recording`."""
        if not 0.005 <= dt <= 5.0:
            self.notify(client, "Bad sampling period", f"dt must lie in [0.005, 5] s; got "
                        f"{dt}", error=True)
            return
        with self.state.lock:
            if self._recorder.running:
                self.notify(client, "Already recording", "Press Stop to keep the recording.")
                return
            self._recording = []
            self._record_dt = dt
            self._recorder.start(lambda stop: repeat(stop, lambda: dt, self._sample))
        self.panel.show_recording(0)

    def _sample(self) -> bool:
        with self.state.lock:
            self._recording.append(self.arm.fk(self.q))
            points = np.array(self._recording)
        self.scene.show_recording(points)
        self.panel.show_recording(len(points))
        return True

    def stop_recording(self, client: viser.ClientHandle | None = None) -> None:
        """Stop sampling; keep the recording if it is a usable demonstration."""
        if not self._recorder.running:
            return
        self._recorder.stop(wait=True)
        self.panel.show_recording(None)
        with self.state.lock:
            X = np.array(self._recording).reshape(-1, 3)
            self._recording = []
            self.scene.show_recording(None)
            n = sum(d.kind == "recording" for d in self.state.demos) + 1
            name = f"Recording {n}"
            try:
                check_path(X, name, self.arm)
            except ValueError as exc:
                self.notify(client, "Recording not kept", str(exc), error=True)
                return
            t = np.arange(len(X)) * self._record_dt
            self.state.add(Demonstration(name=name, t=t, X=X, kind="recording"))
            self._demos_changed()
        self.notify(client, "Recording kept", f"{name}: {len(X)} points.")

    # -- training -----------------------------------------------------------------------
    def start_training(self, setup: TrainingSetup,
                       client: viser.ClientHandle | None = None) -> None:
        """Train in the background on the active (or every kept) demonstration."""
        self.pause()
        with self.state.lock:
            demos = list(self.state.demos) if setup.all_demos else \
                [d for d in [self.state.active_demo] if d is not None]
            if not demos:
                self.notify(client, "Nothing to train on", "Load a sample, record or upload "
                            "a demonstration first.", error=True)
                return
            if not self._trainer.start(lambda stop: self._train(demos, setup, stop, client)):
                self.notify(client, "Already training", "Wait for it or press Stop training.")
                return
        self.panel.show_training(True)

    def _train(self, demos: list[Demonstration], setup: TrainingSetup,
               stop: threading.Event, client: viser.ClientHandle | None) -> None:
        n_iter = int(setup.params.get("n_iter", SEQUENCE_DEFAULTS["n_iter"]))
        started = time.perf_counter()

        def progress(step: int, model) -> bool:
            self.scene.show_units(unit_geometry(model))
            self.panel.show_progress(step / n_iter, f"Training: step {step:,} of {n_iter:,}",
                                     model.history_)
            return stop.is_set()

        try:
            model, paths = train([d.X for d in demos], setup.settings, callback=progress,
                                 callback_every=max(1, n_iter // PROGRESS_FRAMES),
                                 **setup.params)
        except ValueError as exc:
            self.notify(client, "Training failed", str(exc), error=True)
            self.panel.show_progress(0.0, f"Training failed: {exc}", np.zeros((0, 2)))
            return
        finally:
            self.panel.show_training(False)
        seconds = time.perf_counter() - started
        with self.state.lock:
            self.state.set_learned(Learned(model, paths, [d.key for d in demos]))
            self._saving(self.session.save_model, model)
            self._demos_changed()
            self.player = None
            self._show_player()
        self.scene.show_units(unit_geometry(model))
        verb = "Stopped" if model.n_iter_ < n_iter else "Trained"
        self.panel.show_progress(1.0, f"{verb} after {model.n_iter_:,} steps in {seconds:.1f} s"
                                 f" · {self._model_text(model)}", model.history_)

    def stop_training(self) -> None:
        """Stop training; the model as learned so far is kept."""
        self._trainer.stop()

    @staticmethod
    def _model_text(model) -> str:
        demos = model.metadata_.get("n_demonstrations", 1)
        return (f"{len(model.centers_)} units, {model.components_.shape[2]} components, "
                f"{demos} demonstration{'s' if demos > 1 else ''}")

    # -- reproduction -------------------------------------------------------------------
    def reference_path(self) -> np.ndarray:
        """The learned path start points are measured from (holding the lock).

        The active demonstration's learned path if the model learned it, else the first
        learned path, else the units' centres (a model loaded without its demonstration).
        """
        learned = self.state.learned
        active = self.state.active_demo
        by_key = dict(zip(learned.trained_on, learned.paths, strict=True))
        if active is not None and active.key in by_key:
            return by_key[active.key]
        if learned.paths:
            return learned.paths[0]
        return learned.model.centers_[:, :3]

    def _new_player(self) -> Player | None:
        """A reproduction from the panel's start point (call holding the lock)."""
        learned = self.state.learned
        if learned is None:
            return None
        ddr, direction, reverse = self.panel.start
        if not np.isfinite(direction).all() or np.linalg.norm(direction) == 0:
            direction = np.array([1.0, 0.0, 1.0])
        start = start_at_ddr(self.reference_path(), ddr, direction)
        return Player(learned.model, learned.paths, self.plant, start, reverse, self.noise)

    def _ensure_player(self, client: viser.ClientHandle | None) -> Player | None:
        if self.player is None:
            self.player = self._new_player()
            if self.player is None:
                self.notify(client, "No model yet", "Press Train first (Train folder).",
                            error=True)
            else:
                self._show_player()
        return self.player

    def play(self, client: viser.ClientHandle | None = None) -> None:
        """Run the reproduction at the panel's speed until Pause."""
        with self.state.lock:
            if self._ensure_player(client) is None:
                return
            self._playback.start(
                lambda stop: repeat(stop, lambda: 1.0 / float(self.panel.speed.value),
                                    self._tick))
            self.panel.show_playback(self._playback_text())

    def _tick(self) -> bool:
        with self.state.lock:
            if self.player is None:
                return False
            self._show_player(self.player.step())
        return True

    def pause(self) -> None:
        """Stop the running reproduction where it is."""
        self._playback.stop(wait=True)
        with self.state.lock:
            self.panel.show_playback(self._playback_text())

    def step_once(self, client: viser.ClientHandle | None = None) -> None:
        """One reproduction step."""
        self.pause()
        with self.state.lock:
            if self._ensure_player(client) is not None:
                self._tick()

    def reset_playback(self, client: viser.ClientHandle | None = None,
                       keep_playing: bool = False) -> None:
        """Start the reproduction again from the panel's start point."""
        playing = self._playback.running
        self.pause()
        with self.state.lock:
            self.player = self._new_player()
            self._show_player()
        if playing and keep_playing:
            self.play(client)

    def _restart_player(self) -> None:
        """A new start point applies at once if a reproduction exists (holding the lock)."""
        if self.player is not None:
            self.player = self._new_player()
            self._show_player()

    def set_noise(self, e: float) -> None:
        """Feedback error amplitude of eq. 18 for the running and later reproductions."""
        with self.state.lock:
            self.noise = float(e)
            if self.player is not None:
                self.player.noise = self.noise

    def _show_player(self, result: StepResult | None = None) -> None:
        """Arm, trail, marker, winner and readout of the reproduction (holding the lock)."""
        player = self.player
        if player is None:
            self.scene.show_trail(None)
            self.scene.show_marker(None)
            self.scene.highlight(None)
        else:
            marker = player.positions[-1] if player.out_of_reach else None
            self.scene.show_arm(self.q)
            self.scene.show_trail(np.array(player.positions))
            self.scene.show_marker(marker)
            self.scene.highlight(None if result is None else result.winner)
        self.panel.show_playback(self._playback_text())

    def _playback_text(self) -> str:
        player = self.player
        ddr = self.panel.start[0]
        if player is None:
            ready = "Press **Play**." if self.state.learned else "Train a model first."
            return f"Start DDR {ddr:.3g}. {ready}"
        state = "▶ Playing" if self._playback.running else "❚❚ Paused"
        lines = [f"{state} · start DDR {ddr:.3g} · step {player.steps} · "
                 f"distance to path **{player.distance * 1000:.2f} mm**"]
        if player.reached_at is not None:
            lines.append(f"Reached the path (E < {E_TH * 1000:g} mm, eq. 19) after "
                         f"**{player.reached_at} steps**.")
        else:
            lines.append(f"Not within {E_TH * 1000:g} mm of the path yet.")
        if player.out_of_reach:
            lines.append("Open loop: the target is out of the arm's reach (orange marker).")
        return "  \n".join(lines)

    # -- files --------------------------------------------------------------------------
    def upload_demo(self, name: str, content: bytes,
                    client: viser.ClientHandle | None = None) -> None:
        """Keep an uploaded demonstration CSV if it is valid; otherwise say why not."""
        try:
            t, X = demonstration_from_bytes(content, name, self.arm)
        except ValueError as exc:
            self.notify(client, "Upload refused", str(exc), error=True)
            return
        with self.state.lock:
            self.state.add(Demonstration(name=name, t=t, X=X, kind="upload"))
            self._demos_changed()
            self._restart_player()
        self.notify(client, "Demonstration loaded", f"{name}: {len(X)} points.")

    def upload_model(self, name: str, content: bytes,
                     client: viser.ClientHandle | None = None) -> None:
        """Use an uploaded model if it is a valid sequence model; otherwise say why not."""
        try:
            model = model_from_upload(content, name)
        except ValueError as exc:
            self.notify(client, "Upload refused", str(exc), error=True)
            return
        self.pause()
        with self.state.lock:
            self._adopt_model(model, [])
            self._saving(self.session.save_model, model)
            self._demos_changed()
            self._show_player()
        self.notify(client, "Model loaded", f"{name}: {self._model_text(model)}.")

    def download_demo(self, client: viser.ClientHandle | None) -> None:
        """Send the active demonstration as CSV to the tab that asked."""
        with self.state.lock:
            demo = self.state.active_demo
            if demo is None:
                self.notify(client, "No demonstration", "There is nothing to download.",
                            error=True)
                return
            data = demo_to_csv(demo.t, demo.X).encode()
        name = demo.name if demo.name.endswith(".csv") else f"{demo.name}.csv"
        self.send_file(client, name.replace(" ", "_").lower(), data)

    def download_model(self, client: viser.ClientHandle | None) -> None:
        """Send the trained model as ``.npz`` to the tab that asked."""
        with self.state.lock:
            if self.state.learned is None:
                self.notify(client, "No model", "Train a model first.", error=True)
                return
            data = model_to_bytes(self.state.learned.model)
        self.send_file(client, "ngpca_model.npz", data)

    def send_file(self, client: viser.ClientHandle | None, name: str, data: bytes) -> None:
        """Have the tab that asked save ``data`` as ``name``."""
        if client is not None:
            client.send_file_download(name, data, save_immediately=True)

    # -- experiments --------------------------------------------------------------------
    def run_experiment(self, kind: str, client: viser.ClientHandle | None = None) -> None:
        """Start the DDR or noise sweep in the background."""
        self.experiments.start(kind, client)

    def stop_experiment(self) -> None:
        """Stop the running sweep."""
        self.experiments.stop()

    def download_results(self, client: viser.ClientHandle | None) -> None:
        """Send the last sweep's results as CSV."""
        self.experiments.download(client)
