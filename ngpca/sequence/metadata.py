"""The metadata schema of a sequence model: what ``NGPCA.metadata_`` records about training.

Every reader and writer of a sequence model's metadata goes through
:class:`SequenceMetadata`, so the keys are named in this one place.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass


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
        Seconds one reproduction step takes in each unit (one per unit, in unit order), as
        demonstrated; empty for models trained before timing was kept (a step then takes
        ``SAMPLE_PERIOD``).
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
    verified: bool | None = None
    verification: str = ""

    def to_dict(self) -> dict:
        """The JSON-ready dict stored as ``NGPCA.metadata_``."""
        meta = asdict(self)
        meta["demonstrations"] = list(self.demonstrations)
        meta["step_durations"] = list(self.step_durations)
        return meta

    @classmethod
    def from_dict(cls, meta: dict) -> SequenceMetadata:
        """Read ``metadata_``; keys it does not know are ignored, missing ones default."""
        if not isinstance(meta, dict):
            raise ValueError(f"sequence metadata must be a mapping; got {type(meta).__name__}")
        known = {k: meta[k] for k in cls.__dataclass_fields__ if k in meta}
        if "demonstrations" in known:
            known["demonstrations"] = tuple(str(name) for name in known["demonstrations"])
        if "step_durations" in known:
            known["step_durations"] = tuple(float(v) for v in known["step_durations"])
        return cls(**known)
