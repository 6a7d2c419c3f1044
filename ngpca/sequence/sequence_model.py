"""A learned motion set as one object: the estimator, its metadata, the motions it learned,
its training snapshots and its verification, and the file that holds them.

A :class:`SequenceModel` is what the sequence fits return
(:func:`~ngpca.sequence.fit_sequence`, :func:`~ngpca.sequence.fit_demonstrations`,
:func:`~ngpca.sequence.fit_verified`) and what the CLI, the studio, the C export and the
benchmarks save, load and reproduce. It is the only writer of its
:class:`~ngpca.sequence.SequenceMetadata`: a change (a verification, new timing) is a new
object from :meth:`SequenceModel.with_metadata` or :meth:`SequenceModel.with_verification`,
checked as a file's metadata is.

The file is the estimator's ``.npz`` container (:mod:`ngpca.model_file`) with the metadata as its
JSON ``metadata`` entry and two kinds of optional arrays (``extra.<name>`` entries), named
here and nowhere else:

* ``path_<k>``, shape (N_k, D): the prepared path ``k`` the patterns were built from, so
  distances (eq. 19), start points (eq. 20) and the DDR refer to the model's own paths;
* ``snapshot_step`` (S,), ``snapshot_centers`` (S, m, d), ``snapshot_components``
  (S, m, d, q), ``snapshot_eigenvalues`` (S, m, q), ``snapshot_sigma2`` (S, m): the units
  at up to :data:`~ngpca.sequence.snapshots.MAX_SNAPSHOTS` training callbacks, for a replay.

The paths are grouped into motions (:class:`Motion`): one path each, named by the metadata's
``demonstrations``, unless the metadata's ``motions`` entry groups them. That entry (written
when a motion is a skill or the model records which units each motion owns) lists
``{"name", "kind", "paths", "units", "skill"}`` per motion: ``units`` the ``[start, stop)``
range of the estimator's units the motion owns (absent: not recorded, as in files written
before motions owned units; their reproductions recall over all units), ``skill`` what a
skill's step needs (:mod:`~ngpca.sequence.skill_record`, which also names the optional arrays
``skill<k>_<field>`` holding a skill's units as trained, ``k`` the motion's place).

A file written before paths or snapshots were kept carries neither;
readers then fall back (paths prepared again from the demonstrations,
:func:`~ngpca.sequence.learned_paths`; no replay). Every model file written since the format's
version 1 loads (``tests/data/models``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from ..files import atomic_write_bytes
from ..model import NGPCA
from ..model_file import EXTRA_MAX_BYTES, pack_model, read_file_bytes, unpack_model
from .metadata import SequenceMetadata
from .snapshots import SNAPSHOT_FIELDS, Snapshots

KINDS = ("path", "skill")
PATH_PREFIX = "path_"
MAX_PATHS = 32
SNAPSHOT_NAMES = ("snapshot_step", *(f"snapshot_{field}" for field in SNAPSHOT_FIELDS))
#: How a skill's step is written to and read from a file: ``skill_record``,
#: ``skill_from_record`` and ``own_unit_arrays`` of :mod:`~ngpca.sequence.skill_record`, which
#: sets them when imported (with :mod:`ngpca.sequence`). The skill imports the reproduction,
#: which imports this module: the file format names the functions instead of importing them.
SKILL_FILES: dict = {}


class VerificationReport(Protocol):
    """What a model keeps of its verification (:class:`ngpca.sequence.VerificationReport`)."""

    passed: bool

    def summary(self) -> str:
        """The report in one paragraph of plain language."""


@dataclass(frozen=True, eq=False)
class Motion:
    """One learned motion: a path (one demonstration, possibly of several laps) or a skill
    (several demonstrations of one motion, from different starts, to one goal).

    Attributes
    ----------
    name : str
        The demonstration's name for a path (may be empty: not recorded), the skill's for a
        skill.
    kind : {"path", "skill"}
    paths : tuple of ndarray, shape (N_k, D)
        The prepared (learned) path of each demonstration: one for a path, one or more for
        a skill.
    units : tuple of int (start, stop) or None
        The range of the model's estimator units this motion owns (its reproduction recalls
        over these alone); None: not recorded (a file written before motions owned units),
        or a skill beside paths, whose units only its :attr:`skill` holds.
    skill : ngpca.sequence.skill.Skill or None
        For a skill: what its step needs (its units in its motion's frame, goal, frame,
        spacing, paces, capture radius, extent, duration); None for a path.
    """

    name: str
    kind: str
    paths: tuple[np.ndarray, ...]
    units: tuple[int, int] | None = None
    skill: Any = None

    def __post_init__(self):
        if not isinstance(self.name, str):
            raise ValueError(f"a motion's name must be a text; got {self.name!r}"[:200])
        if self.kind not in KINDS:
            raise ValueError(f"a motion's kind must be one of {', '.join(KINDS)}; got "
                             f"{self.kind!r}"[:200])
        paths = tuple(np.array(path, dtype=np.float64) for path in self.paths)
        if not paths or (self.kind == "path" and len(paths) != 1):
            needs = "one path" if self.kind == "path" else "at least one path"
            raise ValueError(f"a {self.kind} holds {needs}; got {len(paths)}")
        for k, path in enumerate(paths):
            if path.ndim != 2 or len(path) < 2 or path.shape[1] != paths[0].shape[1]:
                raise ValueError(f"learned path {k + 1} of motion {self.name!r} must have shape "
                                 f"(N, {paths[0].shape[-1]}) with N >= 2; got {path.shape}")
            if not np.isfinite(path).all():
                raise ValueError(f"learned path {k + 1} of motion {self.name!r} holds NaN or inf")
        object.__setattr__(self, "paths", paths)
        if self.units is not None:
            units = tuple(self.units)
            if len(units) != 2 or not all(type(u) is int for u in units) or not (
                    0 <= units[0] < units[1]):
                raise ValueError(f"motion {self.name!r}: units must be a range (start, stop) "
                                 f"with 0 <= start < stop; got {self.units!r}"[:200])
            object.__setattr__(self, "units", units)
        if self.skill is not None and self.kind != "skill":
            raise ValueError(f"motion {self.name!r} is a {self.kind}; only a skill has a skill")

    @classmethod
    def path(cls, name: str, points, units: tuple[int, int] | None = None) -> Motion:
        """A path motion of one demonstration's learned ``points`` (N, D)."""
        return cls(name, "path", (points,), units)

    @property
    def goal(self) -> np.ndarray:
        """Where the motion ends, shape (D,): a skill's goal, else the mean last point of its
        paths."""
        if self.skill is not None:
            return np.array(self.skill.goal, dtype=float)
        return np.mean([path[-1] for path in self.paths], axis=0)


