"""The metadata schema of a sequence model: what it records about its training.

A :class:`~ngpca.sequence.SequenceModel` holds one :class:`SequenceMetadata` and is its only
writer; its file stores :meth:`SequenceMetadata.to_dict` and reads it back with
:meth:`SequenceMetadata.from_dict`, so the keys are named in this one place.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from .._validation import finite_float, non_negative_float, positive_float, positive_int
from ..limits import MAX_UNITS
from ..preprocess import Preprocessing


@dataclass(frozen=True)
class SequenceMetadata:
    """How a sequence model's patterns were made.

    Attributes
    ----------
    point_dim : int or None
        Dimension ``D`` of one point (None: not recorded, derived from the window).
    window : int
        Points per pattern (2: the paper's pairs, eq. 12).
    spacing : float or None
        Distance between consecutive training points, metres (sets the sigma floor).
    sigma_floor : float
        Floor on each unit's minor standard deviation, in multiples of ``spacing``.
    preprocessing : dict or None
        :meth:`ngpca.preprocess.Preprocessing.to_dict`, or None for raw samples.
    n_demonstrations : int
        How many demonstrations were learned together.
    demonstrations : tuple of str
        Their names (file names in the CLI, the studio's keys), when known.
    step_durations : tuple of float
        Seconds one forward reproduction step takes in each unit (one per unit, in unit
        order), as demonstrated; empty for models trained before timing was kept (a step
        then takes ``SAMPLE_PERIOD``).
    reverse_step_durations : tuple of float
        The same for a reversed reproduction (the demonstration's step into a window's
        first point, not its last); empty: as ``step_durations``.
    step_paces : tuple of float
        Seconds per metre of a forward step in each unit, as demonstrated (the inverse of
        the hand's speed there); a step then lasts its length times its winner's pace, so
        a reproduction whose steps are shorter or longer than the demonstrated spacing
        still moves at the demonstrated speed. Empty for models trained before paces were
        kept: a step then lasts its winner's ``step_durations``.
    reverse_step_paces : tuple of float
        The same for a reversed reproduction; empty: as ``step_paces``.
    verified : bool or None
        Whether the model passed :func:`~ngpca.sequence.verify.verify` on its own
        demonstrations (None: not checked).
    verification : str
        The verification's report in plain language (why it failed, when it did).
    """

    point_dim: int | None = None
    window: int = 2
    spacing: float | None = None
    sigma_floor: float = 0.0
    preprocessing: dict | None = None
    n_demonstrations: int = 1
    demonstrations: tuple[str, ...] = ()
    step_durations: tuple[float, ...] = ()
    reverse_step_durations: tuple[float, ...] = ()
    step_paces: tuple[float, ...] = ()
    reverse_step_paces: tuple[float, ...] = ()
    verified: bool | None = None
    verification: str = ""

    def to_dict(self) -> dict:
        """The JSON-ready dict stored in the model file's ``metadata`` entry."""
        meta = asdict(self)
        meta["demonstrations"] = list(self.demonstrations)
        meta["step_durations"] = list(self.step_durations)
        meta["reverse_step_durations"] = list(self.reverse_step_durations)
        meta["step_paces"] = list(self.step_paces)
        meta["reverse_step_paces"] = list(self.reverse_step_paces)
        return meta

    @classmethod
    def from_dict(cls, meta: dict) -> SequenceMetadata:
        """Read a model file's ``metadata``; keys it does not know are ignored, missing ones
        default.

        Raises
        ------
        ValueError
            If ``meta`` is not a mapping or a known key has a value of the wrong type or
            range (it may come from a file: :meth:`ngpca.sequence.SequenceModel.load`).
        """
        if not isinstance(meta, dict):
            raise ValueError(f"sequence metadata must be a mapping; got {type(meta).__name__}")
        known = {k: meta[k] for k in cls.__dataclass_fields__ if k in meta}
        for name, check in _CHECKS.items():
            if name in known:
                known[name] = check(known[name], f"model metadata {name!r}")
        return cls(**known)


def _optional(check):
    return lambda value, name: None if value is None else check(value, name)


def _names(value, name: str) -> tuple[str, ...]:
    if not isinstance(value, list | tuple) or not all(isinstance(v, str) for v in value):
        raise ValueError(f"{name} must be a list of names; got {value!r}"[:200])
    return tuple(value)


def _preprocessing(value, name: str) -> dict:
    if not isinstance(value, dict) or not set(value) <= set(Preprocessing.__dataclass_fields__):
        raise ValueError(f"{name} must be a dict of Preprocessing settings; got {value!r}"[:200])
    fields = {key: None if key == "spacing" and setting is None else finite_float(setting, name)
              for key, setting in value.items()}
    try:
        return Preprocessing(**fields).to_dict()
    except ValueError as exc:
        raise ValueError(f"{name}: {exc}") from None


def _per_unit(what: str):
    """A check of a list of at most ``MAX_UNITS`` positive numbers, ``what`` they are."""
    def check(value, name: str) -> tuple[float, ...]:
        if not isinstance(value, list | tuple) or len(value) > MAX_UNITS:
            raise ValueError(f"{name} must be a list of at most {MAX_UNITS} {what}; got "
                             f"{value!r}"[:200])
        numbers = (int, float, np.integer, np.floating)
        if all(type(v) is not bool and isinstance(v, numbers) for v in value):
            values = np.array(value, dtype=float)
            if np.all(np.isfinite(values) & (values > 0)):  # the common case, at array speed
                return tuple(values.tolist())
        return tuple(positive_float(v, name) for v in value)  # names the first bad one
    return check


def _flag(value, name: str) -> bool:
    if not isinstance(value, bool):
        raise ValueError(f"{name} must be true or false; got {value!r}"[:200])
    return value


def _text(value, name: str) -> str:
    if not isinstance(value, str) or len(value) > 10_000:
        raise ValueError(f"{name} must be a text of at most 10,000 characters")
    return value


_CHECKS = {
    "point_dim": _optional(positive_int),
    "window": lambda value, name: positive_int(value, name, minimum=2),
    "spacing": _optional(positive_float),
    "sigma_floor": non_negative_float,
    "preprocessing": _optional(_preprocessing),
    "n_demonstrations": positive_int,
    "demonstrations": _names,
    "step_durations": _per_unit("durations"),
    "reverse_step_durations": _per_unit("durations"),
    "step_paces": _per_unit("paces (seconds per metre)"),
    "reverse_step_paces": _per_unit("paces (seconds per metre)"),
    "verified": _optional(_flag),
    "verification": _text,
}
