"""Training that checks itself: is a model's reproduction its demonstration, the right way?

Nearness alone (:func:`~ngpca.sequence.metrics.coverage`) cannot see a reproduction that
goes the wrong way round or takes the other branch at a crossing: both stay near the path.
:func:`verify` therefore tracks every reproduced point along the demonstration's own
arc-length parameter ``s`` - searching only near the previous ``s``, so that a jump to the
other branch of a crossing shows as a distance, not as progress - and measures the order:
``s`` must grow (forward, eq. 16-17) or shrink (reversed, eq. 21) round a full loop, or to
the end (the start) of an open path, and come to rest there.

:func:`fit_verified` is the training the CLI and the studio run: it fits, verifies, and on
failure climbs :data:`LADDER` before it gives up and marks the model unverified.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from ..limits import MAX_COORDINATE
from .fitting import SequenceSettings, capacity, fit_prepared, preprocessing_of, timed_paths
from .loops import arc_length, mean_loop, true_runs
from .metrics import distance_to_path, start_at_ddr, steps_to_reach
from .overlap import shared_stretches
from .reproduce import Reproducer, rollout
from .sequence_model import SequenceModel

#: A reproduced point counts as on the path within this many spacings of it.
ON_PATH = 1.5
#: Search for a point's place on the path this many spacings either side of the last place.
TRACK_REACH = 4.0
#: A step going back along the path by more than this many spacings, also summed with its
#: two neighbours, counts as wrong-way (:func:`wrong_way_fraction`) ...
BACKWARD_STEP = 0.3
#: ... and at most this fraction of the steps may.
MAX_WRONG_WAY = 0.02
#: A far start has reached the path within this many spacings of it: the paper's
#: E_th = 0.1 cm (eq. 19) at the default 3-5 mm spacing, in the path's own scale, so that the
#: verdict does not depend on the unit of length.
REACHED = 0.3
#: Far starts of the check: DDRs (eq. 20) and directions in the first three coordinates
#: (:func:`far_directions`): three irregular ones and the eight corners of a cube. A model
#: may hold a stray orbit off its path that catches the starts from one side only: a figure
#: eight at 4 mm of hand noise (seed 82, 32 units) sent 3 of 8 random directions round one
#: 22-47 mm from the path, which the four directions checked before (the three and the corner
#: (1, 1, -1)) all missed and two other corners found.
FAR_RATIOS = (2.0, 10.0)
FAR_DIRECTIONS = np.array([[1.0, 0.0, 1.0], [-1.0, 1.0, 0.0], [0.0, -1.0, -1.0]]
                          + [list(corner) for corner in itertools.product((-1.0, 1.0), repeat=3)])
#: Steps a far start may take to reach the path, and steps it must then follow it.
FAR_STEPS, FAR_FOLLOW = 120, 80
#: An open path's reproduction must end at rest: over its last ``REST_STEPS`` steps within
#: 2 spacings of the path's end and moving at most ``REST_WANDER`` spacings in all. Trained
#: alone an arc or s-curve rests exactly (0.0 mm over 200 steps); beside closed paths an arc
#: was seen reaching its end and then circling within 1 mm of it, 0.9 mm a step.
REST_STEPS, REST_WANDER = 10, 1.0
#: Starts on the path: places evenly along each demonstration, one every ``ON_PATH_EVERY``
#: spacings, each started from rest both ways, must move on along it the right way by
#: ``MOVES_ON`` spacings within ``ON_PATH_STEPS`` steps. A model may have a fixed point
#: anywhere on its path (seen: a stretch of 2-3 spacings before an out-and-back's tip); the
#: start of a demonstration finds only one there.
ON_PATH_EVERY, ON_PATH_STEPS, MOVES_ON = 1.0, 20, 5.0
#: The approach check: starts at this DDR (eq. 20) in the ``FAR_DIRECTIONS`` must reach the
#: path (eq. 19) and follow it in a median of at most ``APPROACH_STEPS`` steps, the paper's
#: Table 2 (36 at DDR 1000). With the paper's completion everywhere the winner's affine map
#: contracts by about ``(lambda - sigma^2) / (lambda + (k - 1) sigma^2)`` per step along its
#: principal direction far from the path, so a few long thin units made every distant start
#: crawl back; the reproduction's support (:class:`~ngpca.sequence.Reproducer`) brings them
#: back in a step or two, and a model whose distant starts mostly do not come back fails.
APPROACH_RATIO, APPROACH_STEPS = 1000.0, 36
#: The speed profile is compared over this many stretches of equal length along the path ...
SPEED_STRETCHES = 40
#: ... where the demonstrated speed varies (its coefficient of variation over the stretches
#: at least this; a steady speed has no profile to follow).
SPEED_VARIES = 0.2


@dataclass(frozen=True)
class DirectionCheck:
    """One reproduction from a demonstration's start (forward) or its end (reversed).

    Attributes
    ----------
    demonstration : int
        Index of the demonstration.
    reverse : bool
    closed : bool
        Whether the demonstration is a loop (else it must stop at its end).
    travelled : float
        Progress along the path in the expected direction: loops (closed) or the fraction of
        the open path.
    wrong_way : float
        Fraction of the steps that went back along the path.
    max_distance : float
        Largest distance from the path at the tracked place, metres.
    seconds : float
        Time the reproduction took for one loop (or the whole open path); nan if it never
        got round.
    demonstrated_seconds : float
        Time the demonstration took for it.
    problem : str
        Empty when the check passed, else what went wrong, in plain language.
    speed_correlation : float
        Correlation of the reproduced and the demonstrated speed at the same place, over
        ``SPEED_STRETCHES`` stretches; nan where the demonstrated speed hardly varies
        (``SPEED_VARIES``) or it cannot be measured.
    """

    demonstration: int
    reverse: bool
    closed: bool
    travelled: float
    wrong_way: float
    max_distance: float
    seconds: float
    demonstrated_seconds: float
    problem: str
    speed_correlation: float = float("nan")


@dataclass(frozen=True)
class VerificationReport:
    """What :func:`verify` found.

    Attributes
    ----------
    checks : tuple of DirectionCheck
        Forward and reversed, for every demonstration.
    far_returned, far_total : int
        Far starts that reached a path within ``E_th`` (eq. 19) and then followed it.
    approach_steps : float or None
        Median steps the starts at ``APPROACH_RATIO`` took to reach a path and follow it
        (inf when most did not); None when not measured.
    attempt : str
        The rungs of :data:`LADDER` climbed above the settings as given to train this model
        (:func:`fit_verified`), empty if none.
    shared : tuple of str
        Demonstrations that run together the same way (:mod:`~ngpca.sequence.overlap`), one
        plain sentence each: the likely reason when several do not verify together.
    stalls : tuple of str
        The starts on the path (:func:`on_path_stalls`) that did not move on: which
        demonstration, which way and where along it.
    on_path_total : int
        Starts on the path tried.
    """

    checks: tuple[DirectionCheck, ...]
    far_returned: int
    far_total: int
    approach_steps: float | None = None
    attempt: str = ""
    shared: tuple[str, ...] = ()
    stalls: tuple[str, ...] = ()
    on_path_total: int = 0

    @property
    def approach_slow(self) -> bool:
        """The starts at ``APPROACH_RATIO`` took more than ``APPROACH_STEPS`` (median)."""
        return self.approach_steps is not None and not self.approach_steps <= APPROACH_STEPS

    @property
    def passed(self) -> bool:
        """Every direction check passed, every start on the path moved on, every far start
        came back and the distant ones did so within ``APPROACH_STEPS`` (median)."""
        return (all(not c.problem for c in self.checks) and not self.stalls
                and self.far_returned == self.far_total and not self.approach_slow)

    @property
    def problems(self) -> list[str]:
        """What went wrong, one plain sentence each."""
        problems = [c.problem for c in self.checks if c.problem]
        if self.stalls:
            problems.append(f"{len(self.stalls)} of {self.on_path_total} starts on the path do "
                            f"not move on along it ({self.stalls[0]}"
                            + (", ..." if len(self.stalls) > 1 else "") + ")")
        if self.far_returned < self.far_total:
            problems.append(f"{self.far_total - self.far_returned} of {self.far_total} "
                            f"far starts did not come back to the path")
        if self.approach_slow and np.isfinite(self.approach_steps):
            problems.append(f"starts at DDR {APPROACH_RATIO:g} take a median of "
                            f"{self.approach_steps:g} steps to come back (the paper's Table 2: "
                            f"{APPROACH_STEPS})")
        elif self.approach_slow:
            problems.append(f"most starts at DDR {APPROACH_RATIO:g} do not come back")
        return problems

    @property
    def speed_correlation(self) -> float:
        """The lowest ``speed_correlation`` of the checks (nan if none was measured)."""
        measured = [c.speed_correlation for c in self.checks
                    if np.isfinite(c.speed_correlation)]
        return min(measured) if measured else float("nan")

    def summary(self) -> str:
        """One line: verified or not, why, and the timing."""
        count = len({c.demonstration for c in self.checks})
        several = count > 1
        if self.passed:
            which = f"each of the {count} demonstrations" if several else "the demonstration"
            text = (f"Verified: follows {which} forward and reversed"
                    + (f" from {self.on_path_total} starts on the path"
                       if self.on_path_total else "")
                    + f"; {self.far_returned}/{self.far_total} far starts return")
        else:
            text = "Not verified: " + "; ".join(self.problems)
            if self.shared:
                text += ". " + " ".join(self.shared).rstrip(".")
        timed = [c for c in self.checks if not c.reverse and np.isfinite(c.seconds)]
        correlated = np.isfinite(self.speed_correlation)
        if timed and several:
            shares = [c.seconds / c.demonstrated_seconds for c in timed]
            text += (f". Timing: each takes {min(shares):.0%}–{max(shares):.0%} of its "
                     f"demonstrated time")
            if correlated:
                text += (f", the speed correlating {self.speed_correlation:.2f} or better with "
                         f"the demonstrated speed")
        elif timed:
            c = timed[0]
            what = "a loop" if c.closed else "the path"
            text += (f". Timing: {what} takes {c.seconds:.1f} s "
                     f"(demonstrated {c.demonstrated_seconds:.1f} s)")
            if correlated:
                text += (f", the speed along it correlating {self.speed_correlation:.2f} with "
                         f"the demonstrated speed")
        if self.attempt:
            text += f". Trained with {self.attempt}"
        return text + "."

    def lines(self) -> list[str]:
        """The report as a few lines for a terminal."""
        lines = [self.summary()]
        for c in self.checks:
            unit = "loops" if c.closed else "of the path"
            lines.append(f"  demonstration {c.demonstration + 1} "
                         f"{'reversed' if c.reverse else 'forward '}: {c.travelled:.2f} {unit}, "
                         f"wrong way {c.wrong_way:.0%}, max distance "
                         f"{c.max_distance * 1000:.1f} mm"
                         + (f", {c.seconds:.1f} s (shown {c.demonstrated_seconds:.1f} s)"
                            if np.isfinite(c.seconds) else "")
                         + (f", speed correlation {c.speed_correlation:.2f}"
                            if np.isfinite(c.speed_correlation) else "")
                         + (f" - {c.problem}" if c.problem else ""))
        if self.on_path_total:
            lines.append(f"  starts on the path: {self.on_path_total - len(self.stalls)}/"
                         f"{self.on_path_total} moved on the right way"
                         + "".join(f"\n    {stall}" for stall in self.stalls))
        lines.append(f"  far starts (DDR {', '.join(f'{r:g}' for r in FAR_RATIOS)}): "
                     f"{self.far_returned}/{self.far_total} came back and followed")
        if self.approach_steps is not None:
            steps = "step" if self.approach_steps == 1 else "steps"
            lines.append(f"  starts at DDR {APPROACH_RATIO:g}: back in a median of "
                         f"{self.approach_steps:g} {steps} (at most {APPROACH_STEPS})")
        return lines


class PathTrack:
    """Places ``s`` of points along one path, each searched near the last (the tracking).

    Parameters
    ----------
    path : ndarray, shape (N, D)
        One loop (closed) or the whole path (open).
    closed : bool
        Whether the path's end joins its start (places then wrap round).
    spacing : float
        The step of a reproduction; the search reaches ``TRACK_REACH`` of them either side.
    """

    def __init__(self, path: np.ndarray, closed: bool, spacing: float):
        self.path, self.closed = path, closed
        self.S = arc_length(path)
        self.length = float(self.S[-1])
        self.a, self.ab = path[:-1], np.diff(path, axis=0)
        self.mid = (self.S[:-1] + self.S[1:]) / 2
        self.reach = TRACK_REACH * spacing

    def wrap(self, ds: np.ndarray) -> np.ndarray:
        """Arc-length differences, round the loop the short way if closed."""
        if not self.closed:
            return ds
        return (ds + self.length / 2) % self.length - self.length / 2

    def nearest(self, point: np.ndarray) -> float:
        """The place of the path's nearest point (no tracking)."""
        return self.place(point, np.arange(len(self.a)))[0]

    def branches(self, point: np.ndarray, radius: float) -> list[float]:
        """Places of the path's nearest point on every stretch of it within ``radius`` of
        ``point`` (nearest first; the nearest place alone if none is that near). Near a
        crossing there are two: a point there lies on both branches."""
        f, d = self._project(point, self.a, self.ab)
        near = d <= radius
        if not near.any():
            return [self.nearest(point)]
        found = []
        for start, stop in true_runs(near, self.closed):  # stretches of near segments
            stretch = np.arange(start, stop if stop > start else stop + len(d)) % len(d)
            k = stretch[np.argmin(d[stretch])]  # one place per stretch: where it comes nearest
            found.append((d[k], float(self.S[k] + f[k] * (self.S[k + 1] - self.S[k]))))
        return [place for _, place in sorted(found)]

    def place(self, point: np.ndarray, segments: np.ndarray) -> tuple[float, float]:
        """Place and distance of the nearest point on the given ``segments``."""
        f, d = self._project(point, self.a[segments], self.ab[segments])
        k = int(np.argmin(d))
        seg = segments[k]
        return float(self.S[seg] + f[k] * (self.S[seg + 1] - self.S[seg])), float(d[k])

    @staticmethod
    def _project(point: np.ndarray, a: np.ndarray, ab: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
        """Where ``point`` projects onto the segments ``a + f ab`` (``f`` in 0..1) and its
        distance from each."""
        f = np.clip(((point - a) * ab).sum(1) / np.maximum((ab**2).sum(1), 1e-300), 0.0, 1.0)
        return f, np.linalg.norm(point - (a + f[:, None] * ab), axis=1)

    def follow(self, points: np.ndarray, s0: float) -> tuple[np.ndarray, np.ndarray]:
        """Tracked places and distances of ``points`` starting near ``s0``: each point's
        place on the segments near the last place (compiled, :mod:`._tracking`; the same
        numbers as :meth:`follow_reference`)."""
        from . import _tracking  # compiled on first use: importing ngpca stays light

        return _tracking.follow(self.a, self.ab, self.S, self.mid, self.length, self.closed,
                                self.reach, np.ascontiguousarray(points, dtype=float),
                                float(s0))

    def follow_reference(self, points: np.ndarray, s0: float
                         ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`follow` point by point with :meth:`place` (the reference)."""
        s, places, distances = s0, [], []
        for point in points:
            segments = np.flatnonzero(np.abs(self.wrap(self.mid - s)) <= self.reach)
            if len(segments) == 0:
                segments = np.arange(len(self.a))
            s, d = self.place(point, segments)
            places.append(s)
            distances.append(d)
        return np.array(places), np.array(distances)


def wrong_way_fraction(progress: np.ndarray, spacing: float) -> float:
    """The fraction of steps that go back along the path.

    A step counts when it goes back more than ``BACKWARD_STEP`` spacings and so do the
    three steps around it together. A reproduction going the wrong way goes back step after
    step; where it cuts a hairpin's tip, the tracked place falls back once and then jumps
    ahead two or three spacings, which is not going the wrong way.

    Parameters
    ----------
    progress : ndarray, shape (n,)
        Each step's progress along the path, metres (positive: the right way).
    spacing : float

    Returns
    -------
    float
    """
    if len(progress) == 0:
        return 0.0
    limit = -BACKWARD_STEP * spacing
    around = progress + np.r_[0.0, progress[:-1]] + np.r_[progress[1:], 0.0]
    return float(np.mean((progress < limit) & (around < limit)))


def check_direction(model: SequenceModel, track: PathTrack, spacing: float, reverse: bool,
                    tolerance: float, demonstration: int = 0,
                    loop_seconds: float = float("nan"),
                    loop_times: np.ndarray | None = None) -> DirectionCheck:
    """Reproduce from a path's start (forward; reversed from its end if open) and judge the
    order: within ``tolerance`` of the tracked place, the right way, a full loop or to the
    end and at rest there (``REST_STEPS``, ``REST_WANDER``).

    Parameters
    ----------
    model : SequenceModel
    track : PathTrack
        The path (one loop, or the whole open path).
    spacing : float
        The model's step.
    reverse : bool
    tolerance : float
        Largest accepted distance from the tracked place, metres.
    demonstration : int
        Index reported in the check.
    loop_seconds : float
        How long the demonstration took for the path.
    loop_times : ndarray, shape (len(track.path),), optional
        When the demonstration passed each point of the track; gives the speed profile.

    Returns
    -------
    DirectionCheck
    """
    L, closed = track.length, track.closed
    n_steps = int(np.ceil(1.3 * L / spacing)) + 30
    at_end = reverse and not closed
    result = rollout(model, track.path[-1] if at_end else track.path[0], n_steps,
                     reverse=reverse, motion=_motion_of(model, demonstration))
    s, distance = track.follow(result.positions, L if at_end else 0.0)
    progress = (-1.0 if reverse else 1.0) * track.wrap(np.diff(s))
    travelled = float(progress.sum() / L)
    wrong_way = wrong_way_fraction(progress, spacing)
    max_distance = float(distance.max())
    done = np.flatnonzero(np.cumsum(progress) >= (1.0 if closed else 0.97) * L)
    seconds = float(result.times[done[0] + 1]) if len(done) else float("nan")
    name = f"demonstration {demonstration + 1} {'reversed' if reverse else 'forward'}"
    problem = ""
    if max_distance > tolerance:
        problem = (f"{name} leaves the path ({max_distance * 1000:.1f} mm from it, or onto "
                   f"another branch)")
    elif wrong_way > MAX_WRONG_WAY or travelled < 0:
        problem = f"{name} goes the wrong way along the path"
    elif closed and travelled < 1.0:
        problem = f"{name} does not get round the loop ({travelled:.2f} loops)"
    elif not closed and np.abs(s[-REST_STEPS:] - (0.0 if reverse else L)).max() > 2 * spacing:
        problem = f"{name} does not stop at the path's {'start' if reverse else 'end'}"
    elif not closed and (wander := arc_length(result.positions[-REST_STEPS:])[-1]) > (
            REST_WANDER * spacing):
        problem = (f"{name} reaches the path's {'start' if reverse else 'end'} but does not "
                   f"rest there (it moves {wander * 1000:.0f} mm in its last {REST_STEPS} "
                   "steps)")
    speed = (speed_correlation(track, loop_times, s, result.times)
             if loop_times is not None else float("nan"))
    return DirectionCheck(demonstration, reverse, closed, travelled, wrong_way, max_distance,
                          seconds, loop_seconds, problem, speed)


def speed_correlation(track: PathTrack, loop_times: np.ndarray, s: np.ndarray,
                      times: np.ndarray, stretches: int = SPEED_STRETCHES) -> float:
    """Correlation of the demonstrated and the reproduced speed over ``stretches`` equal
    stretches of the path.

    The demonstrated speed in a stretch is its arc length over the time ``loop_times`` (at
    the track's points) spent in it; the reproduced speed the tracked progress ``s`` over
    the ``times`` of the steps whose middle lies in it. Stretches the reproduction did not
    pass are left out. nan if the demonstrated speed hardly varies (``SPEED_VARIES``) or
    fewer than three stretches are left.
    """
    S, length = track.S, track.length
    shown_bin = np.minimum(((S[:-1] + S[1:]) / 2 / length * stretches).astype(int),
                           stretches - 1)
    shown = _per_bin(np.diff(S), np.diff(np.asarray(loop_times, dtype=float)), shown_bin,
                     stretches)
    step = track.wrap(np.diff(s))
    middle = (s[:-1] + step / 2) % length if track.closed else s[:-1] + step / 2
    moved_bin = np.clip((middle / length * stretches).astype(int), 0, stretches - 1)
    reproduced = _per_bin(np.abs(step), np.diff(times), moved_bin, stretches)
    ok = np.isfinite(shown) & np.isfinite(reproduced)
    if ok.sum() < 3 or not np.std(shown[ok]) >= SPEED_VARIES * np.mean(shown[ok]) \
            or np.std(reproduced[ok]) == 0:
        return float("nan")
    return float(np.corrcoef(shown[ok], reproduced[ok])[0, 1])


def _per_bin(distance: np.ndarray, seconds: np.ndarray, where: np.ndarray, bins: int
             ) -> np.ndarray:
    """Speed per bin: the distances over the seconds of the entries in it (nan if none)."""
    travelled = np.bincount(where, weights=distance, minlength=bins)
    spent = np.bincount(where, weights=seconds, minlength=bins)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(spent > 0, travelled / spent, np.nan)


def far_start_returns(model: SequenceModel, start, tracks: Sequence[PathTrack], spacing: float,
                      tolerance: float, n_steps: int = FAR_STEPS,
                      follow: int = FAR_FOLLOW) -> int | None:
    """Steps a start takes to come within ``REACHED`` spacings of one of the paths (eq. 19,
    with ``E_th`` in the path's scale), if it does
    so within ``n_steps`` and then follows that path for ``follow`` steps (within
    ``tolerance``, the right way, on round a loop or to the end of an open path); else None.
    Where the start comes to a crossing, following either branch counts
    (:meth:`PathTrack.branches`).
    """
    positions = rollout(model, start, n_steps + follow).positions
    reached = [steps_to_reach(positions[: n_steps + 1], t.path, REACHED * spacing)
               for t in tracks]
    if all(n is None for n in reached):
        return None
    n = min(r for r in reached if r is not None)
    track = tracks[int(np.argmin([distance_to_path(positions[n][None], t.path)[0]
                                  for t in tracks]))]
    after = positions[n:]
    # Near a crossing the start has reached both branches: it follows the path if it
    # follows either (the tracker, started on the other, would see a jump).
    for s0 in track.branches(after[0], tolerance):
        s, distance = track.follow(after, s0)
        progress = track.wrap(np.diff(s))
        if track.closed:
            moved = progress.sum() >= min(0.5 * follow * spacing, 0.5 * track.length)
        else:
            moved = abs(s[-1] - track.length) <= 2 * spacing
        if (distance.max() <= tolerance and moved
                and wrong_way_fraction(progress, spacing) <= MAX_WRONG_WAY):
            return n
    return None


def on_path_stalls(model: SequenceModel, track: PathTrack, spacing: float, tolerance: float,
                   demonstration: int = 0, every: float = ON_PATH_EVERY
                   ) -> tuple[list[str], int]:
    """Starts from rest at places evenly along a path, one every ``every`` spacings, each
    way, that do not move on along it.

    A start moves on if, within ``ON_PATH_STEPS`` steps, it goes ``MOVES_ON`` spacings the
    right way along the path (tracked from its place, on either branch at a crossing),
    within ``tolerance`` of it. Single steps back are not counted against it: started from
    rest, the memory holds no direction, and the first steps may go back a little before
    the motion sets in (the direction checks judge the order over whole loops). On an open
    path only the places with that much path ahead are started.

    Returns
    -------
    stalls : list of str
        One plain description per start that did not move on.
    tried : int
        Starts tried.
    """
    ahead = (MOVES_ON + 2.0) * spacing
    n_starts = max(1, int(np.ceil(track.length / (every * spacing))))
    stalls, tried = [], 0
    for reverse in (False, True):
        sign = -1.0 if reverse else 1.0
        reproducer = Reproducer(model, track.path[0], reverse,
                                motion=_motion_of(model, demonstration))
        for place in (np.arange(n_starts) + 0.5) / n_starts * track.length:
            if not track.closed and (place < ahead if reverse else
                                     place > track.length - ahead):
                continue
            tried += 1
            start = _point_at(track, place)
            reproducer.reset(start)
            positions = np.vstack([start, reproducer.run(ON_PATH_STEPS)[1]])
            moved = False
            for s0 in track.branches(start, tolerance):
                s, distance = track.follow(positions, s0)
                progress = sign * track.wrap(np.diff(s))
                if progress.sum() >= MOVES_ON * spacing and distance.max() <= tolerance:
                    moved = True
                    break
            if not moved:
                stalls.append(f"demonstration {demonstration + 1} "
                              f"{'reversed' if reverse else 'forward'} from "
                              f"{place / track.length:.0%} along it")
    return stalls, tried


def _motion_of(model: SequenceModel, demonstration: int) -> int | None:
    """The motion a demonstration's checks play: the path motion it was learned as (each
    plays on its own units), or None (the best-explaining motion) where the model does not
    hold it as one."""
    motions = model.motions
    if len(motions) == len(model.paths) and demonstration < len(motions):
        return demonstration
    return None


def _point_at(track: PathTrack, place: float) -> np.ndarray:
    """The point of the path at arc length ``place``."""
    return np.array([np.interp(place, track.S, column) for column in track.path.T])


def far_directions(dimension: int) -> np.ndarray:
    """:data:`FAR_DIRECTIONS` in a space of ``dimension`` coordinates: cut to its first
    coordinates or padded with zeros, each distinct direction once."""
    directions = np.zeros((len(FAR_DIRECTIONS), dimension))
    kept = min(dimension, FAR_DIRECTIONS.shape[1])
    directions[:, :kept] = FAR_DIRECTIONS[:, :kept]
    distinct = dict.fromkeys(tuple(row) for row in directions if np.any(row))
    return np.array(list(distinct))


def verify_prepared(model: SequenceModel, paths: Sequence[np.ndarray],
                    path_times: Sequence[np.ndarray], spacing: float) -> VerificationReport:
    """:func:`verify` on paths prepared by :func:`~ngpca.sequence.fitting.timed_paths`."""
    tolerance = ON_PATH * spacing
    checks, tracks = [], []
    for k, (Y, t) in enumerate(zip(paths, path_times, strict=True)):
        loop, closed, loop_times = mean_loop(np.asarray(Y), spacing, np.asarray(t, dtype=float))
        seconds = float(loop_times[-1] - loop_times[0])
        tracks.append(PathTrack(loop, closed, spacing))
        checks += [check_direction(model, tracks[-1], spacing, reverse, tolerance, k, seconds,
                                   loop_times)
                   for reverse in (False, True)]
    stalls, on_path_total = [], 0
    for k, track in enumerate(tracks):
        found, tried = on_path_stalls(model, track, spacing, tolerance, k)
        stalls += found
        on_path_total += tried
    reference = np.vstack(paths)
    directions = far_directions(reference.shape[1])
    returned = sum(far_start_returns(model, start_at_ddr(reference, ratio, direction), tracks,
                                     spacing, tolerance) is not None
                   for ratio in FAR_RATIOS for direction in directions)
    starts = [start_at_ddr(reference, APPROACH_RATIO, direction) for direction in directions]
    approach_steps = None  # a path near the largest coordinates has no start that far out
    if np.abs(starts).max() <= MAX_COORDINATE:
        approach = [far_start_returns(model, start, tracks, spacing, tolerance)
                    for start in starts]
        approach_steps = float(np.median([np.inf if n is None else n for n in approach]))
    return VerificationReport(tuple(checks), int(returned), len(FAR_RATIOS) * len(directions),
                              approach_steps, stalls=tuple(stalls), on_path_total=on_path_total)


def verify(model: SequenceModel, demos: Sequence, times: Sequence = ()) -> VerificationReport:
    """Check a sequence model against the demonstrations it learned.

    For every demonstration: a forward reproduction from its start and a reversed one (from
    its start round a loop, from its end along an open path) must stay within
    ``ON_PATH`` spacings of it at the tracked place, go the demonstrated way (at most
    ``MAX_WRONG_WAY`` of the steps back), get round a full loop (or to the end of an open
    path and come to rest there, ``REST_WANDER``). Started from rest every
    ``ON_PATH_EVERY`` spacings along it, each way, the reproduction must move on along it
    (:func:`on_path_stalls`). Far starts (``FAR_RATIOS`` x ``FAR_DIRECTIONS``, eq. 20) must
    reach a path within ``E_th`` (eq. 19) in ``FAR_STEPS`` steps and then follow it, and the
    starts at ``APPROACH_RATIO`` must do so in a median of at most ``APPROACH_STEPS``.

    Parameters
    ----------
    model : SequenceModel
        A sequence model (its metadata records how its demonstrations were prepared).
    demos : sequence of array-like, shape (N_k, D)
    times : sequence of array-like, shape (N_k,), optional
        Sample times, seconds (default: every ``SAMPLE_PERIOD``).

    Returns
    -------
    VerificationReport
    """
    paths, path_times, spacing = timed_paths(demos, preprocessing_of(model), times)
    return verify_prepared(model, paths, path_times, spacing)


def _more_units(settings: SequenceSettings, params: dict, auto: dict):
    units = min(2 * int(params.get("n_units", auto["n_units"])), auto["most_units"])
    steps = 2 * int(params.get("n_iter", auto["n_iter"]))
    return settings, {**params, "n_units": units, "n_iter": steps}


def _floor(sigma_floor: float) -> Callable:
    """A rung that sets the sigma floor (spacings), replacing any explicit ``min_variance``."""
    def rung(settings: SequenceSettings, params: dict, auto: dict):
        return (replace(settings, sigma_floor=max(settings.sigma_floor, sigma_floor)),
                {k: v for k, v in params.items() if k != "min_variance"})
    return rung


#: What :func:`fit_verified` tries, in order, until the model verifies, each rung on top of the
#: one before: the settings as given, sigma floors of 0.675, 0.75 and 0.825 spacings (a wider
#: floor makes each unit's completion pull harder towards its path), twice the units and
#: steps (a long or complicated path), windows two points longer (a longer memory for
#: crossings), a floor of 0.9 spacings (a trefoil at 4 mm of noise took another branch at
#: 0.9). A floor never goes down from the settings as given, and a rung that changes nothing
#: is skipped (from the default floor of 0.75 the first retry is 0.825). The floors come
#: before more units or longer windows, which change what the model learns of the path
#: itself: at 4 mm of noise twice the units merged an out-and-back's two legs 6 mm apart.
LADDER: tuple[tuple[str, Callable], ...] = (
    ("the settings as given", lambda settings, params, auto: (settings, params)),
    ("a sigma floor of 0.675 spacings", _floor(0.675)),
    ("a sigma floor of 0.75 spacings", _floor(0.75)),
    ("a sigma floor of 0.825 spacings", _floor(0.825)),
    ("twice the units", _more_units),
    ("windows two points longer",
     lambda settings, params, auto: (replace(settings, window=settings.window + 2), params)),
    ("a sigma floor of 0.9 spacings", _floor(0.9)),
)


def fit_verified(demos: Sequence, settings: SequenceSettings | None = None,
                 callback=None, names: Sequence[str] = (), times: Sequence = (),
                 labels: Sequence[str] = (), on_retry=None,
                 **params) -> tuple[SequenceModel, VerificationReport]:
    """Train, verify, and climb :data:`LADDER` until the model verifies.

    Parameters are those of :func:`~ngpca.sequence.fitting.fit_demonstrations` (``settings``
    None: :class:`SequenceSettings`'s defaults), and ``labels``: how the report names the
    demonstrations (default ``names``). Demonstrations that run together the same way
    (:func:`~ngpca.sequence.overlap.shared_stretches`) are named in the report. A training
    stopped by ``callback`` is verified as it is, without retries. ``on_retry(rung, why)``,
    if given, is called before each rung after the first with the rung's name and the last
    model's first problem, both plain text (what a progress display shows). When no rung
    verifies, the first rung's model (the settings the user chose) is returned, marked
    unverified.

    Returns
    -------
    model : SequenceModel
        Its metadata records ``verified`` and the report's summary as ``verification``;
        :attr:`SequenceModel.report` is ``report``.
    report : VerificationReport
    """
    settings = settings if settings is not None else SequenceSettings()
    paths, path_times, spacing = timed_paths(demos, settings.preprocessing, times)
    auto = {**capacity(paths, spacing, settings.window),
            "most_units": max(1, sum(len(Y) - settings.window + 1 for Y in paths) // 2)}
    shared = tuple(stretch.describe(labels or names) for stretch in
                   shared_stretches(paths, spacing, settings.window))
    first = None
    rung_settings, rung_params = settings, dict(params)
    climbed: list[str] = []
    why = ""
    for name, rung in LADDER:
        climbed_to = rung(rung_settings, rung_params, auto)
        if climbed and climbed_to == (rung_settings, rung_params):
            continue  # the settings already hold this rung (a floor as high or higher)
        stopped = []

        def watch(step, model, _stopped=stopped):
            stop = bool(callback(step, model)) if callback is not None else False
            if stop:
                _stopped.append(step)
            return stop

        if climbed and on_retry is not None:
            on_retry(name, why)
        rung_settings, rung_params = climbed_to
        model = fit_prepared(paths, path_times, spacing, rung_settings, watch, names,
                             **rung_params)
        report = verify_prepared(model, paths, path_times, spacing)
        climbed.append(name)
        report = replace(report, attempt=", ".join(climbed[1:]), shared=shared)
        if first is None:
            first = (model, report)
        if stopped or report.passed:
            break
        why = f"the model did not verify: {report.problems[0]}"
    else:
        model, report = first
    return model.with_verification(report), report