class SequenceModel:
    """A learned motion set: an :class:`~ngpca.NGPCA` estimator trained on windows of
    consecutive points (eq. 12, 14) with what it learned beside it.

    Parameters
    ----------
    estimator : NGPCA
        Fitted on windows of ``metadata.window`` points of dimension ``D``.
    metadata : SequenceMetadata, optional
        How its patterns were made (None: a plain estimator of the paper's pairs, no
        metadata recorded, :attr:`records_metadata` False).
    motions : sequence of Motion, optional
        The motions it learned, with their prepared paths.
    snapshots : Snapshots, optional
        Its units during training, shapes matching the estimator's.
    report : VerificationReport, optional
        The verification of this training, when it ran in this process (a loaded model
        keeps only its summary: :attr:`SequenceMetadata.verification`).

    Raises
    ------
    ValueError
        If the estimator is not fitted, the paths or snapshots do not match its shapes, or
        they exceed what a file keeps (:data:`MAX_PATHS` paths,
        :data:`ngpca.model_file.EXTRA_MAX_BYTES` bytes of optional arrays).
    """

    def __init__(self, estimator: NGPCA, metadata: SequenceMetadata | None = None,
                 motions: Sequence[Motion] = (), snapshots: Snapshots | None = None,
                 report: VerificationReport | None = None):
        if not isinstance(estimator, NGPCA):
            raise ValueError(f"a sequence model holds an NGPCA estimator; got "
                             f"{type(estimator).__name__}")
        estimator._check_fitted()
        if metadata is not None and not isinstance(metadata, SequenceMetadata):
            raise ValueError(f"metadata must be a SequenceMetadata; got "
                             f"{type(metadata).__name__}")
        self._estimator = estimator
        self._records_metadata = metadata is not None
        self._metadata = metadata if metadata is not None else SequenceMetadata()
        self._motions = tuple(motions)
        self._snapshots = snapshots
        self._report = report
        self._check_carried()

    @classmethod
    def trained(cls, estimator: NGPCA, metadata: SequenceMetadata, paths: Sequence[np.ndarray],
                snapshots: Snapshots | None, units: Sequence[int] | None = None
                ) -> SequenceModel:
        """A freshly trained model with its one-path ``paths`` (named by
        ``metadata.demonstrations``) and as many evenly spread training ``snapshots`` as fit
        in a file's budget for optional arrays (:data:`ngpca.model_file.EXTRA_MAX_BYTES`).
        ``units``: how many of the estimator's units each path owns, in order (None: not
        known; its reproductions then recall over all units).

        The paths come first but take at most half of it; paths that do not fit (more than
        :data:`MAX_PATHS`, or very long) are not kept, and readers fall back on the
        demonstrations. A model too large for two snapshots keeps no replay.
        """
        budget = EXTRA_MAX_BYTES
        path_bytes = 8 * sum(np.asarray(p).size for p in paths)
        motions: list[Motion] = []
        if len(paths) <= MAX_PATHS and path_bytes <= budget // 2:
            names = list(metadata.demonstrations) + [""] * len(paths)
            ranges = _ranges(units, len(paths), len(estimator.centers_))
            motions = [Motion.path(name, path, owned) for name, path, owned
                       in zip(names, paths, ranges, strict=False)]
            budget -= path_bytes
        kept = None
        if snapshots is not None and len(snapshots):
            count = int(budget // (snapshots.nbytes / len(snapshots)))
            if count >= 2:
                kept = snapshots.thinned(count)
        return cls(estimator, metadata, motions, kept)

    # -- what it holds --------------------------------------------------------------------
    @property
    def estimator(self) -> NGPCA:
        """The fitted :class:`~ngpca.NGPCA` (its units, recall, potentials)."""
        return self._estimator

    @property
    def metadata(self) -> SequenceMetadata:
        """How its patterns were made, its timing and its verification."""
        return self._metadata

    @property
    def records_metadata(self) -> bool:
        """Whether the metadata was recorded by a sequence fit (False for a plain estimator
        of pairs, whose metadata are the defaults)."""
        return self._records_metadata

    @property
    def motions(self) -> tuple[Motion, ...]:
        """The motions it learned (empty if it keeps no paths)."""
        return self._motions

    @property
    def paths(self) -> list[np.ndarray]:
        """Every learned path, motion after motion, each (N_k, D) float64."""
        return [path for motion in self._motions for path in motion.paths]

    def motion_index(self, motion: int | str) -> int:
        """The place in :attr:`motions` of ``motion``: its place (0 for the first) or its
        name.

        Raises
        ------
        ValueError
            If the model learned no such motion.
        """
        names = [m.name for m in self._motions]
        if isinstance(motion, str) and motion in names:
            return names.index(motion)
        if isinstance(motion, int | np.integer) and not isinstance(motion, bool) \
                and 0 <= motion < len(names):
            return int(motion)
        known = ", ".join(f"{k + 1} ({name or 'unnamed'}, {m.kind})"
                          for k, (name, m) in enumerate(zip(names, self._motions, strict=True)))
        raise ValueError(f"the model learned no motion {motion!r}; it learned "
                         f"{known or 'none it records'}"[:300])

    @property
    def owns_units(self) -> bool:
        """Whether every unit belongs to one motion: the motions' ranges split the estimator's
        units (a skill may keep its own). Files written before motions owned units, or models
        whose units were replaced, do not: their reproductions recall over all units."""
        if not self._motions or any(m.units is None and m.skill is None
                                    for m in self._motions):
            return False
        owned = sorted(m.units for m in self._motions if m.units is not None)
        ends = [0] + [stop for _, stop in owned]
        return all(start == end for (start, _), end in zip(owned, ends, strict=False)) and (
            ends[-1] == len(self._estimator.centers_))

    def motion_estimator(self, motion: int | str) -> NGPCA:
        """An :class:`~ngpca.NGPCA` of the units one motion owns (the estimator itself when
        it owns them all), in the model's frame; a skill beside paths returns its units in
        its motion's frame (:attr:`Motion.skill`).

        Raises
        ------
        ValueError
            If there is no such motion or it does not record its units.
        """
        record = self._motions[self.motion_index(motion)]
        if record.units is None:
            if record.skill is not None:
                return record.skill.model
            raise ValueError(f"motion {record.name!r} does not record its units")
        return unit_subset(self._estimator, *record.units)

    @property
    def snapshots(self) -> Snapshots | None:
        """The units during training (None: none kept)."""
        return self._snapshots

    @property
    def report(self) -> VerificationReport | None:
        """The verification report of this training (None if not verified in this process)."""
        return self._report

    @property
    def window(self) -> int:
        """Points per pattern (2: the paper's pairs, eq. 12)."""
        return self._metadata.window

    @property
    def point_dim(self) -> int:
        """Dimension ``D`` of one point of its patterns.

        Raises
        ------
        ValueError
            If the estimator's dimension is not a whole number of points.
        """
        d, k = self._estimator.n_features_in_, self.window
        if d % k:
            raise ValueError(f"model of dimension {d} is not made of {k} points")
        return d // k

    @property
    def verified(self) -> bool | None:
        """Whether it passed verification on its own demonstrations (None: not checked)."""
        return self._metadata.verified

    # -- changes ----------------------------------------------------------------------------
    def with_metadata(self, **changes) -> SequenceModel:
        """The same model with metadata fields changed, checked as a file's are
        (:meth:`SequenceMetadata.from_dict`).

        Raises
        ------
        ValueError
            If a name is not a metadata field or a value is of the wrong type or range.
        """
        unknown = sorted(set(changes) - set(SequenceMetadata.__dataclass_fields__))
        if unknown:
            raise ValueError(f"unknown sequence metadata field(s): {', '.join(unknown)}")
        metadata = SequenceMetadata.from_dict({**self._metadata.to_dict(), **changes})
        return self._replaced(metadata=metadata)

    def with_verification(self, report: VerificationReport) -> SequenceModel:
        """The same model recording ``report``: ``verified`` and its summary."""
        changed = self.with_metadata(verified=report.passed, verification=report.summary())
        changed._report = report
        return changed

    def _replaced(self, **parts) -> SequenceModel:
        fields = {"metadata": self._metadata, "motions": self._motions,
                  "snapshots": self._snapshots, "report": self._report, **parts}
        return SequenceModel(self._estimator, **fields)

    def start_on(self, demonstration: int | str, reverse: bool = False) -> np.ndarray:
        """A start on one of its learned paths: its first point, its last if reversed.

        Parameters
        ----------
        demonstration : int or str
            The path's number (1 for the first) or its demonstration's name as the model
            records it (:attr:`SequenceMetadata.demonstrations`).
        reverse : bool, default=False

        Returns
        -------
        ndarray, shape (D,)
        """
        paths = self.paths
        if not paths:
            raise ValueError("the model carries no learned paths to start on (saved before "
                             "models kept them): give the start point instead")
        names = list(self._metadata.demonstrations)
        known = ", ".join(f"{k + 1} ({name})" if k < len(names) else str(k + 1)
                          for k, name in enumerate(names + [""] * (len(paths) - len(names))))
        if isinstance(demonstration, str) and demonstration in names[:len(paths)]:
            index = names.index(demonstration)
        elif isinstance(demonstration, str) and demonstration.isdigit():
            index = int(demonstration) - 1
        elif isinstance(demonstration, int) and not isinstance(demonstration, bool):
            index = demonstration - 1
        else:
            index = -1
        if not 0 <= index < len(paths):
            raise ValueError(f"the model learned no demonstration {demonstration!r}; it learned "
                             f"{known}"[:300])
        return paths[index][-1 if reverse else 0].copy()

    # -- files ------------------------------------------------------------------------------
    def to_bytes(self) -> bytes:
        """The model as ``.npz`` bytes: the estimator's container with the metadata and the
        optional arrays (paths, snapshots) beside it."""
        meta, arrays = self._estimator.to_container()
        metadata = self._metadata.to_dict() if self._records_metadata else {}
        if any(motion.kind != "path" or motion.units is not None for motion in self._motions):
            metadata["motions"] = [_motion_entry(motion) for motion in self._motions]
        return pack_model({**meta, "metadata": metadata}, arrays, self._extras())

    @classmethod
    def from_bytes(cls, data: bytes, source: str = "model file") -> SequenceModel:
        """Read a model written by :meth:`to_bytes` (or by :meth:`ngpca.NGPCA.to_bytes`: a
        plain estimator, read as a model of pairs without recorded metadata).

        Raises
        ------
        ValueError
            If the bytes are not a model of this format version, or its parameters, arrays,
            metadata or paths are inconsistent; the message starts with ``source``.
        """
        meta, arrays, extras = unpack_model(data, source)
        estimator = NGPCA.from_container(meta, arrays, source)
        stored = meta.get("metadata", {})
        try:
            metadata = SequenceMetadata.from_dict(stored)
        except ValueError as exc:
            raise ValueError(f"{source} is not a sequence model: {exc}") from None
        try:
            paths = []
            while f"{PATH_PREFIX}{len(paths)}" in extras:
                paths.append(extras[f"{PATH_PREFIX}{len(paths)}"])
            motions = _motions(paths, metadata.demonstrations, stored.get("motions"), extras)
            return cls(estimator, metadata if "window" in stored else None, motions,
                       _snapshots(estimator, extras))
        except ValueError as exc:
            raise ValueError(f"{source}: {exc}") from None

    def save(self, path) -> None:
        """Write the model to an ``.npz`` file atomically (temporary file, then rename)."""
        atomic_write_bytes(path, self.to_bytes())

    @classmethod
    def load(cls, path) -> SequenceModel:
        """Read a model written by :meth:`save`.

        Raises
        ------
        ValueError
            If the file is missing or unreadable, or as :meth:`from_bytes`.
        """
        return cls.from_bytes(read_file_bytes(path, "model file"), source=str(path))

    def _extras(self) -> dict[str, np.ndarray]:
        extras = {f"{PATH_PREFIX}{k}": path for k, path in enumerate(self.paths)}
        for k, motion in enumerate(self._motions):
            if motion.skill is not None:
                extras.update(SKILL_FILES["own_unit_arrays"](motion.skill, k))
        if self._snapshots is not None:
            extras.update(zip(SNAPSHOT_NAMES, (getattr(self._snapshots, field) for field in
                                               ("step", *SNAPSHOT_FIELDS)), strict=True))
        return extras

    def _check_carried(self) -> None:
        """The paths and snapshots fit the estimator and a file's limits (ValueError)."""
        for motion in self._motions:
            if not isinstance(motion, Motion):
                raise ValueError(f"motions must be Motion records; got {type(motion).__name__}")
        m = len(self._estimator.centers_)
        for motion in self._motions:
            if motion.units is not None and motion.units[1] > m:
                raise ValueError(f"motion {motion.name!r} owns units {motion.units[0]}-"
                                 f"{motion.units[1] - 1}; the model has {m}")
        paths = self.paths
        if len(paths) > MAX_PATHS:
            raise ValueError(f"at most {MAX_PATHS} paths are kept with a model; got {len(paths)}")
        snapshots = self._snapshots
        if snapshots is not None:
            for field in SNAPSHOT_FIELDS:
                expected = getattr(self._estimator, f"{field}_").shape
                got = getattr(snapshots, field).shape[1:]
                if got != expected:
                    raise ValueError(f"snapshot {field} must have shape (S, {expected}); got "
                                     f"{got}")
        total = sum(8 * np.size(value) for value in self._extras().values())
        if total > EXTRA_MAX_BYTES:
            raise ValueError(f"the paths and snapshots would take {total:,} bytes; at most "
                             f"{EXTRA_MAX_BYTES:,} are kept with a model")


def as_sequence_model(model: SequenceModel | NGPCA) -> SequenceModel:
    """``model`` as a :class:`SequenceModel`: itself, or a plain fitted estimator as a model of
    the paper's pairs (eq. 12) without recorded metadata.

    Raises
    ------
    ValueError
        If ``model`` is neither, or an estimator that is not fitted.
    """
    if isinstance(model, SequenceModel):
        return model
    if isinstance(model, NGPCA):
        return SequenceModel(model)
    raise ValueError(f"expected a SequenceModel or a fitted NGPCA; got {type(model).__name__}")


def carried_paths(model: SequenceModel) -> list[np.ndarray]:
    """The paths ``model`` learned, in order (empty if it keeps none):
    :attr:`SequenceModel.paths`."""
    return model.paths


def carried_snapshots(model: SequenceModel) -> Snapshots | None:
    """The training snapshots ``model`` keeps: :attr:`SequenceModel.snapshots`."""
    return model.snapshots


def start_on(model: SequenceModel, demonstration: int | str, reverse: bool = False
             ) -> np.ndarray:
    """A start on one of the paths ``model`` learned: :meth:`SequenceModel.start_on`."""
    return model.start_on(demonstration, reverse)


def _motions(paths: list[np.ndarray], names: Sequence[str], grouping,
             extras: dict[str, np.ndarray]) -> list[Motion]:
    """The motions of a file's ``paths``: one path each named by ``names``, or as the
    metadata's ``motions`` entry ``[{"name", "kind", "paths": count, "units", "skill"},
    ...]`` groups them."""
    if grouping is None:
        names = list(names) + [""] * len(paths)
        return [Motion.path(name, path) for name, path in zip(names, paths, strict=False)]
    required, allowed = {"name", "kind", "paths"}, {"name", "kind", "paths", "units", "skill"}
    if not isinstance(grouping, list) or not all(
            isinstance(entry, dict) and required <= set(entry) <= allowed
            and type(entry["paths"]) is int and entry["paths"] >= 1 for entry in grouping):
        raise ValueError(f"model metadata 'motions' must be a list of {{name, kind, paths}}; "
                         f"got {grouping!r}"[:200])
    if sum(entry["paths"] for entry in grouping) != len(paths):
        raise ValueError(f"model metadata 'motions' groups "
                         f"{sum(entry['paths'] for entry in grouping)} paths; the model "
                         f"carries {len(paths)}")
    motions, start = [], 0
    for k, entry in enumerate(grouping):
        own = tuple(paths[start:start + entry["paths"]])
        units = entry.get("units")
        if units is not None:
            if not isinstance(units, list) or len(units) != 2 or not all(
                    type(u) is int for u in units):
                raise ValueError(f"model metadata 'motions' units must be [start, stop]; got "
                                 f"{units!r}"[:200])
            units = tuple(units)
        skill = None
        if entry.get("skill") is not None:
            skill = SKILL_FILES["skill_from_record"](entry["skill"], own, extras, k)
        motions.append(Motion(entry["name"], entry["kind"], own, units, skill))
        start += entry["paths"]
    return motions


def _motion_entry(motion: Motion) -> dict:
    """A motion's entry in the file's ``motions`` metadata (see the module docstring)."""
    entry = {"name": motion.name, "kind": motion.kind, "paths": len(motion.paths)}
    if motion.units is not None:
        entry["units"] = list(motion.units)
    if motion.skill is not None:
        entry["skill"] = SKILL_FILES["skill_record"](motion.skill)
    return entry


def _ranges(counts: Sequence[int] | None, n_paths: int, m: int
            ) -> list[tuple[int, int] | None]:
    """Consecutive unit ranges of ``counts`` units each (None each if the counts are not
    known or do not add up to the ``m`` units of the model)."""
    if counts is None or len(counts) != n_paths or sum(counts) != m:
        return [None] * n_paths
    ends = np.cumsum([0, *counts]).tolist()
    return [(int(a), int(b)) for a, b in zip(ends[:-1], ends[1:], strict=True)]


def unit_subset(estimator: NGPCA, start: int, stop: int) -> NGPCA:
    """An :class:`~ngpca.NGPCA` of units ``start`` .. ``stop - 1`` of ``estimator`` (the
    estimator itself for all of them): the same numbers, so its recall is the recall of a
    model holding only those units."""
    m = len(estimator.centers_)
    if (start, stop) == (0, m):
        return estimator
    part = NGPCA(**{**estimator.get_params(), "n_units": stop - start})
    rows = slice(start, stop)
    return part.set_fitted(estimator.centers_[rows], estimator.components_[rows],
                           estimator.eigenvalues_[rows], estimator.sigma2_[rows],
                           variance_floor=estimator.variance_floor_,
                           n_iter=estimator.n_iter_, validate=False)


def _snapshots(estimator: NGPCA, extras: dict[str, np.ndarray]) -> Snapshots | None:
    """The training snapshots a file carries (None if none, or inconsistent with its units:
    a replay is optional, the model still loads)."""
    if not all(name in extras for name in SNAPSHOT_NAMES):
        return None
    step, *units = (extras[name] for name in SNAPSHOT_NAMES)
    count = len(step)
    ok = step.ndim == 1 and count >= 1 and all(
        a.shape[0] == count and a.shape[1:] == getattr(estimator, f"{f}_").shape
        for a, f in zip(units, SNAPSHOT_FIELDS, strict=True))
    if not ok:
        return None
    snapshots = Snapshots(step.astype(float), *(a.astype(float) for a in units))
    positive = (snapshots.eigenvalues > 0).all() and (snapshots.sigma2 > 0).all()
    return snapshots if positive else None

