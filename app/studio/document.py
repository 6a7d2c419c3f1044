"""The studio's document: the kept demonstrations and the trained model, behind one lock.

GUI callbacks run on a thread pool and background jobs (training, playback, recording) on
their own threads; everything they share lives in one :class:`StudioState` and is read or
changed only while holding ``state.lock``, an :class:`OwnedLock` that can tell whether the
calling thread holds it, so helpers that must run under it can check (:func:`holding_lock`).
"""

from __future__ import annotations

import dataclasses
import functools
import threading
import uuid
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ngpca.preprocess import extent
from ngpca.sequence import SequenceModel

KINDS = ("sample", "recording", "upload", "file")
#: A demonstration's motion: grouped with others automatically (the library decides which
#: show one motion), a motion of its own, or the key of a demonstration of the same motion.
AUTO, OWN = "auto", "own"


class OwnedLock:
    """A re-entrant lock that knows whether the calling thread holds it."""

    def __init__(self):
        self._lock = threading.RLock()
        self._owner: int | None = None
        self._depth = 0

    def __enter__(self) -> OwnedLock:
        self._lock.acquire()
        self._owner = threading.get_ident()
        self._depth += 1
        return self

    def __exit__(self, *exc) -> None:
        self._depth -= 1
        if self._depth == 0:
            self._owner = None
        self._lock.release()

    def held(self) -> bool:
        """Whether the calling thread holds the lock."""
        return self._owner == threading.get_ident()

    def require(self, what: str) -> None:
        """Raise ``RuntimeError`` unless the calling thread holds the lock."""
        if not self.held():
            raise RuntimeError(f"{what} must be called holding the studio lock")


def holding_lock(method: Callable) -> Callable:
    """Mark a controller method that runs under ``self.ctx.lock``: it refuses to run without."""

    @functools.wraps(method)
    def checked(self, *args, **kwargs):
        self.ctx.lock.require(method.__qualname__)
        return method(self, *args, **kwargs)

    return checked


@dataclass(frozen=True)
class Demonstration:
    """One demonstrated motion.

    Attributes
    ----------
    name : str
        What the panel shows.
    t : ndarray, shape (N,)
        Sample times, seconds.
    X : ndarray, shape (N, 3)
        End-effector positions, metres.
    kind : {"sample", "recording", "upload", "file"}
        Where it came from.
    key : str
        Stable identifier (its file name in the data directory).
    motion : str
        Which motion it shows: ``AUTO`` (found when training), ``OWN`` (a motion of its
        own), or the key of another demonstration of the same motion ("Record again").
    """

    name: str
    t: np.ndarray
    X: np.ndarray
    kind: str = "recording"
    key: str = field(default_factory=lambda: uuid.uuid4().hex[:12])
    motion: str = AUTO

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}; got {self.kind!r}")
        if not isinstance(self.motion, str) or not (
                self.motion in (AUTO, OWN) or self.motion.isalnum()):
            raise ValueError(f"motion must be {AUTO!r}, {OWN!r} or a demonstration's key; "
                             f"got {self.motion!r}"[:200])
        if self.motion == self.key:
            raise ValueError("a demonstration cannot be the same motion as itself: use "
                             f"{OWN!r}")

    @property
    def duration(self) -> float:
        """Seconds from the first to the last sample."""
        return float(self.t[-1] - self.t[0])

    @cached_property
    def extent(self) -> float:
        """Largest distance between two samples, metres (``m_d`` of eq. 20); computed once."""
        return extent(self.X)

    def summary(self) -> str:
        """One line for the panel: size, duration and extent."""
        return (f"{len(self.X)} points, {self.duration:.1f} s, "
                f"extent {self.extent * 100:.1f} cm")


@dataclass(frozen=True)
class MotionChange:
    """A motion set on a kept demonstration (the Motion dropdown), as the undo stack keeps it.

    Attributes
    ----------
    key : str
        The changed demonstration's key.
    before : str
        Its motion before the change (``AUTO``, ``OWN`` or another demonstration's key).
    """

    key: str
    before: str


