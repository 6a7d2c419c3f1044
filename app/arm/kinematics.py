"""Kinematics of a serial arm: forward kinematics, Jacobian and inverse kinematics.

The MiniARM block of the paper's Fig. 2 is controlled in the operating space: a target point
goes through inverse kinematics to joint angles, and the measured joint angles go back through
forward kinematics to a point (eq. 13). This module gives both directions for the serial chain
of a URDF robot, by default the MiniARM of ``robot/miniarm.urdf`` (the chain itself, with
prismatic, continuous, fixed and mimic joints, is read by :mod:`app.arm.chain`):

* ``Arm.fk`` evaluates the chain from the URDF joint origins and axes in numpy, vectorised over
  any number of configurations (yourdfpy is used only to parse the file);
* ``Arm.jacobian`` is the analytic position Jacobian, column ``i`` = axis_i x (x_ee - o_i)
  (axis_i for a prismatic joint);
* ``Arm.ik`` is damped least squares (Levenberg-Marquardt damping) with that Jacobian, joint
  limits respected (joints at a limit that the step would push further are frozen, then the
  result is clamped), and motion in the null space of the task toward the comfortable
  ``home`` posture. Warm-started from the previous solution, consecutive targets give smooth
  joint motion; a warm start that fails is retried from ``home``.

Units are SI: metres and radians (metres for prismatic joints).
"""

from __future__ import annotations

import logging
import math
import pathlib
from dataclasses import dataclass

import numpy as np
import yourdfpy

from app.arm.chain import MOVING_TYPES, build_chain, chain_joints, check_tree, choose_ee_link
from app.resources import miniarm_urdf

_log = logging.getLogger(__name__)
#: The MiniARM's home, radians: elbow up, forearm forward, pen pointing straight down; the
#: tip at (0.25, 0, 0.20) m.
HOME = np.array([0.0, 0.4185, 0.0, 1.5083, 0.0, 1.2148, 0.0])

_DAMPING = 1e-2  # lambda_0, the least damping of the least squares, metres
_NULL_DAMPING = 1e-6  # mu, regularises the null-space projector only, metres
_NULL_GAIN = 0.2  # fraction of the way to `home` moved in the null space per iteration
_MAX_TASK_STEP = 0.05  # largest Cartesian correction asked for in one iteration, metres
MAX_JOINT_STEP = 0.3  # largest joint change in one iteration, radians
_STALL_ITERS = 5  # a solve gives up after this many iterations without progress ...
_STALL_PROGRESS = 1e-4  # ... by this fraction of its error (or tol / 100)
# Configurations per pass of the chain's products: a larger batch's temporaries fall out of
# the CPU's cache (100,000 configurations at once took 1.27 s, in passes of 2,048 0.2 s).
_FRAMES_CHUNK = 2048
#: Most moving joints on the chain to the end effector: arms have 3 to 10 and snake robots a
#: few tens; each IK iteration costs O(n) 4x4 products and the scene one node per link.
MAX_CHAIN_JOINTS = 100


@dataclass
class IKResult:
    """The outcome of one inverse-kinematics solve.

    Attributes
    ----------
    q : ndarray, shape (n,)
        Joint angles, within the joint limits, radians.
    position : ndarray, shape (3,)
        Forward kinematics of ``q``, metres.
    error : float
        Distance from ``position`` to the target, metres.
    reached : bool
        ``error <= tol``.
    iterations : int
        Damped-least-squares iterations used (both solves when the warm start was retried).
    """

    q: np.ndarray
    position: np.ndarray
    error: float
    reached: bool
    iterations: int = 0


def _distance(a: np.ndarray, b: np.ndarray) -> float:
    """Euclidean distance of two (3,) points."""
    d = a - b
    return math.sqrt(float(d @ d))


def _as_vector(x, n: int, name: str) -> np.ndarray:
    """``x`` as a finite float (n,) array, else ValueError."""
    arr = np.asarray(x, dtype=np.float64)
    if arr.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},); got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} must be finite; got {arr}")
    return arr


