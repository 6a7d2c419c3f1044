"""A reproduction through the arm as a ROS 2 bag (MCAP or sqlite3), written without ROS.

``ngpca-studio reproduce --through-arm -o run.mcap`` (and the studio's Files panel) write the
joint trajectory of :func:`app.arm.joint_trajectory.reproduce_through_arm` as a rosbag2 bag
that ``ros2 bag play``, Foxglove and RViz read. The messages are serialised by ``rosbags``
(pure Python; its typestore carries the ROS 2 message definitions). The topics:

- ``/joint_trajectory`` (``trajectory_msgs/msg/JointTrajectory``, once): the arm's actuated
  joints, one point a step, ``time_from_start`` in the demonstrated real time;
- ``/joint_states`` (``sensor_msgs/msg/JointState``, one a step): every actuated joint of the
  URDF;
- ``/tf`` (``tf2_msgs/msg/TFMessage``, one a step): every moving joint's parent -> child
  transform; ``/tf_static`` (once): the fixed joints';
- ``/robot_description`` (``std_msgs/msg/String``, once): the URDF;
- ``/ngpca/path`` (``nav_msgs/msg/Path``, once): the reproduced end-effector path (forward
  kinematics, eq. 13);
- ``/ngpca/demonstrations`` (``visualization_msgs/msg/MarkerArray``, once): one line strip per
  learned path;
- ``/ngpca/units`` (``visualization_msgs/msg/MarkerArray``, once): one sphere per unit, scaled
  and turned to its ellipsoid (:func:`unit_ellipsoids`);
- ``/ngpca/info`` (``std_msgs/msg/String``, once): JSON with the noise ``e`` (eq. 18), the
  start, the verification verdict and the version (also the bag's ``custom_data``).

The once-only topics are offered latched (transient local), as ``robot_state_publisher``
offers ``/tf_static`` and ``/robot_description``, so a late subscriber of ``ros2 bag play``
still gets them. Frames are the URDF's link names; everything is in the base link's frame.
The ``/joint_trajectory`` header stamp is zero ("start on receipt" for a
``joint_trajectory_controller``); the other stamps are the bag's start plus the run's time.

A file output (``run.mcap``, ``run.db3``) is the single storage file ``ros2 bag play`` and
Foxglove open directly; a folder output (no suffix) is a rosbag2 folder with
``metadata.yaml`` and sqlite3 storage. Both are written under a temporary name in the
target's folder and renamed at the end, so an interrupted write leaves no half bag.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore
from scipy.spatial.transform import Rotation

from app.arm.chain import MOVING_TYPES
from app.arm.kinematics import MAX_JOINT_STEP, Arm
from ngpca import NGPCA, __version__
from ngpca.files import atomic_write_bytes, output_target
from ngpca.sequence import SequenceModel

#: The message definitions the bag is written with (ROS 2 Jazzy, the current LTS release).
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
#: rosbag2 metadata version 8, the one ROS 2 Jazzy writes.
BAG_VERSION = 8
#: Output suffixes and the storage each names ("" : a bag folder).
STORAGES = {".mcap": StoragePlugin.MCAP, ".db3": StoragePlugin.SQLITE3,
            "": StoragePlugin.SQLITE3}
#: Joint values this far beyond a limit (radians or metres) are rounding, not a violation.
LIMIT_TOLERANCE = 1e-9
#: Semi-axes of the units' ellipsoids in standard deviations (as the studio draws them).
N_STD = 2.0
#: Topics and their message types, in the order they are added to the bag.
TOPICS = {
    "/robot_description": "std_msgs/msg/String",
    "/tf_static": "tf2_msgs/msg/TFMessage",
    "/ngpca/info": "std_msgs/msg/String",
    "/ngpca/units": "visualization_msgs/msg/MarkerArray",
    "/ngpca/demonstrations": "visualization_msgs/msg/MarkerArray",
    "/ngpca/path": "nav_msgs/msg/Path",
    "/joint_trajectory": "trajectory_msgs/msg/JointTrajectory",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/tf": "tf2_msgs/msg/TFMessage",
}
_ONCE = ("/robot_description", "/tf_static", "/ngpca/info", "/ngpca/units",
         "/ngpca/demonstrations", "/ngpca/path")
#: A ROS name token (rcl's rule for the tokens of node, topic and parameter names): what a
#: joint name must be for ros2_control, which builds parameter names from it
#: (``gains.<joint>.p``) and interface names (``<joint>/position``).
_ROS_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")

_DEFAULT = QosTime(sec=0, nsec=0)  # deadline, lifespan, lease: the middleware's default
_LATCHED = Qos(QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL,
               _DEFAULT, _DEFAULT, QosLiveliness.AUTOMATIC, _DEFAULT, False)
_STREAMED = Qos(QosHistory.KEEP_LAST, 10, QosReliability.RELIABLE, QosDurability.VOLATILE,
                _DEFAULT, _DEFAULT, QosLiveliness.AUTOMATIC, _DEFAULT, False)


@dataclass(frozen=True)
class ArmRun:
    """One reproduction through the arm and what it came from: everything a bag holds.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Seconds from the start in the demonstrated real time (increasing).
    Q : ndarray, shape (n, arm.n_joints)
        Commanded joint values, radians (metres for prismatic joints): within the joint
        limits, no joint moving more than the IK's step limit from one row to the next.
    arm : Arm
    model : SequenceModel
        The sequence model of 3-D points that was reproduced.
    demonstrations : sequence of ndarray, shape (N_k, 3)
        The learned paths, metres, where the motion was reproduced.
    noise : float
        Feedback error amplitude ``e`` of eq. 18.
    start : ndarray, shape (3,)
        The start point asked for, metres.
    reverse : bool
        Reproduced backwards (eq. 21).
    seed : int or None
        Seed of the feedback error.
    offset : ndarray, shape (3,)
        ``P_d`` of eq. 13: the units are drawn moved by it (the demonstrations are given
        moved).
    """

    t: np.ndarray
    Q: np.ndarray
    arm: Arm
    model: SequenceModel
    demonstrations: Sequence[np.ndarray] = ()
    noise: float = 0.0
    start: np.ndarray = field(default_factory=lambda: np.zeros(3))
    reverse: bool = False
    seed: int | None = None
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self):
        t, Q = np.asarray(self.t, dtype=float), np.asarray(self.Q, dtype=float)
        if t.ndim != 1 or Q.shape != (len(t), self.arm.n_joints) or len(t) == 0:
            raise ValueError(f"need t (n,) and Q (n, {self.arm.n_joints}) with n >= 1; got "
                             f"{t.shape} and {Q.shape}")
        if not (np.isfinite(t).all() and np.isfinite(Q).all()) or np.any(np.diff(t) <= 0):
            raise ValueError("a bag needs finite joint values and increasing times")
        low, high = self.arm.lower - LIMIT_TOLERANCE, self.arm.upper + LIMIT_TOLERANCE
        outside = np.less(Q, low) | np.greater(Q, high)
        if outside.any():
            i, k = np.argwhere(outside)[0]
            raise ValueError(f"step {i} puts joint {self.arm.joint_names[k]!r} at {Q[i, k]:.4f}, "
                             f"outside its limits [{self.arm.lower[k]}, {self.arm.upper[k]}]")
        jumps = np.abs(np.diff(Q, axis=0))
        if jumps.size and jumps.max() > MAX_JOINT_STEP:
            i, k = np.argwhere(jumps > MAX_JOINT_STEP)[0]
            raise ValueError(f"step {i + 1} moves joint {self.arm.joint_names[k]!r} by "
                             f"{jumps[i, k]:.3f} in {t[i + 1] - t[i]:.3f} s, more than the IK's "
                             f"step limit of {MAX_JOINT_STEP}: a robot would jump there (a long "
                             "step back from a start far from the path?); start on or nearer "
                             "the path")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "Q", Q)

    def info(self) -> dict:
        """What ``/ngpca/info`` and the bag's ``custom_data`` say about the run (JSON-ready)."""
        meta = self.model.metadata
        return {"ngpca_studio_version": __version__, "noise_e": float(self.noise),
                "start": [float(v) for v in self.start], "reverse": bool(self.reverse),
                "seed": self.seed, "steps": len(self.t) - 1,
                "offset": [float(v) for v in self.offset],
                "verified": meta.verified, "verification": meta.verification,
                "robot": self.arm.urdf.robot.name, "base_frame": self.arm.base_link,
                "ee_link": self.arm.ee_link, "joints": list(self.arm.joint_names)}