@dataclass
class Learned:
    """A trained model with what it learned from.

    Attributes
    ----------
    model : SequenceModel
    paths : list of ndarray, shape (N_k, 3)
        The prepared paths the patterns were built from (reproduction is measured
        against them, eq. 19).
    trained_on : list of str
        Keys of the demonstrations, one per path (may name demonstrations no longer kept),
        or empty: a model's own paths whose demonstrations are not known here.
    """

    model: SequenceModel
    paths: list[np.ndarray]
    trained_on: list[str]


class StudioState:
    """Demonstrations, the active one and the trained model, guarded by ``lock``.

    The methods take the lock themselves (it is re-entrant, so callers may hold it across
    several calls to make them one step).
    """

    def __init__(self):
        self.lock = OwnedLock()
        self.demos: list[Demonstration] = []
        self.active: int | None = None
        self.learned: Learned | None = None
        # the undo stack: removals (each a batch of (index, demonstration)) and motion changes
        self.removed: list[list[tuple[int, Demonstration]] | MotionChange] = []

    # -- demonstrations -----------------------------------------------------------------
    @property
    def active_demo(self) -> Demonstration | None:
        """The selected demonstration, if any."""
        with self.lock:
            return None if self.active is None else self.demos[self.active]

    def add(self, demo: Demonstration) -> int:
        """Keep ``demo`` and select it; returns its index."""
        with self.lock:
            self.demos.append(demo)
            self.active = len(self.demos) - 1
            return self.active

    def find(self, name: str, kind: str) -> int | None:
        """Index of a kept demonstration with this name and kind."""
        with self.lock:
            for i, demo in enumerate(self.demos):
                if demo.name == name and demo.kind == kind:
                    return i
            return None

    def select(self, index: int) -> Demonstration:
        """Make demonstration ``index`` the active one."""
        with self.lock:
            if not 0 <= index < len(self.demos):
                raise ValueError(f"no demonstration number {index + 1}; "
                                 f"{len(self.demos)} are kept")
            self.active = index
            return self.demos[index]

    def undo_recording(self) -> Demonstration | None:
        """Forget the most recent recording; returns it (None if there is none).

        Like every removal it can be taken back with :meth:`restore_removed`.
        """
        with self.lock:
            for i in range(len(self.demos) - 1, -1, -1):
                if self.demos[i].kind == "recording":
                    return self.remove(i)
            return None

    def remove(self, index: int) -> Demonstration:
        """Forget demonstration ``index`` (recoverable with :meth:`restore_removed`)."""
        with self.lock:
            if not 0 <= index < len(self.demos):
                raise ValueError(f"no demonstration number {index + 1}; "
                                 f"{len(self.demos)} are kept")
            removed = self.demos.pop(index)
            self.removed.append([(index, removed)])
            self._fix_active(index)
            return removed

    def reopen(self, demos: list[Demonstration], active: int | None) -> None:
        """Start from demonstrations reopened from the data directory, ``active`` selected
        (None: none; out of range: the last one)."""
        with self.lock:
            self.demos = list(demos)
            self.active = None if active is None or not self.demos else \
                active if 0 <= active < len(self.demos) else len(self.demos) - 1

    def clear(self) -> list[Demonstration]:
        """Forget every demonstration (the model stays; recoverable); returns them."""
        with self.lock:
            removed, self.demos, self.active = self.demos, [], None
            if removed:
                self.removed.append(list(enumerate(removed)))
            return removed

    def next_restore(self) -> str | None:
        """What :meth:`restore_removed` takes back next: ``"removal"``, ``"motion"`` (a
        motion change) or None (nothing)."""
        with self.lock:
            if not self.removed:
                return None
            return "motion" if isinstance(self.removed[-1], MotionChange) else "removal"

    def restore_removed(self) -> list[Demonstration]:
        """Take back the last removal, clear or motion change: bring back what a removal
        took, at its old places, or give a demonstration its motion from before the change;
        returns the demonstrations brought back or changed (empty if there is nothing to
        take back)."""
        with self.lock:
            if not self.removed:
                return []
            batch = self.removed.pop()
            if isinstance(batch, MotionChange):
                index = next((i for i, d in enumerate(self.demos) if d.key == batch.key), None)
                if index is None:  # not kept any more (removed without an undo entry)
                    return []
                self.demos[index] = dataclasses.replace(self.demos[index], motion=batch.before)
                self.active = index
                return [self.demos[index]]
            for index, demo in batch:
                self.demos.insert(min(index, len(self.demos)), demo)
            self.active = min(batch[-1][0], len(self.demos) - 1)
            return [demo for _, demo in batch]

    # -- motions ------------------------------------------------------------------------
    def set_motion(self, index: int, motion: str) -> Demonstration:
        """Say which motion demonstration ``index`` shows: ``AUTO``, ``OWN`` or the key of a
        kept demonstration of the same motion; returns the changed demonstration. A change
        can be taken back with :meth:`restore_removed`."""
        with self.lock:
            if not 0 <= index < len(self.demos):
                raise ValueError(f"no demonstration number {index + 1}; "
                                 f"{len(self.demos)} are kept")
            if motion not in (AUTO, OWN) and motion not in {d.key for d in self.demos}:
                raise ValueError(f"no kept demonstration has the key {motion!r}"[:200])
            before = self.demos[index].motion
            self.demos[index] = dataclasses.replace(self.demos[index], motion=motion)
            if motion != before:
                self.removed.append(MotionChange(self.demos[index].key, before))
            return self.demos[index]

    def motion_groups(self, indices: list[int] | None = None
                      ) -> tuple[list[list[int]], list[int]]:
        """The motions the user set among demonstrations ``indices`` (default: all kept).

        Returns
        -------
        groups : list of list of int
            Demonstrations the user grouped ("same as", "Record again"; a link to one not
            among ``indices`` is ignored) and those of their own motion, each increasing, in
            order of their first member.
        automatic : list of int
            The rest: left to the automatic grouping.
        """
        with self.lock:
            chosen = list(range(len(self.demos))) if indices is None else sorted(set(indices))
            position = {self.demos[i].key: i for i in chosen}
            parent = {i: i for i in chosen}

            def root(i: int) -> int:
                while parent[i] != i:
                    parent[i] = parent[parent[i]]
                    i = parent[i]
                return i

            linked = set()
            for i in chosen:
                target = position.get(self.demos[i].motion)
                if target is not None:
                    parent[root(i)] = root(target)
                    linked |= {i, target}
            explicit = linked | {i for i in chosen if self.demos[i].motion == OWN}
            groups: dict[int, list[int]] = {}
            for i in chosen:
                if i in explicit:
                    groups.setdefault(root(i), []).append(i)
            return list(groups.values()), [i for i in chosen if i not in explicit]

    def motion_of(self, index: int) -> list[int]:
        """The demonstrations the user grouped with ``index`` (itself included), in order."""
        with self.lock:
            groups, _ = self.motion_groups()
            return next((g for g in groups if index in g), [index])

    def forgotten_sources(self) -> list[str]:
        """Keys the current model was trained on that are no longer kept."""
        with self.lock:
            if self.learned is None:
                return []
            kept = {d.key for d in self.demos}
            return [k for k in self.learned.trained_on if k not in kept]

    def _fix_active(self, removed: int) -> None:
        """Keep the selection on the same demonstration after ``demos[removed]`` went."""
        if not self.demos or self.active is None:
            self.active = None if not self.demos else len(self.demos) - 1
        elif self.active > removed:
            self.active -= 1
        elif self.active == removed:
            self.active = min(removed, len(self.demos) - 1)

    def names(self) -> list[str]:
        """Panel labels of the kept demonstrations, numbered."""
        with self.lock:
            return [f"{i + 1}. {d.name}" for i, d in enumerate(self.demos)]

    # -- model --------------------------------------------------------------------------
    def set_learned(self, learned: Learned | None) -> None:
        """Replace the trained model (or drop it with None)."""
        with self.lock:
            self.learned = learned
