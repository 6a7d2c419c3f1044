"""Verification that fits a skill: leave one demonstration out, train on the rest, and play
from its start (the LASA benchmark's held-out protocol, on the user's own demonstrations).

A held-out case is judged on what a user of the skill cares about (:class:`HeldOut`):

* it **reaches the goal**: the reproduction ends within ``E_TH`` (1 mm, eq. 19) of it;
* it **follows the motion**: its DTW distance
  (:func:`~ngpca.sequence.similarity.dtw_distance`) to the held-out demonstration is at most
  ``DTW_FACTOR`` times how far the demonstrations of its motion themselves lie from it (the
  median DTW distance of the others of its motion: those within ``SAME_MOTION`` times the
  nearest one's distance; the others of a mix of motions to one goal, LASA's Multi_Models,
  are another motion), never less than ``DTW_EXTENT`` of the motion's extent and never more
  than ``BRANCH`` of it (farther, a run follows another branch by the skill's own measure).
  A run the wrong way round, onto another branch, or of another motion is far from it;
* it **keeps the demonstrated speed**: no step is faster than ``SPEED_FACTOR`` times the
  fastest demonstrated speed (no jump), and it arrives within ``DURATION_FACTOR`` of the
  demonstrations' durations (shortest / factor .. longest x factor).

The full skill must also bring far starts back (DDR 10, eq. 20) to the goal. The skill
verifies when every case passes. A failing case says how far off the reproduction is, and
where: the share of the way along the held-out demonstration where it strays farthest
beyond the other demonstrations of its motion (:func:`~ngpca.sequence.similarity.dtw_profile`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..preprocess import extent
from .metrics import E_TH
from .similarity import dtw_distance, dtw_profile
from .skill import (
    BRANCH,
    Skill,
    fit_prepared,
    prepared_demonstrations,
    resampled_by_length,
)

#: A held-out reproduction may lie this many times farther (DTW) from its demonstration than
#: the other demonstrations of its motion do (their median), but no farther than ``BRANCH``
#: of the motion's extent: on LASA twice the median reaches 0.22 of it (CShape), and three
#: routes to one goal each shown once, forced into a skill, 0.6 of it (one route, left out,
#: passed 48 mm from its demonstration, 0.45 of the extent) ...
DTW_FACTOR = 2.0
#: ... and at least this share of the motion's extent (a skill trained with far too few
#: units, or on different motions, lies 10-30 mm from a LASA demonstration 50 mm across;
#: a working one 0.3-3 mm).
DTW_EXTENT = 0.05
#: The others of the held-out demonstration's motion: those at most this many times as far
#: (DTW) from it as the nearest (on LASA's Multi_Models, those of its own motion lie within
#: 3.2 times the nearest one's distance, those of another 5.3-30 times as far).
SAME_MOTION = 4.0
#: No step of a held-out reproduction is faster than this times the fastest demonstrated
#: speed (the benchmark's "no teleport": the working LASA reproductions stay below 1.0).
SPEED_FACTOR = 2.0
#: A held-out reproduction arrives at the goal after between the shortest demonstration's
#: duration divided by this and the longest one's times this (the LASA reproductions that
#: reach the goal and follow the motion arrive after 0.87 times the shortest to 1.53 times
#: the longest, one that wanders about the goal before it settles 1.8 times; a run at 3
#: times the speed of demonstrations that vary by 10 % after 0.37 times the shortest).
DURATION_FACTOR = 2.0
#: Far starts: DDR (eq. 20), along every axis both ways ...
FAR_DDR = 10.0
#: ... run this many times longer than a start near the motion (a far start pulled in to
#: a unit's support may land beside the motion's far end).
FAR_RUN = 5


@dataclass(frozen=True)
class HeldOut:
    """One demonstration left out and played from its start.

    Attributes
    ----------
    index : int
    final : float
        Distance of the reproduction's last point to the goal, metres.
    dtw : float
        DTW distance to the held-out demonstration, metres.
    bound : float
        The largest DTW distance that passes, metres.
    spread : float
        How far the other demonstrations of its motion lie from it (median DTW), metres.
    worst_phase : float
        Share of the way along the held-out demonstration (0 start, 1 end) where the
        reproduction strays farthest beyond the other demonstrations of its motion.
    worst_off : float
        How far the reproduction is from the held-out demonstration there, metres.
    worst_others : float
        How far the farthest other demonstration of its motion is from it there, metres.
    duration : float
        Seconds until the reproduction first comes within ``E_TH`` of the goal (inf: never).
    durations : tuple of float
        The shortest and longest demonstration's duration, seconds.
    speed : float
        The reproduction's fastest step over the fastest demonstrated speed.
    """

    index: int
    final: float
    dtw: float
    bound: float
    spread: float
    worst_phase: float
    worst_off: float
    worst_others: float
    duration: float
    durations: tuple
    speed: float

    @property
    def reached(self) -> bool:
        """It ended within ``E_TH`` (eq. 19) of the goal."""
        return self.final <= E_TH

    @property
    def followed(self) -> bool:
        """Its DTW distance to the held-out demonstration is within ``bound``."""
        return self.dtw <= self.bound

    @property
    def on_time(self) -> bool:
        """It arrived within ``DURATION_FACTOR`` of the demonstrated durations."""
        low, high = self.durations
        return low / DURATION_FACTOR <= self.duration <= high * DURATION_FACTOR

    @property
    def timed(self) -> bool:
        """It arrived on time and made no step faster than ``SPEED_FACTOR`` times the fastest
        demonstrated speed."""
        return self.on_time and self.speed <= SPEED_FACTOR

    @property
    def passed(self) -> bool:
        """It reached the goal, followed the motion and kept its speed."""
        return self.reached and self.followed and self.timed

    def problems(self) -> list[str]:
        """What is wrong with the reproduction, in a user's words (empty if it passed)."""
        out = []
        if not self.reached:
            out.append(f"ends {self.final * 1e3:.1f} mm from the goal")
        if not self.followed and DTW_FACTOR * self.spread > self.bound:
            out.append(f"lies {self.dtw * 1e3:.1f} mm from it (DTW; at most "
                       f"{self.bound * 1e3:.1f} passes), but so do the others: they lie "
                       f"{self.spread * 1e3:.1f} mm from it, another motion (show this one "
                       f"again, or train it apart)")
        elif not self.followed:
            out.append(f"strays {self.worst_off * 1e3:.1f} mm from it {self.worst_phase:.0%} "
                       f"of the way along (the other demonstrations of its motion: "
                       f"{self.worst_others * 1e3:.1f} mm there), DTW {self.dtw * 1e3:.1f} mm "
                       f"(at most {self.bound * 1e3:.1f} passes)")
        if self.reached and self.speed > SPEED_FACTOR:
            out.append(f"jumps: a step {self.speed:.1f} times the fastest demonstrated speed")
        low, high = self.durations
        if self.reached and not self.on_time:
            out.append(f"takes {self.duration:.1f} s to the goal (the demonstrations "
                       f"{low:.1f}-{high:.1f} s)")
        return out


