"""The serial chain of a URDF robot as numpy arrays: which joints, in which order, how they move.

A robot description is a tree of links joined by joints. The arm of :class:`app.arm.kinematics.Arm`
is one path of that tree, from the base link to an end-effector link:

* revolute and continuous joints turn about their axis, prismatic joints slide along it;
* fixed joints are folded into the origin of the next moving joint (or into the tip);
* a mimic joint is not actuated: its value is ``multiplier * q_master + offset``. When its
  master lies on the chain it moves with it (the Jacobian column of the master then sums both
  joints' contributions); otherwise it is held where the master's value is 0 (clipped into the
  master's limits);
* joint limits come from ``<limit>``; continuous joints are unbounded.

Without a named end-effector link, :func:`choose_ee_link` follows the tree from the base
toward the longest actuated chain: at each branching it takes the branch with the most moving
joints, and stops where branches tie (a gripper's two fingers) at the link they branch from.
From there it goes on through fixed joints to the farthest fixed descendant (a tool frame).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yourdfpy

from ngpca.files import read_regular_file

#: Largest URDF file read, bytes: published robots' URDFs are under 1 MB.
MAX_URDF_BYTES = 16 * 2**20

MOVING_TYPES = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class Chain:
    """The chain base -> EE as numpy arrays over its ``K`` moving joints.

    ``R0``/``p0`` (K, 3, 3)/(K, 3) are each moving joint's origin in its parent's frame (fixed
    joints before it folded in) and ``axis0`` (K, 3) its unit axis in the parent's frame. With
    ``K`` the skew matrix of the axis in the joint frame, a revolute joint's child has the
    orientation ``R0 (I + sin(t) K + (1 - cos(t)) K^2)`` (Rodrigues) in its parent's frame:
    ``R0K = R0 K``, ``R0K2 = R0 K^2`` (both zero for prismatic joints, whose child keeps
    ``R0`` and is displaced by ``t axis0``). ``prismatic`` (K,) marks the sliding joints.

    Joint values are ``t = multiplier * q[source] + offset`` with ``q`` the (n,) actuated
    configuration; ``source`` (K,) indexes ``q`` (actuated joints have multiplier 1 and
    offset 0). ``tip`` (3,) is the EE origin in the last moving joint's child frame.
    ``direct``: no mimic joint, so ``t = q``; ``slides``: some joint is prismatic (both
    spare the general computation on the common chains).
    """

    R0: np.ndarray
    p0: np.ndarray
    axis0: np.ndarray
    R0K: np.ndarray
    R0K2: np.ndarray
    prismatic: np.ndarray
    source: np.ndarray
    multiplier: np.ndarray
    offset: np.ndarray
    tip: np.ndarray
    direct: bool
    slides: bool

    def values(self, q: np.ndarray) -> np.ndarray:
        """Values (..., K) of the chain's moving joints for actuated ``q`` (..., n)."""
        return q if self.direct else q[..., self.source] * self.multiplier + self.offset

    def spread(self, columns: np.ndarray, n: int) -> np.ndarray:
        """Jacobian over ``q`` (..., 3, n) from per-moving-joint columns (..., 3, K)."""
        if self.direct:
            return columns
        S = np.zeros((len(self.source), n))
        S[np.arange(len(self.source)), self.source] = self.multiplier
        return columns @ S


@dataclass(frozen=True)
class ChainSpec:
    """What :func:`build_chain` reads off the URDF.

    Attributes
    ----------
    joint_names : list of str
        The actuated joints (moving, not mimic) in chain order.
    lower, upper : ndarray, shape (n,)
        Their limits; ``-inf``/``inf`` for continuous joints.
    prismatic : ndarray of bool, shape (n,)
    chain : Chain
    """

    joint_names: list[str]
    lower: np.ndarray
    upper: np.ndarray
    prismatic: np.ndarray
    chain: Chain


