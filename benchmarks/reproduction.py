"""Reproduction quality: the paper's raw pairs against this project's defaults.

For noisy hand-like demonstrations (1000 samples, 2 mm noise, 10 cm shapes, several seeds)
each setting is trained and then asked to (a) go round the path from a point on it, forward
and reversed, and (b) come back from start points at DDR 2, 10, 100, 1000 (eq. 20) in
eight directions, reaching the planted path within E_th = 1 mm (eq. 19) and then following
it. Prints one row per setting and shape; run ``python benchmarks/reproduction.py``.
"""

from __future__ import annotations

import time

import numpy as np

from ngpca.datasets import SHAPES, make_demonstration, true_path
from ngpca.sequence import (
    SequenceSettings,
    coverage,
    distance_to_path,
    fit_sequence,
    rollout,
    start_at_ddr,
    steps_to_reach,
)

RATIOS = (2, 10, 100, 1000)
SEEDS = (11, 12, 13)
SETTINGS = {
    "paper: raw pairs, 20 units": (SequenceSettings.paper(), {"n_units": 20}),
    "pairs, preprocessed": (SequenceSettings(window=2), {}),
    "window 4, sigma floor 0.4": (SequenceSettings(sigma_floor=0.4), {}),
    "default: window 4, floor 0.6": (SequenceSettings(), {}),
    "window 4, sigma floor 0.9": (SequenceSettings(sigma_floor=0.9), {}),
}


def evaluate(model, path, directions) -> dict:
    """Coverage both ways, far-start failures and mean steps to reach per DDR."""
    result = {}
    for reverse in (False, True):
        positions = rollout(model, path[0], 600, reverse=reverse).positions[200:]
        result["reverse" if reverse else "forward"] = coverage(positions, path[::20], 0.005)
    failures, steps = 0, {r: [] for r in RATIOS}
    for ratio in RATIOS:
        for direction in directions:
            positions = rollout(model, start_at_ddr(path, ratio, direction), 300).positions
            n = steps_to_reach(positions, path)
            after = positions[n + 10 :] if n is not None else positions[:0]
            follows = len(after) > 100 and coverage(after, path[::20], 0.005) > 0.97 and (
                distance_to_path(after, path).max() < 0.004)
            failures += not follows
            if follows:
                steps[ratio].append(n)
    result["failures"] = failures
    result["steps"] = {r: np.mean(s) if s else np.nan for r, s in steps.items()}
    return result


def main() -> None:
    directions = np.random.default_rng(0).normal(size=(8, 3))
    start = time.perf_counter()
    print("| setting | shape | forward coverage | reverse coverage | far starts failed "
          "| steps at DDR " + " / ".join(map(str, RATIOS)) + " |")
    print("| --- | --- | ---: | ---: | ---: | ---: |")
    for name, (settings, params) in SETTINGS.items():
        for shape in SHAPES:
            path = true_path(shape)
            runs = []
            for seed in SEEDS:
                _, X, _ = make_demonstration(shape, seed=seed)
                runs.append(evaluate(fit_sequence(X, settings, seed=seed, **params), path,
                                     directions))
            forward = np.mean([r["forward"] for r in runs])
            reverse = np.mean([r["reverse"] for r in runs])
            failed = sum(r["failures"] for r in runs)
            total = len(SEEDS) * len(RATIOS) * len(directions)
            steps = " / ".join(f"{np.nanmean([r['steps'][k] for r in runs]):.0f}"
                               if any(np.isfinite(r['steps'][k]) for r in runs) else "-"
                               for k in RATIOS)
            print(f"| {name} | {shape} | {forward:.2f} | {reverse:.2f} | {failed}/{total} "
                  f"| {steps} |", flush=True)
    print(f"\n{len(SEEDS)} demonstrations per shape (seeds {SEEDS}), 8 start directions; "
          f"the paper's Table 2: 13 / 18 / 24 / 36. Whole run {time.perf_counter() - start:.0f} s.")


if __name__ == "__main__":
    main()