def bag_storage(path) -> StoragePlugin:
    """The storage an output path names: ``.mcap`` MCAP, ``.db3`` or no suffix (a bag
    folder) sqlite3.

    Raises
    ------
    ValueError
        If the suffix names no rosbag2 storage (the message lists those that do).
    """
    suffix = Path(path).suffix.lower()
    if suffix not in STORAGES:
        hint = " (ROS 1 bags are not written)" if suffix == ".bag" else ""
        raise ValueError(f"{path}: the suffix {suffix!r} names no ROS 2 bag storage{hint}; "
                         "use .mcap (MCAP), .db3 (sqlite3), no suffix for a bag folder, or "
                         ".csv for the joint table")
    return STORAGES[suffix]


def check_bag_output(path) -> StoragePlugin:
    """Check before any work that a bag can be written at ``path``; its storage.

    Raises
    ------
    ValueError
        If the suffix names no storage (:func:`bag_storage`) or a bag folder exists already.
    """
    storage = bag_storage(path)
    if not Path(path).suffix and Path(path).exists():
        raise ValueError(f"{path} exists already: a bag folder is written new, as ros2 bag "
                         "record does; remove it or choose another name")
    return storage


def check_ros_names(arm: Arm) -> None:
    """Refuse a robot whose names ROS would refuse, before anything is written.

    Actuated joint names must be ROS name tokens (letters, digits, underscores, not starting
    with a digit): ros2_control builds parameter and interface names from them. Link names
    are tf frame ids: tf2 refuses an empty one or one starting with ``/``.

    Raises
    ------
    ValueError
        Naming every offending joint and link.
    """
    joints = [j.name for j in arm.urdf.robot.joints
              if j.type in MOVING_TYPES and not _ROS_NAME.fullmatch(j.name)]
    links = [link.name for link in arm.urdf.robot.links
             if not link.name or link.name.startswith("/") or link.name != link.name.strip()]
    problems = []
    if joints:
        problems.append(f"joint names {', '.join(map(repr, joints))} are not ROS names "
                        "(letters, digits and underscores, not starting with a digit)")
    if links:
        problems.append(f"link names {', '.join(map(repr, links))} are not tf frame ids "
                        "(not empty, no leading '/' or surrounding spaces)")
    if problems:
        where = arm.path or "the robot"
        raise ValueError(f"{where}: ROS would refuse its " + "; ".join(problems)
                         + ": rename them in the URDF")


