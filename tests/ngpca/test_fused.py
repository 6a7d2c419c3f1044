"""The fused training loops (ngpca._kernels.fused.driver) against the generic kernel, every shape.

For each shape of ``ngpca._kernels.fused.codegen.SHAPES`` both loops run the same steps; the fused
loop must give the generic loop's state and error bit for bit, on every path of a step
(every unit updated, a gathered block of units, units one by one) and where RRLSA loses a
direction. The generated kernels must be what ``ngpca._kernels.fused.codegen`` generates.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_array_equal

from ngpca._kernels import generic as generic_loop
from ngpca._kernels import reference
from ngpca._kernels.fused import codegen, driver
from ngpca._kernels.reference import RANKINGS
from tests.helpers.patterns import anisotropic_patterns, schedules

SHAPES = codegen.SHAPES
RANKED = codegen.RANKED_SHAPES


def assert_same_steps(P, state, order, eps_t, rho_t, floor, ranking, cutoff=True,
                      rank_floor=0.0, loop="_online_steps"):
    """Run the generic and the fused ``loop`` on copies of ``state``; they must agree
    exactly."""
    generic = [a.copy() for a in state]
    fused = [a.copy() for a in state]
    args = (P, order, eps_t, rho_t)
    code = RANKINGS.index(ranking)
    error = generic_loop._online_steps(*args, *generic, floor, code, cutoff, rank_floor)
    fused_steps = getattr(driver.fused_loop(*state[1].shape[1:]), loop)
    error_fused = fused_steps(*args, *fused, floor, code, cutoff, rank_floor)
    assert error_fused == error
    for got, want in zip(fused, generic, strict=True):
        assert_array_equal(got, want)


@pytest.mark.parametrize(("shape", "updates"), [(s, True) for s in SHAPES]
                         + [(s, False) for s in RANKED])
def test_generated_kernels_are_up_to_date(shape, updates):
    assert (codegen.module_path(*shape).read_text()
            == codegen.module_source(*shape, updates=updates))


def test_every_generated_module_is_a_shape():
    generated = sorted(codegen.module_path(6, 2).parent.glob("d*q*.py"))
    assert generated == sorted(codegen.module_path(*shape) for shape in SHAPES + RANKED)


def test_the_entry_point_runs_the_distance_pass_of_a_ranked_shape(monkeypatch):
    called = []
    monkeypatch.setattr(generic_loop, "_online_steps", lambda *a: called.append(a) or 0.0)
    rng = np.random.default_rng(0)
    for (d, q), generic in ((RANKED[0], False), ((RANKED[0][0], RANKED[0][1] - 1), True)):
        P = anisotropic_patterns(rng, 30, d)
        state = reference.initial_units(P, 5, q, rng)
        driver.online_steps(P, np.array([0]), np.array([0.1]), np.array([1.0]),
                                   *state, 1e-9, "volume")
        assert len(called) == generic


@pytest.mark.parametrize("shape", SHAPES)
def test_the_entry_point_runs_the_fused_loop(shape, monkeypatch):
    """``online_steps`` takes the fused loop for a generated shape, the generic one else."""
    called = []
    monkeypatch.setattr(generic_loop, "_online_steps", lambda *a: called.append(a) or 0.0)
    rng = np.random.default_rng(0)
    d, q = shape
    for shape_run, fused in (((d, q), True), ((d + 1, q), False)):
        P = anisotropic_patterns(rng, 30, shape_run[0])
        state = reference.initial_units(P, 5, shape_run[1], rng)
        driver.online_steps(P, np.array([0]), np.array([0.1]), np.array([1.0]),
                            *state, 1e-9, "volume")
        assert len(called) == (0 if fused else 1)


def test_a_shape_without_generated_kernels_is_logged_once_by_name(monkeypatch, caplog):
    monkeypatch.setattr(generic_loop, "_online_steps", lambda *a: 0.0)
    monkeypatch.setattr(driver, "_GENERIC_SHAPES", set())
    rng = np.random.default_rng(0)
    caplog.set_level("INFO", logger=driver.__name__)
    for d, q in ((18, 2), (18, 2), (6, 2), (5, 1), (18, 2)):
        P = anisotropic_patterns(rng, 30, d)
        state = reference.initial_units(P, 5, q, rng)
        driver.online_steps(P, np.array([0]), np.array([0.1]), np.array([1.0]), *state, 1e-9,
                            "volume")
    messages = [record.getMessage() for record in caplog.records]
    assert [m.split(" (")[0] for m in messages] == ["no generated kernels for d = 18, q = 2",
                                                    "no generated kernels for d = 5, q = 1"]


@pytest.mark.parametrize("m", [1, 3, 20, 37])
@pytest.mark.parametrize("ranking", RANKINGS)
@pytest.mark.parametrize(("cutoff", "rank_floor"), [(True, 0.0), (False, 0.0), (True, 1e-6)])
@pytest.mark.parametrize("shape", SHAPES)
def test_fused_equals_generic_over_a_full_schedule(shape, m, ranking, cutoff, rank_floor):
    d, q = shape
    rng = np.random.default_rng(m)
    P = anisotropic_patterns(rng, 300, d)
    state = reference.initial_units(P, m, q, rng)
    order = rng.integers(0, len(P), 3000)
    eps_t, rho_t = schedules(3000)
    assert_same_steps(P, state, order, eps_t, rho_t, 1e-9, ranking, cutoff, rank_floor)


@pytest.mark.parametrize("m", [1, 5, 40, 160])
@pytest.mark.parametrize("ranking", RANKINGS)
@pytest.mark.parametrize(("cutoff", "rank_floor"), [(True, 0.0), (False, 0.0), (True, 1e-4)])
@pytest.mark.parametrize("shape", RANKED)
def test_ranked_equals_generic_over_a_full_schedule(shape, m, ranking, cutoff, rank_floor):
    d, q = shape
    rng = np.random.default_rng(m)
    P = anisotropic_patterns(rng, 500, d)
    state = reference.initial_units(P, m, q, rng)
    order = rng.integers(0, len(P), 3000)
    eps_t, rho_t = schedules(3000, rho=(0.5, 0.01))
    assert_same_steps(P, state, order, eps_t, rho_t, 1e-9, ranking, cutoff, rank_floor,
                      loop="_ranked_steps")


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), m=st.integers(1, 45), n_steps=st.integers(1, 300),
       ranking=st.sampled_from(RANKINGS))
def test_ranked_equals_generic_on_random_runs(seed, m, n_steps, ranking):
    d, q = RANKED[0]
    rng = np.random.default_rng(seed)
    P = anisotropic_patterns(rng, 100, d)
    state = reference.initial_units(P, m, q, rng)
    order = rng.integers(0, len(P), n_steps)
    eps_t = rng.uniform(0.0, 0.6, n_steps)
    rho_t = np.exp(rng.uniform(np.log(0.01), np.log(20.0), n_steps))
    assert_same_steps(P, state, order, eps_t, rho_t, 1e-9, ranking, loop="_ranked_steps")


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), shape=st.sampled_from(SHAPES), m=st.integers(1, 45),
       n_steps=st.integers(1, 300), ranking=st.sampled_from(RANKINGS))
def test_fused_equals_generic_on_random_runs(seed, shape, m, n_steps, ranking):
    d, q = shape
    rng = np.random.default_rng(seed)
    P = anisotropic_patterns(rng, 100, d)
    state = reference.initial_units(P, m, q, rng)
    order = rng.integers(0, len(P), n_steps)
    eps_t = rng.uniform(0.0, 0.6, n_steps)
    rho_t = np.exp(rng.uniform(np.log(0.01), np.log(20.0), n_steps))
    assert_same_steps(P, state, order, eps_t, rho_t, 1e-9, ranking)


@pytest.mark.parametrize("rho", [0.01, 0.12, 0.2, 1.0, 100.0])
@pytest.mark.parametrize("shape", SHAPES)
def test_fused_redoes_a_unit_that_lost_a_direction(shape, rho):
    """eps = 1 and a pattern on unit 0's centre: its candidate w~ is exactly 0. The range
    ``rho`` sends the step down each path (one unit, a block, every unit)."""
    d, q = shape
    rng = np.random.default_rng(6)
    P = anisotropic_patterns(rng, 60, d)
    state = reference.initial_units(P, 20, q, rng)
    state[0][0] = P[0]
    assert_same_steps(P, state, np.array([0, 1, 0]), np.ones(3), np.full(3, rho), 1e-6,
                      "volume")
