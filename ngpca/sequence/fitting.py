"""Learning a motion from one demonstration or several: settings, patterns and the fit.

Several demonstrations are prepared with one common spacing (the smallest of their own, so
every pattern's step is the same length), turned into windows each on its own (no window
spans two demonstrations: eq. 12 per path), stacked and fitted together. The start point of
a reproduction then decides which learned path it falls into (the paper's Fig. 6).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from .._validation import as_patterns
from ..model import NGPCA
from ..preprocess import Preprocessing, prepare
from .carried import SnapshotRecorder, carry_paths, carry_snapshots
from .metadata import SequenceMetadata
from .patterns import windows

#: NGPCA parameters of :func:`fit_sequence` unless overridden; chosen by measurement on noisy
#: 10 cm squares, circles and figure eights (see the README's "Choosing the defaults").
SEQUENCE_DEFAULTS = {"n_units": 30, "n_components": 2, "n_iter": 20_000}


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
    sigma_floor : float, default=0.6
        Floor on every unit's minor standard deviation, as a multiple of the resampled
        spacing (0: only the numerical floor). On a clean path the residual variance
        collapses, units become thin lines and recall slides off their ends; a floor near
        the spacing keeps every unit attracting (far starts come back in about
        ``log(distance)`` steps) while the step ``x_{i+1} - x_i`` stays large enough that
        the completion has no fixed point inside a unit. Measured with the other defaults
        (``benchmarks/reproduction.py``): at 0.4 some far starts no longer come back, at 1.4
        the reproduction starts losing its way at corners and the figure eight's crossing;
        0.6 sits between with far starts taking Table 2-like step counts.
    """

    preprocessing: Preprocessing | None = Preprocessing()
    window: int = 4
    sigma_floor: float = 0.6

    @classmethod
    def paper(cls) -> SequenceSettings:
        """The paper's path: raw pairs, no preprocessing, no floor beyond the numerical one."""
        return cls(preprocessing=None, window=2, sigma_floor=0.0)


def prepared_paths(demos: Sequence, preprocessing: Preprocessing | None
                   ) -> tuple[list[np.ndarray], float]:
    """The paths a model learns from demonstrations, with one common spacing.

    Parameters
    ----------
    demos : sequence of array-like, shape (N_k, D)
    preprocessing : Preprocessing or None
        ``None`` keeps the raw samples (the spacing is then the median raw step).

    Returns
    -------
    paths : list of ndarray, shape (N'_k, D)
    spacing : float
        Distance between consecutive points of the prepared paths.
    """
    if len(demos) == 0:
        raise ValueError("no demonstration to train on: give at least one")
    demos = [as_patterns(X, f"demonstration {k + 1}") for k, X in enumerate(demos)]
    dims = sorted({X.shape[1] for X in demos})
    if len(dims) > 1:
        raise ValueError(f"the demonstrations must share one dimension; got points of "
                         f"dimension {', '.join(map(str, dims))}")
    if preprocessing is None:
        paths = [prepare(X, None) for X in demos]
        return [Y for Y, _ in paths], float(np.median([s for _, s in paths]))
    spacing = preprocessing.spacing or min(prepare(X, preprocessing)[1] for X in demos)
    common = replace(preprocessing, spacing=spacing)
    return [prepare(X, common)[0] for X in demos], float(spacing)


def training_patterns(paths: Sequence[np.ndarray], window: int = 2) -> np.ndarray:
    """Windows of consecutive points of every path, stacked (eq. 12, 14 per path).

    Returns
    -------
    ndarray, shape (sum_k (N_k - window + 1), window * D)
    """
    return np.vstack([windows(Y, window) for Y in paths])


def fit_demonstrations(demos: Sequence, settings: SequenceSettings = SequenceSettings(),
                       callback=None, names: Sequence[str] = (), **params) -> NGPCA:
    """Learn one model of one or several demonstrations (the CLI and the studio call this).

    Parameters
    ----------
    demos : sequence of array-like, shape (N_k, D)
        The demonstrated positions, each in order.
    settings : SequenceSettings
    callback : callable, optional
        Passed to :meth:`NGPCA.fit`; returning True stops training.
    names : sequence of str, optional
        The demonstrations' names, recorded in the metadata.
    **params
        :class:`NGPCA` parameters; unset ones come from :data:`SEQUENCE_DEFAULTS`.

    Returns
    -------
    NGPCA
        Fitted; ``metadata_`` is a :class:`SequenceMetadata`'s dict, and the model carries
        its prepared paths and snapshots of its training (:mod:`ngpca.sequence.carried`).
    """
    paths, spacing = prepared_paths(demos, settings.preprocessing)
    preprocessing = settings.preprocessing
    if preprocessing is not None:
        preprocessing = replace(preprocessing, spacing=spacing)
    if settings.sigma_floor > 0:
        params.setdefault("min_variance", (settings.sigma_floor * spacing) ** 2)
    model = NGPCA(**{**SEQUENCE_DEFAULTS, **params})
    model.metadata_ = SequenceMetadata(
        point_dim=paths[0].shape[1], window=settings.window, spacing=spacing,
        sigma_floor=settings.sigma_floor,
        preprocessing=None if preprocessing is None else preprocessing.to_dict(),
        n_demonstrations=len(paths), demonstrations=tuple(names)).to_dict()
    recorder = SnapshotRecorder()

    def recording(step: int, fitted: NGPCA):
        recorder.record(step, fitted)
        return None if callback is None else callback(step, fitted)

    model.fit(training_patterns(paths, settings.window), callback=recording)
    carry_paths(model, paths)
    carry_snapshots(model, recorder.snapshots())
    return model


def fit_sequence(X, settings: SequenceSettings = SequenceSettings(), callback=None,
                 **params) -> NGPCA:
    """Learn a motion from one demonstration ``X`` (N, D); see :func:`fit_demonstrations`."""
    return fit_demonstrations([X], settings, callback, **params)


def learned_paths(model: NGPCA, demos: Sequence) -> list[np.ndarray]:
    """Prepare demonstrations the way ``model`` was trained (for a reloaded model).

    Parameters
    ----------
    model : NGPCA
        A sequence model whose metadata records its preprocessing and spacing.
    demos : sequence of array-like, shape (N_k, D)

    Returns
    -------
    list of ndarray
    """
    meta = SequenceMetadata.from_dict(model.metadata_)
    if meta.preprocessing is None:
        return [prepare(X, None)[0] for X in demos]
    settings = Preprocessing(**meta.preprocessing)
    if settings.spacing is None and meta.spacing:
        settings = replace(settings, spacing=float(meta.spacing))
    return [prepare(X, settings)[0] for X in demos]
