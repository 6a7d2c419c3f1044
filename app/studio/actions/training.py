"""The Train folder: train in the background with live ellipsoids, stop, adopt a model."""

from __future__ import annotations

import contextlib
import threading
import time
from dataclasses import dataclass, field

import numpy as np
import viser

from app.studio.actions.demos import Demonstrations
from app.studio.actions.playback import Playback
from app.studio.actions.relocation import Relocation
from app.studio.actions.replay import Replay
from app.studio.context import StudioContext
from app.studio.document import Demonstration, Learned, holding_lock
from app.studio.geometry import model_geometry, unit_geometry
from app.studio.jobs import Worker
from app.studio.texts import model_summary, verification_detail, verification_status
from app.studio.views import TrainView
from ngpca import NGPCA
from ngpca.messages import plural
from ngpca.sequence import (
    SequenceModel,
    SequenceSettings,
    fit_motions,
    learned_paths,
)
from ngpca.sequence.grouping import group_demonstrations


@dataclass(frozen=True)
class UserGrouping:
    """The motions the user set among the demonstrations trained.

    Attributes
    ----------
    chosen : list of list of int
        Demonstrations the user grouped, or gave a motion of their own (indices into the
        demonstrations trained).
    automatic : list of int
        The rest, grouped automatically.
    """

    chosen: list[list[int]]
    automatic: list[int]

    def groups(self, demos: list[Demonstration]) -> list[list[int]] | None:
        """The groups to train (None: every demonstration grouped automatically); the
        automatic ones are grouped among themselves (:func:`group_demonstrations`)."""
        if not self.chosen:
            return None
        found = [] if not self.automatic else [
            [self.automatic[k] for k in group.members] for group in group_demonstrations(
                [demos[i].X for i in self.automatic], [demos[i].t for i in self.automatic])]
        return sorted(self.chosen + found)


@dataclass(frozen=True)
class TrainingSetup:
    """What the Train panel asks for.

    Attributes
    ----------
    settings : SequenceSettings
        Preprocessing, window and sigma floor.
    params : dict
        :class:`NGPCA` parameters (units, components, iterations, schedules, seed).
    all_demos : bool
        Train on every kept demonstration together instead of the active one's motion (it
        and the demonstrations the user grouped with it).
    """

    settings: SequenceSettings = SequenceSettings()
    params: dict = field(default_factory=dict)
    all_demos: bool = False