def _skew(a: np.ndarray) -> np.ndarray:
    """Cross-product matrix of a (3,) vector, shape (3, 3)."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def _moving(joint) -> bool:
    return joint.type in MOVING_TYPES


def _origin(joint) -> np.ndarray:
    return np.eye(4) if joint.origin is None else np.asarray(joint.origin, dtype=float)


def choose_ee_link(urdf: yourdfpy.URDF) -> str:
    """The tip of the longest actuated chain of ``urdf`` (see the module docstring).

    Raises
    ------
    ValueError
        If no joint of the robot moves.
    """
    children: dict[str, list] = {}
    for joint in urdf.robot.joints:
        children.setdefault(joint.parent, []).append(joint)

    depth = _moving_depths(urdf.base_link, children)

    def moving_depth(link: str) -> int:
        return depth.get(link, 0)

    if moving_depth(urdf.base_link) == 0:
        raise ValueError("the robot has no actuated chain: none of its joints is revolute, "
                         "continuous or prismatic")
    link = urdf.base_link
    while True:
        scored = [(int(_moving(j)) + moving_depth(j.child), j) for j in children.get(link, [])]
        best = max((s for s, _ in scored), default=0)
        leaders = [j for s, j in scored if s == best and s > 0]
        if len(leaders) != 1:
            break
        link = leaders[0].child
    return _farthest_fixed_descendant(link, children)


def _moving_depths(base: str, children: dict[str, list]) -> dict[str, int]:
    """For each link below ``base``, the most moving joints on a path from it down to a leaf.

    Iterative (a 2,000-joint chain would exceed Python's recursion limit); each link is
    finished after all its children.
    """
    depth: dict[str, int] = {}
    stack, seen = [base], {base}
    order = []
    while stack:
        link = stack.pop()
        order.append(link)
        for joint in children.get(link, []):
            if joint.child not in seen:
                seen.add(joint.child)
                stack.append(joint.child)
    for link in reversed(order):
        depth[link] = max((int(_moving(j)) + depth.get(j.child, 0)
                           for j in children.get(link, [])), default=0)
    return depth


def _farthest_fixed_descendant(link: str, children: dict[str, list]) -> str:
    """The link reached from ``link`` through fixed joints farthest from it (itself if none);
    ties go to the one met first in the file."""
    best, best_distance = link, 0.0
    stack = [(link, np.eye(4))]
    while stack:
        current, T = stack.pop(0)
        for joint in children.get(current, []):
            if joint.type != "fixed":
                continue
            T_child = T @ _origin(joint)
            distance = float(np.linalg.norm(T_child[:3, 3]))
            if distance > best_distance + 1e-12:
                best, best_distance = joint.child, distance
            stack.append((joint.child, T_child))
    return best


def check_tree(path: Path) -> None:
    """Refuse a URDF whose joints do not form a tree before yourdfpy reads it (it fails on
    a link with two parents with an unhelpful message).

    Raises
    ------
    ValueError
        If the file is larger than :data:`MAX_URDF_BYTES` or not XML, a link is the child of
        two joints, or joints form a loop.
    """
    text = read_regular_file(path, "URDF", MAX_URDF_BYTES)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise ValueError(f"could not parse URDF {path}: not valid XML ({exc})") from None
    parent_of: dict[str, str] = {}
    for joint in root.iter("joint"):
        child = joint.find("child")
        if child is None or joint.find("parent") is None:
            continue  # a <joint> inside <transmission>, or left for yourdfpy to refuse
        link, name = child.get("link"), joint.get("name")
        if link in parent_of:
            raise ValueError(f"{path}: link {link!r} is the child of two joints "
                             f"({parent_of[link]!r} and {name!r}); the robot is not a tree, "
                             "so there is no single chain to the end effector")
        parent_of[link] = name
    _refuse_loops(path, {j.find("child").get("link"): (j.get("name"), j.find("parent").get("link"))
                         for j in root.iter("joint")
                         if j.find("child") is not None and j.find("parent") is not None})


def _refuse_loops(path: Path, up: dict[str, tuple[str, str]]) -> None:
    """Raise if following the parents from some link comes back to it, naming the joints of
    the loop (``up``: link -> (joint name, parent link))."""
    done: set[str] = set()
    for start in up:
        trail: dict[str, int] = {}
        link = start
        while link in up and link not in done and link not in trail:
            trail[link] = len(trail)
            link = up[link][1]
        if link in trail:
            loop = list(trail)[trail[link]:]
            joints = ", ".join(repr(up[member][0]) for member in loop)
            raise ValueError(f"{path}: the joints {joints} form a loop (links "
                             f"{' -> '.join(loop + [link])}); a URDF robot is a tree")
        done.update(trail)


def chain_joints(urdf: yourdfpy.URDF, ee_link: str) -> list:
    """The URDF joints from the base link to ``ee_link``, in chain order.

    Raises
    ------
    ValueError
        If ``ee_link`` is not a link of the robot, or no path leads from the base to it
        (links with two parents are refused earlier by :func:`check_tree`).
    """
    if ee_link not in urdf.link_map:
        raise ValueError(f"the URDF has no end-effector link named {ee_link!r}")
    by_child = {joint.child: joint for joint in urdf.robot.joints}
    joints, link, seen = [], ee_link, set()
    while link != urdf.base_link:
        if link not in by_child or link in seen:
            raise ValueError(f"there is no single chain from the base link "
                             f"{urdf.base_link!r} to the end-effector link {ee_link!r} "
                             f"(link {link!r} is not connected to the base)")
        seen.add(link)
        joints.append(by_child[link])
        link = by_child[link].parent
    return joints[::-1]


def _limits(joint) -> tuple[float, float]:
    """``(lower, upper)`` of a moving joint; unbounded for continuous ones."""
    if joint.type == "continuous":
        return -math.inf, math.inf
    if joint.limit is None or joint.limit.lower is None or joint.limit.upper is None:
        raise ValueError(f"joint {joint.name!r} is {joint.type} without <limit lower=... "
                         "upper=...>; give its limits or make it continuous")
    lower, upper = float(joint.limit.lower), float(joint.limit.upper)
    if not lower <= upper:
        raise ValueError(f"joint {joint.name!r} has lower limit {lower} above its upper "
                         f"limit {upper}")
    return lower, upper


def _master(urdf: yourdfpy.URDF, joint) -> tuple[object, float, float]:
    """The non-mimic joint a mimic joint follows, with the composed multiplier and offset."""
    multiplier, offset, seen = 1.0, 0.0, set()
    while joint.mimic is not None:
        if joint.name in seen or joint.mimic.joint not in urdf.joint_map:
            raise ValueError(f"mimic joint {joint.name!r} follows {joint.mimic.joint!r}, "
                             "which is not a joint of the robot or loops back")
        seen.add(joint.name)
        m = 1.0 if joint.mimic.multiplier is None else float(joint.mimic.multiplier)
        o = 0.0 if joint.mimic.offset is None else float(joint.mimic.offset)
        multiplier, offset = multiplier * m, multiplier * o + offset
        joint = urdf.joint_map[joint.mimic.joint]
    return joint, multiplier, offset


def build_chain(urdf: yourdfpy.URDF, joints: list) -> ChainSpec:
    """Fold fixed joints, follow mimic joints and lay the chain out as arrays.

    Raises
    ------
    ValueError
        If a joint is of an unsupported type (floating, planar), lacks limits, or the chain
        has no actuated joint.
    """
    names, lower, upper, prismatic = [], [], [], []
    rows = []  # (origin (4, 4), unit axis (3,), prismatic, master joint, multiplier, offset)
    pending = np.eye(4)
    for joint in joints:
        origin = pending @ _origin(joint)
        if joint.type == "fixed":
            pending = origin
            continue
        if not _moving(joint):
            raise ValueError(f"joint {joint.name!r} is {joint.type!r}: the arm supports "
                             "revolute, continuous, prismatic and fixed joints")
        axis = np.array([1.0, 0.0, 0.0]) if joint.axis is None else np.asarray(joint.axis,
                                                                               dtype=float)
        norm = float(np.linalg.norm(axis))
        if not norm > 0:
            raise ValueError(f"joint {joint.name!r} has a zero axis")
        master, multiplier, offset = _master(urdf, joint)
        if master is joint:
            lo, hi = _limits(joint)
            names.append(joint.name)
            lower.append(lo)
            upper.append(hi)
            prismatic.append(joint.type == "prismatic")
        rows.append((origin, axis / norm, joint.type == "prismatic", master, multiplier, offset))
        pending = np.eye(4)
    if not names:
        raise ValueError("the chain from the base link to the end effector has no actuated "
                         "(revolute, continuous or prismatic, non-mimic) joint")
    index = {name: i for i, name in enumerate(names)}
    source, multipliers, offsets = [], [], []
    for _, _, _, master, multiplier, offset in rows:
        if master.name in index:
            source.append(index[master.name])
            multipliers.append(multiplier)
            offsets.append(offset)
        else:  # the master is off the chain: hold it at 0, clipped into its limits
            lo, hi = _limits(master)
            source.append(0)
            multipliers.append(0.0)
            offsets.append(multiplier * min(max(0.0, lo), hi) + offset)
    R0 = np.stack([r[0][:3, :3] for r in rows])
    sliding = np.array([r[2] for r in rows])
    K = np.stack([np.zeros((3, 3)) if r[2] else _skew(r[1]) for r in rows])
    chain = Chain(
        R0=R0,
        p0=np.stack([r[0][:3, 3] for r in rows]),
        axis0=np.einsum("nij,nj->ni", R0, np.stack([r[1] for r in rows])),
        R0K=R0 @ K,
        R0K2=R0 @ K @ K,
        prismatic=sliding,
        source=np.array(source, dtype=int),
        multiplier=np.array(multipliers),
        offset=np.array(offsets),
        tip=pending[:3, 3].copy(),
        direct=len(rows) == len(names),
        slides=bool(sliding.any()),
    )
    return ChainSpec(names, np.array(lower), np.array(upper), np.array(prismatic), chain)