def _dls(J: np.ndarray, e: np.ndarray, pull: np.ndarray) -> np.ndarray:
    """Damped least squares with null-space motion, shape (n,).

    ``J# e + N pull`` with the damped pseudo-inverse ``J# = J^T (J J^T + lambda^2 I)^-1``,
    ``lambda^2 = lambda_0^2 + |e|^2`` (Levenberg-Marquardt style: strong damping while far
    from the target, so steps toward an unreachable target do not oscillate at the
    stretched-out singularity; weak near it, so convergence is fast), and the null-space
    projector ``N = I - J^T (J J^T + mu^2 I)^-1 J`` with ``mu`` tiny, so that the pull does
    not leak into the task (with ``J#`` in ``N`` it would leave a steady error); ``N``'s
    eigenvalues stay in [0, 1] even at a singularity.

    Parameters
    ----------
    J : ndarray, shape (3, n)
        Position Jacobian.
    e : ndarray, shape (3,)
        Cartesian error, metres.
    pull : ndarray, shape (n,)
        Desired joint motion, projected onto the null space of ``J``.
    """
    JJt = J @ J.T
    damping2 = _DAMPING**2 + float(e @ e)
    task = J.T @ (np.linalg.inv(JJt + damping2 * np.eye(3)) @ e)
    return task + pull - J.T @ (np.linalg.inv(JJt + _NULL_DAMPING**2 * np.eye(3)) @ (J @ pull))