@dataclass
class SkillReport:
    """What leave-one-out verification found.

    Attributes
    ----------
    names : tuple of str
        The demonstrations' names.
    cases : list of HeldOut
    far_finals : list of float
        Final distances to the goal of the full skill's far starts, metres.
    """

    names: tuple
    cases: list = field(default_factory=list)
    far_finals: list = field(default_factory=list)

    @property
    def passed(self) -> bool:
        """Every held-out case passed and every far start came back to the goal."""
        return (bool(self.cases) and all(c.passed for c in self.cases)
                and all(f <= E_TH for f in self.far_finals))

    def _name(self, k: int) -> str:
        return self.names[k] if k < len(self.names) and self.names[k] else f"d{k + 1}"

    def summary(self) -> str:
        """One line: the verdict and why."""
        good = sum(c.passed for c in self.cases)
        if self.passed:
            return (f"Verified: each of {len(self.cases)} demonstrations left out is "
                    f"reproduced from its start to the goal, along it (DTW at most "
                    f"{max(c.dtw for c in self.cases) * 1e3:.1f} mm) at its speed, and far "
                    f"starts come back")
        failing = [c for c in self.cases if not c.passed]
        if failing:
            c = failing[0]
            return (f"Not verified: {good} of {len(self.cases)} demonstrations left out are "
                    f"reproduced; with {self._name(c.index)} left out, the reproduction from "
                    f"its start {'; '.join(c.problems())}")
        far = sum(f > E_TH for f in self.far_finals)
        return (f"Not verified: {far} of {len(self.far_finals)} far starts (DDR {FAR_DDR:g}) do "
                f"not come back to the goal")

    def lines(self, verbose: bool = False) -> list[str]:
        """The report: the summary and one line per held-out demonstration (at most about
        15 lines); ``verbose`` adds each case's timing and the far starts one by one."""
        out = [self.summary()]
        for c in self.cases:
            out.append(f"  {self._name(c.index)} left out: {'ok' if c.passed else 'FAILED'}, "
                       f"ends {c.final * 1e3:.2f} mm from the goal, DTW {c.dtw * 1e3:.2f} mm "
                       f"(at most {c.bound * 1e3:.2f})")
            if verbose:
                low, high = c.durations
                out.append(f"    farthest off {c.worst_phase:.0%} of the way: "
                           f"{c.worst_off * 1e3:.2f} mm (the other demonstrations of its "
                           f"motion {c.worst_others * 1e3:.2f} mm); {c.duration:.2f} s to the "
                           f"goal (demonstrated {low:.2f}-{high:.2f} s); fastest step "
                           f"{c.speed:.2f} times the fastest demonstrated")
        back = sum(f <= E_TH for f in self.far_finals)
        out.append(f"  far starts at DDR {FAR_DDR:g}: {back} of {len(self.far_finals)} back "
                   f"at the goal")
        if verbose:
            out += [f"    far start {i + 1}: ends {f * 1e3:.2f} mm from the goal"
                    for i, f in enumerate(self.far_finals)]
        return out


