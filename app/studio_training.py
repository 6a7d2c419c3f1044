"""Training a sequence model on one demonstration or several together.

One demonstration goes straight through :func:`ngpca.sequence.fit_sequence`. Several are
prepared with one common spacing (the smallest of their own, so every pattern's step is the
same length), turned into windows each on its own (no window spans two demonstrations, eq. 12
per path), stacked, and fitted with :func:`ngpca.sequence.fit_patterns`. The start point of a
reproduction then decides which learned path it falls into (the paper's Fig. 6).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from ngpca import NGPCA
from ngpca.preprocess import Preprocessing, prepare
from ngpca.sequence import SequenceSettings, fit_patterns, windows

DEFAULT_SETTINGS = SequenceSettings()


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
        Train on every kept demonstration together instead of the active one.
    """

    settings: SequenceSettings = DEFAULT_SETTINGS
    params: dict = field(default_factory=dict)
    all_demos: bool = False


def prepared_paths(demos: Sequence[np.ndarray],
                   preprocessing: Preprocessing | None) -> tuple[list[np.ndarray], float]:
    """The paths the model learns from several demonstrations, with one common spacing.

    Parameters
    ----------
    demos : sequence of ndarray, shape (N_k, 3)
    preprocessing : Preprocessing or None
        ``None`` keeps the raw samples (the spacing is then the median raw step).

    Returns
    -------
    paths : list of ndarray, shape (N'_k, 3)
    spacing : float
        Metres between consecutive points of the prepared paths.
    """
    if not demos:
        raise ValueError("no demonstration to train on: load a sample, record or upload one")
    if preprocessing is None:
        paths = [prepare(X, None) for X in demos]
        return [Y for Y, _ in paths], float(np.median([s for _, s in paths]))
    spacing = preprocessing.spacing or min(prepare(X, preprocessing)[1] for X in demos)
    common = replace(preprocessing, spacing=spacing)
    return [prepare(X, common)[0] for X in demos], float(spacing)


def training_patterns(paths: Sequence[np.ndarray], window: int = 2) -> np.ndarray:
    """Windows of consecutive points of every path, stacked (eq. 12, 14 per path).

    Parameters
    ----------
    paths : sequence of ndarray, shape (N_k, D)
    window : int

    Returns
    -------
    ndarray, shape (sum_k (N_k - window + 1), window * D)
    """
    return np.vstack([windows(Y, window) for Y in paths])


def train(demos: Sequence[np.ndarray], settings: SequenceSettings = DEFAULT_SETTINGS,
          callback=None, **params) -> tuple[NGPCA, list[np.ndarray]]:
    """Fit a sequence model to one or several demonstrations.

    Parameters
    ----------
    demos : sequence of ndarray, shape (N_k, 3)
    settings : SequenceSettings
    callback : callable, optional
        ``callback(step, model)``, see :meth:`NGPCA.fit`; returning True stops training.
    **params
        :class:`NGPCA` parameters.

    Returns
    -------
    model : NGPCA
    paths : list of ndarray
        The prepared paths (what reproduction is measured against, eq. 19).
    """
    paths, spacing = prepared_paths(demos, settings.preprocessing)
    if settings.preprocessing is not None:
        settings = replace(settings, preprocessing=replace(settings.preprocessing,
                                                           spacing=spacing))
    model = fit_patterns(training_patterns(paths, settings.window), settings, spacing,
                         paths[0].shape[1], callback=callback, **params)
    model.metadata_["n_demonstrations"] = len(paths)
    return model, paths


def learned_paths(model: NGPCA, demos: Sequence[np.ndarray]) -> list[np.ndarray]:
    """Prepare demonstrations the way ``model`` was trained (for a reloaded model).

    Parameters
    ----------
    model : NGPCA
        A sequence model whose ``metadata_`` records its preprocessing and spacing.
    demos : sequence of ndarray, shape (N_k, 3)

    Returns
    -------
    list of ndarray
    """
    meta = model.metadata_
    if meta.get("preprocessing") is None:
        return [prepare(X, None)[0] for X in demos]
    settings = Preprocessing(**meta["preprocessing"])
    if settings.spacing is None and meta.get("spacing"):
        settings = replace(settings, spacing=float(meta["spacing"]))
    return [prepare(X, settings)[0] for X in demos]
