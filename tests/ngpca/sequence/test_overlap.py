"""Demonstrations that run together the same way (ngpca.sequence.overlap), on planted paths."""

import numpy as np
import pytest

from ngpca.sequence.overlap import shared_stretches

SPACING = 0.003


def circle(radius=0.05, centre=(0.0, 0.0, 0.0), laps=2.0, reverse=False, phase=0.0):
    """A circle in the x-y plane sampled at SPACING, ``laps`` times round."""
    n = int(round(laps * 2 * np.pi * radius / SPACING))
    angle = phase + np.arange(n) * SPACING / radius * (-1 if reverse else 1)
    return np.c_[radius * np.cos(angle), radius * np.sin(angle), np.zeros(n)] + centre


def line(start, stop):
    """A straight open path from ``start`` to ``stop`` sampled at SPACING."""
    start, stop = np.asarray(start, float), np.asarray(stop, float)
    n = int(np.linalg.norm(stop - start) / SPACING) + 1
    return start + np.linspace(0, 1, n)[:, None] * (stop - start)


def test_a_circle_shown_twice_a_millimetre_apart_runs_together_all_round():
    found = shared_stretches([circle(), circle(centre=(0.001, 0.0, 0.0), phase=1.0)], SPACING)
    assert len(found) == 1
    stretch = found[0]
    assert (stretch.first, stretch.second) == (0, 1)
    assert stretch.fraction > 0.95
    assert stretch.length > 0.9 * 2 * np.pi * 0.05


@pytest.mark.parametrize("other", [
    circle(reverse=True),  # the same place, the other way round: the memory tells them apart
    circle(centre=(0.13, 0.0, 0.0)),  # side by side, 3 cm apart
    line((0.0, -0.08, 0.0), (0.0, 0.08, 0.0)),  # crossing at right angles: a short meeting
])
def test_paths_the_memory_tells_apart_are_not_reported(other):
    assert shared_stretches([circle(), other], SPACING) == []


def test_a_circle_touching_a_line_tangentially_shares_the_stretch_round_the_touch():
    # within 1.5 spacings of the tangent for 2 sqrt(2 r 1.5 s) = 2 x 21 mm, the same way
    tangent = line((0.08, 0.05, 0.0), (-0.08, 0.05, 0.0))  # the circle's heading at the top
    found = shared_stretches([circle(), tangent], SPACING)
    assert len(found) == 1
    assert 0.03 < found[0].length < 0.06
    assert np.linalg.norm(found[0].where - [0.0, 0.05, 0.0]) < 0.005
    assert "Move one of them apart" in found[0].describe(["circle", "line"])
    assert found[0].describe(["circle", "line"]).startswith("circle and line run together")


def test_a_longer_memory_tolerates_a_longer_shared_stretch():
    tangent = line((0.08, 0.05, 0.0), (-0.08, 0.05, 0.0))
    assert shared_stretches([circle(), tangent], SPACING, window=10) == []


def test_every_pair_is_checked():
    paths = [circle(), circle(centre=(0.2, 0.0, 0.0)), circle(centre=(0.0005, 0.0, 0.0))]
    assert [(s.first, s.second) for s in shared_stretches(paths, SPACING)] == [(0, 2)]


def test_a_spacing_that_is_not_positive_is_refused():
    with pytest.raises(ValueError, match="spacing"):
        shared_stretches([circle(), circle()], 0.0)