def far_starts(skill: Skill) -> np.ndarray:
    """Starts at DDR ``FAR_DDR`` (eq. 20) from the centre of the demonstrations, along each
    axis both ways, shape (2 D, D)."""
    points = np.vstack(skill.paths)
    center = points.mean(axis=0)
    D = points.shape[1]
    directions = np.vstack([np.eye(D), -np.eye(D)])
    return center + FAR_DDR * extent(points) * directions


def arrival(positions: np.ndarray, times: np.ndarray, goal: np.ndarray) -> float:
    """Seconds until ``positions`` (n, D) first come within ``E_TH`` of ``goal`` (inf:
    never)."""
    inside = np.flatnonzero(np.linalg.norm(positions - goal, axis=1) <= E_TH)
    return float(times[inside[0]] - times[0]) if len(inside) else np.inf


def fastest_speed(demos: Sequence[np.ndarray], times: Sequence[np.ndarray],
                  spacing: float) -> float:
    """The fastest demonstrated speed, m/s: over steps of ``spacing`` along each
    demonstration (:func:`~ngpca.sequence.skill.resampled_by_length`, as a skill trains on
    them), so the hand's noise between samples does not count as speed."""
    return max(float(spacing / np.diff(resampled_by_length(X, t, spacing)[1]).min())
               for X, t in zip(demos, times, strict=True))


