"""The library's public functions given values of the wrong type, shape or size: always a
``ValueError``, never a ``TypeError`` or a numpy error from deep inside (issue 10)."""

from __future__ import annotations

import numpy as np
import pytest

from app.resources import load_sample
from ngpca import NGPCA
from ngpca.preprocess import Preprocessing
from ngpca.sequence import (
    SequenceSettings,
    fit_demonstrations,
    fit_sequence,
    learned_paths,
    rollout,
    windows,
)
from tests.helpers.models import random_model

BAD = [None, "abc", {}, [[1, 2], [3]], np.zeros((2, 2, 2)), [np.nan] * 4, [1e308] * 4,
       np.zeros(0), object(), [1j] * 4, np.array(["a"] * 4), True, -1, 1e300]


@pytest.fixture(scope="module")
def unit_model():
    return random_model(3, 4, 2, np.random.default_rng(0))


@pytest.fixture(scope="module")
def square():
    return load_sample("square")[1]


@pytest.fixture(scope="module")
def sequence_model(square):
    return fit_sequence(square, n_iter=500, n_units=5)


CALLS = {
    "complete_masked x": lambda m, s, q, v: m.complete_masked(v, np.array([1, 1, 0, 0], bool)),
    "complete_masked known": lambda m, s, q, v: m.complete_masked([0.0] * 4, v),
    "complete p": lambda m, s, q, v: m.complete(v, np.eye(4)[:, 2:]),
    "complete M": lambda m, s, q, v: m.complete([0.0] * 4, v),
    "potential": lambda m, s, q, v: m.potential(v),
    "fit": lambda m, s, q, v: NGPCA(n_units=2, n_iter=10).fit(v),
    "from_bytes": lambda m, s, q, v: NGPCA.from_bytes(v),
    "windows": lambda m, s, q, v: windows(v, 2),
    "windows size": lambda m, s, q, v: windows(np.zeros((5, 3)), v),
    "rollout start": lambda m, s, q, v: rollout(q, v, 5),
    "rollout steps": lambda m, s, q, v: rollout(q, s[0], v),
    "rollout noise": lambda m, s, q, v: rollout(q, s[0], 5, noise=v),
    "rollout rng": lambda m, s, q, v: rollout(q, s[0], 5, noise=0.1, rng=v),
    "fit_demonstrations": lambda m, s, q, v: fit_demonstrations(v, n_iter=100, n_units=3),
    "fit_demonstrations one": lambda m, s, q, v: fit_demonstrations([s, v], n_iter=100,
                                                                    n_units=3),
    "names": lambda m, s, q, v: fit_demonstrations([s], names=v, n_iter=100, n_units=3),
    "n_units": lambda m, s, q, v: fit_sequence(s, n_iter=100, n_units=v),
    "window": lambda m, s, q, v: SequenceSettings(window=v),
    "sigma_floor": lambda m, s, q, v: SequenceSettings(sigma_floor=v),
    "smoothing": lambda m, s, q, v: Preprocessing(smoothing=v),
    "spacing": lambda m, s, q, v: Preprocessing(spacing=v),
    "learned_paths": lambda m, s, q, v: learned_paths(q, v),
}


@pytest.mark.parametrize("call", sorted(CALLS))
def test_bad_arguments_are_value_errors(unit_model, square, sequence_model, call):
    for value in BAD:
        try:
            CALLS[call](unit_model, square, sequence_model, value)
        except ValueError:
            continue
        except Exception as exc:  # noqa: BLE001 - the point of the test
            pytest.fail(f"{call}({value!r:.40}) raised {type(exc).__name__}: {exc}")