def save_bag(path, run: ArmRun, start_ns: int | None = None) -> Path:
    """Write ``run`` as a ROS 2 bag at ``path``: a ``.mcap`` or ``.db3`` file, or a bag
    folder (no suffix), under a temporary name in the same folder, renamed at the end.

    A file replaces an earlier one only when complete; a folder must not exist yet (as for
    ``ros2 bag record``).

    Parameters
    ----------
    path : path-like
    run : ArmRun
    start_ns : int, optional
        The bag's start, nanoseconds since the epoch (default: now).

    Returns
    -------
    Path
        The file or folder written.

    Raises
    ------
    ValueError
        If the suffix names no storage, a name is not a ROS name, a folder exists, or
        writing fails.
    """
    path = Path(path)
    storage = check_bag_output(path)
    if path.suffix:
        atomic_write_bytes(path, bag_bytes(run, storage, start_ns))
        return path
    check_ros_names(run.arm)
    target = output_target(path)
    try:
        staging = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".tmp",
                                        dir=target.parent))
    except OSError as exc:
        raise ValueError(f"cannot write {path}: {exc.strerror or exc}") from None
    try:
        _write(staging / target.name, run, storage, start_ns)
        os.replace(staging / target.name, target)
    except OSError as exc:
        raise ValueError(f"cannot write {path}: {exc.strerror or exc}") from None
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return path


