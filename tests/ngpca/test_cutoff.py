"""The cut-off of the compiled online kernel (ngpca._kernels.generic) against the untruncated step.

A unit whose rank weight lies below its cut-off level is not updated. The untruncated step
leaves its centre and residual variance unchanged too (checked bit for bit) and only
re-normalises its eigenvectors, which moves each eigenvalue by up to about 3 ulps and, where two
eigenvalues are equal, may swap the pair; so eigenvalues are compared in ulps and
eigenvectors through the basis-independent ``W Lambda W^T``. The partial selection and the
per-unit update are checked against a stable argsort and the block update exactly.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_array_equal

from ngpca._kernels import generic, reference
from tests.helpers.patterns import anisotropic_patterns, schedules

ULPS = 4  # the untruncated re-normalisation moves an eigenvalue by up to about 3 ulps


def principal_covariances(W, lam):
    """``W_j diag(lambda_j) W_j^T`` of every unit, shape (m, d, d)."""
    return np.einsum("mdq,mq,meq->mde", W, lam, W, optimize=True)


def compare_steps(P, state, order, eps_t, rho_t, floor, ranking):
    """Step along the untruncated trajectory; from each state, one cut-off step must match
    one untruncated step. Returns how many steps skipped at least one unit."""
    state = [a.copy() for a in state]
    skipping = 0
    for k in range(len(order)):
        step = (P, order[k : k + 1], eps_t[k : k + 1], rho_t[k : k + 1])
        cut = [a.copy() for a in state]
        generic.online_steps(*step, *cut, floor, ranking, cutoff=True)
        before = [a.copy() for a in state]
        generic.online_steps(*step, *state, floor, ranking, cutoff=False)
        centers, W, lam, v_res = cut
        assert_array_equal(centers, state[0])
        assert_array_equal(v_res, state[3])
        assert np.all(np.abs(lam - state[2]) <= ULPS * np.spacing(state[2]))
        scale = np.spacing(state[2].max(axis=1))[:, None, None]
        difference = principal_covariances(W, lam) - principal_covariances(*state[1:3])
        assert np.all(np.abs(difference) <= 8 * ULPS * scale)
        untouched = np.all(before[1] == W, axis=(1, 2)) & np.all(lam == before[2], axis=1)
        skipping += bool(untouched.any())
    return skipping


@pytest.mark.parametrize("ranking", reference.RANKINGS)
def test_cutoff_step_equals_the_untruncated_step_over_a_schedule(ranking):
    rng = np.random.default_rng(11)
    P = anisotropic_patterns(rng, 400, 6)
    state = reference.initial_units(P, 40, 2, rng)
    order = rng.integers(0, len(P), 1500)
    eps_t, rho_t = schedules(1500)
    skipping = compare_steps(P, state, order, eps_t, rho_t, 1e-9, ranking)
    assert skipping > 500  # the cut-off was active for most of the schedule


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), m=st.integers(2, 60), d=st.integers(2, 8),
       q=st.integers(1, 4), ranking=st.sampled_from(reference.RANKINGS))
def test_cutoff_step_equals_the_untruncated_step(seed, m, d, q, ranking):
    q = min(q, d - 1)
    rng = np.random.default_rng(seed)
    P = anisotropic_patterns(rng, 100, d)
    state = reference.initial_units(P, m, q, rng)
    order = rng.integers(0, len(P), 200)
    eps_t, rho_t = schedules(200, rho=(float(rng.uniform(0.05, 3.0)), 0.01))
    compare_steps(P, state, order, eps_t, rho_t, 1e-9, ranking)


@settings(max_examples=200, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), m=st.integers(1, 300), ties=st.booleans(),
       fraction=st.floats(0.0, 1.0))
def test_select_gives_the_leading_ranks_of_a_stable_sort(seed, m, ties, fraction):
    """Every path of the selection: insertion, threshold and counting, merge sort (m > 256)."""
    rng = np.random.default_rng(seed)
    dist = rng.integers(0, 4, m).astype(float) if ties else rng.random(m)
    n = max(1, round(fraction * m))
    top, buffer = np.empty(m, np.int64), np.empty(m, np.int64)
    generic._select(dist, n, top, buffer, np.empty(2 * m))
    assert_array_equal(top[:n], np.argsort(dist, kind="stable")[:n])


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), m=st.integers(1, 12), d=st.integers(2, 8),
       q=st.integers(1, 4), vanishing=st.booleans())
def test_unit_update_equals_the_block_update_bit_for_bit(seed, m, d, q, vanishing):
    q = min(q, d - 1)
    rng = np.random.default_rng(seed)
    C = rng.standard_normal((d, m))
    Wt = np.ascontiguousarray(np.linalg.qr(rng.standard_normal((m, d, q)))[0].transpose(2, 1, 0))
    L = rng.uniform(0.1, 2.0, (q, m))
    v_res = rng.uniform(0.1, 1.0, m)
    xi = np.zeros((d, m)) if vanishing else rng.standard_normal((d, m))
    y = np.einsum("dm,ldm->lm", xi, Wt)
    residual = np.maximum((xi**2).sum(0) - (y**2).sum(0), 0.0)
    alpha = 1.0 if vanishing else rng.uniform(0.0, 1.0, m)
    alpha = np.broadcast_to(alpha, (m,)).copy()
    floor, v_floor = 1e-3, 1e-3 * (d - q)
    block = [a.copy() for a in (C, Wt, L, v_res)]
    scratch, W_new = np.empty((3 * d + 2, m)), np.empty((q, d, m))
    generic._update(*block, xi.copy(), y, residual, alpha, m, floor, v_floor, W_new,
                           scratch)
    block[1] = W_new  # the block update writes the new eigenvectors there
    units = [a.copy() for a in (C, Wt, L, v_res)]
    for j in range(m):
        generic._update_unit(j, *units, xi, y, residual, alpha[j], floor, v_floor,
                                    np.empty((q, d, m)), np.empty((3 * d + 2, m)))
    for got, want in zip(units, block, strict=True):
        assert_array_equal(got, want)
    cache_block, cache_units = np.empty((5 + q, m)), np.empty((5 + q, m))
    generic._refresh(*block, v_floor, cache_block, m)
    for j in range(m):
        generic._refresh_unit(j, *block, v_floor, cache_units)
    assert_array_equal(cache_units, cache_block)
