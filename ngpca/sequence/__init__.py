"""Sequences with NGPCA: learn a motion from patterns of consecutive points and reproduce it
forward or reversed from the same model (paper sections 3 and 5).

* :mod:`~ngpca.sequence.patterns`: windows of consecutive points (eq. 12, 14), step constraints;
* :mod:`~ngpca.sequence.fitting`: learning from one demonstration or several;
* :mod:`~ngpca.sequence.reproduce`: the step-by-step reproduction and the closed loop (Fig. 2);
* :mod:`~ngpca.sequence.metrics`: the paper's measures (eq. 19, 20);
* :mod:`~ngpca.sequence.sequence_model`: the learned motion set as one object and its file;
* :mod:`~ngpca.sequence.metadata`: what a sequence model records about its training;
* :mod:`~ngpca.sequence.loops`: where a demonstration closes its first loop;
* :mod:`~ngpca.sequence.verify`: does a model reproduce its demonstrations, the right way?
* :mod:`~ngpca.sequence.ladder`: the training policy: fit, verify, retry with other settings;
* :mod:`~ngpca.sequence.motions`: the one training entry point: demonstrations grouped into
  paths and skills, trained, verified, in one model;
* :mod:`~ngpca.sequence.snapshots`: snapshots of training, for a replay.
"""

from .fitting import (
    SEQUENCE_DEFAULTS,
    SequenceSettings,
    capacity,
    fit_demonstrations,
    fit_sequence,
    learned_paths,
    prepared_paths,
    timed_paths,
    training_patterns,
)
from .ladder import fit_verified
from .metadata import SequenceMetadata
from .metrics import (
    E_TH,
    coverage,
    ddr,
    distance_to_path,
    path_center,
    start_at_ddr,
    steps_to_reach,
)
from .motions import MotionsReport, fit_motions
from .patterns import (
    SAMPLE_PERIOD,
    pairs,
    point_dim,
    sequence_point_dim,
    step_constraint,
    window_of,
    windows,
)
from .reproduce import (
    ANY_MOTION,
    SUPPORT,
    Plant,
    Reproducer,
    Rollout,
    identity_plant,
    next_point,
    rollout,
)
from .sequence_model import (
    Motion,
    SequenceModel,
    as_sequence_model,
    carried_paths,
    carried_snapshots,
    start_on,
)
from .snapshots import Snapshots
from .verify import VerificationReport, verify

__all__ = [
    "ANY_MOTION", "MotionsReport", "fit_motions",
    "E_TH", "SAMPLE_PERIOD", "SEQUENCE_DEFAULTS", "SUPPORT", "Motion", "Plant", "Reproducer",
    "Rollout", "SequenceMetadata", "SequenceModel", "as_sequence_model",
    "SequenceSettings", "Snapshots", "VerificationReport", "capacity", "carried_paths",
    "carried_snapshots", "coverage", "ddr", "distance_to_path", "fit_demonstrations",
    "fit_sequence", "fit_verified", "identity_plant", "learned_paths", "next_point", "pairs",
    "path_center", "point_dim", "prepared_paths", "rollout", "sequence_point_dim",
    "start_at_ddr", "start_on", "step_constraint", "steps_to_reach", "timed_paths",
    "training_patterns",
    "verify", "window_of", "windows",
]