def bag_bytes(run: ArmRun, storage: StoragePlugin = StoragePlugin.MCAP,
              start_ns: int | None = None) -> bytes:
    """The single storage file of the bag of ``run`` (an ``.mcap`` or ``.db3``), as bytes.

    Raises
    ------
    ValueError
        If a joint or link name is not a ROS name (:func:`check_ros_names`).
    """
    check_ros_names(run.arm)
    with tempfile.TemporaryDirectory(prefix="ngpca-bag-") as folder:
        bag = Path(folder) / "run"
        _write(bag, run, storage, start_ns)
        suffix = ".mcap" if storage == StoragePlugin.MCAP else ".db3"
        return (bag / f"run{suffix}").read_bytes()


def _write(bag: Path, run: ArmRun, storage: StoragePlugin, start_ns: int | None) -> None:
    """Write the rosbag2 folder ``bag`` (which must not exist)."""
    start_ns = time.time_ns() if start_ns is None else int(start_ns)
    stamps = start_ns + np.round(run.t * 1e9).astype(np.int64)
    messages = _messages(run, stamps)
    writer = Writer(bag, version=BAG_VERSION, storage_plugin=storage)
    writer.set_custom_data("ngpca", json.dumps(run.info()))
    writer.open()
    try:
        for topic, msgtype in TOPICS.items():
            connection = writer.add_connection(
                topic, msgtype, typestore=TYPESTORE,
                offered_qos_profiles=[_LATCHED if topic in _ONCE else _STREAMED])
            for stamp, message in messages[topic]:
                writer.write(connection, int(stamp),
                             TYPESTORE.serialize_cdr(message, msgtype))
    except BaseException:
        writer.abort()
        raise
    writer.close()


# -- the messages ----------------------------------------------------------------------


def _msg(msgtype: str, /, **fields):
    return TYPESTORE.types[msgtype](**fields)


