"""Several demonstrations in one model: how often a mix verifies, and after how many retries.

``python -m benchmarks.mixes [--seeds N ...]``: each mix of :data:`MIXES` is demonstrated
at 2 mm and 4 mm of hand noise, its shapes 6 cm across and 14-16 cm apart (closed shapes
shown for 4 laps, open ones once), and trained as the CLI and the studio train several
demonstrations (:func:`fit_verified`). A line per model: verified or not, the rungs of the
ladder it climbed, its units, and how many of its paths it reproduces the right way against
the planted, noiseless shapes, forward and reversed from each one's start (the judge of
``benchmarks/reproduction.py``: within 4 mm, in order, a full loop or to the end and at
rest). Seeds 101-102 unless given (never used to choose a default); ``--size`` sets the
shapes' size (the places' offsets scale with it).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from benchmarks.reproduction import TOLERANCE, planted_track
from ngpca.datasets import OPEN_SHAPES, make_demonstration
from ngpca.sequence import SequenceSettings, fit_verified
from ngpca.sequence.verify import check_direction

#: Where each shape of a mix is centred, metres: side by side, the third above them.
PLACES = ((0.25, -0.08, 0.20), (0.25, 0.08, 0.20), (0.25, 0.0, 0.34))
MIXES = (("circle", "arc"), ("figure_eight", "arc"), ("circle", "figure_eight", "arc"),
         ("circle", "s_curve"), ("square", "arc"), ("circle", "figure_eight"))
NOISES = (0.002, 0.004)


def place(k: int, size: float) -> np.ndarray:
    """The centre of a mix's ``k``-th shape: :data:`PLACES` for 6 cm shapes, the offsets from
    the first scaled with ``size``."""
    return np.add(PLACES[0], np.subtract(PLACES[k], PLACES[0]) * size / 0.06)


def mix_demonstrations(mix, noise: float, seed: int, size: float = 0.06):
    """The demonstrations of ``mix`` (its samples and their times), each shape ``size`` across
    at its :func:`place`."""
    demos, times = [], []
    for k, shape in enumerate(mix):
        center = place(k, size)
        shown_once = shape in OPEN_SHAPES
        t, X, _ = make_demonstration(shape, n_samples=300 if shown_once else 1000,
                                     laps=1.0 if shown_once else 4.0, size=size, noise=noise,
                                     seed=10 * seed + k, center=center)
        demos.append(X)
        times.append(t)
    return demos, times


def right_ways(model, mix, size: float) -> int:
    """How many of the ``2 len(mix)`` reproductions, forward and reversed from each planted
    shape's start, follow that shape the right way (a closed one from its point farthest from
    any other branch)."""
    spacing = model.metadata.spacing
    right = 0
    for k, shape in enumerate(mix):
        _, track = planted_track(shape, spacing, size=size, center=place(k, size))
        right += sum(not check_direction(model, track, spacing, reverse, TOLERANCE).problem
                     for reverse in (False, True))
    return right


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[101, 102])
    parser.add_argument("--size", type=float, default=0.06)
    args = parser.parse_args()
    verified = total = right = directions = 0
    for mix in MIXES:
        for noise in NOISES:
            for seed in args.seeds:
                demos, times = mix_demonstrations(mix, noise, seed, args.size)
                rungs: list[str] = []
                start = time.perf_counter()
                model, report = fit_verified(demos, SequenceSettings(), times=times,
                                             on_retry=lambda rung, _why, seen=rungs:
                                             seen.append(rung))
                seconds = time.perf_counter() - start
                ok, ways = report.passed, right_ways(model, mix, args.size)
                verified, total = verified + ok, total + 1
                right, directions = right + ways, directions + 2 * len(mix)
                print(f"{' + '.join(mix)}, {noise * 1e3:.0f} mm, seed {seed}: "
                      f"{'verified' if ok else 'NOT verified'} after {len(rungs)} retries, "
                      f"{model.estimator.n_units} units, {seconds:.1f} s; right way "
                      f"{ways}/{2 * len(mix)}", flush=True)
    print(f"{verified}/{total} verified; {right}/{directions} paths the right way, forward "
          f"and reversed, against the planted shapes")


if __name__ == "__main__":
    main()
