"""Several demonstrations in one model: each path's units trained on its own windows, merged.

Neural Gas places its units where the patterns are dense and where the data spreads. Trained
on the windows of all paths at once, a path's share of the units depends on what lies beside
it: an open arc shown once got 5-6 of 39 units beside a circle shown for four laps where its
length earns 15, and with its windows repeated to the circle's density still 15 of 45 where
it earns 22, because the laps' noise spreads their windows and the repeated copies do not.
Its units then came out 2-3 times as long as alone, none held the arc's end alone, and the
reproduction overshot the end by 12 mm. ``benchmarks/mixes.py``: 8 of 24 held-out mixes
verified that way, 17 and 19 of 24 (two pairs of seeds) trained as here.

Here each path gets the units it would get alone (:func:`~ngpca.sequence.fitting.capacity`
adds them up, :func:`~ngpca.sequence.fitting.unit_shares` splits a number the user or the
ladder sets in the same proportions), is trained on its own windows exactly as it would be
alone, and the units of all paths form one model. An NGPCA model is a set of local units and
recall (eq. 8, 15-17) picks among all of them, so the start point still decides which learned
path a reproduction falls into (the paper's Fig. 6).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from ..model import NGPCA
from .patterns import windows
from .snapshots import MAX_SNAPSHOTS, SNAPSHOT_FIELDS, SnapshotRecorder, Snapshots

Callback = Callable[[int, NGPCA], bool | None]


def fit_each_path(paths: Sequence[np.ndarray], units: Sequence[int], params: dict, window: int,
                  callback: Callback | None = None) -> tuple[NGPCA, Snapshots | None]:
    """Train each path's units on its windows, one path after the other, and merge them
    into one model.

    Parameters
    ----------
    paths : sequence of ndarray, shape (N_k, D)
        Prepared paths.
    units : sequence of int
        Each path's units (:func:`~ngpca.sequence.fitting.unit_shares`).
    params : dict
        :class:`NGPCA` parameters of the whole model. An online fit's ``n_iter`` is split in
        proportion to the units (the same steps per unit as one path alone gets); a batch
        fit's epochs are each path's.
    window : int
    callback : callable, optional
        ``callback(step, model)`` with the units trained so far: the paths done and the one in
        training, ``step`` counted over all of them against the whole ``n_iter``. Returning
        True stops training; the model then holds the units trained so far.

    Returns
    -------
    model : NGPCA
        Fitted, ``n_units`` the units of all paths in path order.
    snapshots : Snapshots or None
        Training snapshots of the merged model: while one path trains, the paths before it
        show their trained units and those after it their first recorded ones.
    """
    batch = params.get("solver", "online") == "batch"
    total_steps = int(params["n_iter"])
    steps = [total_steps if batch else max(1, round(total_steps * k / sum(units)))
             for k in units]
    done: list[NGPCA] = []
    recorded: list[Snapshots] = []
    offset = 0
    for Y, k, n_iter in zip(paths, units, steps, strict=True):

        def watch(step: int, model: NGPCA, _offset=offset) -> bool:
            if callback is None:
                return False
            view = merged(done + [model], params, _offset + step, total_steps)
            return bool(callback(_offset + step, view))

        model, snapshots = fit_recorded(windows(Y, window),
                                        {**params, "n_units": int(k), "n_iter": n_iter},
                                        watch, max(2, MAX_SNAPSHOTS // len(paths)))
        done.append(model)
        recorded.append(snapshots)
        offset += model.n_iter_
        if model.n_iter_ < n_iter:  # the callback stopped training
            break
    model = merged(done, params, offset, total_steps)
    return model, merged_snapshots(done, recorded)


def fit_recorded(P: np.ndarray, params: dict, callback: Callback | None = None,
                 limit: int = MAX_SNAPSHOTS) -> tuple[NGPCA, Snapshots | None]:
    """One :class:`NGPCA` fit on ``P`` with at most ``limit`` training snapshots
    (:class:`~ngpca.sequence.snapshots.SnapshotRecorder`)."""
    recorder = SnapshotRecorder(limit)

    def recording(step: int, fitted: NGPCA):
        recorder.record(step, fitted)
        return None if callback is None else callback(step, fitted)

    model = NGPCA(**params)
    model.fit(P, callback=recording)
    return model, recorder.snapshots()


def merged(models: Sequence[NGPCA], params: dict, steps: int, n_iter: int) -> NGPCA:
    """One model with the units of ``models`` in order, ``steps`` run of ``n_iter``; its
    history is theirs, one after the other."""
    model = NGPCA(**{**params, "n_units": sum(len(m.centers_) for m in models),
                     "n_iter": n_iter})
    history, offset = [], 0
    for m in models:
        history.append(m.history_ + [offset, 0.0])
        offset += m.n_iter_
    return model.set_fitted(
        *(np.concatenate([getattr(m, f"{f}_") for m in models]) for f in SNAPSHOT_FIELDS),
        variance_floor=min(m.variance_floor_ for m in models), n_iter=steps,
        history=np.vstack(history), validate=False)


def merged_snapshots(models: Sequence[NGPCA], recorded: Sequence[Snapshots | None]
                     ) -> Snapshots | None:
    """The snapshots of each path's training as snapshots of the merged units (see
    :func:`fit_each_path`), steps counted over all paths."""
    if any(s is None for s in recorded):
        return None
    final = [[getattr(m, f"{f}_") for f in SNAPSHOT_FIELDS] for m in models]
    first = [[getattr(s, f)[0] for f in SNAPSHOT_FIELDS] for s in recorded]
    steps, fields = [], [[] for _ in SNAPSHOT_FIELDS]
    offset = 0
    for k, (model, snaps) in enumerate(zip(models, recorded, strict=True)):
        for i in range(len(snaps)):
            now = [getattr(snaps, f)[i] for f in SNAPSHOT_FIELDS]
            for f, column in enumerate(fields):
                column.append(np.concatenate([u[f] for u in final[:k]] + [now[f]]
                                             + [u[f] for u in first[k + 1:]]))
            steps.append(offset + snaps.step[i])
        offset += model.n_iter_
    return Snapshots(np.array(steps, float), *(np.stack(column) for column in fields))
