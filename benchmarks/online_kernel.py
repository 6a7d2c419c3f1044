"""The generic and the fused (d = 6, q = 2) online training loop, side by side in one process.

Run as ``python -m benchmarks.online_kernel`` from the repository root. Both loops train
from the same fresh state on the 999 square pairs with the schedule of
:func:`benchmarks.run.online_rate` (eps 0.5 -> 0.001, rho 2.0 -> 0.01), alternating
generic and fused runs so that a busy machine slows both alike; each rate is the best of
five. The fused loop must end in the generic loop's state bit for bit.
"""

from __future__ import annotations

import time

import numpy as np

from ngpca import _online_fused, _online_kernel, online
from ngpca.online import RANKINGS

from .run import Q, square_pairs

CASES = ((20, 200_000), (160, 50_000))  # (units, steps)


def rates(P: np.ndarray, m: int, n_steps: int, repeats: int = 5):
    """Patterns per second of the generic and the fused loop; and whether they agree."""
    rng = np.random.default_rng(0)
    order = rng.integers(0, len(P), n_steps)
    t = np.arange(n_steps)
    eps_t = online.Schedule(0.5, 0.001, n_steps)(t)
    rho_t = online.Schedule(2.0, 0.01, n_steps)(t)
    floor = 1e-9 * float(P.var(axis=0).mean())
    start = online.initial_units(P, m, Q, np.random.default_rng(1))
    loops = (_online_kernel._online_steps, _online_fused._online_steps)
    best, states = [np.inf, np.inf], [None, None]
    for repeat in range(repeats + 1):  # the first round compiles (or loads the cache)
        for which, steps in enumerate(loops):
            state = [a.copy() for a in start]
            begin = time.perf_counter()
            steps(P, order, eps_t, rho_t, *state, floor, RANKINGS.index("volume"), True)
            if repeat:
                best[which] = min(best[which], time.perf_counter() - begin)
            states[which] = state
    same = all(np.array_equal(a, b) for a, b in zip(*states, strict=True))
    return n_steps / best[0], n_steps / best[1], same


def main() -> None:
    P = square_pairs(999)
    print("| m | generic, patterns/s | fused, patterns/s | fused / generic | bit for bit |")
    print("| ---: | ---: | ---: | ---: | --- |")
    for m, n_steps in CASES:
        generic, fused, same = rates(P, m, n_steps)
        print(f"| {m} | {generic:,.0f} | {fused:,.0f} | {fused / generic:.2f} | {same} |")


if __name__ == "__main__":
    main()
