"""A skill whose own runs from the demonstrations' starts do not all come home is trained
again with the next seed (``FITS``), and the fit with the fewest such runs is kept."""

import numpy as np
import pytest

from ngpca.model import NGPCA
from ngpca.sequence.skill import FITS, Skill, fit_skill
from tests.helpers.skills import demonstrations


def with_runs_astray(monkeypatch, astray_by_seed: dict) -> list:
    """Make each fit's count of runs astray depend on its training seed; returns the list
    of seeds fitted, in order."""
    fitted = []
    original = NGPCA.fit

    def fit(self, X, *args, **kwargs):
        fitted.append(self.seed)
        return original(self, X, *args, **kwargs)

    monkeypatch.setattr(NGPCA, "fit", fit)
    monkeypatch.setattr(Skill, "astray", lambda self: astray_by_seed[self.model.seed])
    return fitted


def test_a_fit_whose_runs_do_not_all_come_home_is_trained_again_with_the_next_seed(
        monkeypatch):
    fitted = with_runs_astray(monkeypatch, {5: 6, 6: 0, 7: 0})
    demos, times = demonstrations(k=4, seed=1)
    skill = fit_skill(demos, times, seed=5)
    assert fitted == [5, 6]
    assert skill.model.seed == 6


def test_the_fit_with_the_fewest_runs_astray_is_kept_after_fits_many(monkeypatch):
    astray = {seed: 3 for seed in range(FITS)}
    astray[1] = 1
    fitted = with_runs_astray(monkeypatch, astray)
    demos, times = demonstrations(k=4, seed=1)
    skill = fit_skill(demos, times)
    assert fitted == list(range(FITS))
    assert skill.model.seed == 1


def test_a_skill_whose_runs_all_come_home_is_trained_once(monkeypatch):
    fitted = with_runs_astray(monkeypatch, {2: 0})
    demos, times = demonstrations(k=4, seed=1)
    assert fit_skill(demos, times, seed=2).model.seed == 2
    assert fitted == [2]


def test_a_planted_skills_own_runs_all_come_home():
    demos, times = demonstrations(seed=3)
    assert fit_skill(demos, times).astray() == 0


@pytest.mark.slow
def test_lasas_wshape_fold_with_a_sink_at_seed_3_reaches_the_goal():
    """Trained at seed 3 on WShape without its 7th demonstration, the step had a sink in
    the last valley on an AVX-512 host: none of the six own runs came home, and the
    held-out run stopped 21 mm from the goal (on another host the sink may not occur; the
    run must reach the goal either way)."""
    from benchmarks.lasa_data import load

    motion = load("WShape")
    skill = fit_skill(motion.demos[:6], motion.times[:6], seed=3)
    assert skill.astray() == 0
    Y, _ = skill.reproduce(motion.demos[6][0])
    assert np.linalg.norm(Y[-1] - motion.goal) < 1e-3