def _time(ns: int):
    return _msg("builtin_interfaces/msg/Time", sec=int(ns // 1_000_000_000),
                nanosec=int(ns % 1_000_000_000))


def _duration(seconds: float):
    ns = int(round(seconds * 1e9))
    return _msg("builtin_interfaces/msg/Duration", sec=ns // 1_000_000_000,
                nanosec=ns % 1_000_000_000)


def _header(ns: int, frame: str):
    return _msg("std_msgs/msg/Header", stamp=_time(ns), frame_id=frame)


def _vector3(p):
    return _msg("geometry_msgs/msg/Vector3", x=float(p[0]), y=float(p[1]), z=float(p[2]))


def _point(p):
    return _msg("geometry_msgs/msg/Point", x=float(p[0]), y=float(p[1]), z=float(p[2]))


def _quaternion(xyzw):
    return _msg("geometry_msgs/msg/Quaternion", x=float(xyzw[0]), y=float(xyzw[1]),
                z=float(xyzw[2]), w=float(xyzw[3]))


def _string(text: str):
    return _msg("std_msgs/msg/String", data=text)


def _messages(run: ArmRun, stamps: np.ndarray) -> dict[str, list]:
    """Every topic's ``(log time ns, message)`` list."""
    arm, first = run.arm, int(stamps[0])
    frame = arm.base_link
    names, values = joint_values(arm, run.Q)
    velocities = joint_velocities(run.t, values)
    moving, fixed = link_transforms(arm, values)
    chain = [names.index(name) for name in arm.joint_names]
    points = [_msg("trajectory_msgs/msg/JointTrajectoryPoint",
                   positions=values[i, chain].copy(), velocities=velocities[i, chain].copy(),
                   accelerations=np.empty(0), effort=np.empty(0),
                   time_from_start=_duration(run.t[i] - run.t[0]))
              for i in range(len(run.t))]
    trajectory = _msg("trajectory_msgs/msg/JointTrajectory", header=_header(0, frame),
                      joint_names=list(arm.joint_names), points=points)
    states = [(int(s), _msg("sensor_msgs/msg/JointState", header=_header(int(s), ""),
                            name=list(names), position=values[i].copy(),
                            velocity=velocities[i].copy(), effort=np.empty(0)))
              for i, s in enumerate(stamps)]
    tf = [(int(s), _tf_message(moving, i, int(s))) for i, s in enumerate(stamps)]
    tip = arm.fk(run.Q)
    path = _msg("nav_msgs/msg/Path", header=_header(first, frame), poses=[
        _msg("geometry_msgs/msg/PoseStamped", header=_header(int(s), frame),
             pose=_msg("geometry_msgs/msg/Pose", position=_point(x),
                       orientation=_quaternion((0.0, 0.0, 0.0, 1.0))))
        for s, x in zip(stamps, tip, strict=True)])
    return {
        "/robot_description": [(first, _string(arm.path.read_text()))],
        "/tf_static": [(first, _tf_message(fixed, 0, first))],
        "/ngpca/info": [(first, _string(json.dumps(run.info())))],
        "/ngpca/units": [(first, unit_markers(run.model.estimator, frame, first, run.offset))],
        "/ngpca/demonstrations": [(first, demonstration_markers(run.demonstrations, frame,
                                                                first))],
        "/ngpca/path": [(first, path)],
        "/joint_trajectory": [(first, trajectory)],
        "/joint_states": states,
        "/tf": tf,
    }


def joint_values(arm: Arm, Q: np.ndarray) -> tuple[list[str], np.ndarray]:
    """Every actuated joint of the URDF (moving, not mimic) and its values at each step.

    The arm's own joints take ``Q``; joints off its chain (a gripper's fingers) are held
    where the chain holds an off-chain joint: at 0, clipped into the joint's limits.

    Parameters
    ----------
    arm : Arm
    Q : ndarray, shape (n, arm.n_joints)

    Returns
    -------
    names : list of str
        In the URDF's order.
    values : ndarray, shape (n, len(names))
    """
    actuated = actuated_joints(arm)
    column = {name: k for k, name in enumerate(arm.joint_names)}
    values = np.empty((len(Q), len(actuated)))
    for k, joint in enumerate(actuated):
        if joint.name in column:
            values[:, k] = Q[:, column[joint.name]]
        else:
            values[:, k] = _held(joint)
    return [j.name for j in actuated], values


def actuated_joints(arm: Arm) -> list:
    """The URDF's actuated joints (revolute, continuous or prismatic, not mimic), in file
    order: the joints a ``/joint_states`` message names."""
    return [j for j in arm.urdf.robot.joints if j.type in MOVING_TYPES and j.mimic is None]


def _held(joint) -> float:
    """0 clipped into the joint's limits (continuous joints: 0)."""
    limit = joint.limit
    if joint.type == "continuous" or limit is None or limit.lower is None:
        return 0.0
    return float(min(max(0.0, limit.lower), limit.upper))


def joint_velocities(t: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Joint velocities (n, k) of the trajectory: central differences over the run's real
    time, at rest (zero) at the first and last point, where the arm starts and stops."""
    velocities = np.zeros_like(values)
    if len(t) > 2:
        velocities[1:-1] = (values[2:] - values[:-2]) / (t[2:] - t[:-2])[:, None]
    return velocities


@dataclass(frozen=True)
class Transforms:
    """Parent -> child transforms of some of the URDF's joints at every step.

    Attributes
    ----------
    parents, children : list of str
        Frame ids (link names), one per joint.
    translations : ndarray, shape (n, k, 3)
        Child origin in the parent frame, metres.
    rotations : ndarray, shape (n, k, 4)
        Child orientation in the parent frame, quaternions (x, y, z, w).
    """

    parents: list[str]
    children: list[str]
    translations: np.ndarray
    rotations: np.ndarray


def link_transforms(arm: Arm, values: np.ndarray) -> tuple[Transforms, Transforms]:
    """Each joint's parent -> child transform, as ``robot_state_publisher`` publishes them.

    A moving joint's child is its origin composed with a turn about its axis (revolute,
    continuous) or a slide along it (prismatic) by its value, a mimic joint's value being
    ``multiplier * master + offset``; a fixed joint's child is its origin.

    Parameters
    ----------
    arm : Arm
    values : ndarray, shape (n, k)
        The actuated joints' values, as :func:`joint_values` orders them.

    Returns
    -------
    moving : Transforms
        The moving joints', at each of the n steps (for ``/tf``).
    fixed : Transforms
        The fixed (and other non-moving) joints', once (for ``/tf_static``).
    """
    urdf = arm.urdf
    index = {joint.name: k for k, joint in enumerate(actuated_joints(arm))}
    moving = ([], [], [], [])
    fixed = ([], [], [], [])
    for joint in urdf.robot.joints:
        origin = np.eye(4) if joint.origin is None else np.asarray(joint.origin, dtype=float)
        R0, p0 = Rotation.from_matrix(origin[:3, :3]), origin[:3, 3]
        if joint.type not in MOVING_TYPES:
            _append(fixed, joint, p0[None], R0.as_quat()[None])
            continue
        value = _mimicked(urdf, joint, values, index)
        axis = np.array([1.0, 0.0, 0.0]) if joint.axis is None else np.asarray(joint.axis,
                                                                               dtype=float)
        axis = axis / np.linalg.norm(axis)
        if joint.type == "prismatic":
            translation = p0 + (value[:, None] * axis) @ origin[:3, :3].T
            rotation = np.repeat(R0.as_quat()[None], len(value), axis=0)
        else:
            translation = np.repeat(p0[None], len(value), axis=0)
            rotation = (R0 * Rotation.from_rotvec(value[:, None] * axis)).as_quat()
        _append(moving, joint, translation, rotation)
    return _transforms(moving, len(values)), _transforms(fixed, 1)


def _mimicked(urdf, joint, values: np.ndarray, index: dict[str, int]) -> np.ndarray:
    """A moving joint's values (n,): its own column, or its master's through the mimic."""
    multiplier, offset = 1.0, 0.0
    while joint.mimic is not None:
        m = 1.0 if joint.mimic.multiplier is None else float(joint.mimic.multiplier)
        o = 0.0 if joint.mimic.offset is None else float(joint.mimic.offset)
        multiplier, offset = multiplier * m, multiplier * o + offset
        joint = urdf.joint_map[joint.mimic.joint]
    return multiplier * values[:, index[joint.name]] + offset


def _append(lists: tuple, joint, translation: np.ndarray, rotation: np.ndarray) -> None:
    for target, value in zip(lists, (joint.parent, joint.child, translation, rotation),
                             strict=True):
        target.append(value)


def _transforms(lists: tuple, n: int) -> Transforms:
    parents, children, translations, rotations = lists
    if not parents:
        return Transforms([], [], np.zeros((n, 0, 3)), np.zeros((n, 0, 4)))
    return Transforms(parents, children, np.stack(translations, axis=1),
                      np.stack(rotations, axis=1))


def _tf_message(transforms: Transforms, i: int, stamp: int):
    """The ``tf2_msgs/msg/TFMessage`` of step ``i``."""
    return _msg("tf2_msgs/msg/TFMessage", transforms=[
        _msg("geometry_msgs/msg/TransformStamped", header=_header(stamp, parent),
             child_frame_id=child,
             transform=_msg("geometry_msgs/msg/Transform",
                            translation=_vector3(transforms.translations[i, k]),
                            rotation=_quaternion(transforms.rotations[i, k])))
        for k, (parent, child) in enumerate(zip(transforms.parents, transforms.children,
                                                strict=True))])


def unit_ellipsoids(model: NGPCA, n_std: float = N_STD
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The ellipsoid of each unit's current-point marginal, as the studio draws it.

    Unit ``j`` is a Gaussian over a window of points with covariance
    ``C_j = W_j Lambda_j W_j^T + sigma_j^2 (I - W_j W_j^T)`` (the inverse of ``D_j``, eq. 11);
    its marginal over the window's first point (``x_i`` of a pairs model, eq. 12) is the
    top-left 3 x 3 block. The ellipsoid has that block's eigenvectors as axes and ``n_std``
    standard deviations along each as semi-axes (:func:`app.studio.geometry.unit_geometry`
    draws the same).

    Returns
    -------
    centers : ndarray, shape (m, 3)
        ``c_j``'s first-point part, metres.
    rotations : ndarray, shape (m, 4)
        The axes as quaternions (x, y, z, w).
    semi_axes : ndarray, shape (m, 3)
        Along the rotated x, y, z axes, metres.
    """
    _, W, lam, sigma2 = model.recall_parameters()
    block = (np.einsum("mdq,mq,meq->mde", W[:, :3], lam, W[:, :3])
             + sigma2[:, None, None] * (np.eye(3)[None]
                                        - np.einsum("mdq,meq->mde", W[:, :3], W[:, :3])))
    values, vectors = np.linalg.eigh(block)
    vectors[np.linalg.det(vectors) < 0, :, 2] *= -1.0  # a proper rotation
    return (model.centers_[:, :3].copy(), Rotation.from_matrix(vectors).as_quat(),
            n_std * np.sqrt(np.maximum(values, 0.0)))


def _color(r: float, g: float, b: float, a: float):
    return _msg("std_msgs/msg/ColorRGBA", r=r, g=g, b=b, a=a)


def _marker(frame: str, stamp: int, ns: int | str, id_: int, kind: int, **fields):
    defaults = dict(pose=_msg("geometry_msgs/msg/Pose", position=_point((0, 0, 0)),
                              orientation=_quaternion((0.0, 0.0, 0.0, 1.0))),
                    scale=_vector3((1.0, 1.0, 1.0)), color=_color(1.0, 1.0, 1.0, 1.0),
                    points=[], colors=[])
    defaults.update(fields)
    Marker = TYPESTORE.types["visualization_msgs/msg/Marker"]
    return Marker(header=_header(stamp, frame), ns=ns, id=id_, type=kind, action=Marker.ADD,
                  lifetime=_duration(0.0), frame_locked=False, texture_resource="",
                  texture=_msg("sensor_msgs/msg/CompressedImage", header=_header(0, ""),
                               format="", data=np.empty(0, dtype=np.uint8)),
                  uv_coordinates=[], text="", mesh_resource="",
                  mesh_file=_msg("visualization_msgs/msg/MeshFile", filename="",
                                 data=np.empty(0, dtype=np.uint8)),
                  mesh_use_embedded_materials=False, **defaults)


def unit_markers(model: NGPCA, frame: str, stamp: int, offset=(0.0, 0.0, 0.0)):
    """The units' ellipsoids (:func:`unit_ellipsoids`) as sphere markers: a sphere marker's
    scale is its diameter along its own x, y and z axes."""
    centers, rotations, semi_axes = unit_ellipsoids(model)
    Marker = TYPESTORE.types["visualization_msgs/msg/Marker"]
    return _msg("visualization_msgs/msg/MarkerArray", markers=[
        _marker(frame, stamp, "units", j, Marker.SPHERE,
                pose=_msg("geometry_msgs/msg/Pose", position=_point(c + np.asarray(offset)),
                          orientation=_quaternion(q)),
                scale=_vector3(2 * s), color=_color(0.2, 0.5, 1.0, 0.35))
        for j, (c, q, s) in enumerate(zip(centers, rotations, semi_axes, strict=True))])


def demonstration_markers(demonstrations: Sequence[np.ndarray], frame: str, stamp: int):
    """One line strip (2 mm wide) per demonstration, metres."""
    Marker = TYPESTORE.types["visualization_msgs/msg/Marker"]
    return _msg("visualization_msgs/msg/MarkerArray", markers=[
        _marker(frame, stamp, "demonstrations", k, Marker.LINE_STRIP,
                scale=_vector3((0.002, 0.0, 0.0)), color=_color(1.0, 0.6, 0.1, 0.9),
                points=[_point(p) for p in np.asarray(X, dtype=float)])
        for k, X in enumerate(demonstrations)])
