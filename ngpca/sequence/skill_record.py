"""A skill inside a sequence model's file: what its step needs, and where its units live.

A :class:`~ngpca.sequence.skill.Skill` is trained on goal-relative pairs (eq. 12) in its
motion's frame (``basis``: a planar motion in 3-D is learned in its plane). Its units are
kept, exactly as trained, as the optional arrays ``skill<k>_centers``, ``skill<k>_components``,
``skill<k>_eigenvalues`` and ``skill<k>_sigma2`` (``k`` the motion's place); what else its
step needs (goal, frame, spacing, per-unit paces, capture radius, extent, duration) is the
motion's ``skill`` record in the file's metadata, and its resampled demonstrations are the
motion's paths. A model of skills alone also holds each skill's units in its estimator,
placed in the model's frame (:func:`embedded_units`): the tube a viewer draws and the
paper's recall over all units (``motion="any"``) see them there.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .._validation import finite_float, non_negative_float, positive_float
from ..model import NGPCA
from .sequence_model import SKILL_FILES
from .skill import Skill

FIELDS = ("centers", "components", "eigenvalues", "sigma2")
NUMBERS = ("spacing", "capture", "extent", "duration")


def skill_record(skill: Skill) -> dict:
    """The JSON-ready record of ``skill``'s step (its units aside)."""
    model = skill.model
    return {"goal": [float(v) for v in skill.goal],
            "basis": np.asarray(skill.basis, dtype=float).tolist(),
            **{name: float(getattr(skill, name)) for name in NUMBERS},
            "noise": float(skill.noise),
            "paces": [float(v) for v in skill.paces],
            "n_components": int(model.n_components),
            "min_variance": float(model.min_variance),
            "variance_floor": float(model.variance_floor_)}


def own_unit_arrays(skill: Skill, place: int) -> dict[str, np.ndarray]:
    """The optional arrays holding a skill's units (its motion's frame), motion ``place``."""
    return {f"skill{place}_{field}": np.asarray(getattr(skill.model, f"{field}_"))
            for field in FIELDS}


def embedded_units(skills: Sequence[Skill]) -> tuple[np.ndarray, ...]:
    """The units of ``skills`` one after the other in the model's frame: each pattern's
    points taken out of the motion's frame (``x = goal + y @ basis``), the principal
    directions with them; eigenvalues and residual variances as learned. Centres (m, d),
    components (m, d, q), eigenvalues (m, q), sigma2 (m,), d = 2 D."""
    parts = []
    for skill in skills:
        model, basis = skill.model, np.asarray(skill.basis, dtype=float)
        window = model.n_features_in_ // len(basis)
        lift = np.kron(np.eye(window), basis)  # (window D', window D)
        parts.append((model.centers_ @ lift + np.tile(skill.goal, window),
                      np.einsum("ki,mkq->miq", lift, model.components_),
                      model.eigenvalues_, model.sigma2_))
    return tuple(np.concatenate([p[i] for p in parts]) for i in range(4))


def skill_from_record(record, paths: Sequence[np.ndarray], extras: dict[str, np.ndarray],
                      place: int) -> Skill:
    """The :class:`Skill` of a file's motion ``place``.

    Raises
    ------
    ValueError
        If the record or the skill's units are missing or inconsistent.
    """
    needed = {"goal", "basis", "paces", "n_components", "min_variance", "variance_floor",
              *NUMBERS}
    if not isinstance(record, dict) or not needed <= set(record):
        raise ValueError(f"motion {place + 1}'s skill record is incomplete: {record!r}"[:200])
    D = paths[0].shape[1]
    goal = np.array(record["goal"], dtype=float)
    basis = np.array(record["basis"], dtype=float)
    if goal.shape != (D,) or not np.isfinite(goal).all():
        raise ValueError(f"motion {place + 1}'s skill goal must be {D} finite numbers")
    if basis.ndim != 2 or basis.shape[1] != D or not 1 <= len(basis) <= D or not np.allclose(
            basis @ basis.T, np.eye(len(basis)), atol=1e-9):
        raise ValueError(f"motion {place + 1}'s skill frame must be orthonormal rows of {D}")
    numbers = {name: positive_float(record[name], f"skill {name}") for name in NUMBERS}
    min_variance = finite_float(record["min_variance"], "skill min_variance")
    names = [f"skill{place}_{field}" for field in FIELDS]
    if not all(name in extras for name in names):
        raise ValueError(f"motion {place + 1} is a skill whose units the file does not carry")
    centers, components, eigenvalues, sigma2 = (extras[name] for name in names)
    model = NGPCA(n_units=len(centers), n_components=int(record["n_components"]),
                  min_variance=min_variance)
    model.set_fitted(centers, components, eigenvalues, sigma2,
                     variance_floor=positive_float(record["variance_floor"],
                                                   "skill variance_floor"))
    if model.n_features_in_ % len(basis):
        raise ValueError(f"motion {place + 1}'s skill units do not fit its frame")
    paces = np.array(record["paces"], dtype=float)
    if paces.shape != (len(centers),) or not np.all(np.isfinite(paces) & (paces > 0)):
        raise ValueError(f"motion {place + 1}'s skill paces must be one positive number per "
                         f"unit ({len(centers)})")
    noise = non_negative_float(record.get("noise", 0.0), "skill noise")  # older files: none kept
    return Skill(model=model, goal=goal, paces=paces, starts=np.array([Y[0] for Y in paths]),
                 paths=list(paths), basis=basis, noise=noise, **numbers)


SKILL_FILES.update(skill_record=skill_record, skill_from_record=skill_from_record,
                   own_unit_arrays=own_unit_arrays)
