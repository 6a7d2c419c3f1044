"""Model files written before the sequence-model object still load and reproduce as they did.

The files and their rollouts in ``tests/data/models`` were written by the code of commit
42774b2 (see the README there): the rollouts are an independent record of what each model
did, made before :class:`~ngpca.sequence.SequenceModel` existed.
"""

from __future__ import annotations

import numpy as np
import pytest

from ngpca import NGPCA
from ngpca.sequence import SequenceModel, rollout
from tests.helpers.files import REPO

DATA = REPO / "tests" / "data" / "models"
NAMES = ("single_path", "several_paths", "unverified", "raw_pairs")
RECORDED = np.load(DATA / "rollouts.npz")
#: A rollout from a loaded model is the same arithmetic on the same numbers; on the host that
#: recorded them they agree bit for bit. Another CPU may round a compiled sum differently in
#: the last bits, and 300 steps carry that along: 1.1e-12 m on an AVX-512 host (one point of
#: 903). A nanometre is a thousand times that and still a millionth of the millimetres by
#: which a changed model or a changed recall moves a reproduction.
TOLERANCE = 1e-9


@pytest.mark.parametrize("name", NAMES)
def test_an_old_file_reproduces_its_recorded_rollouts(name):
    model = SequenceModel.load(DATA / f"{name}.npz")
    start = RECORDED[f"{name}.forward.positions"][0]
    for way, reverse in (("forward", False), ("reverse", True)):
        result = rollout(model, start, 300, reverse=reverse)
        for field in ("positions", "times"):
            np.testing.assert_allclose(result.__dict__[field],
                                       RECORDED[f"{name}.{way}.{field}"], rtol=0,
                                       atol=TOLERANCE, err_msg=f"{name} {way} {field}")
        np.testing.assert_array_equal(result.winners, RECORDED[f"{name}.{way}.winners"])
    noisy = rollout(model, start + 0.05, 300, noise=0.01, rng=7)
    np.testing.assert_allclose(noisy.positions, RECORDED[f"{name}.noisy.positions"], rtol=0,
                               atol=TOLERANCE)


@pytest.mark.parametrize("name", NAMES)
def test_an_old_file_is_written_back_byte_for_byte(name):
    raw = (DATA / f"{name}.npz").read_bytes()
    assert SequenceModel.from_bytes(raw).to_bytes() == raw


def test_what_the_old_files_hold():
    single = SequenceModel.load(DATA / "single_path.npz")
    assert single.verified is True and single.metadata.demonstrations == ("square",)
    assert [(m.name, m.kind, len(m.paths)) for m in single.motions] == [("square", "path", 1)]
    several = SequenceModel.load(DATA / "several_paths.npz")
    assert [m.name for m in several.motions] == ["circle", "figure_eight"]
    assert several.snapshots is not None and several.snapshots.centers.shape[1:] == \
        several.estimator.centers_.shape
    assert SequenceModel.load(DATA / "unverified.npz").verified is None
    raw = SequenceModel.load(DATA / "raw_pairs.npz")
    assert not raw.records_metadata and raw.window == 2 and raw.motions == ()


@pytest.mark.parametrize("name", NAMES)
def test_the_estimator_alone_loads_from_a_sequence_file(name):
    model = SequenceModel.load(DATA / f"{name}.npz")
    estimator = NGPCA.load(DATA / f"{name}.npz")
    for field in ("centers_", "components_", "eigenvalues_", "sigma2_", "history_"):
        np.testing.assert_array_equal(getattr(estimator, field),
                                      getattr(model.estimator, field))
    assert estimator.get_params() == model.estimator.get_params()
