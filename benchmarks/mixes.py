"""Several demonstrations in one model: how often a mix verifies, and after how many retries.

``python -m benchmarks.mixes [--seeds N ...]``: each mix of :data:`MIXES` is demonstrated
at 2 mm and 4 mm of hand noise, its shapes 6 cm across and 14-16 cm apart (closed shapes
shown for 4 laps, open ones once), and trained as the CLI and the studio train several
demonstrations (:func:`fit_verified`). A line per model: verified or not, the rungs of the
ladder it climbed, its units. Seeds 101-102 unless given (never used to choose a default).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from ngpca.datasets import OPEN_SHAPES, make_demonstration
from ngpca.sequence import SequenceSettings, fit_verified

#: Where each shape of a mix is centred, metres: side by side, the third above them.
PLACES = ((0.25, -0.08, 0.20), (0.25, 0.08, 0.20), (0.25, 0.0, 0.34))
MIXES = (("circle", "arc"), ("figure_eight", "arc"), ("circle", "figure_eight", "arc"),
         ("circle", "s_curve"), ("square", "arc"), ("circle", "figure_eight"))
NOISES = (0.002, 0.004)


def mix_demonstrations(mix, noise: float, seed: int, size: float = 0.06):
    """The demonstrations of ``mix`` (its samples and their times), each shape ``size`` across
    at its place (:data:`PLACES` for 6 cm shapes, their offsets from the first scaled with
    ``size``)."""
    demos, times = [], []
    for k, shape in enumerate(mix):
        center = np.add(PLACES[0], np.subtract(PLACES[k], PLACES[0]) * size / 0.06)
        shown_once = shape in OPEN_SHAPES
        t, X, _ = make_demonstration(shape, n_samples=300 if shown_once else 1000,
                                     laps=1.0 if shown_once else 4.0, size=size, noise=noise,
                                     seed=10 * seed + k, center=center)
        demos.append(X)
        times.append(t)
    return demos, times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[101, 102])
    parser.add_argument("--size", type=float, default=0.06)
    args = parser.parse_args()
    verified = total = 0
    for mix in MIXES:
        for noise in NOISES:
            for seed in args.seeds:
                demos, times = mix_demonstrations(mix, noise, seed, args.size)
                rungs: list[str] = []
                start = time.perf_counter()
                model, report = fit_verified(demos, SequenceSettings(), times=times,
                                             on_retry=lambda rung, _why, seen=rungs:
                                             seen.append(rung))
                ok = report.passed
                verified, total = verified + ok, total + 1
                print(f"{' + '.join(mix)}, {noise * 1e3:.0f} mm, seed {seed}: "
                      f"{'verified' if ok else 'NOT verified'} after {len(rungs)} retries, "
                      f"{model.n_units} units, {time.perf_counter() - start:.1f} s", flush=True)
    print(f"{verified}/{total} verified")


if __name__ == "__main__":
    main()
