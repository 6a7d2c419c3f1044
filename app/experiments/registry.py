"""The paper's experiments by name: what each sweeps, tabulates and draws.

``ngpca-studio experiment ddr|noise|kinematics`` runs :func:`run_experiment`, which looks the
name up in :data:`EXPERIMENTS`: far starts (Table 2, Fig. 9), feedback noise (Fig. 7) and the
learned kinematics (the abstract, Hoffmann 2003). An experiment is one :class:`Experiment`
record; a new one is one more entry.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from app.arm.kinematics import Arm
from app.arm.spec import ArmSpec
from app.arm.workspace import place_path, sample_placement
from app.experiments import reports, sweeps
from app.experiments.progress import Progress, stderr_progress
from app.resources import is_sample, sample_path
from ngpca.files import atomic_write_bytes, check_output
from ngpca.io import load_demo
from ngpca.sequence import SUPPORT, fit_sequence, learned_paths


@dataclass(frozen=True)
class Run:
    """What an experiment is run on: the arm, the demonstration (None: the square sample),
    the seed, the reproduction's support and the progress display."""

    arm: Arm
    demo: Path | None
    seed: int
    support: float | None
    progress: Progress


@dataclass(frozen=True)
class Experiment:
    """One named experiment.

    Attributes
    ----------
    sweep : callable
        ``sweep(run, **settings) -> rows`` (one dict per configuration).
    table, figure : callable
        ``rows -> str`` (markdown) and ``rows -> bytes`` (PNG): :mod:`app.experiments.reports`.
    quick : dict
        Sweep settings of a quick run: small, but end to end (a full run uses the sweep's
        defaults).
    """

    sweep: Callable[..., list[dict]]
    table: Callable[[list[dict]], str]
    figure: Callable[[list[dict]], bytes]
    quick: dict = field(default_factory=dict)


def demonstration(run: Run):
    """The sequence model of ``run``'s demonstration (learned with
    :func:`ngpca.sequence.fit_sequence`'s defaults, a shipped sample placed in the arm's
    workspace first) and its learned path."""
    demo = sample_path("square") if run.demo is None else Path(run.demo)
    _, X = load_demo(demo)
    if is_sample(demo):
        X = place_path(X, sample_placement(run.arm))
    model = fit_sequence(X, seed=run.seed)
    return model, learned_paths(model, [X])[0]


def _ddr(run: Run, **settings) -> list[dict]:
    model, path = demonstration(run)
    return sweeps.ddr_sweep(model, path, arm=run.arm, seed=run.seed, progress=run.progress,
                            support=run.support, **settings)


def _noise(run: Run, **settings) -> list[dict]:
    model, path = demonstration(run)
    return sweeps.noise_sweep(model, path, arm=run.arm, seed=run.seed, progress=run.progress,
                              **settings)


def _kinematics(run: Run, **settings) -> list[dict]:
    return sweeps.kinematics_sweep(run.arm, seed=run.seed, progress=run.progress, **settings)


#: Every experiment by the name the CLI knows it by.
EXPERIMENTS: dict[str, Experiment] = {
    "ddr": Experiment(_ddr, reports.ddr_table, reports.ddr_figure,
                      {"ratios": (2, 100), "n_directions": 2, "n_steps": 60}),
    "noise": Experiment(_noise, reports.noise_table, reports.noise_figure,
                        {"levels": (0.0, 0.1), "n_steps": 80}),
    "kinematics": Experiment(_kinematics, reports.kinematics_table, reports.kinematics_figure,
                             {"unit_counts": (5, 20), "n_samples": 2000, "n_test": 200,
                              "n_iter": 4000}),
}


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
    name : str
        A key of :data:`EXPERIMENTS`: ``ddr``, ``noise`` or ``kinematics``.
    demo : Path or None
        Demonstration CSV (``t,x,y,z``), the square sample if None; unused by ``kinematics``.
    seed : int
    out : Path
        Output folder (created).
    quick : bool
        The experiment's quick settings (few directions, steps, units), end to end.
    arm : ArmSpec, optional
        The robot; default the MiniARM.
    support : float or None
        The reproduction's support in ``ddr`` (:func:`~app.experiments.sweeps.ddr_sweep`;
        None: the paper's completion everywhere, Table 2's steps).

    Returns
    -------
    list of Path
        The CSV and the PNG written.
    """
    if name not in EXPERIMENTS:
        raise ValueError(f"unknown experiment {name!r}; expected one of {', '.join(EXPERIMENTS)}")
    experiment = EXPERIMENTS[name]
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
    run = Run((arm or ArmSpec()).load(), demo, seed, support, stderr_progress(name))
    rows = experiment.sweep(run, **(experiment.quick if quick else {}))
    print(experiment.table(rows))
    atomic_write_bytes(written[0], reports.rows_to_csv(rows))
    atomic_write_bytes(written[1], experiment.figure(rows))
    print(f"{name}: {time.perf_counter() - start:.1f} s", file=sys.stderr)
    return written
