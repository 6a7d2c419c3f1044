"""A skill inside a sequence model's file: what its step needs, and where its units live.

A :class:`~ngpca.sequence.skill.Skill` is trained on goal-relative pairs (eq. 12). In a
:class:`~ngpca.sequence.SequenceModel` its units either sit in the model's estimator (a
``units`` range, centres in the model's frame: the goal added), when its patterns are the
model's (window and components), or are kept beside it as optional arrays
``skill<k>_<field>`` in the goal's frame. The rest of what the step needs (goal, spacing,
per-unit paces, capture radius, extent, duration) is the motion's ``skill`` record in the
file's metadata; the skill's resampled demonstrations are the motion's paths.

Both ways the skill's estimator is derived from the stored numbers by the same arithmetic
(:func:`skill_in_estimator`), so a trained model and its file reproduce bit for bit.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from .._validation import finite_float, positive_float
from ..model import NGPCA
from .skill import Skill

FIELDS = ("centers", "components", "eigenvalues", "sigma2")
NUMBERS = ("spacing", "capture", "extent", "duration")


def skill_record(skill: Skill) -> dict:
    """The JSON-ready record of ``skill``'s step (its units aside)."""
    model = skill.model
    return {"goal": [float(v) for v in skill.goal],
            **{name: float(getattr(skill, name)) for name in NUMBERS},
            "paces": [float(v) for v in skill.paces],
            "n_components": int(model.n_components),
            "min_variance": float(model.min_variance),
            "variance_floor": float(model.variance_floor_)}


def own_unit_arrays(skill: Skill, place: int) -> dict[str, np.ndarray]:
    """The optional arrays holding a skill's own units (goal frame), motion ``place``."""
    return {f"skill{place}_{field}": np.asarray(getattr(skill.model, f"{field}_"))
            for field in FIELDS}


def skill_in_estimator(estimator: NGPCA, units: tuple[int, int], goal: np.ndarray,
                       params: dict | None = None) -> NGPCA:
    """The goal-frame estimator of the skill whose units are ``units`` of ``estimator``
    (their centres less the goal in every point of the pattern)."""
    start, stop = units
    d = estimator.n_features_in_
    rows = slice(start, stop)
    shift = np.tile(goal, d // len(goal))
    part = NGPCA(**{**estimator.get_params(), **(params or {}), "n_units": stop - start})
    return part.set_fitted(estimator.centers_[rows] - shift, estimator.components_[rows],
                           estimator.eigenvalues_[rows], estimator.sigma2_[rows],
                           variance_floor=estimator.variance_floor_, n_iter=estimator.n_iter_,
                           validate=False)


def placed(skill: Skill, estimator: NGPCA, units: tuple[int, int]) -> Skill:
    """``skill`` with its estimator derived from its units in ``estimator``
    (:func:`skill_in_estimator`): what a file of the model gives back."""
    params = {"min_variance": skill.model.min_variance}
    return replace(skill, model=skill_in_estimator(estimator, units, skill.goal, params))


def absolute_units(skills: Sequence[Skill]) -> tuple[np.ndarray, ...]:
    """The units of ``skills`` one after the other, centres in the model's frame: centres
    (m, d), components (m, d, q), eigenvalues (m, q), sigma2 (m,)."""
    parts = []
    for skill in skills:
        model = skill.model
        shift = np.tile(skill.goal, model.n_features_in_ // len(skill.goal))
        parts.append((model.centers_ + shift, model.components_, model.eigenvalues_,
                      model.sigma2_))
    return tuple(np.concatenate([p[i] for p in parts]) for i in range(4))


def skill_from_record(record, paths: Sequence[np.ndarray], estimator: NGPCA,
                      units: tuple[int, int] | None, extras: dict[str, np.ndarray],
                      place: int) -> Skill:
    """The :class:`Skill` of a file's motion ``place``.

    Raises
    ------
    ValueError
        If the record or the skill's units are missing or inconsistent.
    """
    if not isinstance(record, dict) or not {"goal", "paces", "n_components", "min_variance",
                                            "variance_floor", *NUMBERS} <= set(record):
        raise ValueError(f"motion {place + 1}'s skill record is incomplete: {record!r}"[:200])
    D = paths[0].shape[1]
    goal = np.array(record["goal"], dtype=float)
    if goal.shape != (D,) or not np.isfinite(goal).all():
        raise ValueError(f"motion {place + 1}'s skill goal must be {D} finite numbers")
    numbers = {name: positive_float(record[name], f"skill {name}") for name in NUMBERS}
    min_variance = finite_float(record["min_variance"], "skill min_variance")
    params = {"min_variance": min_variance}
    if units is not None:
        model = skill_in_estimator(estimator, units, goal, params)
    else:
        names = [f"skill{place}_{field}" for field in FIELDS]
        if not all(name in extras for name in names):
            raise ValueError(f"motion {place + 1} is a skill whose units the file does not "
                             f"carry")
        centers, components, eigenvalues, sigma2 = (extras[name] for name in names)
        model = NGPCA(n_units=len(centers), n_components=int(record["n_components"]),
                      min_variance=min_variance)
        model.set_fitted(centers, components, eigenvalues, sigma2,
                         variance_floor=positive_float(record["variance_floor"],
                                                       "skill variance_floor"))
    paces = np.array(record["paces"], dtype=float)
    if paces.shape != (len(model.centers_),) or not np.all(np.isfinite(paces) & (paces > 0)):
        raise ValueError(f"motion {place + 1}'s skill paces must be one positive number per "
                         f"unit ({len(model.centers_)})")
    return Skill(model=model, goal=goal, paces=paces, starts=np.array([Y[0] for Y in paths]),
                 paths=list(paths), **numbers)
