"""Bad arguments raise ValueError naming the problem and the expectation."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ngpca import NGPCA

X = np.random.default_rng(0).normal(size=(100, 4))


@pytest.mark.parametrize("P, message", [
    (np.r_[X[:5], [[np.nan, 0, 0, 0]]], "finite"),
    (np.r_[X[:5], [[np.inf, 0, 0, 0]]], "finite"),
    (X[:, 0], "shape \\(n, d\\)"),
    (X[None], "shape \\(n, d\\)"),
    (X[:3], "at least as many patterns as units"),
    (np.ones((50, 4)), "zero variance"),
    ([["a", "b"]], "numeric"),
])
def test_bad_training_data(P, message):
    with pytest.raises(ValueError, match=message):
        NGPCA(n_units=5, n_components=2, n_iter=10).fit(P)


@pytest.mark.parametrize("params, message", [
    ({"n_components": 4}, "smaller than the pattern dimension"),
    ({"n_components": 0}, "n_components"),
    ({"n_units": 2.5}, "n_units"),
    ({"n_iter": -1}, "n_iter"),
    ({"eps": (0.5,)}, "pair"),
    ({"eps": (2.0, 0.1)}, "\\(0, 1\\]"),
    ({"rho": (1.0, -1.0)}, "positive"),
    ({"ranking": "euclid"}, "ranking"),
    ({"solver": "magic"}, "solver"),
    ({"backend": "cuda"}, "backend"),
    ({"min_variance": -1.0}, "min_variance"),
    ({"rank_floor": -1e-6}, "rank_floor"),
    ({"rank_floor": 1.0}, "rank_floor must lie in \\[0, 1\\)"),
    ({"rank_floor": float("nan")}, "rank_floor"),
    ({"rank_floor": "1e-4"}, "rank_floor"),
])
def test_bad_parameters(params, message):
    with pytest.raises(ValueError, match=message):
        NGPCA(**{"n_units": 3, "n_iter": 10, **params}).fit(X)


@settings(max_examples=30, deadline=None)
@given(shape=st.tuples(st.integers(1, 4), st.integers(1, 7)).filter(lambda s: s[1] != 4))
def test_recall_inputs_of_the_wrong_width_are_rejected(shape):
    model = NGPCA(n_units=3, n_components=2, n_iter=200).fit(X)
    with pytest.raises(ValueError, match="shape"):
        model.potential(np.zeros(shape))
    with pytest.raises(ValueError, match="shape"):
        model.complete_masked(np.zeros(shape), np.array([True, False, True, False]))
