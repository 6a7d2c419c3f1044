"""The paper's experiments: far starts (Table 2, Fig. 9), feedback noise (Fig. 7) and the
learned kinematics (the abstract, Hoffmann 2003).

Importable (the browser app's Experiments panel calls :func:`ddr_sweep` and
:func:`noise_sweep`) and from the command line, ``ngpca-studio experiment
ddr|noise|kinematics`` or ``python -m app.experiments.sweeps ddr|noise|kinematics``, which call
:func:`run_experiment`.

Where the arm is measured. Eq. 18 perturbs the *feedback* ``theta``: the arm itself goes to
``theta_hat``, i.e. to the commanded target (within the IK tolerance); only what the pattern
constructor reads back (eq. 13) is off. The arm's trajectory is therefore the start point
followed by the targets the model commanded, and the steps to reach the path (eq. 19) and the
arm's distance to it are measured on that trajectory; the measured (fed-back) positions are
reported beside it in the noise sweep. On the measured positions, a 1 mm threshold (E_th)
would count the luck of a noise draw landing in a 1 mm tube, not the model's convergence.
"""

from __future__ import annotations

import csv
import io
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter, ScalarFormatter

from app.arm.kinematics import Arm
from app.arm.learned_kinematics import (
    KINEMATICS_DEFAULTS,
    KINEMATICS_SAMPLES,
    fit_kinematics,
    kinematics_errors,
    kinematics_patterns,
)
from app.arm.plant import ReachAwarePlant
from app.arm.spec import ArmSpec
from app.arm.workspace import place_path, sample_placement
from app.experiments.progress import Progress, stderr_progress
from app.resources import is_sample, sample_path
from ngpca.io import atomic_write_bytes, check_output, load_demo
from ngpca.preprocess import extent
from ngpca.sequence import (
    E_TH,
    SUPPORT,
    Rollout,
    SequenceModel,
    coverage,
    distance_to_path,
    fit_sequence,
    learned_paths,
    rollout,
    start_at_ddr,
    steps_to_reach,
)

#: Radius, as a fraction of the path's maximum dimension (eq. 20), within which the
#: reproduction must pass a point of the path for the point to count as covered.
COVERAGE_RADIUS = 0.05
EXPERIMENTS = ("ddr", "noise", "kinematics")


# -- the sweeps -------------------------------------------------------------------------
class _CountingPlant(ReachAwarePlant):
    """A :class:`ReachAwarePlant` that counts the steps it spent out of the arm's reach."""

    def __init__(self, arm: Arm):
        super().__init__(arm)
        self.steps_outside = 0

    def __call__(self, target, noise: float = 0.0, rng=None) -> np.ndarray:
        measured = super().__call__(target, noise, rng)
        self.steps_outside += self.outside_reach
        return measured


def arm_trajectory(x0, result: Rollout) -> np.ndarray:
    """Where the arm actually was: ``x0`` then the commanded targets, shape (n_steps + 1, D)."""
    return np.vstack([np.asarray(x0, dtype=float), result.targets])


