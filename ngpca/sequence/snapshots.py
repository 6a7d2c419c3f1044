"""Snapshots of training: the units at up to :data:`MAX_SNAPSHOTS` moments, for a replay.

A sequence model keeps them beside its units and saves them in its file
(:class:`~ngpca.sequence.SequenceModel`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import NGPCA

#: At most this many training snapshots are kept, for the replay of training.
MAX_SNAPSHOTS = 100
SNAPSHOT_FIELDS = ("centers", "components", "eigenvalues", "sigma2")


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

    def model_at(self, estimator: NGPCA, i: int) -> NGPCA:
        """A copy of ``estimator`` with the units of snapshot ``i`` (for drawing or recall)."""
        at = NGPCA(**estimator.get_params())
        return at.set_fitted(self.centers[i], self.components[i], self.eigenvalues[i],
                             self.sigma2[i], variance_floor=estimator.variance_floor_,
                             n_iter=int(self.step[i]))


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
