"""The Experiments folder: the paper's sweeps run in the background, plotted in the panel.

The sweeps themselves are :func:`app.experiments.sweeps.ddr_sweep` (Table 2, Fig. 9) and
:func:`app.experiments.sweeps.noise_sweep` (Fig. 7), their tables and CSV
:mod:`app.experiments.reports`; this module runs them through the arm on the studio's current
model and learned path, shows their progress, table and plot, and keeps the results for
download as CSV.
"""

from __future__ import annotations

import threading

import numpy as np
import viser

from app.experiments import reports, sweeps
from app.studio.actions.playback import Playback
from app.studio.context import StudioContext
from app.studio.jobs import Worker
from app.studio.views import ExperimentsView
from ngpca.sequence import SequenceModel

LABELS = {"ddr": "DDR sweep", "noise": "Noise sweep"}


class _Stopped(Exception):
    """Raised from a sweep's progress callback to end it early."""


class Experiments:
    """Runs one sweep at a time on the current model and keeps the last results.

    Parameters
    ----------
    ctx : StudioContext
    view : ExperimentsView
        Where it draws: the Experiments folder's progress, status and plot.
    playback : Playback
        Gives the reference path and the far starts' support, as the Reproduce folder plays.

    Attributes
    ----------
    csv : bytes or None
        The last finished sweep's rows as CSV.
    kind : str or None
        Which sweep they came from ("ddr" or "noise").
    """

    def __init__(self, ctx: StudioContext, view: ExperimentsView, playback: Playback):
        self.ctx = ctx
        self.view = view
        self.playback = playback
        self._worker = Worker("experiment", ctx.background_error)
        self.csv: bytes | None = None
        self.kind: str | None = None

    def start(self, kind: str, client: viser.ClientHandle | None = None) -> None:
        """Start the sweep ``kind`` ("ddr" or "noise") on the current model."""
        if kind not in LABELS:
            raise ValueError(f"unknown sweep {kind!r}; expected one of {list(LABELS)}")
        ctx = self.ctx
        with ctx.lock:
            learned = ctx.state.learned
            if learned is None:
                ctx.notify(client, "No model yet", "Train a model first.", error=True)
                return
            model, path = learned.model, self.playback.reference_path()
        if not self._worker.start(lambda stop: self._run(kind, model, path, stop, client)):
            ctx.notify(client, "A sweep is running", "Wait for it or press Stop sweep.")
            return
        self.view.show_experiment(True, 0.0, f"{LABELS[kind]}: starting…")

    @property
    def running(self) -> bool:
        """Whether a sweep is running."""
        return self._worker.running

    def _run(self, kind: str, model: SequenceModel, path: np.ndarray, stop: threading.Event,
             client: viser.ClientHandle | None) -> None:
        def progress(done: int, total: int) -> None:
            if stop.is_set():
                raise _Stopped
            self.view.show_experiment(True, done / total,
                                      f"{LABELS[kind]}: {done} of {total} reproductions")

        sweep = sweeps.ddr_sweep if kind == "ddr" else sweeps.noise_sweep
        # far starts as the Playback folder plays them
        options = {"support": self.playback.support} if kind == "ddr" else {}
        try:
            rows = sweep(model, path, arm=self.ctx.arm, progress=progress, **options)
        except _Stopped:
            self.view.show_experiment(False, 0.0, f"{LABELS[kind]} stopped.")
            return
        except ValueError as exc:
            self.view.show_experiment(False, 0.0, f"{LABELS[kind]} failed: {exc}")
            self.ctx.notify(client, f"{LABELS[kind]} failed", str(exc), error=True)
            return
        self.csv, self.kind = reports.rows_to_csv(rows), kind
        table = reports.ddr_table(rows) if kind == "ddr" else \
            reports.noise_table(rows, compact=True)
        self.view.show_experiment(False, 1.0, table)
        if kind == "ddr":
            self._plot_ddr(rows)
        else:
            self._plot_noise(rows)

    def _plot_ddr(self, rows: list[dict]) -> None:
        """Steps to reach the path against DDR, one line per noise level (Fig. 9)."""
        ratios = sorted({r["ddr"] for r in rows})
        series = {}
        for e in sorted({r["noise"] for r in rows}):
            by_ddr = {r["ddr"]: r["steps_mean"] for r in rows if r["noise"] == e}
            series["n" if e == 0 else f"n{round(100 * e)}"] = [by_ddr[x] for x in ratios]
        self.view.show_experiment_plot("Steps to reach the path (Table 2)",
                                           np.array(ratios), series, "DDR", log_x=True)

    def _plot_noise(self, rows: list[dict]) -> None:
        """The arm's mean distance to the path against ``e``, forward and reverse (Fig. 7)."""
        levels = sorted({r["noise"] for r in rows})
        series = {}
        for direction in ("forward", "reverse"):
            by_e = {r["noise"]: r["mean_dist_m"] for r in rows if r["direction"] == direction}
            series[f"{direction} (mm)"] = [1000.0 * by_e[e] for e in levels]
        self.view.show_experiment_plot("Mean distance to the path (Fig. 7)",
                                           np.array(levels), series, "e", log_x=False)

    def stop(self) -> None:
        """Ask the running sweep to stop (at its next reproduction)."""
        self._worker.stop()

    def download(self, client: viser.ClientHandle | None = None) -> None:
        """Send the last results as CSV to the tab that asked."""
        if self.csv is None:
            self.ctx.notify(client, "No results yet", "Run a sweep first.", error=True)
        else:
            self.ctx.send_file(client, f"ngpca_{self.kind}_sweep.csv", self.csv)