class Training:
    """Trains one model at a time and makes a model the learned one.

    Parameters
    ----------
    ctx : StudioContext
    view : TrainView
        Where it draws: the Train folder: the buttons, progress, error plot and report.
    demos : Demonstrations
        Redrawn and saved with what the new model was trained on.
    playback : Playback
        Its reproduction is dropped when training starts and when the model changes.
    relocation : Relocation
        Puts the motion back in its own place when the model changes.
    replay : Replay
        Scrubs the new model's training snapshots.
    """

    def __init__(self, ctx: StudioContext, view: TrainView, demos: Demonstrations,
                 playback: Playback, relocation: Relocation, replay: Replay):
        self.ctx = ctx
        self.view = view
        self.demos = demos
        self.playback = playback
        self.relocation = relocation
        self.replay = replay
        self._worker = Worker("training", ctx.background_error)

    @property
    def running(self) -> bool:
        """Whether training is in progress."""
        return self._worker.running

    def start(self, setup: TrainingSetup, client: viser.ClientHandle | None = None) -> None:
        """Train in the background on the active demonstration's motion (or every kept
        demonstration), grouped into motions as the user said
        (:meth:`~app.studio.document.StudioState.motion_groups`) and otherwise automatically."""
        self.playback.discard()
        self.replay.stop()
        ctx = self.ctx
        with ctx.lock:
            state = ctx.state
            indices = list(range(len(state.demos))) if setup.all_demos else \
                [] if state.active is None else state.motion_of(state.active)
            if not indices:
                ctx.notify(client, "Nothing to train on", "Load a sample, record or upload "
                           "a demonstration first.", error=True)
                return
            demos = [state.demos[i] for i in indices]
            labels = [state.names()[i] for i in indices]  # unique: numbered
            chosen, automatic = state.motion_groups(indices)
            where = {i: k for k, i in enumerate(indices)}
            grouping = UserGrouping([[where[i] for i in g] for g in chosen],
                                    [where[i] for i in automatic])
            if not self.running:
                self.view.show_replay(0, 0, None)  # no replay while training
            if not self._worker.start(lambda stop: self._train(demos, labels, grouping, setup,
                                                               stop, client)):
                ctx.notify(client, "Already training", "Wait for it or press Stop training.")
                return
        self.view.show_training(True)

    def refuse(self, reason: str, client: viser.ClientHandle | None = None) -> None:
        """Say why the Train folder's settings cannot be used (nothing starts)."""
        self.ctx.notify(client, "Training settings refused", reason, error=True)

    def stop(self, wait: bool = False) -> None:
        """Stop training; the model as learned so far is kept (and shown, with ``wait``,
        before this returns)."""
        self._worker.stop(wait=wait)

    def adopt(self, model: SequenceModel, trained_on: list[str]) -> None:
        """Make ``model`` the learned one and save it.

        Its paths are those it carries (:attr:`~ngpca.sequence.SequenceModel.paths`); a model
        saved without them gets them prepared again from the demonstrations it names (or
        the active one).
        """
        self.playback.discard()
        with self.ctx.lock:
            carried = model.paths
            if carried:
                names = list(model.metadata.demonstrations)
                keys = list(trained_on) if len(trained_on) == len(carried) else \
                    names if len(names) == len(carried) else []
                self._set_learned(model, carried, keys)
            else:
                by_key = {d.key: d for d in self.ctx.state.demos}
                sources = [by_key[k] for k in trained_on if k in by_key]
                if not sources and self.ctx.state.active_demo is not None:
                    sources = [self.ctx.state.active_demo]
                self._set_learned(model, learned_paths(model, [d.X for d in sources]),
                                  [d.key for d in sources])
        estimator = model.estimator
        history = estimator.history_ if len(estimator.history_) else np.zeros((0, 2))
        self.view.show_progress(1.0, f"{model_summary(model)}  \n"
                                         f"{verification_status(model)}", history)
        self.view.show_report(verification_detail(model))

    def _train(self, demos: list[Demonstration], labels: list[str], grouping: UserGrouping,
               setup: TrainingSetup, stop: threading.Event,
               client: viser.ClientHandle | None) -> None:
        ctx = self.ctx
        started = time.perf_counter()

        retry = []  # the rung being trained after the first, and why

        def progress(step: int, model: NGPCA) -> bool:
            with contextlib.suppress(ValueError):  # a skill's units in its motion's frame (a
                ctx.scene.show_units(unit_geometry(model))  # plane): drawn once placed
            note = f"  \nRetrying with {retry[0]}: {retry[1]}" if retry else ""
            self.view.show_progress(step / model.n_iter,
                                   f"Training {plural(model.n_units, 'unit')}: step {step:,} "
                                   f"of {model.n_iter:,}{note}", model.history_)
            return stop.is_set()

        def retrying(rung: str, why: str) -> None:
            retry[:] = [rung, why]

        try:
            model = self._fit(demos, labels, grouping.groups(demos), setup, progress,
                              retrying)
        except ValueError as exc:
            ctx.notify(client, "Training failed", str(exc), error=True)
            self.view.show_progress(0.0, f"Training failed: {exc}", np.zeros((0, 2)))
            return
        finally:
            self.view.show_training(False)
        seconds = time.perf_counter() - started
        self.playback.discard()
        with ctx.lock:
            self._set_learned(model, model.paths, list(model.metadata.demonstrations))
        estimator = model.estimator
        verb = "Stopped" if estimator.n_iter_ < estimator.n_iter else "Trained"
        self.view.show_progress(1.0, f"{verb} after {plural(estimator.n_iter_, 'step')} in "
                                    f"{seconds:.1f} s · {model_summary(model)}  \n"
                                    f"{verification_status(model)}", estimator.history_)
        self.view.show_report(verification_detail(model))

    @staticmethod
    def _fit(demos: list[Demonstration], labels: list[str], groups: list[list[int]] | None,
             setup: TrainingSetup, progress, retrying) -> SequenceModel:
        """Train and verify the motions of ``demos`` (``groups``: as the user grouped them;
        None: automatically), named in the report by their panel ``labels``."""
        model = fit_motions([d.X for d in demos], [d.t for d in demos], labels, groups,
                            setup.settings, callback=progress, on_retry=retrying,
                            **setup.params)
        # the model names each learned path's demonstration by its key, as the studio's
        # models always have (an uploaded model finds its demonstrations by them)
        key_of = dict(zip(labels, (d.key for d in demos), strict=True))
        return model.with_metadata(demonstrations=[key_of[label] for label in
                                                   model.metadata.demonstrations])

    @holding_lock
    def _set_learned(self, model: SequenceModel, paths: list[np.ndarray], keys: list[str]) -> None:
        """Make ``model`` the learned one with its ``paths`` (named by ``keys``, or unnamed
        when empty) and save it."""
        self.ctx.state.set_learned(Learned(model, paths, keys))
        self.relocation.model_changed()
        self.replay.model_changed()
        self.ctx.saving(self.ctx.session.save_model, model)
        self.demos.changed()
        self.ctx.scene.show_units(model_geometry(model))
