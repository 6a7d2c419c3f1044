"""The experiments' results as the paper shows them: tables (markdown), figures (PNG) and
CSV, from the rows the sweeps return (:mod:`app.experiments.sweeps`)."""

from __future__ import annotations

import csv
import io

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter, ScalarFormatter

from ngpca.sequence import E_TH


# -- tables -----------------------------------------------------------------------------
def ddr_table(rows: list[dict]) -> str:
    """Table 2 as markdown: DDR columns, rows ``n`` (noiseless) and ``n_e`` (noisy)."""
    ratios = sorted({r["ddr"] for r in rows})
    lines = ["| DDR | " + " | ".join(f"{x:g}" for x in ratios) + " |",
             "|:---:|" + ":---:|" * len(ratios)]
    for e in sorted({r["noise"] for r in rows}):
        cells = {r["ddr"]: r for r in rows if r["noise"] == e}
        label = "n" if e == 0 else f"n{round(100 * e)}"
        lines.append(f"| {label} | " + " | ".join(_steps_cell(cells[x]) for x in ratios) + " |")
    return "\n".join(lines)


def _steps_cell(row: dict) -> str:
    """Mean steps, with the fraction reached when some starts did not reach."""
    if row["reached"] == 0:
        return "-"
    text = f"{row['steps_mean']:.1f}"
    return text if row["reached"] == 1 else f"{text} ({100 * row['reached']:.0f} %)"


def noise_table(rows: list[dict], compact: bool = False) -> str:
    """Fig. 7 as markdown: distances in mm and coverage per noise level and direction.

    ``compact`` keeps only where the arm went (not the noisy feedback), with one-word
    headers and the unit in a caption, for a narrow panel.
    """
    if compact:
        lines = ["Distances of the arm to the path, mm:", "",
                 "| e | sense | mean | max | coverage |", "|:---:|:---:|---:|---:|---:|"]
        lines += [f"| {r['noise']:g} | {r['direction'][:3]}. | {1e3 * r['mean_dist_m']:.2f} | "
                  f"{1e3 * r['max_dist_m']:.2f} | {r['coverage']:.0%} |" for r in rows]
        return "\n".join(lines)
    lines = ["| e | direction | arm mean (mm) | arm max (mm) | measured mean (mm) | "
             "measured max (mm) | coverage |", "|:---:|:---|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['noise']:g} | {r['direction']} | {1e3 * r['mean_dist_m']:.2f} | "
                     f"{1e3 * r['max_dist_m']:.2f} | {1e3 * r['mean_measured_m']:.2f} | "
                     f"{1e3 * r['max_measured_m']:.2f} | {r['coverage']:.2f} |")
    return "\n".join(lines)


def kinematics_table(rows: list[dict]) -> str:
    """Learned kinematics errors as markdown, millimetres."""
    lines = ["| units | FK mean (mm) | FK p95 (mm) | IK mean (mm) | IK p95 (mm) |",
             "|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['n_units']} | {1e3 * r['fk_mean_m']:.2f} | {1e3 * r['fk_p95_m']:.2f}"
                     f" | {1e3 * r['ik_mean_m']:.2f} | {1e3 * r['ik_p95_m']:.2f} |")
    return "\n".join(lines)


# -- figures ----------------------------------------------------------------------------
def _figure() -> tuple[Figure, Axes]:
    """A 6 x 4 inch figure drawn by Agg (no pyplot, no display) and its axes."""
    fig = Figure(figsize=(6.0, 4.0), dpi=100)
    FigureCanvasAgg(fig)
    return fig, fig.add_subplot()


def _png(fig: Figure) -> bytes:
    """The figure as PNG bytes."""
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    return buffer.getvalue()


def ddr_figure(rows: list[dict]) -> bytes:
    """Fig. 9 (right): steps to reach the path against DDR on a log axis, PNG bytes."""
    fig, ax = _figure()
    for e in sorted({r["noise"] for r in rows}):
        sel = sorted((r for r in rows if r["noise"] == e), key=lambda r: r["ddr"])
        x = [r["ddr"] for r in sel]
        y = np.array([r["steps_mean"] for r in sel])
        spread = np.abs(np.array([[r["steps_min"], r["steps_max"]] for r in sel]).T - y)
        label = "n (noiseless)" if e == 0 else f"n{round(100 * e)} (e = {e:g})"
        ax.errorbar(x, y, yerr=spread, marker="o", capsize=3, label=label)
    ax.set_xscale("log")
    ax.set_xlabel("DDR (eq. 20)")
    ax.set_ylabel(f"steps to reach the path (E < {1e3 * E_TH:g} mm)")
    ax.set_title("Far starts (Table 2, Fig. 9): mean, min-max over directions")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    return _png(fig)


def noise_figure(rows: list[dict]) -> bytes:
    """Fig. 7 summary: distance to the path against ``e``, forward and reverse, PNG bytes."""
    fig, ax = _figure()
    for direction, colour in (("forward", "C0"), ("reverse", "C1")):
        sel = [r for r in rows if r["direction"] == direction]
        e = [r["noise"] for r in sel]
        ax.plot(e, [1e3 * r["mean_dist_m"] for r in sel], "o-", color=colour,
                label=f"{direction}: arm, mean")
        ax.plot(e, [1e3 * r["max_dist_m"] for r in sel], "^:", color=colour,
                label=f"{direction}: arm, max")
        ax.plot(e, [1e3 * r["mean_measured_m"] for r in sel], "s--", color=colour,
                label=f"{direction}: measured, mean")
    ax.set_xlabel("feedback error e (eq. 18)")
    ax.set_ylabel("distance to the learned path (mm)")
    ax.set_title("Feedback noise (Fig. 7)")
    ax.legend(fontsize="small")
    ax.grid(True, alpha=0.3)
    return _png(fig)


def kinematics_figure(rows: list[dict]) -> bytes:
    """Learned FK and IK errors against the number of units (log-log), PNG bytes."""
    fig, ax = _figure()
    m = [r["n_units"] for r in rows]
    for key, style, label in (("fk_mean_m", "o-", "FK mean"), ("fk_p95_m", "o:", "FK p95"),
                              ("ik_mean_m", "s-", "IK mean"), ("ik_p95_m", "s:", "IK p95")):
        ax.plot(m, [1e3 * r[key] for r in rows], style, label=label)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xticks(m, [str(n) for n in m])
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.yaxis.set_major_formatter(ScalarFormatter())
    ax.yaxis.set_minor_formatter(ScalarFormatter())
    ax.set_xlabel("NGPCA units")
    ax.set_ylabel("position error (mm)")
    ax.set_title("Learned kinematics, held-out configurations")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    return _png(fig)


# -- CSV --------------------------------------------------------------------------------
def rows_to_csv(rows: list[dict]) -> bytes:
    """Rows of equal keys as CSV bytes with a header."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buffer.getvalue().encode()
