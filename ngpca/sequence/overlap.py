"""Where two demonstrations run together the same way: places no sequence model can separate.

A sequence model's state is the last ``window`` points (eq. 12 with a longer window). Where
two demonstrations pass through the same places heading the same way for longer than that
memory spans, the state is the same on both, so no model can tell which demonstration it is
reproducing there; where they part it follows one of them, not necessarily the one it
started on. Crossings (short) and the two legs of an out-and-back motion (opposite headings)
are told apart by the memory and are not reported.

:func:`shared_stretches` finds such stretches before training, so that the CLI and the
studio can say why several demonstrations trained together will not verify, and what to do.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from .loops import first_loop, headings, true_runs

#: Two paths run together where they lie within this many spacings of each other ...
TOGETHER = 1.5
#: ... heading the same way (the cosine of the angle between the headings at least this) ...
SAME_WAY = 0.8
#: ... for longer than the memory spans, ``window - 1`` spacings, times this.
MEMORY_MARGIN = 2.0


@dataclass(frozen=True)
class SharedStretch:
    """The longest stretch of one demonstration that runs along another the same way.

    Attributes
    ----------
    first, second : int
        Indices of the two demonstrations (``first < second``).
    length : float
        Arc length of the stretch along ``first``, in the paths' unit.
    fraction : float
        Fraction of ``first``'s loop (or open path) that runs along ``second``.
    where : ndarray, shape (D,)
        The middle of the stretch.
    """

    first: int
    second: int
    length: float
    fraction: float
    where: np.ndarray

    def describe(self, names: Sequence[str] = (), unit: float = 1e-3,
                 unit_name: str = "mm") -> str:
        """A plain sentence: which two demonstrations, how far together, and what to do."""

        def name(index: int) -> str:
            return names[index] if index < len(names) and names[index] else \
                f"demonstration {index + 1}"

        return (f"{name(self.first)} and {name(self.second)} run together the same way for "
                f"{self.length / unit:.0f} {unit_name} ({self.fraction:.0%} of "
                f"{name(self.first)}): a model sees only positions and cannot tell there which "
                f"one it is on. Move one of them apart, or train them separately.")


def shared_stretches(paths: Sequence[np.ndarray], spacing: float, window: int = 4
                     ) -> list[SharedStretch]:
    """Pairs of demonstrations that run together the same way for longer than the memory.

    Parameters
    ----------
    paths : sequence of ndarray, shape (N_k, D)
        Prepared demonstrations (:func:`~ngpca.sequence.fitting.timed_paths`), resampled at
        ``spacing``.
    spacing : float
        Distance between consecutive points.
    window : int
        Points per pattern of the model to be trained (its memory is ``window - 1`` steps).

    Returns
    -------
    list of SharedStretch
        One per pair with such a stretch (its longest), in pair order.
    """
    if spacing <= 0:
        raise ValueError(f"spacing must be positive; got {spacing!r}")
    loops = [first_loop(np.asarray(path, dtype=float), spacing) for path in paths]
    longest = MEMORY_MARGIN * max(window - 1, 1) * spacing
    found = []
    for a in range(len(loops)):
        for b in range(a + 1, len(loops)):
            stretch = _longest_together(loops[a], loops[b], spacing)
            if stretch is not None and stretch[0] > longest:
                length, fraction, where = stretch
                found.append(SharedStretch(a, b, length, fraction, where))
    return found


def _longest_together(first: tuple[np.ndarray, bool], second: tuple[np.ndarray, bool],
                      spacing: float) -> tuple[float, float, np.ndarray] | None:
    """The longest run of ``first``'s points near ``second`` heading its way: its arc
    length, the fraction of ``first`` near ``second``, its middle point; None if none is."""
    path, closed = first
    other, _ = second
    if len(path) < 2 or len(other) < 2:
        return None
    distance, nearest = cKDTree(other).query(path)
    together = (distance <= TOGETHER * spacing) & (
        np.sum(headings(path) * headings(other)[nearest], axis=1) >= SAME_WAY)
    if not together.any():
        return None
    steps = np.linalg.norm(np.diff(path, axis=0), axis=1)
    runs = true_runs(together, closed)
    start, stop = max(runs, key=lambda run: _run_length(steps, run, closed))
    middle = (start + (stop - start) % len(path) // 2) % len(path)
    return (_run_length(steps, (start, stop), closed),
            float(together.mean()), path[middle].copy())


def _run_length(steps: np.ndarray, run: tuple[int, int], closed: bool) -> float:
    """Arc length covered by the points of ``run`` (``steps`` are the distances between
    consecutive points)."""
    start, stop = run
    if stop > start:
        return float(steps[start : max(stop - 1, start)].sum())
    return float(steps[start:].sum() + steps[: max(stop - 1, 0)].sum()) if closed else 0.0
