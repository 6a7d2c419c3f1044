"""The compiled kernels (ngpca._kernels.generic, ngpca._kernels.recall) against the numpy
references.

Training: ``driver.online_steps`` (the generic kernel, or the fused loop for the
shapes of ``codegen.SHAPES``; with and without the cut-off) and
``reference.online_steps`` run the same random pattern sequence in chunks and must agree on all
four state arrays after every chunk.
Recall: the compiled ``complete_one`` and ``complete`` of ``ConstrainedRecall`` against
``complete_reference`` on random models.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from ngpca._kernels import reference
from ngpca._kernels.fused import driver
from ngpca.recall import ConstrainedRecall, mask_constraint
from tests.helpers.patterns import anisotropic_patterns, schedules

RTOL = 1e-9


def assert_close(actual, desired):
    """``rtol = 1e-9``, plus an absolute slack of 1e-12 of the array's scale for zeros."""
    desired = np.asarray(desired)
    assert_allclose(actual, desired, rtol=RTOL, atol=1e-12 * float(np.abs(desired).max()))




def pattern_scale(P: np.ndarray) -> float:
    """The patterns' mean squared distance from their mean."""
    return float(np.mean(np.sum((P - P.mean(axis=0)) ** 2, axis=1)))


def run_both(P, state, order, eps_t, rho_t, chunks, floor, ranking, cutoff=True, rank_floor=0.0):
    """Run reference and kernel on copies of ``state`` chunk by chunk, comparing as they go."""
    expected = [a.copy() for a in state]
    compiled = [a.copy() for a in state]
    bounds = np.cumsum([0, *chunks])
    for start, stop in zip(bounds[:-1], bounds[1:], strict=True):
        args = (P, order[start:stop], eps_t[start:stop], rho_t[start:stop])
        error_ref = reference.online_steps(*args, *expected, floor, ranking, rank_floor)
        error = driver.online_steps(*args, *compiled, floor, ranking, cutoff=cutoff,
                                    rank_floor=rank_floor)
        # the error xi^T xi - y^T y cancels: it is as exact as the patterns' squared scale
        # allows, not relative to itself (a winner 1.5e-7 off its patterns of scale 1 came
        # out 2.2e-15 apart on an AVX-512 host)
        assert error == pytest.approx(error_ref, rel=RTOL, abs=1e-12 * pattern_scale(P))
        for got, want in zip(compiled, expected, strict=True):
            assert_close(got, want)
    return compiled


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    m=st.integers(1, 12),
    d=st.integers(2, 7),
    q=st.integers(1, 3),
    ranking=st.sampled_from(reference.RANKINGS),
    chunks=st.lists(st.integers(1, 150), min_size=1, max_size=4),
)
@example(seed=82974121, m=10, d=3, q=2, ranking="potential", chunks=[68, 150, 150, 1])
def test_kernel_equals_reference_chunk_by_chunk(seed, m, d, q, ranking, chunks):
    q = min(q, d - 1)
    rng = np.random.default_rng(seed)
    P = anisotropic_patterns(rng, 80, d)
    state = reference.initial_units(P, m, q, rng)
    n_steps = sum(chunks)
    order = rng.integers(0, len(P), n_steps)
    eps_t, rho_t = schedules(n_steps)
    run_both(P, state, order, eps_t, rho_t, chunks, 1e-9, ranking)


@pytest.mark.parametrize("cutoff", [True, False])
@pytest.mark.parametrize("ranking", reference.RANKINGS)
@pytest.mark.parametrize("q", [1, 2, 3])
def test_kernel_equals_reference_over_a_full_schedule(ranking, q, cutoff):
    rng = np.random.default_rng(q)
    P = anisotropic_patterns(rng, 500, 6)
    state = reference.initial_units(P, 20, q, rng)
    order = rng.integers(0, len(P), 3000)
    eps_t, rho_t = schedules(3000)
    run_both(P, state, order, eps_t, rho_t, [1, 7, 92, 900, 2000], 1e-9, ranking, cutoff)


@pytest.mark.parametrize("cutoff", [True, False])
@pytest.mark.parametrize("ranking", reference.RANKINGS)
@pytest.mark.parametrize("shape", [(6, 2), (10, 7)])  # the fused loop, the generic one
def test_a_rank_floor_truncates_the_kernel_as_the_reference(shape, ranking, cutoff):
    d, q = shape
    rng = np.random.default_rng(d)
    P = anisotropic_patterns(rng, 500, d)
    state = reference.initial_units(P, 20, q, rng)
    order = rng.integers(0, len(P), 3000)
    eps_t, rho_t = schedules(3000)
    truncated = run_both(P, state, order, eps_t, rho_t, [1, 99, 2900], 1e-9, ranking, cutoff,
                         rank_floor=1e-3)
    whole = [a.copy() for a in state]
    driver.online_steps(P, order, eps_t, rho_t, *whole, 1e-9, ranking)
    # the floor leaves out updates the untruncated step makes (early, rho = 2: ranks 14-19)
    assert np.abs(truncated[0] - whole[0]).max() > 1e-6


def test_equal_distances_are_ranked_by_unit_index():
    rng = np.random.default_rng(3)
    P = anisotropic_patterns(rng, 50, 4)
    centers, W, lam, v_res = reference.initial_units(P, 5, 2, rng)
    for a in (centers, W, lam, v_res):
        a[1] = a[0]  # units 0 and 1 tie on every pattern of the first step
    order = rng.integers(0, len(P), 200)
    eps_t, rho_t = schedules(200)
    run_both(P, (centers, W, lam, v_res), order, eps_t, rho_t, [1, 199], 1e-9, "volume")