class Arm:
    """A robot's serial chain: FK, analytic Jacobian and damped-least-squares IK.

    Parameters
    ----------
    urdf : yourdfpy.URDF
        A parsed robot whose chain from its base link to ``ee_link`` has revolute, continuous
        or prismatic joints (fixed and mimic joints in between are allowed; see
        :mod:`app.arm.chain`).
    ee_link : str, optional
        The end-effector link; default :func:`~app.arm.chain.choose_ee_link`, the tip of the
        longest actuated chain (logged).
    home : array_like, shape (n,), optional
        The comfortable posture the IK's null-space motion pulls toward; default the middle
        of each joint's range (0 for a continuous joint).
    path : pathlib.Path, optional
        The file ``urdf`` came from, for the scene's meshes.
    package_paths : sequence of path-like
        Folders searched for ``package://`` meshes (:mod:`app.arm.meshes`).
    mesh_folder : pathlib.Path, optional
        An uploaded robot's own folder: its meshes are read only from there
        (:mod:`app.arm.mesh_paths`).

    Attributes
    ----------
    urdf : yourdfpy.URDF
    joint_names : list of str
        The actuated joints in chain order.
    lower, upper : ndarray, shape (n,)
        Joint limits, radians (metres for prismatic joints); infinite for continuous joints.
    prismatic : ndarray of bool, shape (n,)
    home : ndarray, shape (n,)
    base_link, ee_link : str
    path : pathlib.Path or None
    package_paths : tuple of pathlib.Path
    mesh_folder : pathlib.Path or None
    """

    def __init__(self, urdf: yourdfpy.URDF, ee_link: str | None = None, home=None,
                 path: pathlib.Path | None = None, package_paths=(),
                 mesh_folder: pathlib.Path | None = None) -> None:
        self.urdf = urdf
        self.base_link: str = urdf.base_link
        if ee_link is None:
            ee_link = choose_ee_link(urdf)
            _log.info("end effector: %r, the tip of the longest actuated chain of %s "
                      "(choose another with --ee-link)", ee_link, path or "the robot")
        self.ee_link: str = ee_link
        joints = chain_joints(urdf, ee_link)
        moving = sum(joint.type in MOVING_TYPES for joint in joints)
        if moving > MAX_CHAIN_JOINTS:
            raise ValueError(f"the chain to {ee_link!r} has {moving:,} moving joints; at most "
                             f"{MAX_CHAIN_JOINTS} are supported")
        spec = build_chain(urdf, joints)
        self.joint_names, self.lower, self.upper = spec.joint_names, spec.lower, spec.upper
        self.prismatic, self._chain = spec.prismatic, spec.chain
        bounded = np.isfinite(self.lower) & np.isfinite(self.upper)
        middle = np.zeros(self.n_joints)
        middle[bounded] = (self.lower[bounded] + self.upper[bounded]) / 2
        self.home = middle if home is None else _as_vector(home, self.n_joints, "home").copy()
        if np.any(self.home < self.lower) or np.any(self.home > self.upper):
            raise ValueError(f"home {self.home} is outside the joint limits "
                             f"[{self.lower}, {self.upper}] of {self.joint_names}")
        self.path = path
        self.package_paths = tuple(pathlib.Path(p) for p in package_paths)
        self.mesh_folder = mesh_folder

    @property
    def is_miniarm(self) -> bool:
        """Whether this is the shipped MiniARM."""
        return _is_miniarm(self.path)

    @classmethod
    def load(cls, path: str | pathlib.Path | None = None, ee_link: str | None = None,
             home=None, package_paths=(), mesh_folder: pathlib.Path | None = None) -> Arm:
        """Parse a URDF file with yourdfpy (meshes are not read here; see
        :mod:`app.arm.meshes`).

        Parameters
        ----------
        path : path-like, optional
            The URDF; default the shipped MiniARM, whose default home is :data:`HOME`.
        ee_link, home, package_paths, mesh_folder
            As for :class:`Arm`.

        Raises
        ------
        ValueError
            Naming the file and the problem: it is missing or does not parse, has no actuated
            chain, has no single chain to ``ee_link``, has no link ``ee_link``, or ``home``
            does not fit.
        """
        path = miniarm_urdf() if path is None else pathlib.Path(path)
        if not path.is_file():
            raise ValueError(f"URDF file not found: {path}")
        check_tree(path)
        try:
            urdf = yourdfpy.URDF.load(str(path), load_meshes=False, build_scene_graph=True,
                                      mesh_dir=str(path.parent))
        except Exception as exc:  # yourdfpy raises many kinds on a malformed file
            raise ValueError(f"could not parse URDF {path}: {exc}") from None
        if home is None and _is_miniarm(path):
            home = HOME
        try:
            return cls(urdf, ee_link, home, path=path, package_paths=package_paths,
                       mesh_folder=mesh_folder)
        except ValueError as exc:
            raise ValueError(f"{path}: {exc}") from None

    @property
    def n_joints(self) -> int:
        """Number of actuated joints."""
        return len(self.joint_names)

    @property
    def first_joint(self) -> np.ndarray:
        """Origin of the chain's first moving joint in the base frame, (3,); no joint moves
        it."""
        return self._chain.p0[0].copy()

    def sampling_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Finite joint ranges to draw random configurations from: the limits, with
        continuous joints over one turn (-pi, pi); two (n,) arrays."""
        return np.maximum(self.lower, -math.pi), np.minimum(self.upper, math.pi)

    def _frames(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint origins (..., K, 3), world joint axes (..., K, 3) and EE position (..., 3)
        of the chain's K moving joints, in passes of ``_FRAMES_CHUNK`` configurations."""
        rows = q.reshape(-1, q.shape[-1])
        if len(rows) <= _FRAMES_CHUNK:
            return self._chain_frames(q)
        parts = [self._chain_frames(rows[s : s + _FRAMES_CHUNK])
                 for s in range(0, len(rows), _FRAMES_CHUNK)]
        return tuple(np.concatenate(arrays).reshape(q.shape[:-1] + arrays[0].shape[1:])
                     for arrays in zip(*parts, strict=True))

    def _chain_frames(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`_frames` of a batch ``q`` (..., n) in one pass.

        ``rot[..., k]`` is the orientation of joint k's parent link and ``links[..., k]`` the
        origin of its child; joint k sits at ``o_k = links_(k-1) + rot_k p0_k`` and turns
        about (or slides along) ``a_k = rot_k axis0_k``; its child's origin is ``o_k``, plus
        ``t_k a_k`` if it slides.
        """
        c = self._chain
        t = c.values(q)  # (..., K)
        s, co = np.sin(t)[..., None, None], np.cos(t)[..., None, None]
        local = c.R0 + s * c.R0K + (1.0 - co) * c.R0K2  # (..., K, 3, 3)
        n = t.shape[-1]
        rot = np.empty(t.shape[:-1] + (n + 1, 3, 3))
        rot[..., 0, :, :] = np.eye(3)
        for i in range(n):
            rot[..., i + 1, :, :] = rot[..., i, :, :] @ local[..., i, :, :]
        offsets = (rot[..., :n, :, :] @ c.p0[..., None])[..., 0]
        axes = (rot[..., :n, :, :] @ c.axis0[..., None])[..., 0]
        if c.slides:
            slides = np.where(c.prismatic[:, None], t[..., None] * axes, 0.0)
            links = np.cumsum(offsets + slides, axis=-2)  # child origins of each joint
            origins = links - slides
        else:
            links = origins = np.cumsum(offsets, axis=-2)
        return origins, axes, links[..., -1, :] + rot[..., n, :, :] @ c.tip

    def joint_positions(self, q) -> np.ndarray:
        """Where the chain's moving joints sit at configuration ``q`` (n,), shape (K, 3),
        metres (K counts mimic joints on the chain too)."""
        return self._frames(self._check_q(q))[0]

    def _check_q(self, q) -> np.ndarray:
        """``q`` as a finite float array of shape (..., n), else ValueError."""
        arr = np.asarray(q, dtype=np.float64)
        if arr.ndim == 0 or arr.shape[-1] != self.n_joints:
            raise ValueError(f"q must have shape (..., {self.n_joints}); got {arr.shape}")
        if not np.isfinite(arr).all():
            raise ValueError("q must be finite; it holds NaN or inf")
        return arr

    def fk(self, q) -> np.ndarray:
        """End-effector position of joint configurations (the forward half of eq. 13).

        Parameters
        ----------
        q : array_like, shape (..., n)
            Joint values, radians (metres for prismatic joints).

        Returns
        -------
        ndarray, shape (..., 3)
            Position of ``ee_link`` in the base frame, metres.
        """
        return self._frames(self._check_q(q))[2]

    def _fk_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """EE position (..., 3) and position Jacobian (..., 3, n) of checked ``q``.

        A revolute joint's column is ``a_k x (x_ee - o_k)``, a prismatic one's ``a_k``; a
        mimic joint adds its column times its multiplier to its master's.
        """
        origins, axes, ee = self._frames(q)
        lever = ee[..., None, :] - origins
        a0, a1, a2 = axes[..., 0], axes[..., 1], axes[..., 2]
        l0, l1, l2 = lever[..., 0], lever[..., 1], lever[..., 2]
        turning = np.stack([a1 * l2 - a2 * l1, a2 * l0 - a0 * l2, a0 * l1 - a1 * l0], axis=-2)
        if self._chain.slides:
            turning = np.where(self._chain.prismatic, np.swapaxes(axes, -1, -2), turning)
        return ee, self._chain.spread(turning, self.n_joints)

    def jacobian(self, q) -> np.ndarray:
        """Analytic position Jacobian d x_ee / d q: column i is axis_i x (x_ee - o_i).

        Parameters
        ----------
        q : array_like, shape (n,) or (..., n)

        Returns
        -------
        ndarray, shape (3, n) or (..., 3, n)
            Metres per radian.
        """
        return self._fk_jacobian(self._check_q(q))[1]

    def _step(self, q: np.ndarray, e: np.ndarray, J: np.ndarray) -> np.ndarray:
        """One damped-least-squares step toward the Cartesian error ``e`` (3,), limit-aware.

        ``dq = J# e + N k (home - q)`` (see ``_dls``), ``e`` clipped to ``_MAX_TASK_STEP`` and
        ``dq`` scaled to at most ``MAX_JOINT_STEP`` per joint. Joints sitting on a limit that
        ``dq`` would push past are frozen (their Jacobian column and null-space pull zeroed)
        and the step is redone without them.
        """
        norm = math.sqrt(float(e @ e))
        e = e * min(1.0, _MAX_TASK_STEP / norm) if norm > 0.0 else e
        pull = _NULL_GAIN * (self.home - q)
        at_lower, at_upper = q <= self.lower, q >= self.upper
        dq = _dls(J, e, pull)
        if at_lower.any() or at_upper.any():
            free = np.ones(self.n_joints)
            blocked = (at_lower & (dq < 0.0)) | (at_upper & (dq > 0.0))
            while blocked.any():
                free[blocked] = 0.0
                dq = _dls(J * free, e, pull * free)
                blocked = (free > 0.0) & ((at_lower & (dq < 0.0)) | (at_upper & (dq > 0.0)))
        biggest = float(np.abs(dq).max())
        return dq * (MAX_JOINT_STEP / biggest) if biggest > MAX_JOINT_STEP else dq

    def ik(self, target, q0=None, *, tol: float = 1e-4, max_iter: int = 100) -> IKResult:
        """Joint angles that put the end effector on ``target`` (the IK of the arm block).

        Damped least squares with the analytic Jacobian and null-space motion toward
        ``home``, warm-started from ``q0``; every iterate stays within the joint limits. If
        the warm start does not reach the target (a local minimum on the limits, or the target
        is out of reach) and the target is not certainly out of reach, the solve is repeated
        from ``home`` and the closer of the two poses is kept (the warm one unless the other is
        closer by more than ``tol``). An unreachable target gives the closest pose found, with
        ``reached=False``.

        Parameters
        ----------
        target : array_like, shape (3,)
            Desired EE position, metres.
        q0 : array_like, shape (n,), optional
            Start configuration (clamped to the limits); default ``home``.
        tol : float
            Position tolerance, metres.
        max_iter : int
            Iteration cap of each of the (at most two) solves; a solve also stops when its
            error has not shrunk by ``max(tol / 100, 0.01 %)`` for ``_STALL_ITERS`` iterations.

        Returns
        -------
        IKResult
        """
        x_t = _as_vector(target, 3, "target")
        q0 = self.home if q0 is None else _as_vector(q0, self.n_joints, "q0")
        if not (tol > 0 and math.isfinite(tol)) or max_iter < 1:
            raise ValueError(f"need tol > 0 and max_iter >= 1; got tol={tol}, max_iter={max_iter}")
        res = self._solve(x_t, q0, tol, max_iter)
        if res.reached or np.array_equal(q0, self.home) or not self._within_reach(x_t):
            return res
        fresh = self._solve(x_t, self.home, tol, max_iter)
        total = res.iterations + fresh.iterations
        res = fresh if fresh.error < res.error - tol else res
        res.iterations = total
        return res

    def _within_reach(self, x: np.ndarray) -> bool:
        """False if ``x`` (3,) is certainly out of reach: farther from the first joint (which
        never moves) than the sum of the chain's link offsets and the longest slides."""
        c = self._chain
        travel = np.maximum(np.abs(self.lower), np.abs(self.upper))[self.prismatic].sum()
        bound = float(np.linalg.norm(c.p0[1:], axis=1).sum() + np.linalg.norm(c.tip) + travel)
        return _distance(x, c.p0[0]) <= bound

    def _solve(self, x_t: np.ndarray, q0: np.ndarray, tol: float, max_iter: int) -> IKResult:
        """Damped-least-squares iterations from ``q0`` toward ``x_t``; the best pose seen."""
        q = np.minimum(np.maximum(q0, self.lower), self.upper)
        x, J = self._fk_jacobian(q)
        best = (_distance(x_t, x), q, x)
        iterations = stalled = 0
        while best[0] > tol and iterations < max_iter and stalled < _STALL_ITERS:
            q = np.minimum(np.maximum(q + self._step(q, x_t - x, J), self.lower), self.upper)
            x, J = self._fk_jacobian(q)
            iterations += 1
            err = _distance(x_t, x)
            progress = best[0] - err
            stalled = 0 if progress >= max(tol / 100, _STALL_PROGRESS * best[0]) else stalled + 1
            if err < best[0]:
                best = (err, q, x)
        err, q, x = best
        return IKResult(q=q, position=x, error=err, reached=err <= tol, iterations=iterations)

    def reachable(self, points, tol: float = 1e-3) -> np.ndarray:
        """Whether the EE can follow a path of points, IK chained along it (warm start).

        Parameters
        ----------
        points : array_like, shape (n, 3)
            Metres, in path order; the first solve starts from ``home``.
        tol : float
            Position tolerance, metres.

        Returns
        -------
        ndarray of bool, shape (n,)
        """
        pts = np.asarray(points, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise ValueError(f"points must have shape (n, 3); got {pts.shape}")
        q, out = self.home, np.zeros(len(pts), dtype=bool)
        for i, p in enumerate(pts):
            res = self.ik(p, q, tol=tol)
            q, out[i] = res.q, res.reached
        return out


def _is_miniarm(path: pathlib.Path | None) -> bool:
    return path is not None and path.resolve() == miniarm_urdf().resolve()
