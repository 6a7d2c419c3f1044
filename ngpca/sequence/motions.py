"""One training entry point: demonstrations in, a verified (or not) sequence model out.

:func:`fit_motions` groups the demonstrations into motions
(:func:`~ngpca.sequence.grouping.group_demonstrations`, or the user's groups), trains every
group of one as a path (each path on its own units, :mod:`~ngpca.sequence.per_path`, verified
and retrained by the ladder, :func:`~ngpca.sequence.ladder.fit_verified`) and every group of
several as a skill (:func:`~ngpca.sequence.skill.fit_skill`, verified by leaving one
demonstration out, :func:`~ngpca.sequence.skill_verify.verify_skill`), and puts them all in
one :class:`~ngpca.sequence.SequenceModel`: every unit belongs to one motion, and a
reproduction plays one motion (:class:`~ngpca.sequence.Reproducer`'s ``motion``).

Where the units live: every skill keeps its units as trained (in its motion's frame); a model
of skills alone also holds them in its estimator, placed in the model's frame (pairs, eq. 12),
each skill owning its range; beside paths (windows of the paths' length) the estimator is
the paths' (:mod:`~ngpca.sequence.skill_record`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..model import NGPCA
from .fitting import SequenceSettings, checked_demonstrations
from .grouping import Group, group_demonstrations
from .ladder import fit_verified
from .metadata import SequenceMetadata
from .metrics import E_TH
from .sequence_model import Motion, SequenceModel
from .similarity import dtw_distance
from .skill import Skill, common_goal, fit_skill
from .skill_record import embedded_units
from .skill_verify import SkillReport, fit_verified_skill


@dataclass
class MotionReport:
    """The verification of one motion (or of the paths, verified together).

    Attributes
    ----------
    label : str
        Which motion: ``"skill d1-d7"``, ``"paths square, circle"``.
    report : VerificationReport or SkillReport or TwoShownReport
    """

    label: str
    report: object

    @property
    def passed(self) -> bool:
        """Whether this motion verified."""
        return bool(self.report.passed)


@dataclass
class MotionsReport:
    """What :func:`fit_motions` found: the grouping's reasons and each motion's
    verification.

    Attributes
    ----------
    reasons : list of str
        One line per group: which demonstrations and why.
    motions : list of MotionReport
    """

    reasons: list = field(default_factory=list)
    motions: list = field(default_factory=list)

    @property
    def passed(self) -> bool:
        """Every motion verified."""
        return bool(self.motions) and all(m.passed for m in self.motions)

    def summary(self) -> str:
        """One line: verified or not, per motion."""
        verdicts = [f"{m.label}: {m.report.summary()}" for m in self.motions]
        head = "Verified" if self.passed else "Not verified"
        if len(verdicts) == 1:
            return self.motions[0].report.summary()
        bad = [m.label for m in self.motions if not m.passed]
        return (f"{head}: {len(self.motions) - len(bad)} of {len(self.motions)} motions verify"
                + (f" (not {', '.join(bad)})" if bad else "") + ". " + " ".join(verdicts))

    def lines(self, verbose: bool = False) -> list[str]:
        """The report for a terminal: the grouping (one line per group), then each motion's
        verdict (one line); ``verbose`` adds each motion's detail lines."""
        out = [f"grouped: {reason}" for reason in self.reasons]
        for m in self.motions:
            out.append(f"{m.label}: {m.report.summary()}")
            if verbose:
                detail = (m.report.lines(verbose=True) if isinstance(m.report, SkillReport)
                          else m.report.lines())
                out += ["  " + line for line in detail[1:]]
        return out


@dataclass
class TwoShownReport:
    """A skill shown twice: nothing to leave out (leave one out needs three), so each
    demonstration's start is played on the skill of both and must reach the goal within
    ``E_TH`` (eq. 19) and follow its demonstration within ``bound`` (DTW)."""

    finals: list
    dtws: list
    bound: float

    @property
    def passed(self) -> bool:
        """Both starts reach the goal within ``E_TH`` and follow within ``bound``."""
        return all(f <= E_TH for f in self.finals) and all(d <= self.bound for d in self.dtws)

    def summary(self) -> str:
        """One line: the verdict and the worst distance to the goal and DTW."""
        verdict = "Verified" if self.passed else "Not verified"
        return (f"{verdict} (shown twice, so nothing to leave out): from each start the skill "
                f"ends {max(self.finals) * 1e3:.2f} mm from the goal at most and follows its "
                f"demonstration within {max(self.dtws) * 1e3:.1f} mm (DTW; at most "
                f"{self.bound * 1e3:.1f} mm passes)")

    def lines(self, verbose: bool = False) -> list[str]:
        """The report's lines: the summary alone (there is no further detail)."""
        return [self.summary()]


