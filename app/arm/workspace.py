"""Where an arm can draw: a square in a vertical plane in front of it, found by sampling.

The shipped samples (a 10 cm square, circle and figure eight) were drawn for the MiniARM, in
the vertical plane ``x = 0.25 m`` about ``(0.25, 0, 0.20) m`` (:data:`SHIPPED`). Another arm
gets its own :class:`Placement` from :func:`workspace_placement`:

1. random configurations within the joint limits go through the forward kinematics (eq. 13),
   a cloud of points the end effector reaches;
2. the drawing plane is vertical and faces the arm: its normal is the horizontal direction
   of the end effector at ``home`` (``+x`` when that is straight up), the first in-plane
   axis is horizontal, the second is ``+z``; for an arm that can draw on no vertical square
   (a planar arm moving in a horizontal plane) the plane is horizontal;
3. squares of several sizes (fractions of the arm's reach, largest first) and centres
   (distances in front of the base, heights) are kept above the base's floor plane and
   ranked by how densely the cloud covers a grid on them;
4. the first of the best-ranked squares of a size on whose grid (10 % larger, for a
   demonstration's noise) the IK, chained from ``home`` along a serpentine, reaches every
   point is the placement.

:func:`camera_view` frames the arm and a placement for the studio's initial camera.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from app.arm.kinematics import Arm
from app.arm.reach import REACH_TOL
from app.resources import load_sample

N_SAMPLES = 20_000  # random configurations of the workspace cloud
GRID = 5  # points per side of the grid the IK must reach
SIZES = (0.30, 0.22, 0.16, 0.11, 0.07)  # side of the square, fractions of the reach
DISTANCES = (0.30, 0.40, 0.50, 0.60, 0.70)  # centre in front of the base, fractions of reach
HEIGHTS = (-0.30, -0.15, 0.0, 0.15, 0.30)  # centre above the first joint, fractions of reach
IK_ATTEMPTS = 3  # best-ranked squares of each size checked with the IK
MARGIN = 1.1  # the IK checks a square this much larger (a demonstration's noise)


@dataclass(frozen=True)
class Placement:
    """A square drawing area: ``center + a u + b v`` for ``|a|, |b| <= size / 2``.

    Attributes
    ----------
    center : ndarray, shape (3,)
        Metres, in the arm's base frame.
    size : float
        Side of the square, metres.
    u, v : ndarray, shape (3,)
        Orthonormal in-plane axes: ``u`` horizontal, ``v`` up (a vertical plane; ``normal =
        u x v`` points away from the arm's base) or forward (a horizontal plane).
    flat : bool
        The arm cannot leave the plane (a horizontal placement, found for arms that reach no
        vertical square): paths placed here lose their off-plane part.
    """

    center: np.ndarray
    size: float
    u: np.ndarray
    v: np.ndarray
    flat: bool = False

    @property
    def normal(self) -> np.ndarray:
        """The plane's normal, ``u x v`` (3,)."""
        return np.cross(self.u, self.v)

    def grid(self, k: int = GRID) -> np.ndarray:
        """``k`` x ``k`` points covering the square, in serpentine order, shape (k*k, 3)."""
        s = np.linspace(-0.5, 0.5, k) * self.size
        rows = [(s if i % 2 == 0 else s[::-1]) for i in range(k)]
        return np.array([self.center + a * self.u + b * self.v
                         for b, row in zip(s, rows, strict=True) for a in row])

    def scaled(self, factor: float) -> Placement:
        """The same square ``factor`` times larger about its centre."""
        return Placement(self.center, factor * self.size, self.u, self.v, self.flat)

    def corners(self) -> np.ndarray:
        """The square's four corners, shape (4, 3)."""
        h = self.size / 2
        return np.array([self.center + a * self.u + b * self.v
                         for a, b in ((-h, -h), (h, -h), (h, h), (-h, h))])


#: Where the shipped samples were drawn, for the MiniARM.
SHIPPED = Placement(center=np.array([0.25, 0.0, 0.20]), size=0.10,
                    u=np.array([0.0, 1.0, 0.0]), v=np.array([0.0, 0.0, 1.0]))


def place_path(X, placement: Placement, source: Placement = SHIPPED) -> np.ndarray:
    """Move and scale points drawn in ``source`` onto ``placement``, shape (n, 3).

    In-plane coordinates map onto ``placement``'s axes and off-plane ones onto its normal
    (dropped on a ``flat`` placement), all scaled by ``placement.size / source.size``.
    """
    X = np.asarray(X, dtype=float)
    d = X - source.center
    scale = placement.size / source.size
    off_plane = np.zeros(len(d)) if placement.flat else d @ source.normal
    local = np.c_[d @ source.u, d @ source.v, off_plane] * scale
    return placement.center + local @ np.stack([placement.u, placement.v, placement.normal])


def _facing(arm: Arm) -> np.ndarray:
    """The horizontal unit direction from the base to the end effector at ``home``."""
    d = arm.fk(arm.home) * np.array([1.0, 1.0, 0.0])
    norm = float(np.linalg.norm(d))
    return d / norm if norm > 1e-6 else np.array([1.0, 0.0, 0.0])


def _cloud(arm: Arm, rng: np.random.Generator) -> np.ndarray:
    low, high = arm.sampling_bounds()
    return arm.fk(rng.uniform(low, high, size=(N_SAMPLES, arm.n_joints)))


def workspace_placement(arm: Arm, seed: int = 0) -> Placement:
    """A square in front of ``arm`` that it can draw on (see the module docstring).

    Parameters
    ----------
    arm : Arm
    seed : int
        Seeds the random configurations.

    Returns
    -------
    Placement

    Raises
    ------
    ValueError
        If no square of the sizes tried is reachable.
    """
    rng = np.random.default_rng(seed)
    cloud = _cloud(arm, rng)
    shoulder = arm.first_joint
    reach = float(np.quantile(np.linalg.norm(cloud - shoulder, axis=1), 0.95))
    if not reach > 0:
        raise ValueError("the arm's end effector does not move; it has no workspace to draw in")
    facing = _facing(arm)
    up = np.array([0.0, 0.0, 1.0])
    u = np.cross(up, facing)
    tree = cKDTree(cloud)
    spacing = (4.0 / 3.0 * np.pi * reach**3 / N_SAMPLES) ** (1 / 3)
    floor = 0.05 * reach  # keep clear of the floor plane z = 0 the base stands on
    tried = 0
    for v in (up, facing):  # a vertical plane; a horizontal one for arms that cannot
        for size in SIZES:
            ranked = []
            for dist in DISTANCES:
                for height in HEIGHTS:
                    center = shoulder + (dist * facing + height * up) * reach
                    placement = Placement(center, size * reach, u, v, flat=v is facing)
                    if placement.scaled(MARGIN).corners()[:, 2].min() < floor:
                        continue
                    grid = placement.grid()
                    nearest, _ = tree.query(grid)
                    if nearest.max() > max(placement.size / 4, 1.5 * spacing):
                        continue
                    density = min(len(n) for n in tree.query_ball_point(grid, 1.5 * spacing))
                    ranked.append((density, len(ranked), placement))
            for _, _, placement in sorted(ranked, key=lambda r: (-r[0], r[1]))[:IK_ATTEMPTS]:
                tried += 1
                if arm.reachable(placement.scaled(MARGIN).grid(), tol=REACH_TOL).all():
                    return placement
    raise ValueError(f"found no square in front of the arm that its IK reaches everywhere "
                     f"(tried {tried} squares of {len(SIZES)} sizes, vertical and "
                     "horizontal); the arm's workspace may be very small or oddly shaped")


def sample_placement(arm: Arm) -> Placement:
    """Where the shipped samples go for ``arm``: as shipped on the MiniARM they were drawn
    for, else :func:`workspace_placement`."""
    if arm.is_miniarm:
        return SHIPPED
    return workspace_placement(arm)


def camera_view(arm: Arm, placement: Placement, fov: float) -> tuple[np.ndarray, np.ndarray]:
    """``(look_at, position)`` of a camera that sees the arm's base, its joints at home and the
    drawing square: from the front-right and above (higher above a horizontal square), at a
    distance that fits them in ``fov`` (radians)."""
    points = np.vstack([np.zeros(3), arm.joint_positions(arm.home), arm.fk(arm.home),
                        placement.corners()])
    look_at = (points.min(axis=0) + points.max(axis=0)) / 2
    radius = float(np.linalg.norm(points - look_at, axis=1).max())
    front = placement.normal * np.array([1.0, 1.0, 0.0])
    vertical = bool(np.linalg.norm(front) > 0.5)
    front = front if vertical else placement.v  # the horizontal plane's forward axis
    direction = 0.8 * front - 0.45 * placement.u + (0.4 if vertical else 1.0) * np.array(
        [0.0, 0.0, 1.0])
    direction /= np.linalg.norm(direction)
    distance = 1.25 * radius / np.sin(fov / 2)
    return look_at, look_at + distance * direction


def placed_sample(shape: str, placement: Placement = SHIPPED) -> tuple[np.ndarray, np.ndarray]:
    """Times (N,) and positions (N, 3) of the shipped sample ``shape`` moved onto
    ``placement`` (the samples are drawn for the MiniARM, :data:`SHIPPED`)."""
    t, X = load_sample(shape)
    return t, place_path(X, placement)
