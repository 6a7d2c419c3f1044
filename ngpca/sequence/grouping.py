"""Which demonstrations show one motion (a skill) and which are different motions (paths).

Two demonstrations show one motion when they run together the same way over much of their
length and end at a common goal. "Together" is measured on each one smoothed
(:func:`~ngpca.sequence.skill.denoised`) and resampled by arc length: the share of one's
points that lie within ``TOGETHER`` of the extent of all the demonstrations given of the
other, heading the same way
(the cosine of the angle between the headings at least ``SAME_WAY``), the smaller of the two
shares. Demonstrations are linked when that share is at least ``LINKED`` and their ends lie
within :data:`~ngpca.sequence.skill.GOAL_SPREAD` of the extent; a group is a connected set of
links. Different motions that merely touch or cross share little of their length heading the
same way: on LASA's Multi_Models_1-4 (two or three motions to one goal) the share between
different motions is at most 0.01, within one motion at least 0.27 (Multi_Models_4), and on
the single-motion sets a motion's demonstrations are all linked.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from ..preprocess import extent
from .similarity import resample_by_arc_length
from .skill import GOAL_SPREAD, STEPS_PER_DEMONSTRATION, _checked, demonstration_end, denoised

#: Points within this share of all the demonstrations' extent of the other are together ...
TOGETHER = 0.05
#: ... when their headings' cosine is at least this.
SAME_WAY = 0.8
#: Demonstrations are linked when at least this share of each runs together with the other.
LINKED = 0.25
#: Points each demonstration is resampled to by arc length for the comparison.
COMPARED = 200


@dataclass(frozen=True)
class Group:
    """Demonstrations that show one motion.

    Attributes
    ----------
    members : tuple of int
        Indices into the demonstrations given, increasing.
    kind : str
        ``"skill"`` (two or more demonstrations of one motion) or ``"path"`` (one).
    reason : str
        One line: which demonstrations and why.
    """

    members: tuple
    kind: str
    reason: str


def _headings(Y: np.ndarray) -> np.ndarray:
    h = np.gradient(Y, axis=0)
    return h / np.maximum(np.linalg.norm(h, axis=1, keepdims=True), 1e-300)


def together_share(first: np.ndarray, second: np.ndarray, tolerance: float) -> float:
    """The share of ``first``'s points (resampled, (n, D)) within ``tolerance`` of
    ``second``'s nearest point and heading its way."""
    distance, nearest = cKDTree(second).query(first)
    same = (_headings(first) * _headings(second)[nearest]).sum(axis=1) >= SAME_WAY
    return float(((distance <= tolerance) & same).mean())


def _label(members: Sequence[int], names: Sequence[str]) -> str:
    def name(k):
        return names[k] if k < len(names) and names[k] else f"d{k + 1}"

    run = list(members)
    if not names and len(run) > 2 and run == list(range(run[0], run[-1] + 1)):
        return f"{name(run[0])}-{name(run[-1])}"
    return ", ".join(name(k) for k in run)


def group_demonstrations(demos: Sequence, times: Sequence = (), names: Sequence[str] = ()
                         ) -> list[Group]:
    """Group demonstrations into motions: each group a skill (one motion shown several
    times) or a path (one demonstration), with a one-line reason.

    Parameters
    ----------
    demos : sequence of array-like, shape (N_k, D)
    times : sequence of array-like, shape (N_k,), optional
    names : sequence of str, optional
        Used in the reasons (default ``d1``, ``d2``, ...).

    Returns
    -------
    list of Group
        In order of their first member.
    """
    if len(demos) == 1:
        demos = [np.asarray(demos[0], dtype=float)]
        return [Group((0,), "path", f"{_label([0], names)}: one path: a single "
                                    "demonstration")]
    demos, _ = _checked(demos, times)
    K = len(demos)
    curves = []
    for X in demos:
        rough = extent(X) / STEPS_PER_DEMONSTRATION
        curves.append(resample_by_arc_length(denoised(X, rough) if rough > 0 else X, COMPARED))
    ends = np.array([demonstration_end(X) for X in demos])
    share = np.eye(K)
    apart = np.zeros((K, K))
    linked = np.eye(K, dtype=bool)
    size = extent(np.vstack(curves))
    tolerance = TOGETHER * size
    for a in range(K):
        for b in range(a + 1, K):
            share[a, b] = share[b, a] = min(together_share(curves[a], curves[b], tolerance),
                                            together_share(curves[b], curves[a], tolerance))
            apart[a, b] = apart[b, a] = float(np.linalg.norm(ends[a] - ends[b]))
            linked[a, b] = linked[b, a] = (share[a, b] >= LINKED
                                           and apart[a, b] <= GOAL_SPREAD * size)
    groups, seen = [], set()
    for k in range(K):
        if k in seen:
            continue
        members, frontier = {k}, [k]
        while frontier:
            i = frontier.pop()
            for j in np.flatnonzero(linked[i]):
                if int(j) not in members:
                    members.add(int(j))
                    frontier.append(int(j))
        seen |= members
        members = tuple(sorted(members))
        groups.append(_group(members, share, apart, names))
    return groups


def _group(members: tuple, share: np.ndarray, apart: np.ndarray, names: Sequence[str]
           ) -> Group:
    label = _label(members, names)
    others = [k for k in range(len(share)) if k not in members]
    if len(members) == 1:
        k = members[0]
        if not others:
            return Group(members, "path", f"{label}: one path: a single demonstration")
        closest = max(others, key=lambda j: share[k, j])
        other = _label([closest], names)
        if share[k, closest] >= LINKED:  # together enough, but not to one goal
            return Group(members, "path",
                         f"{label}: one path: it runs together with {other} the same way over "
                         f"{share[k, closest]:.0%} of its length, but they end "
                         f"{apart[k, closest] * 1e3:.0f} mm apart")
        return Group(members, "path",
                     f"{label}: one path: it runs together with no other the same way (at most "
                     f"{share[k, closest]:.0%} of its length, with {other})")
    pairs = [(a, b) for i, a in enumerate(members) for b in members[i + 1:]]
    together = float(np.median([share[a, b] for a, b in pairs]))
    ends = max(apart[a, b] for a, b in pairs)
    text = (f"{label}: one skill: they run together the same way over {together:.0%} of "
            f"their length (median of pairs) and end {ends * 1e3:.1f} mm apart")
    if others:
        most = max(share[a, b] for a in members for b in others)
        text += f"; at most {most:.0%} with any other demonstration"
    return Group(members, "skill", text)
