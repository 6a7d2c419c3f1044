"""The Experiments folder: the paper's sweeps on the current model, their table and plot."""

from __future__ import annotations

import numpy as np
import viser
import viser.uplot as uplot

from app.studio.actions import Experiments
from app.studio.panels.placeholders import EMPTY_PLOT

PLOT_COLORS = ("#1e6ee6", "#e6501e", "#14aa46", "#a03cc8")


class ExperimentsPanel:
    """The Experiments folder's widgets; :meth:`connect` forwards them to the sweeps
    (:class:`~app.studio.views.ExperimentsView` is its display side).

    Parameters
    ----------
    server : viser.ViserServer
        The folder is added to ``server.gui`` where the panel stands, folded.
    """

    def __init__(self, server: viser.ViserServer):
        self.server = server
        gui = server.gui
        self.folder = gui.add_folder("Experiments", expand_by_default=False)
        with self.folder:
            gui.add_markdown("Sweeps of the paper's section 5 on the current model, through "
                             "the arm.")
            self.ddr_sweep = gui.add_button("DDR sweep (Table 2)", icon=viser.Icon.CHART_DOTS)
            self.noise_sweep = gui.add_button("Noise sweep (Fig. 7)",
                                              icon=viser.Icon.CHART_LINE)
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

    def connect(self, experiments: Experiments) -> None:
        """Wire the folder's buttons to ``experiments``."""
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
        self.experiment_plot.remove()
        with self.folder:
            self.experiment_plot = self.server.gui.add_uplot(
                data=(np.asarray(x, float), *(np.asarray(v, float) for v in series.values())),
                series=(uplot.Series(label=x_label),
                        *(uplot.Series(label=name, stroke=PLOT_COLORS[i % len(PLOT_COLORS)],
                                       width=2)
                          for i, name in enumerate(series))),
                title=title, scales={"x": {"time": False, "distr": 3 if log_x else 1}},
                aspect=1.6, order=self.experiment_status.order + 0.5)
