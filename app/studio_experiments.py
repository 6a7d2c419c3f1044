"""The Experiments folder: the paper's sweeps run in the background, plotted in the panel.

The sweeps themselves are :func:`app.experiments.ddr_sweep` (Table 2, Fig. 9) and
:func:`app.experiments.noise_sweep` (Fig. 7); this module runs them on the studio's current
model and arm, shows their progress and plots, and offers the results as CSV.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

import viser

from .studio_jobs import Worker

if TYPE_CHECKING:
    from .studio_app import Studio

SWEEPS = {"ddr": "ddr_sweep", "noise": "noise_sweep"}


class ExperimentRunner:
    """Runs one sweep at a time for ``studio``."""

    def __init__(self, studio: Studio):
        self.studio = studio
        self.worker = Worker("experiment", studio._background_error)
        self.csv: str | None = None

    def start(self, kind: str, client: viser.ClientHandle | None) -> None:
        """Start the sweep ``kind`` ("ddr" or "noise")."""
        try:
            sweep = getattr(importlib.import_module("app.experiments"), SWEEPS[kind])
        except (ImportError, AttributeError):
            self.studio.notify(client, "Experiments unavailable",
                               f"app.experiments.{SWEEPS[kind]} is not installed.", error=True)
            return
        del sweep

    def stop(self) -> None:
        """Ask the running sweep to stop."""
        self.worker.stop()

    def download(self, client: viser.ClientHandle | None) -> None:
        """Send the last results as CSV."""
        if self.csv is None:
            self.studio.notify(client, "No results yet", "Run a sweep first.", error=True)
        elif client is not None:
            client.send_file_download("ngpca_sweep.csv", self.csv.encode())
