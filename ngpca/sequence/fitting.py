"""Learning a motion from one demonstration or several: settings, patterns and the fit.

Several demonstrations are prepared with one common spacing (near each one's own, so every
pattern's step is the same length: :func:`timed_paths`) and turned into windows each on its
own (no window spans two demonstrations: eq. 12 per path). Each path's units are trained on
its own windows, as many as it would get alone, and merged into one model
(:mod:`~ngpca.sequence.per_path`). The start point of a reproduction then decides which
learned path it falls into (the paper's Fig. 6).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from .._validation import as_patterns, non_negative_float, positive_int
from ..limits import MAX_SIGMA_FLOOR, MAX_SMOOTHING, MIN_SIGMA_FLOOR
from ..model import NGPCA
from ..preprocess import Preprocessing, noise_spacing, prepare_timed
from .loops import arc_length, first_loop, loop_end, mean_loop, total_turning
from .metadata import SequenceMetadata
from .patterns import SAMPLE_PERIOD, windows
from .per_path import fit_each_path, fit_recorded
from .sequence_model import SequenceModel, as_sequence_model

#: NGPCA parameters of :func:`fit_sequence` unless overridden; chosen by measurement on noisy
#: 10 cm squares, circles and figure eights (see the README's "Choosing the defaults").
#: Training callbacks of an online fit unless ``callback_every`` is given: the progress a
#: caller sees and the snapshots a model carries (:mod:`ngpca.sequence.snapshots`).
CALLBACKS = 100

#: The estimator's settings when neither the caller nor :func:`capacity` chooses them.
SEQUENCE_DEFAULTS = {"n_units": 30, "n_components": 2, "n_iter": 20_000}

#: Prepared points per unit that :func:`capacity` keeps (the defaults' ratio on a square).
POINTS_PER_UNIT = 4.0
#: The most a unit's stretch of the distinct motion turns, radians, that :func:`capacity`
#: keeps: 14 degrees, so about 26 units a full turn (a circle or a square stays at the
#: defaults' 30 units; a trefoil, whose heading turns through 2 full turns in one loop, gets
#: 52-55). Each unit is one local linear model of the windows (eq. 1-7), which bend with the
#: path: by length alone a trefoil got 35 units, and at 4 mm of hand noise its lobes came back
#: up to 4.3 mm inside the planted curve. Measured by ``benchmarks/reproduction.py`` on every
#: class, seeds 41-43, 51-53, 61-63 and 71-73: 527/528 cases the right way within 4 mm of the
#: planted path at 14 degrees against 525/528 at 18 (two trefoils at 4 mm, 4.0-4.3 mm off),
#: 99.4 % of far starts back against 99.5 %. Two rounds ago, with the paper's completion
#: everywhere, 15 degrees lost a quarter of a figure eight's far starts on one seed of 20;
#: the reproduction's support brings far starts straight back.
TURNING_PER_UNIT = np.radians(14.0)

#: An open path (shown once: no loop closes) is smoothed this many times wider than the
#: settings say. A closed motion is shown several times and the model learns the mean of its
#: laps; an open one has a single pass to average the hand's noise over. Measured on 100 arcs
#: and 100 s-curves at 4 mm of hand noise (300 samples each): 12 % lay more than 4 mm from
#: the planted curve somewhere at 4 samples, 2-3 % at 6; trained and judged by
#: ``benchmarks/reproduction.py`` on seeds 61-72, 24/24 went the right way with every far
#: start back, against 22/24.
OPEN_SMOOTHING = 1.5
#: A closed path is smoothed by twicing (:func:`~ngpca.preprocess.smooth_twiced`) this many
#: times wider than the settings say. Its laps average the hand's noise, but not the
#: smoothing's pull into every bend, which all laps share: at 4 samples a trefoil's mean loop
#: lay a mean 0.82 mm from the planted curve at 2 mm of hand noise (10 seeds), and 0.39 mm
#: twiced at 1.4 times (1.4 makes up for twicing's 1.44 times the noise variance; a circle
#: 0.41 and 0.35 mm, the farthest point of a square 2.5 and 2.0 mm). The model follows its
#: mean loop, and from far starts it comes within E_th (1 mm) of the planted curve in fewer
#: steps: judged by ``benchmarks/reproduction.py`` on seeds 41-43, a trefoil at 2 mm needed a
#: median of 38 steps from DDR 1000, and 30 twiced. An open path gained nothing by twicing
#: (100 arcs and s-curves each), and in the judge on seeds 41-63 two of 36 open models lost
#: their end twiced, one plain.
CLOSED_SMOOTHING = 1.4


#: Several demonstrations share the largest of their own spacings, but at most this many
#: times the smallest (:func:`timed_paths`). A path resampled finer than its own spacing
#: learns its noise: a 6 cm square at 2 and 4 mm of hand noise (seeds 101-106), trained
#: alone with ``fit_verified`` and judged against the planted square forward and reversed,
#: went the right way 23 times in 24 at its own 2.8-3.2 mm and 19 at an arc's 2.0 mm beside
#: it. Coarser costs little up to here: 6 cm arcs and s-curves (seeds 101-108, 2 and 4 mm)
#: went the right way 62 times in 64 at their own spacing and at 1.45 times it, 48 at twice.
MAX_COARSENING = 1.5


@dataclass(frozen=True)
class SequenceSettings:
    """How a demonstration becomes training patterns and recall floors.

    Parameters
    ----------
    preprocessing : Preprocessing or None
        Smoothing and resampling; ``None`` trains on the raw samples (the paper's path).
    window : int, default=4
        Points per pattern; 2 is the paper's pairs (eq. 12). Four points give the state a
        memory of three, enough to keep a figure eight going the demonstrated way round
        each lobe at its crossing.
    sigma_floor : float, default=0.75
        Floor on every unit's minor standard deviation, as a multiple of the resampled
        spacing (0: only the numerical floor). On a clean path the residual variance
        collapses, units become thin lines and recall slides off their ends; a floor near
        the spacing keeps every unit attracting while the step ``x_{i+1} - x_i`` stays large
        enough that the completion has no fixed point inside a unit. Measured with the
        other defaults (``benchmarks/reproduction.py``): at 0.4 some far starts no longer
        come back, at 1.4 the reproduction starts losing its way at corners and the figure
        eight's crossing. At 4 mm of hand noise 0.75 follows the planted path closer than
        0.6 (every class, seeds 51-53 and 61-63: farthest a mean 2.28 and 2.50 mm from it
        against 2.52 and 2.80 mm); at 2 mm both 1.3 mm. 0.6 was the default while far
        starts came back with the paper's completion everywhere, where it gave Table 2-like
        step counts; the reproduction's support made those a step or two at any floor.
    """

    preprocessing: Preprocessing | None = Preprocessing()
    window: int = 4
    sigma_floor: float = 0.75

    def __post_init__(self):
        positive_int(self.window, "window", minimum=2)
        floor = non_negative_float(self.sigma_floor, "sigma_floor")
        if not (floor == 0 or MIN_SIGMA_FLOOR <= floor <= MAX_SIGMA_FLOOR):
            raise ValueError(f"sigma_floor must be 0 (none) or lie in {MIN_SIGMA_FLOOR:g} .. "
                             f"{MAX_SIGMA_FLOOR:g} resampled spacings; got {floor:.3g}")
        if self.preprocessing is not None and not isinstance(self.preprocessing, Preprocessing):
            raise ValueError(f"preprocessing must be a Preprocessing or None; got "
                             f"{self.preprocessing!r}"[:200])

    @classmethod
    def paper(cls) -> SequenceSettings:
        """The paper's path: raw pairs, no preprocessing, no floor beyond the numerical one."""
        return cls(preprocessing=None, window=2, sigma_floor=0.0)


def prepare_demonstration(X, t, preprocessing: Preprocessing | None
                          ) -> tuple[np.ndarray, np.ndarray, float]:
    """:func:`~ngpca.preprocess.prepare_timed`, with a path that closes no loop smoothed
    :data:`OPEN_SMOOTHING` times wider and one that does twiced :data:`CLOSED_SMOOTHING`
    times wider (see there for the arguments and results)."""
    return _prepared_and_floor(X, t, preprocessing)[0]


def demonstration_smoothing(X, t, preprocessing: Preprocessing) -> tuple[Preprocessing, bool]:
    """The preprocessing :func:`prepare_demonstration` gives a demonstration, and whether it
    closes a loop (then it is twiced)."""
    Y, _, spacing = prepare_timed(X, t, preprocessing)
    closed = loop_end(Y, spacing) is not None
    factor = CLOSED_SMOOTHING if closed else OPEN_SMOOTHING
    wider = replace(preprocessing, smoothing=min(factor * preprocessing.smoothing, MAX_SMOOTHING))
    return wider, closed


def least_spacing(X: np.ndarray, t, preprocessing: Preprocessing) -> float:
    """The least spacing the noise of demonstration ``X`` allows
    (:func:`~ngpca.preprocess.noise_spacing`) after the smoothing
    :func:`prepare_demonstration` gives it."""
    return _prepared_and_floor(X, t, preprocessing)[1]


def _prepared_and_floor(X, t, preprocessing: Preprocessing | None
                        ) -> tuple[tuple[np.ndarray, np.ndarray, float], float]:
    """What :func:`prepare_demonstration` and :func:`least_spacing` return, from one look at
    whether the demonstration closes a loop (0 for the least spacing of raw samples)."""
    if preprocessing is None:
        return prepare_timed(X, t, None), 0.0
    if preprocessing.smoothing == 0:
        return prepare_timed(X, t, preprocessing), noise_spacing(X, 0.0)
    wider, closed = demonstration_smoothing(X, t, preprocessing)
    return (prepare_timed(X, t, wider, twicing=closed),
            noise_spacing(X, wider.smoothing, closed))


def timed_paths(demos: Sequence, preprocessing: Preprocessing | None, times: Sequence = ()
                ) -> tuple[list[np.ndarray], list[np.ndarray], float]:
    """The paths a model learns from demonstrations, with one common spacing, and the time
    the demonstration passed each of their points.

    Unless the preprocessing sets it, the common spacing is the largest of the
    demonstrations' own, but at most :data:`MAX_COARSENING` times the smallest, and no less
    than any one's noise allows (:func:`least_spacing`: beside a noisy demonstration, a
    small clean one's spacing, and 1.5 times it, can lie below the noisy one's floor).

    Parameters
    ----------
    demos : sequence of array-like, shape (N_k, D)
    preprocessing : Preprocessing or None
        ``None`` keeps the raw samples (the spacing is then the median raw step).
    times : sequence of array-like, shape (N_k,), optional
        Each demonstration's sample times, seconds; empty: every ``SAMPLE_PERIOD``.

    Returns
    -------
    paths : list of ndarray, shape (N'_k, D)
    path_times : list of ndarray, shape (N'_k,)
    spacing : float
        Distance between consecutive points of the prepared paths.
    """
    demos, times = checked_demonstrations(demos, times)

    def each(settings, done=()):
        """Each demonstration prepared with ``settings`` (:func:`_prepared_and_floor`), or
        taken from ``done`` where that was prepared at the same spacing."""
        prepared = []
        for k, (X, t) in enumerate(zip(demos, times, strict=True)):
            if done and done[k][0][2] == settings.spacing:
                prepared.append(done[k])
                continue
            try:
                prepared.append(_prepared_and_floor(X, t, settings))
            except ValueError as exc:
                raise ValueError(f"demonstration {k + 1}: {exc}") from None
        return prepared

    first = ()
    if preprocessing is None or preprocessing.spacing is None:
        first = each(preprocessing)
        if preprocessing is None:
            return ([Y for (Y, _, _), _ in first], [t for (_, t, _), _ in first],
                    float(np.median([s for (_, _, s), _ in first])))
        own = [s for (_, _, s), _ in first]
        # the largest own spacing, within bounds, and above the noise of every one
        spacing = max(min(max(own), MAX_COARSENING * min(own)), *(f for _, f in first))
    else:
        spacing = preprocessing.spacing
    prepared = each(replace(preprocessing, spacing=spacing), first)
    return [Y for (Y, _, _), _ in prepared], [t for (_, t, _), _ in prepared], float(spacing)


def prepared_paths(demos: Sequence, preprocessing: Preprocessing | None
                   ) -> tuple[list[np.ndarray], float]:
    """The paths a model learns from demonstrations, with one common spacing (see
    :func:`timed_paths`)."""
    paths, _, spacing = timed_paths(demos, preprocessing)
    return paths, spacing


def _check_demo_list(demos) -> None:
    """Refuse anything but a sequence of demonstrations (a string, a number, None)."""
    if isinstance(demos, str | bytes) or not isinstance(demos, Sequence | np.ndarray):
        raise ValueError(f"demonstrations must be a list of (N, D) arrays; got "
                         f"{type(demos).__name__}")


def checked_demonstrations(demos, times: Sequence = (), at_least: int = 1,
                           what: str = "the demonstrations") -> tuple[list, Sequence]:
    """Demonstrations as (N_k, D) float arrays of one dimension, with their sample times.

    Parameters
    ----------
    demos : sequence of array-like, shape (N_k, D)
    times : sequence of array-like, shape (N_k,), optional
        Empty: every ``SAMPLE_PERIOD``; else one per demonstration (as given, unchecked).
    at_least : int
        How many demonstrations there must be.
    what : str
        How the error names them (``"the demonstrations of a skill"``).

    Raises
    ------
    ValueError
        If ``demos`` is not a sequence of at least ``at_least`` point arrays of one
        dimension, or ``times`` does not give one list of times per demonstration.
    """
    _check_demo_list(demos)
    if len(demos) < at_least:
        raise ValueError("no demonstration to train on: give at least one" if at_least == 1
                         else f"a skill needs at least {at_least} demonstrations of the motion; "
                         f"got {len(demos)} (train one demonstration as a path)")
    demos = [as_patterns(X, f"demonstration {k + 1}") for k, X in enumerate(demos)]
    dims = sorted({X.shape[1] for X in demos})
    if len(dims) > 1:
        raise ValueError(f"{what} must share one dimension; got points of dimension "
                         f"{', '.join(map(str, dims))}")
    if len(times) == 0:
        times = [np.arange(len(X)) * SAMPLE_PERIOD for X in demos]
    if len(times) != len(demos):
        raise ValueError(f"got {len(times)} lists of sample times for {len(demos)} "
                         f"demonstrations")
    return demos, times


def training_patterns(paths: Sequence[np.ndarray], window: int = 2) -> np.ndarray:
    """Windows of consecutive points of every path, stacked (eq. 12, 14 per path).

    Returns
    -------
    ndarray, shape (sum_k (N_k - window + 1), window * D)
    """
    return np.vstack([windows(Y, window) for Y in paths])


def capacity(paths: Sequence[np.ndarray], spacing: float, window: int = 4) -> dict:
    """Units and online steps for paths of a given length and bends, when the user sets neither.

    The defaults (:data:`SEQUENCE_DEFAULTS`) were measured on one 10 cm square: 30 units for
    its 120 points per loop, one unit per ``POINTS_PER_UNIT`` = 4 points. A path gets that
    ratio over the length of its distinct motion (its first loop, or the whole of an open
    path, :func:`~ngpca.sequence.loops.first_loop`), and at least one unit per
    ``TURNING_PER_UNIT`` of its turning (of its mean loop,
    :func:`~ngpca.sequence.loops.mean_loop`, where the hand's noise has averaged out), never
    below the defaults; the online steps grow in proportion to the units. Several paths are
    trained each on its own (:mod:`~ngpca.sequence.per_path`) and get what each would get
    alone, added up.

    Returns
    -------
    dict
        ``n_units`` and ``n_iter``.
    """
    units = int(path_units(paths, spacing, window).sum())
    steps = int(SEQUENCE_DEFAULTS["n_iter"] * max(units / SEQUENCE_DEFAULTS["n_units"], 1.0))
    return {"n_units": units, "n_iter": steps}


def path_units(paths: Sequence[np.ndarray], spacing: float, window: int) -> np.ndarray:
    """The units of :func:`capacity` for each path alone, at most half its windows."""
    units = []
    for Y in paths:
        length = arc_length(first_loop(Y, spacing)[0])[-1]
        turning = total_turning(*mean_loop(Y, spacing)[:2])
        earned = max(SEQUENCE_DEFAULTS["n_units"],
                     int(np.ceil(length / (POINTS_PER_UNIT * spacing))),
                     int(np.ceil(turning / TURNING_PER_UNIT)))
        units.append(max(1, min(earned, (len(Y) - window + 1) // 2)))
    return np.array(units)


def unit_shares(paths: Sequence[np.ndarray], spacing: float, n_units: int, window: int
                ) -> np.ndarray:
    """``n_units`` split between ``paths`` in proportion to what each gets alone
    (:func:`path_units`): exactly that at ``n_units = capacity(...)["n_units"]``.

    The units are apportioned by the largest remainder; every path gets at least one and at
    most half its windows (fewer than ``n_units`` in all only then).

    Returns
    -------
    ndarray of int, shape (len(paths),)
    """
    alone = path_units(paths, spacing, window)
    exact = n_units * alone / alone.sum()
    units = np.floor(exact).astype(int)
    units[np.argsort(units - exact, kind="stable")[: max(n_units - units.sum(), 0)]] += 1
    most = np.array([max(1, (len(Y) - window + 1) // 2) for Y in paths])
    return np.clip(units, 1, most)


def step_timing(model: NGPCA, paths: Sequence[np.ndarray], path_times: Sequence[np.ndarray],
                window: int) -> dict[str, tuple[float, ...]]:
    """How long a step takes in each unit, forward and reversed, as demonstrated: the
    per-unit timing fields of :class:`SequenceMetadata`.

    A forward step completes a window's last point from the others (eq. 16-17), a reversed
    step its first (eq. 21). The step timed is the one predicted: from the window's last but
    one point to its last (forward), from its second point to its first (reversed), so a
    change of speed shows where the hand made it, not smeared over the window. Over the
    training windows each unit wins (eq. 8):

    * ``step_durations`` (and ``reverse_``): the mean seconds of that step, the simple
      timing model of one duration per unit (models saved without paces use it);
    * ``step_paces`` (and ``reverse_``): seconds per metre, the steps' seconds over their
      length (the inverse of the hand's mean speed there). A reproduction's step lasts its
      length times its winner's pace (:meth:`~ngpca.sequence.reproduce.Reproducer.duration`),
      so it moves at the demonstrated speed of the place even where its steps are shorter
      than the demonstrated spacing: at a higher sigma floor, or where it cuts a tight turn
      (one duration per unit would slow the motion down there by the ratio of the step
      lengths).

    A unit that wins no window gets the value over all windows.

    Returns
    -------
    dict
        ``step_durations``, ``reverse_step_durations`` (seconds), ``step_paces``,
        ``reverse_step_paces`` (seconds per metre): one number per unit each.
    """
    winners = model.potential(training_patterns(paths, window)).argmin(axis=1)
    m = len(model.centers_)
    ones = np.ones(len(winners))
    steps = {
        "": (np.concatenate([t[window - 1 :] - t[window - 2 : len(t) - 1]
                             for t in path_times]),
             np.concatenate([np.linalg.norm(np.diff(Y[window - 2 :], axis=0), axis=1)
                             for Y in paths])),
        "reverse_": (np.concatenate([t[1 : len(t) - window + 2] - t[: len(t) - window + 1]
                                     for t in path_times]),
                     np.concatenate([np.linalg.norm(np.diff(Y[: len(Y) - window + 2], axis=0),
                                                    axis=1) for Y in paths])),
    }
    timing = {}
    for prefix, (seconds, lengths) in steps.items():
        timing[f"{prefix}step_durations"] = _per_unit(winners, seconds, ones, m)
        timing[f"{prefix}step_paces"] = _per_unit(winners, seconds, lengths, m)
    return {name: tuple(map(float, values)) for name, values in timing.items()}


def _per_unit(winners: np.ndarray, numerator: np.ndarray, denominator: np.ndarray,
              m: int) -> np.ndarray:
    """Each unit's sum of ``numerator`` over its sum of ``denominator`` across the windows it
    wins; a unit that wins none gets the ratio over all windows."""
    top = np.bincount(winners, weights=numerator, minlength=m)
    bottom = np.bincount(winners, weights=denominator, minlength=m)
    return np.where(bottom > 0, top / np.where(bottom > 0, bottom, 1.0),
                    numerator.sum() / denominator.sum())


def fit_demonstrations(demos: Sequence, settings: SequenceSettings = SequenceSettings(),
                       callback=None, names: Sequence[str] = (), times: Sequence = (),
                       **params) -> SequenceModel:
    """Learn one model of one or several demonstrations, with their timing.

    This is the bare fit; :func:`~ngpca.sequence.ladder.fit_verified` (what the CLI and the
    studio call) checks the result and retries on failure.

    Parameters
    ----------
    demos : sequence of array-like, shape (N_k, D)
        The demonstrated positions, each in order.
    settings : SequenceSettings
    callback : callable, optional
        Passed to :meth:`NGPCA.fit` (it sees the estimator); returning True stops training.
    names : sequence of str, optional
        The demonstrations' names, recorded in the metadata.
    times : sequence of array-like, shape (N_k,), optional
        Sample times of each demonstration, seconds (default: every ``SAMPLE_PERIOD``).
    **params
        :class:`NGPCA` parameters; unset units and steps follow the total path length
        (:func:`capacity`), others come from :data:`SEQUENCE_DEFAULTS`.

    Returns
    -------
    SequenceModel
        Fitted; its metadata records the seconds per step of each unit, and it keeps its
        prepared paths (one path motion per demonstration) and snapshots of its training.
    """
    if isinstance(names, str) or not isinstance(names, Sequence) or not all(
            isinstance(name, str) for name in names):
        raise ValueError(f"names must be a list of strings; got {names!r}"[:200])
    paths, path_times, spacing = timed_paths(demos, settings.preprocessing, times)
    return fit_prepared(paths, path_times, spacing, settings, callback, names, **params)


def fit_prepared(paths: Sequence[np.ndarray], path_times: Sequence[np.ndarray], spacing: float,
                 settings: SequenceSettings = SequenceSettings(), callback=None,
                 names: Sequence[str] = (), **params) -> SequenceModel:
    """:func:`fit_demonstrations` on paths already prepared by :func:`timed_paths`."""
    preprocessing = settings.preprocessing
    if preprocessing is not None:
        preprocessing = replace(preprocessing, spacing=spacing)
    if settings.sigma_floor > 0:
        params.setdefault("min_variance", (settings.sigma_floor * spacing) ** 2)
    auto = capacity(paths, spacing, settings.window)
    if "n_units" in params:
        auto["n_iter"] = SEQUENCE_DEFAULTS["n_iter"]
    settled = {**SEQUENCE_DEFAULTS, **auto, **params}
    if settled.get("solver", "online") == "online":  # ~100 callbacks: progress and replay
        settled.setdefault("callback_every", max(1, int(settled["n_iter"]) // CALLBACKS))
    meta = SequenceMetadata(
        point_dim=paths[0].shape[1], window=settings.window, spacing=spacing,
        sigma_floor=settings.sigma_floor,
        preprocessing=None if preprocessing is None else preprocessing.to_dict(),
        n_demonstrations=len(paths), demonstrations=tuple(names))
    if len(paths) == 1:
        estimator, snapshots = fit_recorded(windows(paths[0], settings.window), settled,
                                            callback)
        units = [len(estimator.centers_)]
    else:
        units = unit_shares(paths, spacing, int(settled["n_units"]), settings.window).tolist()
        estimator, snapshots = fit_each_path(paths, units, settled, settings.window, callback)
    meta = replace(meta, **step_timing(estimator, paths, path_times, settings.window))
    return SequenceModel.trained(estimator, meta, paths, snapshots, units)


def fit_sequence(X, settings: SequenceSettings = SequenceSettings(), callback=None,
                 t=None, **params) -> SequenceModel:
    """Learn a motion from one demonstration ``X`` (N, D) sampled at times ``t`` (N,)
    (default: every ``SAMPLE_PERIOD``); see :func:`fit_demonstrations`."""
    return fit_demonstrations([X], settings, callback, times=() if t is None else [t],
                              **params)


def learned_paths(model: SequenceModel, demos: Sequence) -> list[np.ndarray]:
    """Prepare demonstrations the way ``model`` was trained (for a reloaded model).

    Parameters
    ----------
    model : SequenceModel
        A sequence model whose metadata records its preprocessing and spacing.
    demos : sequence of array-like, shape (N_k, D)

    Returns
    -------
    list of ndarray
    """
    _check_demo_list(demos)
    preprocessing = preprocessing_of(model)
    demos = [as_patterns(X, "demonstration", min_rows=3) for X in demos]
    return [prepare_demonstration(X, np.arange(len(X), dtype=float), preprocessing)[0]
            for X in demos]


def preprocessing_of(model: SequenceModel | NGPCA) -> Preprocessing | None:
    """The preprocessing, with its spacing, that ``model`` was trained with (its metadata)."""
    meta = as_sequence_model(model).metadata
    if meta.preprocessing is None:
        return None
    settings = Preprocessing(**meta.preprocessing)
    if settings.spacing is None and meta.spacing:
        settings = replace(settings, spacing=float(meta.spacing))
    return settings
