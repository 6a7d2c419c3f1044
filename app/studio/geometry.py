"""Drawing geometry of a sequence model's units: one ellipsoid and one arrow per unit.

A unit ``j`` of a sequence model is a Gaussian over a window of points with covariance
``C_j = W_j Lambda_j W_j^T + sigma_j^2 (I - W_j W_j^T)`` (the inverse of ``D_j``, eq. 11).
Its marginal over the current-state block ``x_i`` (the first three dimensions) is the
top-left 3 x 3 block of ``C_j``; the ellipsoid drawn for the unit has that block's
eigenvectors as axes and ``n_std`` standard deviations along each as semi-axes. The arrow goes
from the centre's current-state part ``c_in`` to its next-point part ``c_out``: where the
unit moves a point in one step (eq. 15).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
import viser.transforms as vtf

from ngpca import NGPCA
from ngpca.sequence import SequenceModel
from ngpca.sequence.skill import Skill
from ngpca.sequence.skill_record import embedded_units

N_STD = 2.0  # semi-axes in standard deviations of the marginal


@dataclass
class UnitGeometry:
    """Everything the scene needs to draw ``m`` units.

    Attributes
    ----------
    centers : ndarray, shape (m, 3)
        Ellipsoid centres ``c_in``, metres.
    wxyzs : ndarray, shape (m, 4)
        Orientation of each ellipsoid's axes as unit quaternions (w, x, y, z).
    scales : ndarray, shape (m, 3)
        Semi-axis lengths along the rotated x, y, z axes, metres.
    heads : ndarray, shape (m, 3)
        Arrow tips ``c_out``, metres.
    """

    centers: np.ndarray
    wxyzs: np.ndarray
    scales: np.ndarray
    heads: np.ndarray

    @property
    def arrows(self) -> np.ndarray:
        """Arrow shafts as segments, shape (m, 2, 3)."""
        return np.stack([self.centers, self.heads], axis=1)


def unit_covariances(model: NGPCA) -> np.ndarray:
    """``C_j = W Lambda W^T + sigma^2 (I - W W^T)`` of every unit, shape (m, d, d).

    The eigenvalues are those recall uses (floored at ``sigma^2``, see
    :meth:`NGPCA.recall_parameters`).
    """
    _, W, lam, sigma2 = model.recall_parameters()
    d = W.shape[1]
    inside = np.einsum("mdq,mq,meq->mde", W, lam, W)
    projector = np.eye(d)[None] - np.einsum("mdq,meq->mde", W, W)
    return inside + sigma2[:, None, None] * projector


def unit_geometry(model: NGPCA, n_std: float = N_STD, point: int = 3) -> UnitGeometry:
    """Ellipsoids of the current-state marginals and centre arrows of a sequence model.

    Parameters
    ----------
    model : NGPCA
        The fitted estimator of a sequence model (its own, or one in training) of windows
        of ``point``-D points (pattern ``(x_i, x_{i+1}, ...)``).
    n_std : float
        Semi-axes in standard deviations.
    point : int, default=3
        Dimension ``D`` of a point (:attr:`ngpca.sequence.SequenceModel.point_dim`).

    Returns
    -------
    UnitGeometry
    """
    if point != 3:
        raise ValueError(f"the scene draws 3-D sequence models; this one has {point}-D points")
    if model.n_features_in_ % point or model.n_features_in_ < 2 * point:
        raise ValueError(f"a model of dimension {model.n_features_in_} is not made of "
                         f"windows of {point}-D points")
    marginal = unit_covariances(model)[:, :3, :3]
    values, vectors = np.linalg.eigh(marginal)
    # a proper rotation: flip the last axis where the eigenvector basis is left-handed
    vectors[np.linalg.det(vectors) < 0, :, 2] *= -1.0
    centers = model.centers_
    return UnitGeometry(
        centers=centers[:, :3].copy(),
        wxyzs=np.asarray(vtf.SO3.from_matrix(vectors).wxyz),
        scales=n_std * np.sqrt(np.maximum(values, 0.0)),
        heads=centers[:, 3:6].copy(),
    )


def model_geometry(model: SequenceModel, n_std: float = N_STD) -> UnitGeometry:
    """Every unit of a sequence model: its estimator's, then those of each skill that keeps
    its own units beside the paths (a motion's ``skill``, learned in the
    motion's frame, placed in the model's here): the skill's tube with the paths' units."""
    parts = [unit_geometry(model.estimator, n_std, point=model.point_dim)]
    for motion in model.motions:
        if motion.skill is not None and motion.units is None:
            parts.append(unit_geometry(embedded_estimator(motion.skill), n_std,
                                       point=model.point_dim))
    if len(parts) == 1:
        return parts[0]
    return UnitGeometry(*(np.concatenate([getattr(p, name) for p in parts]) for name in
                          ("centers", "wxyzs", "scales", "heads")))


def embedded_estimator(skill: Skill) -> NGPCA:
    """A skill's units in the model's frame (:func:`~ngpca.sequence.skill_record.embedded_units`:
    the motion's frame, a planar motion's plane, lifted into the points' space) as a fitted
    estimator of pairs (eq. 12), for drawing."""
    centers, components, eigenvalues, sigma2 = embedded_units([skill])
    own = skill.model
    return NGPCA(**{**own.get_params(), "n_units": len(centers)}).set_fitted(
        centers, components, eigenvalues, sigma2, variance_floor=own.variance_floor_,
        n_iter=own.n_iter_, validate=False)


def arrow_heads(geometry: UnitGeometry, fraction: float = 0.35) -> tuple[np.ndarray, ...]:
    """Placement of cone arrow heads (a unit cone along +z) at the arrows' tips.

    Parameters
    ----------
    geometry : UnitGeometry
    fraction : float
        Head length as a fraction of the arrow's length.

    Returns
    -------
    positions : ndarray, shape (m, 3)
        Base of each cone.
    wxyzs : ndarray, shape (m, 4)
        Rotations taking +z to the arrow's direction.
    scales : ndarray, shape (m, 3)
        (radius, radius, length) of each cone.
    """
    shaft = geometry.heads - geometry.centers
    length = np.linalg.norm(shaft, axis=1)
    direction = shaft / np.maximum(length, 1e-12)[:, None]
    head = fraction * length
    wxyzs = np.asarray([_rotation_from_z(v) for v in direction])
    scales = np.c_[0.35 * head, 0.35 * head, head]
    return geometry.heads - direction * head[:, None], wxyzs, np.maximum(scales, 1e-6)


def _rotation_from_z(v: np.ndarray) -> np.ndarray:
    """Quaternion (w, x, y, z) of the shortest rotation from +z to the unit vector ``v``."""
    w = 1.0 + v[2]
    if w < 1e-9:  # v = -z: half a turn about x
        return np.array([0.0, 1.0, 0.0, 0.0])
    q = np.array([w, -v[1], v[0], 0.0])  # (1 + z.v, z x v)
    return q / np.linalg.norm(q)


def ellipsoid_mesh(subdivisions: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """A unit icosphere: vertices (n, 3) float32 and faces (f, 3) uint32."""
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions)
    return sphere.vertices.astype(np.float32), sphere.faces.astype(np.uint32)


def cone_mesh(sections: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """A cone of radius 1 and height 1 along +z from z = 0: vertices and faces."""
    cone = trimesh.creation.cone(radius=1.0, height=1.0, sections=sections)
    return cone.vertices.astype(np.float32), cone.faces.astype(np.uint32)