def fit_motions(demos: Sequence, times: Sequence = (), names: Sequence[str] = (),
                groups: Sequence[Sequence[int]] | None = None,
                settings: SequenceSettings | None = None, callback=None, on_retry=None,
                **params) -> SequenceModel:
    """Learn demonstrations as motions in one verified sequence model.

    Parameters
    ----------
    demos : sequence of array-like, shape (N_k, D)
    times : sequence of array-like, shape (N_k,), optional
        Sample times, seconds (default: every ``SAMPLE_PERIOD``).
    names : sequence of str, optional
        The demonstrations' names (reports, the model's records); default ``d1``, ``d2``...
    groups : sequence of sequences of int, optional
        None: grouped automatically (:func:`~ngpca.sequence.grouping.group_demonstrations`:
        demonstrations that run together the same way and end at a common goal are one
        skill; different motions that touch are not merged). Else the user's grouping:
        lists of demonstration indices (0 for the first), each demonstration in at most one;
        one not listed is a path of its own.
    settings : SequenceSettings, optional
        How the paths are prepared (:func:`~ngpca.sequence.ladder.fit_verified`).
    callback : callable, optional
        The paths' training callback ``callback(step, estimator)``; a skill calls it once,
        when it is trained.
    on_retry : callable, optional
        ``on_retry(rung, why)`` before each retry of the paths' ladder.
    **params
        :class:`~ngpca.NGPCA` parameters of the paths (``seed`` is the skills' too).

    Returns
    -------
    SequenceModel
        Its motions in the order of their first demonstration; :attr:`SequenceModel.report`
        is a :class:`MotionsReport` (the grouping's reasons and each motion's verification);
        its metadata records ``verified`` and the report's summary.

    Raises
    ------
    ValueError
        If the demonstrations are not of one dimension, a group is malformed or holds a
        demonstration twice, or a skill's demonstrations have no common goal.
    """
    given_names = list(names)
    demos, times, names = _checked(demos, times, names)
    found = (group_demonstrations(demos, times, given_names) if groups is None
             else _given(groups, len(demos), names))
    found = sorted(found, key=lambda g: g.members[0])
    for g in found:  # a skill without a common goal: the one-line error before any training
        if g.kind == "skill":
            try:
                common_goal([demos[k] for k in g.members])
            except ValueError as exc:
                raise ValueError(f"{_label(g.members, names)}: {exc}") from None
    paths = [g.members[0] for g in found if g.kind == "path"]
    path_model = None
    report = MotionsReport(reasons=[g.reason for g in found])
    if paths:
        path_model, path_report = fit_verified(
            [demos[k] for k in paths], settings, callback=callback,
            names=[names[k] for k in paths], times=[times[k] for k in paths],
            on_retry=on_retry, **params)
        label = ("path " if len(paths) == 1 else "paths ") + ", ".join(names[k] for k in paths)
        report.motions.append(MotionReport(label, path_report))
    skills = []
    for g in found:
        if g.kind != "skill":
            continue
        skill, skill_report = _fit_skill([demos[k] for k in g.members],
                                         [times[k] for k in g.members],
                                         [names[k] for k in g.members], params.get("seed", 0))
        skills.append((g, skill))
        if callback is not None:  # a skill trains in one go: its progress when it is done
            callback(skill.model.n_iter_, skill.model)
        report.motions.append(MotionReport(f"skill {_label(g.members, names)}", skill_report))
    model = _assembled(found, path_model, skills, names)
    return model.with_verification(report)


def _checked(demos, times, names) -> tuple[list, list, list]:
    demos, times = checked_demonstrations(demos, times)
    times = [np.asarray(t, dtype=float).reshape(-1) for t in times]
    if isinstance(names, str) or not all(isinstance(n, str) for n in names):
        raise ValueError(f"names must be a list of strings; got {names!r}"[:200])
    names = list(names)[: len(demos)]
    names += [f"d{k + 1}" for k in range(len(names), len(demos))]
    names = [name or f"d{k + 1}" for k, name in enumerate(names)]
    return demos, times, names


def _label(members: Sequence[int], names: Sequence[str]) -> str:
    """``d1-d7`` (``a.csv ... g.csv`` when named) for three or more consecutive
    demonstrations, else their names."""
    run = list(members)
    if len(run) > 2 and run == list(range(run[0], run[-1] + 1)):
        unnamed = all(names[k] == f"d{k + 1}" for k in run)
        return f"{names[run[0]]}{'-' if unnamed else ' ... '}{names[run[-1]]}"
    return ", ".join(names[k] for k in run)