def judge(Y: np.ndarray, T: np.ndarray, k: int, demos: Sequence[np.ndarray],
          times: Sequence[np.ndarray], ends: np.ndarray, goal: np.ndarray,
          size: float, top_speed: float) -> HeldOut:
    """Judge the reproduction ``Y`` (n, D) at times ``T`` (n,) from the start of
    demonstration ``k`` against it and the other ``demos`` (each ending at its row of
    ``ends``, (K, D)): see the module's criteria.

    ``goal`` (D,) is where it must end, ``size`` the motion's extent (eq. 20) and
    ``top_speed`` the fastest demonstrated speed, m/s (:func:`fastest_speed`).
    """
    # each demonstration as prepared, ending where it ended (smoothing pulls an end back)
    whole = [np.vstack([X, end]) for X, end in zip(demos, ends, strict=True)]
    held = whole[k]
    rest = [i for i in range(len(whole)) if i != k]
    distances = np.array([dtw_distance(whole[i], held) for i in rest])
    mates = distances <= SAME_MOTION * distances.min()  # the others of its motion
    spread = float(np.median(distances[mates]))
    others = np.max([dtw_profile(whole[i], held)
                     for i, mate in zip(rest, mates, strict=True) if mate], axis=0)
    off = dtw_profile(Y, held)
    worst = int(np.argmax(off - others))
    durations = [float(t[-1] - t[0]) for t in times]
    steps = np.linalg.norm(np.diff(Y, axis=0), axis=1) / np.maximum(np.diff(T), 1e-12)
    return HeldOut(index=k, final=float(np.linalg.norm(Y[-1] - goal)),
                   dtw=dtw_distance(Y, held),
                   bound=float(max(min(DTW_FACTOR * spread, BRANCH * size), DTW_EXTENT * size)),
                   spread=spread,
                   worst_phase=worst / (len(off) - 1), worst_off=float(off[worst]),
                   worst_others=float(others[worst]), duration=arrival(Y, T, goal),
                   durations=(min(durations), max(durations)),
                   speed=float(steps.max() / top_speed) if len(steps) else 0.0)


def verify_skill(demos: Sequence, times: Sequence = (), names: Sequence[str] = (),
                 skill: Skill | None = None, fit: Callable = fit_prepared,
                 **fit_options) -> SkillReport:
    """Leave each demonstration out, train on the rest (``fit``, by default
    :func:`~ngpca.sequence.skill.fit_prepared`, with ``fit_options``), play from its start
    and judge against it (:func:`judge`); and play the full ``skill`` (trained here if not
    given) from far starts.

    Parameters
    ----------
    demos, times : sequence of array-like
        As :func:`~ngpca.sequence.skill.fit_skill` takes them, at least three.
    names : sequence of str, optional
        The demonstrations' names in the report.
    skill : Skill, optional
        The skill trained on all of them.
    fit : callable
        ``fit(demos, times, ends, noise, **fit_options)`` trains a held-out case's skill:
        anything whose ``reproduce(start)`` returns positions (n, D) and times (n,) (the
        tests plant wrong skills through it).

    Returns
    -------
    SkillReport
    """
    return verify_prepared(prepared_demonstrations(demos, times), names, skill, fit,
                           **fit_options)


def verify_prepared(prepared: tuple, names: Sequence[str] = (), skill: Skill | None = None,
                    fit: Callable = fit_prepared, **fit_options) -> SkillReport:
    """:func:`verify_skill` on what :func:`~ngpca.sequence.skill.prepared_demonstrations`
    returned."""
    demos, times, ends, noise = prepared
    if len(demos) < 3:
        raise ValueError(f"leave-one-out verification needs at least 3 demonstrations; got "
                         f"{len(demos)}")
    full = skill if skill is not None else fit_prepared(demos, times, ends, noise, **fit_options)
    top_speed = fastest_speed(demos, times, full.spacing)
    report = SkillReport(tuple(names))
    for k in range(len(demos)):
        rest = [i for i in range(len(demos)) if i != k]
        part = fit([demos[i] for i in rest], [times[i] for i in rest], ends[rest], noise,
                   **fit_options)
        Y, T = part.reproduce(demos[k][0])
        report.cases.append(judge(Y, T, k, demos, times, ends, full.goal, full.extent,
                                  top_speed))
    steps = FAR_RUN * full.run_steps
    for start in far_starts(full):
        Y, _ = full.reproduce(start, n_steps=steps)
        report.far_finals.append(float(np.linalg.norm(Y[-1] - full.goal)))
    return report


def fit_verified_skill(demos: Sequence, times: Sequence = (), names: Sequence[str] = (),
                       **fit_options) -> tuple[Skill, SkillReport]:
    """:func:`~ngpca.sequence.skill.fit_skill` on all demonstrations and
    :func:`verify_skill` of it (the demonstrations prepared once for both)."""
    prepared = prepared_demonstrations(demos, times)
    skill = fit_prepared(*prepared, **fit_options)
    return skill, verify_prepared(prepared, names, skill, **fit_options)
