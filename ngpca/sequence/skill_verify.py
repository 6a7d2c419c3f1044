"""Verification that fits a skill: leave one demonstration out, train on the rest, and play
from its start (the LASA benchmark's held-out protocol, on the user's own demonstrations).

A held-out case passes when the reproduction ends within ``E_TH`` (1 mm, eq. 19) of the
goal and its DTW distance to the held-out demonstration
(:func:`~ngpca.sequence.similarity.dtw_distance`) is at most ``DTW_FACTOR`` times that
demonstration's distance to the nearest of the others, and never less than
``DTW_EXTENT`` of the motion's extent: the skill must follow a demonstration it did not
see at least about as well as the nearest one it saw does. The full skill must also bring
far starts back (DDR 10, eq. 20) to the goal. The skill verifies when every case passes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..preprocess import extent
from .metrics import E_TH
from .similarity import dtw_distance
from .skill import RUN_TIME, Skill, fit_prepared, fit_skill, prepared_demonstrations

#: A held-out reproduction may lie this many times farther (DTW) from its demonstration than
#: the nearest other demonstration does ...
DTW_FACTOR = 2.0
#: ... and at least this share of the motion's extent (a skill trained with far too few
#: units, or on different motions, lies 10-30 mm from a LASA demonstration 50 mm across;
#: a working one 0.4-3 mm).
DTW_EXTENT = 0.05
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
    """

    index: int
    final: float
    dtw: float
    bound: float

    @property
    def passed(self) -> bool:
        """It ended within ``E_TH`` (eq. 19) of the goal and followed within ``bound``."""
        return self.final <= E_TH and self.dtw <= self.bound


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
        worst = max(self.cases, key=lambda c: c.dtw / c.bound)
        if self.passed:
            return (f"Verified: each of {len(self.cases)} demonstrations left out is "
                    f"reproduced from its start to the goal (DTW at most "
                    f"{max(c.dtw for c in self.cases) * 1e3:.1f} mm), and far starts come back")
        failing = [c for c in self.cases if not c.passed]
        if failing:
            c = failing[0]
            why = (f"ends {c.final * 1e3:.1f} mm from the goal" if c.final > E_TH else
                   f"runs {c.dtw * 1e3:.1f} mm from it (DTW; at most {c.bound * 1e3:.1f} mm "
                   f"passes)")
            return (f"Not verified: {good} of {len(self.cases)} demonstrations left out are "
                    f"reproduced; with {self._name(c.index)} left out, the reproduction from "
                    f"its start {why}")
        del worst
        far = sum(f > E_TH for f in self.far_finals)
        return (f"Not verified: {far} of {len(self.far_finals)} far starts (DDR {FAR_DDR:g}) do "
                f"not come back to the goal")

    def lines(self, verbose: bool = False) -> list[str]:
        """The report: the summary and one line per held-out demonstration (at most about
        15 lines); ``verbose`` adds the far starts one by one."""
        out = [self.summary()]
        for c in self.cases:
            out.append(f"  {self._name(c.index)} left out: {'ok' if c.passed else 'FAILED'}, "
                       f"ends {c.final * 1e3:.2f} mm from the goal, DTW {c.dtw * 1e3:.2f} mm "
                       f"(at most {c.bound * 1e3:.2f})")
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


def verify_skill(demos: Sequence, times: Sequence = (), names: Sequence[str] = (),
                 skill: Skill | None = None, **fit_options) -> SkillReport:
    """Leave each demonstration out, train on the rest (:func:`fit_skill` with
    ``fit_options``), play from its start and judge against it; and play the full ``skill``
    (trained here if not given) from far starts.

    Returns
    -------
    SkillReport
    """
    demos, times, ends, noise = prepared_demonstrations(demos, times)
    if len(demos) < 3:
        raise ValueError(f"leave-one-out verification needs at least 3 demonstrations; got "
                         f"{len(demos)}")
    full = skill if skill is not None else fit_prepared(demos, times, ends, noise, **fit_options)
    report = SkillReport(tuple(names))
    for k in range(len(demos)):
        rest = [i for i in range(len(demos)) if i != k]
        part = fit_prepared([demos[i] for i in rest], [times[i] for i in rest], ends[rest],
                            noise, **fit_options)
        Y, _ = part.reproduce(demos[k][0])
        nearest = min(dtw_distance(demos[k], demos[i]) for i in rest)
        bound = max(DTW_FACTOR * nearest, DTW_EXTENT * full.extent)
        report.cases.append(HeldOut(k, float(np.linalg.norm(Y[-1] - full.goal)),
                                    dtw_distance(Y, demos[k]), float(bound)))
    steps = FAR_RUN * int(np.ceil(RUN_TIME * max(len(Y) for Y in full.paths)))
    for start in far_starts(full):
        Y, _ = full.reproduce(start, n_steps=steps)
        report.far_finals.append(float(np.linalg.norm(Y[-1] - full.goal)))
    return report


def fit_verified_skill(demos: Sequence, times: Sequence = (), names: Sequence[str] = (),
                       **fit_options) -> tuple[Skill, SkillReport]:
    """:func:`fit_skill` on all demonstrations and :func:`verify_skill` of it."""
    skill = fit_skill(demos, times, **fit_options)
    return skill, verify_skill(demos, times, names, skill=skill, **fit_options)