def test_vanishing_candidate_keeps_the_old_direction():
    """eps = 1 and a pattern on a centre: unit 0's RRLSA candidate w~ is exactly 0."""
    rng = np.random.default_rng(4)
    P = anisotropic_patterns(rng, 30, 5)
    state = reference.initial_units(P, 4, 2, rng)
    state[0][0] = P[0]
    W0 = state[1][0].copy()
    floor = 1e-6
    centers, W, lam, v_res = run_both(P, state, np.array([0]), np.array([1.0]),
                                      np.array([0.5]), [1], floor, "volume")
    assert_array_equal(lam[0], floor)
    assert_close(np.abs(np.sum(W[0] * W0, axis=0)), np.ones(2))
    assert_close(W[0].T @ W[0], np.eye(2))


def test_kernel_rejects_an_unknown_ranking():
    rng = np.random.default_rng(5)
    P = anisotropic_patterns(rng, 10, 3)
    state = reference.initial_units(P, 3, 1, rng)
    with pytest.raises(ValueError, match="ranking"):
        driver.online_steps(P, np.array([0]), np.array([0.1]), np.array([1.0]), *state,
                                   1e-9, "euclidean")


def test_importing_ngpca_compiles_nothing():
    code = (
        "import ngpca, ngpca.recall, ngpca._kernels.recall as k, ngpca._kernels.generic as o\n"
        "import ngpca._kernels.fused.driver as f, ngpca._kernels.fused._generated.d6q2 as g\n"
        "import ngpca._kernels.fused._generated.d12q2 as h, ngpca.sequence._tracking as t\n"
        "from numba.core.registry import CPUDispatcher\n"
        "jitted = [j for m in (k, o, f, g, h, t) for j in vars(m).values()\n"
        "          if isinstance(j, CPUDispatcher)]\n"
        "assert jitted and not any(f.signatures for f in jitted), jitted\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


# -- recall ---------------------------------------------------------------------------
def random_recall(rng, m: int, d: int, q: int, M: np.ndarray) -> ConstrainedRecall:
    """A ConstrainedRecall for random, moderately conditioned units."""
    centers = rng.standard_normal((m, d))
    W = np.linalg.qr(rng.standard_normal((m, d, q)))[0]
    lam = rng.uniform(0.5, 2.0, (m, q))
    sigma2 = rng.uniform(0.02, 0.4, m)
    return ConstrainedRecall(centers, W, lam, sigma2, M)


def random_constraint(rng, d: int, s: int, masked: bool):
    """A mask-type ``M`` (columns of the identity) or a random full-rank one, (d, s)."""
    if masked:
        known = np.ones(d, dtype=bool)
        known[rng.choice(d, s, replace=False)] = False
        return mask_constraint(known, np.zeros((1, d)))[0]
    return rng.standard_normal((d, s))


recall_cases = dict(
    seed=st.integers(0, 2**32 - 1),
    m=st.integers(1, 25),
    d=st.integers(2, 8),
    q=st.integers(1, 4),
    s=st.integers(1, 8),
    masked=st.booleans(),
)


@settings(max_examples=60, deadline=None)
@given(**recall_cases, n=st.integers(1, 150))
def test_compiled_batch_complete_equals_reference(seed, m, d, q, s, masked, n):
    rng = np.random.default_rng(seed)
    q, s = min(q, d - 1), min(s, d - 1 if masked else d)
    recall = random_recall(rng, m, d, q, random_constraint(rng, d, s, masked))
    p = 2.0 * rng.standard_normal((n, d))
    z, winner = recall.complete(p)
    z_ref, winner_ref = recall.complete_reference(p)
    assert_array_equal(winner, winner_ref)
    assert_close(z, z_ref)


@settings(max_examples=60, deadline=None)
@given(**recall_cases)
def test_compiled_complete_one_equals_reference(seed, m, d, q, s, masked):
    rng = np.random.default_rng(seed)
    q, s = min(q, d - 1), min(s, d - 1 if masked else d)
    recall = random_recall(rng, m, d, q, random_constraint(rng, d, s, masked))
    for p in 2.0 * rng.standard_normal((5, d)):
        z, winner = recall.complete_one(p)
        z_ref, winner_ref = recall.complete_reference(p[None, :])
        assert isinstance(winner, int)
        assert winner == winner_ref[0]
        assert_close(z, z_ref[0])


def test_compiled_complete_on_many_patterns_equals_reference():
    rng = np.random.default_rng(6)
    M = np.eye(6)[:, 3:]
    recall = random_recall(rng, 20, 6, 2, M)
    p = np.where(np.arange(6) < 3, rng.standard_normal((20_000, 6)), 0.0)
    z, winner = recall.complete(p)
    z_ref, winner_ref = recall.complete_reference(p)
    assert_array_equal(winner, winner_ref)
    assert_close(z, z_ref)
    assert_array_equal(z[:, :3], p[:, :3])


def test_complete_one_rejects_a_wrong_shape():
    recall = random_recall(np.random.default_rng(7), 3, 4, 1, np.eye(4)[:, 2:])
    with pytest.raises(ValueError, match="shape"):
        recall.complete_one(np.zeros(5))
    with pytest.raises(ValueError, match="shape"):
        recall.complete(np.zeros((2, 3)))
