"""The fused reproduction step (one compiled pass for both completions of the memory test)
against Reproducer.predict_reference (two recalls, the test in Python), the compiled
rollout loop against the Python loop of predict and observe, and the cached public recalls
against the uncached ones."""

from __future__ import annotations

from dataclasses import fields

import numpy as np
import pytest
from numpy.testing import assert_array_equal
from scipy.stats import chi2

from ngpca import NGPCA
from ngpca.datasets import make_demonstration
from ngpca.recall import ConstrainedRecall, mask_constraint
from ngpca.sequence import (
    Reproducer,
    Rollout,
    SequenceSettings,
    fit_sequence,
    identity_plant,
    rollout,
)
from tests.helpers.models import random_model


@pytest.fixture(scope="module")
def models():
    _, X, _ = make_demonstration("figure_eight", seed=3)
    return {window: fit_sequence(X, SequenceSettings(window=window), n_iter=4000)
            for window in (2, 3, 4)}, X


@pytest.mark.parametrize("window", [2, 3, 4])
@pytest.mark.parametrize("reverse", [False, True])
@pytest.mark.parametrize("start", [0.0, 0.05, 2.0])
def test_fused_step_equals_the_two_recall_reference(models, window, reverse, start):
    fitted, X = models
    model = fitted[window]
    rng = np.random.default_rng(window)
    x0 = X[10] + start * np.array([1.0, -0.5, 0.3])
    fused, reference = Reproducer(model, x0, reverse), Reproducer(model, x0, reverse)
    gate_used = set()
    for _ in range(150):
        z, winner = fused.predict()
        z_ref, winner_ref = reference.predict_reference()
        assert_array_equal(z, z_ref)
        assert winner == winner_ref
        assert_array_equal(fused._p, reference._p)
        x = identity_plant(z, 0.1, rng)
        fused.observe(x)
        reference.observe(x)
        if window > 2:
            gate_used.add(_memory_failed(reference))
    if window > 2 and start == 2.0:
        assert gate_used == {True, False}  # both branches of the memory test were taken