def _given(groups, count: int, names: Sequence[str]) -> list[Group]:
    """The user's grouping as groups (a demonstration not listed: a path of its own)."""
    if isinstance(groups, str | bytes) or not isinstance(groups, Sequence):
        raise ValueError(f"groups must be a list of lists of demonstration indices; got "
                         f"{groups!r}"[:200])
    seen: set[int] = set()
    found = []
    for group in groups:
        if isinstance(group, str | bytes) or not isinstance(group, Sequence) or not group:
            raise ValueError(f"each group must be a non-empty list of demonstration indices; "
                             f"got {group!r}"[:200])
        members = []
        for k in group:
            if isinstance(k, bool) or not isinstance(k, int | np.integer) or not 0 <= k < count:
                raise ValueError(f"group {list(group)!r}: demonstration indices run from 0 to "
                                 f"{count - 1}; got {k!r}"[:200])
            if int(k) in seen:
                raise ValueError(f"demonstration {names[k]} is in more than one group")
            seen.add(int(k))
            members.append(int(k))
        members = tuple(sorted(members))
        kind = "skill" if len(members) > 1 else "path"
        found.append(Group(members, kind, f"{_label(members, names)}: one {kind}, as given"))
    for k in range(count):
        if k not in seen:
            found.append(Group((k,), "path", f"{names[k]}: one path, as given"))
    return found


def _fit_skill(demos: list, times: list, names: list, seed: int) -> tuple[Skill, object]:
    """A skill and its verification: leave one out from three demonstrations, else
    :class:`TwoShownReport`."""
    if len(demos) >= 3:
        return fit_verified_skill(demos, times, names, seed=seed)
    skill = fit_skill(demos, times, seed=seed)
    finals, dtws = [], []
    for X in demos:
        Y, _ = skill.reproduce(X[0])
        finals.append(float(np.linalg.norm(Y[-1] - skill.goal)))
        dtws.append(dtw_distance(Y, X))
    bound = max(1.5 * dtw_distance(demos[0], demos[1]), 3.0 * skill.spacing)
    return skill, TwoShownReport(finals, dtws, bound)


def _assembled(groups: list[Group], path_model: SequenceModel | None,
               skills: list[tuple[Group, Skill]], names: list[str]) -> SequenceModel:
    """One model of the trained paths and skills, motions in the order of ``groups``."""
    by_group: dict[tuple, Motion] = {}
    if path_model is not None:
        path_groups = [g for g in groups if g.kind == "path"]
        for g, motion in zip(path_groups, path_model.motions, strict=True):
            by_group[g.members] = motion
        for g, skill in skills:  # beside paths: each skill keeps its own units
            by_group[g.members] = Motion(_label(g.members, names), "skill",
                                         tuple(skill.paths), None, skill)
        estimator, base, snapshots = path_model.estimator, path_model.metadata, \
            path_model.snapshots
    else:
        estimator = _skills_estimator([skill for _, skill in skills])
        start = 0
        for g, skill in skills:
            units = (start, start + len(skill.model.centers_))
            start = units[1]
            by_group[g.members] = Motion(_label(g.members, names), "skill", tuple(skill.paths),
                                         units, skill)
        first = skills[0][1]
        paces = tuple(float(p) for _, skill in skills for p in skill.paces)
        base = SequenceMetadata(point_dim=len(first.goal), window=2, spacing=first.spacing,
                                step_paces=paces)
        snapshots = None
    motions = [by_group[g.members] for g in groups]
    shown = tuple(names[k] for g in groups for k in g.members)
    metadata = SequenceMetadata.from_dict({**base.to_dict(), "n_demonstrations": len(shown),
                                           "demonstrations": list(shown)})
    return SequenceModel(estimator, metadata, motions, snapshots)


def _skills_estimator(skills: list[Skill]) -> NGPCA:
    """One estimator holding the units of ``skills`` in the model's frame."""
    centers, components, eigenvalues, sigma2 = embedded_units(skills)
    first = skills[0].model
    model = NGPCA(**{**first.get_params(), "n_units": len(centers)})
    return model.set_fitted(centers, components, eigenvalues, sigma2,
                            variance_floor=min(s.model.variance_floor_ for s in skills),
                            n_iter=sum(s.model.n_iter_ for s in skills), validate=False)
