"""Leave-one-out verification of a skill: a correct skill verifies, a broken one does not,
and the report stays short."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ngpca.sequence.skill import fit_prepared, prepared_demonstrations
from ngpca.sequence.skill_verify import fit_verified_skill, verify_prepared, verify_skill
from tests.helpers.skills import (
    GOAL,
    WRONG,
    demonstrations,
    faster,
    jump_between,
    planted_fit,
    planted_wave,
)


def test_a_planted_skill_verifies_in_a_short_report():
    demos, times = demonstrations(k=6, seed=5)
    skill, report = fit_verified_skill(demos, times)
    assert report.passed, "\n".join(report.lines())
    assert report.summary().startswith("Verified")
    assert len(report.lines()) <= 15
    assert len(report.lines(verbose=True)) > len(report.lines())
    assert np.allclose(skill.goal, GOAL, atol=1e-6)


@pytest.mark.slow
def test_noisy_planted_skills_verify():
    """At 1 mm of hand noise, 5 demonstrations each (seeds 0-5)."""
    for seed in range(6):
        demos, times = demonstrations(k=5, seed=seed, noise=0.001)
        report = verify_skill(demos, times)
        assert report.passed, f"seed {seed}: " + "\n".join(report.lines())


def test_far_too_few_units_do_not_verify():
    """One unit is one affine map: it cannot follow a motion that bends one way and then the
    other, which the default units learn. (An affine map's spiral does follow a plain arc:
    on an AVX2 host one unit verified the planted arc within its demonstrations' spread.)"""
    for seed in (0, 3):
        demos, times = demonstrations(k=5, seed=seed, curve=planted_wave)
        report = verify_skill(demos, times, n_units=1)
        assert not report.passed, f"seed {seed}"
        assert report.summary().startswith("Not verified")
    assert verify_skill(demos, times).passed


def test_different_motions_to_one_goal_forced_into_a_skill_do_not_verify():
    """Three different routes to one goal (over, straight, under), each shown once: left
    out, none is reproduced from its start by the other two, and the report says the others
    show another motion. (Twice how far the others lie let a run 48 mm from its route pass,
    on an AVX2 EPYC host; the bound is capped at the skill's own branch measure.)"""
    s = np.linspace(0, 1, 300)
    law = 10 * s**3 - 15 * s**4 + 6 * s**5
    demos = [GOAL + np.c_[-0.1 * (1 - law), bow * np.sin(np.pi * law)]
             for bow in (0.05, 0.0, -0.05)]
    times = [s * 2.0] * 3
    report = verify_skill(demos, times)
    assert not report.passed
    assert "another motion" in report.summary()


def test_verification_needs_three_demonstrations():
    demos, times = demonstrations(k=2)
    with pytest.raises(ValueError, match="at least 3"):
        verify_skill(demos, times)


@pytest.fixture(scope="module")
def planted():
    """The planted skill's demonstrations, prepared once, its full skill, and the skills
    trained with each one left out (shared by the planted faults)."""
    demos, times = demonstrations(k=5, seed=5)
    prepared = prepared_demonstrations(demos, times)
    return prepared, fit_prepared(*prepared), {}


def test_the_planted_fit_itself_verifies(planted):
    """The control for the faults below: the same skills, reproductions untouched."""
    prepared, full, trained = planted
    report = verify_prepared(prepared, skill=full, fit=planted_fit(None, trained))
    assert report.passed, "\n".join(report.lines(verbose=True))


@pytest.mark.parametrize("wrong, problem", [
    ("wrong_way_round", "strays"), ("another_motion", "strays"),
    ("stops_halfway", "from the goal"), ("jumps", "jumps"),
    ("three_times_as_fast", "takes"), ("backwards", "from the goal")])
def test_a_planted_wrong_reproduction_does_not_verify_and_says_why(planted, wrong, problem):
    prepared, full, trained = planted
    report = verify_prepared(prepared, skill=full, fit=planted_fit(WRONG[wrong], trained))
    assert not report.passed
    assert all(not c.passed for c in report.cases)  # every held-out start shows the fault
    assert problem in report.summary(), report.summary()
    assert len(report.lines()) <= 15


@pytest.mark.slow
@settings(max_examples=5, deadline=None)
@given(start=st.floats(0.05, 0.75), span=st.floats(0.1, 0.2))
def test_any_jump_along_the_motion_does_not_verify(planted, start, span):
    """A teleport over a tenth to a fifth of the way, anywhere along it (the planted motion
    is 12 cm long, its spacing about 1.2 mm: such a step is 10-20 spacings)."""
    prepared, full, trained = planted
    fault = jump_between(start, start + span)
    report = verify_prepared(prepared, skill=full, fit=planted_fit(fault, trained))
    assert not report.passed and "jumps" in report.summary()


@pytest.mark.slow
@settings(max_examples=5, deadline=None)
@given(factor=st.one_of(st.floats(2.5, 6.0), st.floats(1 / 6.0, 1 / 3.0)))
def test_a_run_much_faster_or_slower_than_shown_does_not_verify(planted, factor):
    """The demonstrations' durations vary by 10 % and the arrival may lie within half the
    shortest and twice the longest: 2.5-6 times as fast, or 3-6 times as slow, is out (the
    planted run arrives within 1 mm of the goal after about 0.8 of a demonstration's
    duration, so a little more slowness than speed is needed)."""
    prepared, full, trained = planted
    report = verify_prepared(prepared, skill=full, fit=planted_fit(faster(factor), trained))
    assert not report.passed and "takes" in report.summary()