@pytest.mark.parametrize("reverse", [False, True])
def test_a_point_beyond_the_support_is_completed_from_its_contour(models, reverse):
    """Far from the path (5 m), the step is the winner's Gaussian conditional mean (eq. 10,
    closed form) at the point pulled straight towards the unit's centre onto the chi-square
    99.9 % contour of the known coordinates (scipy's quantile); with ``support=None`` it is
    the conditional mean at the point itself (eq. 15)."""
    fitted, X = models
    model = fitted[2]
    x0 = X[10] + 5.0 * np.array([1.0, -0.5, 0.3])
    target, winner = Reproducer(model, x0, reverse).predict()
    paper, paper_winner = Reproducer(model, x0, reverse, support=None).predict()
    assert winner == paper_winner
    c, W, lam, sigma2 = (a[winner] for a in model.estimator.recall_parameters())
    C = (W * lam) @ W.T + sigma2 * (np.eye(6) - W @ W.T)
    known, free = (slice(3, 6), slice(0, 3)) if reverse else (slice(0, 3), slice(3, 6))
    gain = C[free, known] @ np.linalg.inv(C[known, known])
    deviation = x0 - c[known]
    m2 = deviation @ np.linalg.solve(C[known, known], deviation)
    limit = chi2.ppf(0.999, 3)
    assert m2 > 100 * limit
    pulled = np.sqrt(limit / m2) * deviation
    np.testing.assert_allclose(target, c[free] + gain @ pulled, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(paper, c[free] + gain @ deviation, rtol=1e-7, atol=1e-9)


def test_a_point_inside_the_support_is_completed_as_the_paper_does(models):
    """On the path every step is eq. 15's, bit for bit."""
    fitted, X = models
    for window, model in fitted.items():
        pulled, paper = Reproducer(model, X[10]), Reproducer(model, X[10], support=None)
        for _ in range(100):
            z, winner = pulled.predict()
            z_paper, winner_paper = paper.predict()
            assert_array_equal(z, z_paper)
            assert winner == winner_paper, window
            pulled.observe(z)
            paper.observe(z)


@pytest.mark.parametrize("support", [0.0, 1.0, -0.5, "high", np.nan, True])
def test_a_support_that_is_not_a_probability_is_refused(models, support):
    with pytest.raises(ValueError, match="support must be a probability"):
        Reproducer(models[0][2], models[1][0], support=support)


def _memory_failed(reproducer: Reproducer) -> bool:
    """Whether the reference's memory test rejects the memory at the current state."""
    p = np.zeros_like(reproducer._p)
    memory = list(reproducer.recent)[::-1] if reproducer.reverse else list(reproducer.recent)
    p[reproducer._known_slice] = np.concatenate(memory)
    energy = reproducer._recall.complete_one_with_energy(p)[2]
    current = np.zeros_like(p)
    current[reproducer._current_slice] = p[reproducer._current_slice]
    energy_current = reproducer._recall_current.complete_one_with_energy(current)[2]
    return not energy - energy_current <= reproducer.memory_threshold


def test_fused_step_rejects_a_non_finite_observation(models):
    model = models[0][4]
    reproducer = Reproducer(model, models[1][0])
    reproducer.observe([np.nan, 0.0, 0.0])
    with pytest.raises(ValueError, match="finite"):
        reproducer.predict()


def step_by_step(target, noise, rng):
    """:func:`identity_plant`, but not it: :func:`rollout` keeps its Python loop of
    ``predict``, the plant and ``observe`` (the reference of the compiled loop)."""
    return identity_plant(target, noise, rng)


@pytest.mark.parametrize("window", [2, 3, 4])
@pytest.mark.parametrize("reverse", [False, True])
@pytest.mark.parametrize(("noise", "offset"), [(0.0, None), (0.1, [0.02, -0.01, 0.03])])
@pytest.mark.parametrize("timed", ["paced", "per unit", "untimed"])
def test_compiled_rollout_equals_the_step_by_step_loop(models, window, reverse, noise, offset,
                                                       timed):
    """Every field, bit for bit: the eq. 18 noise drawn up front is the loop's draws, and
    the step durations (paced, one per unit, or the sample period, untimed) are the
    winners'."""
    fitted, X = models
    model = fitted[window]
    if timed != "paced":
        model = model.with_metadata(step_paces=[], reverse_step_paces=[])
        if timed == "untimed":
            model = model.with_metadata(step_durations=[], reverse_step_durations=[])
    x0 = X[10] + 2.0 * np.array([1.0, -0.5, 0.3])  # far off: both branches of the memory test
    fast = rollout(model, x0, 300, reverse, noise=noise, rng=7, offset=offset)
    loop = rollout(model, x0, 300, reverse, plant=step_by_step, noise=noise, rng=7,
                   offset=offset)
    for field in fields(Rollout):
        assert_array_equal(getattr(fast, field.name), getattr(loop, field.name))
        assert getattr(fast, field.name).dtype == getattr(loop, field.name).dtype


@pytest.mark.parametrize("window", [2, 4])
def test_a_compiled_run_leaves_the_reproducer_as_its_steps_do(models, window):
    fitted, X = models
    model = fitted[window]
    run, stepped = Reproducer(model, X[3], offset=[0.1, 0.0, 0.0]), Reproducer(
        model, X[3], offset=[0.1, 0.0, 0.0])
    targets, positions, winners = run.run(25)
    for target, position, winner in zip(targets, positions, winners, strict=True):
        z, w = stepped.predict()
        assert_array_equal(z, target)
        assert w == winner
        assert_array_equal(position, target)
        stepped.observe(position)
    assert_array_equal(run._p, stepped._p)
    assert_array_equal(np.array(run.recent), np.array(stepped.recent))
    assert_array_equal(run.predict()[0], stepped.predict()[0])


@pytest.mark.parametrize("window", [2, 4])
def test_a_compiled_run_rejects_bad_factors_and_a_non_finite_observation(models, window):
    reproducer = Reproducer(models[0][window], models[1][0])
    with pytest.raises(ValueError, match=r"factors must have shape \(5, 3\)"):
        reproducer.run(5, np.ones((4, 3)))
    reproducer.observe([np.nan, 0.0, 0.0])
    with pytest.raises(ValueError, match="finite"):
        reproducer.run(5)


def test_cached_public_recalls_equal_fresh_recalls():
    rng = np.random.default_rng(4)
    model = random_model(7, 6, 2, rng)
    known = np.array([True, False, True, True, False, True])
    M, _ = mask_constraint(known, np.zeros((1, 6)))
    fresh = ConstrainedRecall(*model.recall_parameters(), M)
    for x in rng.normal(size=(20, 6)):
        for _ in range(2):  # the second call is served from the cache
            z, winner = model.complete_masked(x, known)
            z_fresh, winner_fresh = fresh.complete_reference(np.where(known, x, 0.0)[None])
            assert winner == winner_fresh[0]
            np.testing.assert_allclose(z, z_fresh[0], rtol=1e-12, atol=1e-12)
            assert_array_equal(z[known], x[known])
            z2, winner2 = model.complete(np.where(known, x, 0.0), M)
            assert_array_equal(z2, z)
            assert winner2 == winner


def test_a_mask_or_constraint_changed_in_place_is_a_new_recall():
    # the fast path serves the last mask or M again only if its contents are the same
    rng = np.random.default_rng(8)
    model = random_model(6, 6, 2, rng)
    x = rng.normal(size=6)
    known = np.array([True, True, True, False, False, False])
    model.complete_masked(x, known)
    known[:] = [False, False, False, True, True, True]  # the same array, other contents
    z, winner = model.complete_masked(x, known)
    z_fresh, winner_fresh = random_model(6, 6, 2, np.random.default_rng(8)).complete_masked(
        x, known.copy())
    assert_array_equal(z, z_fresh)
    assert winner == winner_fresh
    M = np.eye(6)[:, 3:]
    model.complete(x, M)
    M[:] = np.eye(6)[:, :3]
    assert_array_equal(model.complete(x, M)[0], model.recall(np.eye(6)[:, :3]).complete_one(x)[0])
    assert_array_equal(model.complete(x, M)[0][3:], x[3:])


def test_recall_cache_stays_bounded():
    rng = np.random.default_rng(5)
    model = random_model(3, 5, 1, rng)
    for k in range(40):
        model.complete(rng.normal(size=5), rng.normal(size=(5, 2)))
        known = np.array([(k >> b) & 1 == 1 for b in range(5)])
        if known.any() and not known.all():
            model.complete_masked(rng.normal(size=5), known)
    assert len(model._recall_cache) <= 8 and len(model._mask_cache) <= 8


@pytest.mark.parametrize("d", [200])
def test_first_recall_at_high_dimension_is_the_gaussian_conditional(d):
    """The matrices of eq. 10-11 at d = 200 (explicit products, no d^4 einsum): one unit's
    completion is the conditional mean of its Gaussian."""
    rng = np.random.default_rng(6)
    model = random_model(1, d, 3, rng)
    known = np.zeros(d, dtype=bool)
    known[rng.choice(d, d // 2, replace=False)] = True
    x = rng.normal(size=d)
    z, _ = model.complete_masked(x, known)
    c, W, lam, sigma2 = (a[0] for a in model.recall_parameters())
    C = (W * lam) @ W.T + sigma2[()] * (np.eye(d) - W @ W.T)
    i, o = known, ~known
    expected = c[o] + C[np.ix_(o, i)] @ np.linalg.solve(C[np.ix_(i, i)], x[i] - c[i])
    np.testing.assert_allclose(z[o], expected, rtol=1e-8, atol=1e-10)
    assert_array_equal(z[i], x[i])


def test_single_and_batch_public_completion_agree():
    rng = np.random.default_rng(8)
    model = NGPCA(n_units=5, n_components=1, n_iter=2000).fit(rng.normal(size=(300, 3)))
    M = np.eye(3)[:, 2:]
    P = np.c_[rng.normal(size=(30, 2)), np.zeros(30)]
    Z, winners = model.complete(P, M)
    for p, z, w in zip(P, Z, winners, strict=True):
        z1, w1 = model.complete(p, M)
        assert w1 == w
        np.testing.assert_allclose(z1, z, rtol=1e-12, atol=1e-15)
