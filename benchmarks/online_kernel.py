"""The generic and the fused online training loops, side by side in one process, per shape.

Run as ``python -m benchmarks.online_kernel`` from the repository root. For each shape with
a fused loop (``ngpca._kernels.fused.codegen.SHAPES``) or a generated distance pass
(``RANKED_SHAPES``) both loops train from the same fresh state with the schedule of
:func:`benchmarks.run.online_schedule` (eps 0.5 -> 0.001, rho 2.0 -> 0.01; for the learned
kinematics its own defaults), alternating generic and fused runs so that a busy machine
slows both alike; each rate is the best of five. The fused loop must end in the generic
loop's state bit for bit. The patterns: the 999 square pairs (d = 6), windows of 4 points of
the same square (d = 12, 30 units as :func:`ngpca.sequence.fit_sequence` trains on the
app's square) and the arm's configurations with their positions (d = 10, q = 7, 160 units,
:mod:`app.arm.learned_kinematics`).
"""

from __future__ import annotations

import time

import numpy as np

from app.arm.kinematics import Arm
from app.arm.learned_kinematics import KINEMATICS_DEFAULTS, training_patterns
from ngpca._kernels import generic, reference
from ngpca._kernels.fused import codegen, driver
from ngpca._kernels.reference import RANKINGS
from ngpca.datasets import make_demonstration
from ngpca.sequence import windows

from .run import online_schedule, square_pairs


def square_windows(n_windows: int, window: int = 4) -> np.ndarray:
    """Windows of ``window`` points of the noisy square of :func:`square_pairs`."""
    n_samples = n_windows + window - 1
    _, X, _ = make_demonstration("square", n_samples=n_samples, laps=4.0 * n_samples / 1000,
                                 seed=0)
    return windows(X, window)


def rates(P: np.ndarray, m: int, q: int, n_steps: int, rho=None, rank_floor: float = 0.0,
          repeats: int = 5):
    """Patterns per second of the generic and the fused loop; and whether they agree.
    ``rho`` (start, end) replaces the schedule's."""
    order, eps_t, rho_t, floor, start = online_schedule(P, m, q, n_steps)
    if rho is not None:
        rho_t = reference.Schedule(*rho, n_steps)(np.arange(n_steps))
    fused = driver.fused_loop(P.shape[1], q)
    loop = (fused._ranked_steps if (P.shape[1], q) in codegen.RANKED_SHAPES
            else fused._online_steps)
    loops = (generic._online_steps, loop)
    best, states = [np.inf, np.inf], [None, None]
    for repeat in range(repeats + 1):  # the first round compiles (or loads the cache)
        for which, steps in enumerate(loops):
            state = [a.copy() for a in start]
            begin = time.perf_counter()
            steps(P, order, eps_t, rho_t, *state, floor, RANKINGS.index("volume"), True,
                  rank_floor)
            if repeat:
                best[which] = min(best[which], time.perf_counter() - begin)
            states[which] = state
    same = all(np.array_equal(a, b) for a, b in zip(*states, strict=True))
    return n_steps / best[0], n_steps / best[1], same


def main() -> None:
    pairs, windows_4 = square_pairs(999), square_windows(997)
    kinematics = {"rho": KINEMATICS_DEFAULTS["rho"],
                  "rank_floor": KINEMATICS_DEFAULTS["rank_floor"]}
    cases = (  # (patterns, q, units, steps, schedule)
        (pairs, 2, 20, 200_000, {}), (pairs, 2, 160, 50_000, {}),
        (windows_4, 2, 30, 20_000, {}), (windows_4, 2, 30, 200_000, {}),
        (training_patterns(Arm.load())[0], 7, 160, 300_000, kinematics),
    )
    print("| d | q | m | steps | generic, patterns/s | fused, patterns/s | fused / generic "
          "| bit for bit |")
    print("| ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |")
    for P, q, m, n_steps, schedule in cases:
        generic, fused, same = rates(P, m, q, n_steps, **schedule)
        print(f"| {P.shape[1]} | {q} | {m} | {n_steps:,} | {generic:,.0f} | {fused:,.0f} "
              f"| {fused / generic:.2f} | {same} |", flush=True)


if __name__ == "__main__":
    main()