def unit_directions(n: int, dim: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` directions uniform on the unit sphere in ``dim`` dimensions, shape (n, dim)."""
    v = rng.standard_normal((n, dim))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def ddr_sweep(model: SequenceModel, path, ratios: Sequence[float] = (2, 10, 100, 1000),
              n_directions: int = 8, noise: float = 0.1, arm: Arm | None = None, seed: int = 0,
              n_steps: int = 300, progress: Progress | None = None,
              support: float | None = SUPPORT) -> list[dict]:
    """Table 2 / Fig. 9: steps to reach the path from far starts, noiseless and noisy.

    For every ratio, ``n_directions`` start points at that DDR (eq. 20) in random directions
    (the same for every ratio, fixed by ``seed``) are reproduced forward for ``n_steps``
    steps, without feedback noise (the paper's ``n``) and with ``e = noise`` (``n10``,
    eq. 18). A start reaches the path when the arm comes within E_th of it (eq. 19). With
    the reproduction's ``support`` (the default) a far start comes straight back, in a step
    or two from any DDR; ``support=None`` is the paper's completion everywhere, whose steps
    grow with the distance as Table 2's.

    Parameters
    ----------
    model : SequenceModel
        A sequence model (:func:`ngpca.sequence.fit_sequence`).
    path : array-like, shape (N, D)
        The learned path (:func:`ngpca.preprocess.prepare` of the demonstration).
    ratios : sequence of float
        DDR values.
    n_directions : int
    noise : float
        ``e`` of eq. 18 for the noisy runs.
    arm : Arm, optional
        Reproduce through :class:`app.arm.plant.ReachAwarePlant` (open loop while out of reach,
        eq. 18 on the joints inside it); default the identity plant.
    seed : int
    n_steps : int
    progress : callable, optional
        ``progress(done, total)`` after every reproduction.
    support : float or None
        :class:`~ngpca.sequence.Reproducer`'s.

    Returns
    -------
    list of dict
        One row per (ratio, noise): ``ddr``, ``noise``, ``steps_mean`` (over the starts that
        reached; NaN if none), ``steps_min``, ``steps_max``, ``reached`` (fraction of starts),
        ``n_starts``, ``outside_reach_mean`` (steps the target was out of the arm's reach,
        0 without an arm).
    """
    path = np.asarray(path, dtype=float)
    directions = unit_directions(n_directions, path.shape[1], np.random.default_rng([seed, 0]))
    levels = (0.0, float(noise))
    total, done, rows = len(ratios) * len(levels) * n_directions, 0, []
    for i, ratio in enumerate(ratios):
        for k, e in enumerate(levels):
            steps, outside = [], []
            for j, direction in enumerate(directions):
                x0 = start_at_ddr(path, ratio, direction)
                plant = None if arm is None else _CountingPlant(arm)
                result = rollout(model, x0, n_steps, plant=plant, noise=e,
                                 rng=np.random.default_rng([seed, 1, i, k, j]),
                                 support=support)
                steps.append(steps_to_reach(arm_trajectory(x0, result), path))
                outside.append(0 if plant is None else plant.steps_outside)
                done += 1
                if progress is not None:
                    progress(done, total)
            rows.append({"ddr": float(ratio), "noise": e, **_steps_summary(steps),
                         "outside_reach_mean": float(np.mean(outside))})
    return rows


def _steps_summary(steps: list[int | None]) -> dict:
    """Mean, min, max of the reached starts' steps, the fraction reached and the count."""
    reached = np.array([s for s in steps if s is not None], dtype=float)
    if len(reached) == 0:
        reached = np.array([np.nan])
    return {"steps_mean": float(np.mean(reached)), "steps_min": float(np.min(reached)),
            "steps_max": float(np.max(reached)),
            "reached": sum(s is not None for s in steps) / len(steps), "n_starts": len(steps)}


def noise_sweep(model: SequenceModel, path, levels: Sequence[float] = (0.0, 0.05, 0.1, 0.15),
                arm: Arm | None = None, seed: int = 0, n_steps: int = 400,
                progress: Progress | None = None) -> list[dict]:
    """Fig. 7: reproduction under feedback noise, forward (eq. 16-17) and reversed (eq. 21).

    Every reproduction starts at the path's first point and runs ``n_steps`` steps with
    feedback error ``e`` (eq. 18).

    Parameters
    ----------
    model : SequenceModel
    path : array-like, shape (N, D)
        The learned path.
    levels : sequence of float
        Values of ``e``.
    arm : Arm, optional
        Reproduce through :class:`app.arm.plant.ReachAwarePlant` (eq. 18 on the joints); default
        the identity plant (eq. 18 on the position).
    seed : int
    n_steps : int
    progress : callable, optional
        ``progress(done, total)`` after every reproduction.

    Returns
    -------
    list of dict
        One row per (level, direction): ``noise``, ``direction`` ("forward" or "reverse"),
        ``mean_dist_m`` and ``max_dist_m`` (the arm's distance to the path), the same of the
        measured positions (``mean_measured_m``, ``max_measured_m``), and ``coverage``: the
        fraction of the path passed within :data:`COVERAGE_RADIUS` of its size by the second
        half of the arm's trajectory (near 1: it kept going round).
    """
    path = np.asarray(path, dtype=float)
    radius = COVERAGE_RADIUS * extent(path)
    total, done, rows = 2 * len(levels), 0, []
    for i, e in enumerate(levels):
        for k, direction in enumerate(("forward", "reverse")):
            result = rollout(model, path[0], n_steps, reverse=direction == "reverse",
                             plant=None if arm is None else ReachAwarePlant(arm),
                             noise=float(e),
                             rng=np.random.default_rng([seed, 2, i, k]))
            traj = arm_trajectory(path[0], result)
            dist = distance_to_path(traj, path)
            measured = distance_to_path(result.positions, path)
            rows.append({"noise": float(e), "direction": direction,
                         "mean_dist_m": float(dist.mean()), "max_dist_m": float(dist.max()),
                         "mean_measured_m": float(measured.mean()),
                         "max_measured_m": float(measured.max()),
                         "coverage": coverage(traj[len(traj) // 2:], path, radius)})
            done += 1
            if progress is not None:
                progress(done, total)
    return rows


def kinematics_sweep(arm: Arm, unit_counts: Sequence[int] = (10, 40, 160),
                     n_samples: int = KINEMATICS_SAMPLES, n_test: int = 2000,
                     n_iter: int = KINEMATICS_DEFAULTS["n_iter"], seed: int = 0,
                     progress: Progress | None = None) -> list[dict]:
    """Learned forward and inverse kinematics errors against the number of units.

    For each unit count, :func:`app.arm.learned_kinematics.fit_kinematics` learns ``(theta, x)``
    from ``n_samples`` configurations; the errors are measured on ``n_test`` held-out ones
    (:func:`app.arm.learned_kinematics.kinematics_errors`).

    Parameters
    ----------
    arm : Arm
    unit_counts : sequence of int
    n_samples, n_test, n_iter : int
        Training patterns, test configurations, NGPCA training steps.
    seed : int
    progress : callable, optional
        ``progress(done, total)`` in training steps, over all unit counts.

    Returns
    -------
    list of dict
        One row per unit count: ``n_units``, ``fk_mean_m``, ``fk_p95_m``, ``ik_mean_m``,
        ``ik_p95_m`` (metres; p95 the 95th percentile).
    """
    q_test = kinematics_patterns(arm, n_test, np.random.default_rng([seed, 3]))[:, :arm.n_joints]
    total, rows = n_iter * len(unit_counts), []
    for i, m in enumerate(unit_counts):
        def callback(step, _model, base=i * n_iter):
            if progress is not None:
                progress(base + step, total)

        learned = fit_kinematics(arm, n_units=m, n_samples=n_samples, seed=seed, n_iter=n_iter,
                                 callback=callback, callback_every=max(n_iter // 20, 1))
        fk, ik = kinematics_errors(learned, arm, q_test)
        rows.append({"n_units": int(m), "fk_mean_m": float(fk.mean()),
                     "fk_p95_m": float(np.percentile(fk, 95)), "ik_mean_m": float(ik.mean()),
                     "ik_p95_m": float(np.percentile(ik, 95))})
    return rows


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


# -- running ----------------------------------------------------------------------------
def rows_to_csv(rows: list[dict]) -> bytes:
    """Rows of equal keys as CSV bytes with a header."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buffer.getvalue().encode()


#: Sweep settings of ``run_experiment(..., quick=True)``: small, but end to end (the full
#: runs use the sweeps' defaults).
QUICK = {"ddr": {"ratios": (2, 100), "n_directions": 2, "n_steps": 60},
         "noise": {"levels": (0.0, 0.1), "n_steps": 80},
         "kinematics": {"unit_counts": (5, 20), "n_samples": 2000, "n_test": 200,
                        "n_iter": 4000}}


def run_experiment(name: str, demo: Path | None, seed: int, out: Path, quick: bool = False,
                   arm: ArmSpec | None = None, support: float | None = SUPPORT) -> list[Path]:
    """Run one of the paper's experiments, print its table and write ``<name>.csv/.png``.

    ``ddr`` and ``noise`` learn ``demo`` with :func:`ngpca.sequence.fit_sequence`'s defaults
    and reproduce through the arm (:class:`app.arm.plant.ReachAwarePlant`); ``kinematics``
    learns the arm itself. Everything random follows ``seed``. A shipped sample
    (the square if ``demo`` is None) is placed in the arm's workspace first
    (:func:`app.arm.workspace.sample_placement`).

    Parameters
    ----------
    name : {"ddr", "noise", "kinematics"}
    demo : Path or None
        Demonstration CSV (``t,x,y,z``), the square sample if None; unused by ``kinematics``.
    seed : int
    out : Path
        Output folder (created).
    quick : bool
        A small setting (few directions, steps, units) that still runs end to end.
    arm : ArmSpec, optional
        The robot; default the MiniARM.
    support : float or None
        The reproduction's support in ``ddr`` (:func:`ddr_sweep`; None: the paper's
        completion everywhere, Table 2's steps).

    Returns
    -------
    list of Path
        The CSV and the PNG written.
    """
    if name not in EXPERIMENTS:
        raise ValueError(f"unknown experiment {name!r}; expected one of {', '.join(EXPERIMENTS)}")
    settings = QUICK[name] if quick else {}
    out = Path(out)
    written = [out / f"{name}.csv", out / f"{name}.png"]
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out} is a file; the results go into a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"cannot create the results directory {out}: {exc.strerror}") from None
    for path in written:  # before the sweep's minutes, not after
        check_output(path, inputs=[] if demo is None else [demo])
    start = time.perf_counter()
    arm = (arm or ArmSpec()).load()
    progress = stderr_progress(name)
    if name == "kinematics":
        rows = kinematics_sweep(arm, seed=seed, progress=progress, **settings)
        table, png = kinematics_table(rows), kinematics_figure(rows)
    else:
        demo = sample_path("square") if demo is None else Path(demo)
        _, X = load_demo(demo)
        if is_sample(demo):
            X = place_path(X, sample_placement(arm))
        model = fit_sequence(X, seed=seed)
        path = learned_paths(model, [X])[0]
        sweep, tabulate, draw = {"ddr": (ddr_sweep, ddr_table, ddr_figure),
                                 "noise": (noise_sweep, noise_table, noise_figure)}[name]
        if name == "ddr":
            settings = {**settings, "support": support}
        rows = sweep(model, path, arm=arm, seed=seed, progress=progress, **settings)
        table, png = tabulate(rows), draw(rows)
    print(table)
    atomic_write_bytes(written[0], rows_to_csv(rows))
    atomic_write_bytes(written[1], png)
    print(f"{name}: {time.perf_counter() - start:.1f} s", file=sys.stderr)
    return written

