"""What a sequence model carries in its file besides its units: the paths it learned and
snapshots of its training.

Both travel as optional arrays of the model container (:meth:`ngpca.NGPCA.set_extra`,
``extra.<name>`` entries of the ``.npz``), named here and nowhere else:

* ``path_<k>``, shape (N_k, D): the prepared path ``k`` the patterns were built from, so
  distances (eq. 19), start points (eq. 20) and the DDR refer to the model's own paths;
* ``snapshot_step`` (S,), ``snapshot_centers`` (S, m, d), ``snapshot_components``
  (S, m, d, q), ``snapshot_eigenvalues`` (S, m, q), ``snapshot_sigma2`` (S, m): the units
  at up to :data:`MAX_SNAPSHOTS` training callbacks, for a replay of training.

A model saved before these existed carries neither; readers then fall back (paths prepared
again from the demonstrations, :func:`~ngpca.sequence.learned_paths`; no replay).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..io import EXTRA_MAX_BYTES
from ..model import NGPCA
from .metadata import SequenceMetadata

PATH_PREFIX = "path_"
#: A model carries its prepared paths only if it learned at most this many.
MAX_PATHS = 32
#: At most this many training snapshots are kept, for the replay of training.
MAX_SNAPSHOTS = 100
SNAPSHOT_FIELDS = ("centers", "components", "eigenvalues", "sigma2")


def carry_paths(model: NGPCA, paths: Sequence[np.ndarray]) -> None:
    """Keep the learned ``paths`` (each (N_k, D)) with ``model``, replacing earlier ones."""
    if len(paths) > MAX_PATHS:
        raise ValueError(f"at most {MAX_PATHS} paths are kept with a model; got {len(paths)}")
    for name in [n for n in model.extras_ if n.startswith(PATH_PREFIX)]:
        del model.extras_[name]
    for k, path in enumerate(paths):
        path = np.asarray(path)
        if path.ndim != 2 or len(path) < 2:
            raise ValueError(f"learned path {k + 1} must have shape (N, D) with N >= 2; "
                             f"got {path.shape}")
        model.set_extra(f"{PATH_PREFIX}{k}", path)


def carried_paths(model: NGPCA) -> list[np.ndarray]:
    """The paths ``model`` carries, in order (empty if it carries none), as float64."""
    paths = []
    while f"{PATH_PREFIX}{len(paths)}" in model.extras_:
        paths.append(model.extras_[f"{PATH_PREFIX}{len(paths)}"].astype(float))
    return paths


def start_on(model: NGPCA, demonstration: int | str, reverse: bool = False) -> np.ndarray:
    """A start on one of the paths ``model`` learned: its first point, its last if reversed.

    Parameters
    ----------
    model : NGPCA
        A sequence model that carries its paths.
    demonstration : int or str
        The path's number (1 for the first) or its demonstration's name as the model
        records it (:attr:`SequenceMetadata.demonstrations`).
    reverse : bool, default=False

    Returns
    -------
    ndarray, shape (D,)
    """
    paths = carried_paths(model)
    if not paths:
        raise ValueError("the model carries no learned paths to start on (saved before "
                         "models kept them): give the start point instead")
    names = list(SequenceMetadata.from_dict(model.metadata_).demonstrations)
    known = ", ".join(f"{k + 1} ({name})" if k < len(names) else str(k + 1)
                      for k, name in enumerate(names + [""] * (len(paths) - len(names))))
    if isinstance(demonstration, str) and demonstration in names[:len(paths)]:
        index = names.index(demonstration)
    elif isinstance(demonstration, str) and demonstration.isdigit():
        index = int(demonstration) - 1
    elif isinstance(demonstration, int) and not isinstance(demonstration, bool):
        index = demonstration - 1
    else:
        index = -1
    if not 0 <= index < len(paths):
        raise ValueError(f"the model learned no demonstration {demonstration!r}; it learned "
                         f"{known}"[:300])
    return paths[index][-1 if reverse else 0].copy()


@dataclass(frozen=True)
class Snapshots:
    """The units at several moments of training (arrays stacked over snapshots).

    Attributes
    ----------
    step : ndarray, shape (S,)
        Training step of each snapshot.
    centers, components, eigenvalues, sigma2 : ndarray
        Shapes (S, m, d), (S, m, d, q), (S, m, q), (S, m).
    """

    step: np.ndarray
    centers: np.ndarray
    components: np.ndarray
    eigenvalues: np.ndarray
    sigma2: np.ndarray

    def __len__(self) -> int:
        return len(self.step)

    @property
    def nbytes(self) -> int:
        """Bytes of all the snapshots as float64."""
        return 8 * sum(getattr(self, f).size for f in ("step", *SNAPSHOT_FIELDS))

    def thinned(self, count: int) -> Snapshots:
        """At most ``count`` (>= 2) snapshots spread evenly, the first and last kept."""
        if count >= len(self):
            return self
        keep = np.unique(np.round(np.linspace(0, len(self) - 1, count)).astype(int))
        return Snapshots(*(getattr(self, f)[keep] for f in ("step", *SNAPSHOT_FIELDS)))

    def model_at(self, model: NGPCA, i: int) -> NGPCA:
        """A copy of ``model`` with the units of snapshot ``i`` (for drawing or recall)."""
        at = NGPCA(**model.get_params())
        return at.set_fitted(self.centers[i], self.components[i], self.eigenvalues[i],
                             self.sigma2[i], variance_floor=model.variance_floor_,
                             n_iter=int(self.step[i]), metadata=model.metadata_)


class SnapshotRecorder:
    """A training callback's helper that copies the units at most :data:`MAX_SNAPSHOTS` times.

    Call :meth:`record` from the callback; when there are more callbacks than room, every
    other kept snapshot is dropped and the interval doubles, so the kept ones stay evenly
    spread over training and the last callback is always kept.
    """

    def __init__(self, limit: int = MAX_SNAPSHOTS):
        self.limit = max(2, int(limit))
        self._kept: list[tuple] = []
        self._every, self._seen = 1, 0
        self._last: tuple | None = None

    def record(self, step: int, model: NGPCA) -> None:
        """Note the units of ``model`` at training step ``step``."""
        snap = (int(step), *(np.array(getattr(model, f"{f}_"), np.float64)
                             for f in SNAPSHOT_FIELDS))
        self._last = snap
        if self._seen % self._every == 0:
            self._kept.append(snap)
            if len(self._kept) > self.limit - 1:
                self._kept = self._kept[::2]
                self._every *= 2
        self._seen += 1

    def snapshots(self) -> Snapshots | None:
        """What was recorded (None if nothing)."""
        kept = list(self._kept)
        if self._last is not None and (not kept or kept[-1][0] != self._last[0]):
            kept.append(self._last)
        if not kept:
            return None
        columns = list(zip(*kept, strict=True))
        return Snapshots(np.array(columns[0], float), *(np.stack(c) for c in columns[1:]))


def carry_snapshots(model: NGPCA, snapshots: Snapshots) -> None:
    """Keep training ``snapshots`` with ``model`` (they must match its units' shapes)."""
    for field in SNAPSHOT_FIELDS:
        expected = getattr(model, f"{field}_").shape
        got = getattr(snapshots, field).shape[1:]
        if got != expected:
            raise ValueError(f"snapshot {field} must have shape (S, {expected}); got {got}")
    model.set_extra("snapshot_step", snapshots.step)
    for field in SNAPSHOT_FIELDS:
        model.set_extra(f"snapshot_{field}", getattr(snapshots, field))


def carried_snapshots(model: NGPCA) -> Snapshots | None:
    """The training snapshots ``model`` carries (None if none or inconsistent)."""
    names = ["snapshot_step", *(f"snapshot_{f}" for f in SNAPSHOT_FIELDS)]
    if not all(n in model.extras_ for n in names):
        return None
    arrays = [model.extras_[n] for n in names]
    count = len(arrays[0])
    ok = arrays[0].ndim == 1 and count >= 1 and all(
        a.shape[0] == count and a.shape[1:] == getattr(model, f"{f}_").shape
        for a, f in zip(arrays[1:], SNAPSHOT_FIELDS, strict=True))
    if not ok:
        return None
    step, *units = arrays
    snapshots = Snapshots(step.astype(float), *(a.astype(float) for a in units))
    positive = (snapshots.eigenvalues > 0).all() and (snapshots.sigma2 > 0).all()
    return snapshots if positive else None


def carry(model: NGPCA, paths: Sequence[np.ndarray], snapshots: Snapshots | None) -> None:
    """Keep the learned ``paths`` and as many evenly spread training ``snapshots`` as fit in
    the container's budget for optional arrays (:data:`ngpca.io.EXTRA_MAX_BYTES`).

    The paths come first but take at most half of it; paths that do not fit (more than
    :data:`MAX_PATHS`, or very long) are not carried, and readers fall back on the
    demonstrations. A model too large for two snapshots carries no replay.
    """
    budget = EXTRA_MAX_BYTES
    path_bytes = 8 * sum(np.asarray(p).size for p in paths)
    if len(paths) <= MAX_PATHS and path_bytes <= budget // 2:
        carry_paths(model, paths)
        budget -= path_bytes
    if snapshots is not None and len(snapshots):
        count = int(budget // (snapshots.nbytes / len(snapshots)))
        if count >= 2:
            carry_snapshots(model, snapshots.thinned(count))
