"""Reproduction quality on held-out demonstrations of every class of motion.

``python -m benchmarks.reproduction [--quick] [--classes SHAPE ...] [--seeds N ...]``: for
each class (closed with corners, smooth closed, self-crossing at a wide and a sharp angle
and three times, a 3-D knot whose branches pass 1.5 cm apart in depth, out and back along
nearly one line, open paths, a speed varying 4x along the path) at 2 mm and 4 mm of hand
noise, on seeds 41-43 (never used to choose a default), the model is trained as the CLI and
the studio train it (:func:`fit_verified`) and then judged against the planted, noiseless path:

* right way: forward and reversed from the path's start (reversed from an open path's end),
  tracked along the path's arc length (:class:`~ngpca.sequence.verify.PathTrack`): within
  4 mm, at most 2 % of the steps backwards, a full loop, or to the end and stopped there;
* far starts at DDR 2, 10, 100, 1000 (eq. 20) in 8 directions: within E_th = 1 mm (eq. 19)
  in 200 steps, then following the path for 100 steps the right way within 4 mm (a start
  that comes to a crossing may follow either branch); on an open
  path a start may also run along it to its end and come to rest there (within 4 mm of the
  path, the right way), counted at the step it is within E_th of where it rests
  (:func:`rests_at_end`);
* on-path starts: from rest every spacing along the planted path, each way, the
  reproduction must move on 5 spacings the right way within 20 steps, within 4 mm
  (:func:`~ngpca.sequence.verify.on_path_stalls`, the verification's check, here against
  the planted path);
* timing: the correlation between the demonstrated and the reproduced speed at the same
  place (40 stretches of the path), and the reproduced over the demonstrated mean speed.

``--approach`` prints Table 2 (steps from far starts to within E_th of the planted path)
with the paper's completion everywhere and with the reproduction's support.
``--settings`` prints the older comparison of settings (the paper's raw pairs against the
defaults) on seeds 11-13.
"""

from __future__ import annotations

import argparse
import time
from itertools import product
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from benchmarks.markdown import markdown_copy
from ngpca.datasets import OPEN_SHAPES, SHAPES, make_demonstration, true_path
from ngpca.sequence import (
    SequenceSettings,
    coverage,
    distance_to_path,
    fit_sequence,
    fit_verified,
    rollout,
    start_at_ddr,
    steps_to_reach,
)
from ngpca.sequence.loops import arc_length
from ngpca.sequence.reproduce import SUPPORT
from ngpca.sequence.verify import (
    MAX_WRONG_WAY,
    REACHED,
    PathTrack,
    check_direction,
    far_start_returns,
    on_path_stalls,
    wrong_way_fraction,
)

CASES = (
    ("closed, corners", "square", 1.0),
    ("smooth closed", "circle", 1.0),
    ("crossing", "figure_eight", 1.0),
    ("crossing at 28 degrees", "narrow_eight", 1.0),
    ("three crossings", "trefoil", 1.0),
    ("3-D, branches 1.5 cm apart", "trefoil_3d", 1.0),
    ("out and back, 6 mm apart", "out_and_back", 1.0),
    ("open", "arc", 1.0),
    ("open", "s_curve", 1.0),
    ("speed varying 4x", "circle", 4.0),
    ("speed varying 4x, slowest at corners", "square", 4.0),
)
NOISES = (0.002, 0.004)
HELD_OUT = (41, 42, 43)
TOLERANCE = 0.004  # metres from the planted path at the tracked place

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


def rests_at_end(model, start, track: PathTrack, spacing: float, n_steps: int = 200,
                 follow: int = 100) -> int | None:
    """An open path's far start that comes to rest at the path's end: the steps until it is
    within E_th (eq. 19) of where it rests, if it gets there within ``n_steps``, keeps
    within ``TOLERANCE`` of the path the right way from its first arrival on, and rests
    within 2 spacings of the end; else None.

    A path shown once ends where the noisy hand stopped: its learned end lies 1-4 mm off the
    planted curve at 4 mm of hand noise, so a start drawn straight to the end can rest there
    correctly without ever coming within E_th of the planted curve. The end the model rests
    at is then the sequence it reached (the paper measures E_th to the learned sequence).
    """
    positions = rollout(model, start, n_steps + follow).positions
    rest = positions[-1]
    at_rest = np.linalg.norm(positions[-10:] - rest, axis=1).max() <= REACHED * spacing
    near = np.flatnonzero(distance_to_path(positions, track.path) <= TOLERANCE)
    if not at_rest or len(near) == 0:
        return None
    after = positions[near[0] :]
    s, distance = track.follow(after, track.nearest(after[0]))
    backwards = wrong_way_fraction(np.diff(s), spacing)
    arrived = int(np.flatnonzero(np.linalg.norm(positions - rest, axis=1)
                                 < REACHED * spacing)[0])
    followed = (distance.max() <= TOLERANCE and abs(s[-1] - track.length) <= 2 * spacing
                and backwards <= MAX_WRONG_WAY)
    return arrived if followed and arrived <= n_steps else None


def far_start_steps(model, start, track: PathTrack, spacing: float) -> int | None:
    """Steps a far start takes to reach the planted path and follow it (None if it does not):
    :func:`~ngpca.sequence.verify.far_start_returns`, or on an open path
    :func:`rests_at_end`."""
    steps = far_start_returns(model, start, [track], spacing, TOLERANCE, n_steps=200,
                              follow=100)
    if steps is None and not track.closed:
        return rests_at_end(model, start, track, spacing)
    return steps


def speed_match(clean, t, result, path, bins: int = 40) -> tuple[float, float]:
    """Correlation of demonstrated and reproduced speed over ``bins`` stretches of ``path``,
    and the reproduced over the demonstrated mean speed."""
    tree = cKDTree(path)

    def per_place(positions, durations):
        steps = np.linalg.norm(np.diff(positions, axis=0), axis=1)
        where = tree.query((positions[1:] + positions[:-1]) / 2)[1] * bins // len(path)
        return np.array([steps[where == k].sum() / durations[where == k].sum()
                         if (where == k).any() else np.nan for k in range(bins)])

    shown = per_place(clean, np.diff(t))
    positions, times = result.positions[30:], result.times[30:]
    reproduced = per_place(positions, np.diff(times))
    ok = np.isfinite(shown) & np.isfinite(reproduced)
    ratio = (arc_length(positions)[-1] / np.ptp(times)) / (arc_length(clean)[-1] / np.ptp(t))
    return float(np.corrcoef(shown[ok], reproduced[ok])[0, 1]), float(ratio)


def isolated_point(loop: np.ndarray, apart: float = 0.1) -> int:
    """The index of the point of a closed ``loop`` farthest from every part of the loop more
    than ``apart`` of its length away along it: a start away from any crossing. Started at
    rest on a crossing a model may rightly take either branch (a trefoil 6 cm across, started
    5 % along, lies 2 mm from its other branch there)."""
    S = arc_length(np.r_[loop, loop[:1]])
    total, S = S[-1], S[:-1]
    tried = np.arange(0, len(loop), max(1, len(loop) // 400))
    along = np.abs(S[tried, None] - S[None, :])
    along = np.minimum(along, total - along)
    distance = np.linalg.norm(loop[tried, None] - loop[None], axis=2)
    gap = np.where(along > apart * total, distance, np.inf).min(axis=1)
    return int(tried[np.argmax(gap)])


def planted_track(shape: str, spacing: float, **placement) -> tuple[np.ndarray, PathTrack]:
    """The planted, noiseless path of ``shape`` (:func:`~ngpca.datasets.true_path` with
    ``placement``), a closed one from its :func:`isolated_point` (from rest at a crossing
    either branch is right), and its :class:`PathTrack`."""
    path = true_path(shape, **placement)
    closed = shape not in OPEN_SHAPES
    if closed:
        path = np.roll(path, -isolated_point(path), axis=0)
    return path, PathTrack(np.r_[path, path[:1]] if closed else path, closed, spacing)


def trained(shape: str, speed_ratio: float, noise: float, seed: int, size: float):
    """One held-out demonstration of ``shape``, ``size`` across, trained as the CLI and the
    studio train it: ``(t, X, clean)``, the model, its verification report, its spacing,
    and the planted path and its track (:func:`planted_track`)."""
    is_open = shape in OPEN_SHAPES
    t, X, clean = make_demonstration(shape, n_samples=300 if is_open else 1000, noise=noise,
                                     seed=seed, speed_ratio=speed_ratio, size=size,
                                     speed_cycles=4 if shape == "square" else 1)
    model, report = fit_verified([X], times=[t])
    spacing = model.metadata.spacing
    return (t, X, clean), model, report, spacing, *planted_track(shape, spacing, size=size)


def judge(shape: str, speed_ratio: float, noise: float, seed: int, directions,
          size: float = 0.10) -> dict:
    """Train one held-out demonstration, ``size`` across, and judge it against the planted
    path."""
    (t, X, clean), model, report, spacing, path, track = trained(shape, speed_ratio, noise,
                                                                 seed, size)
    checks = [check_direction(model, track, spacing, reverse, TOLERANCE)
              for reverse in (False, True)]
    steps = {ratio: [start_steps for direction in directions
                     if (start_steps := far_start_steps(
                         model, start_at_ddr(path, ratio, direction), track, spacing))
                     is not None]
             for ratio in RATIOS}
    timing = (speed_match(clean, t, rollout(model, clean[0], 500), path)
              if speed_ratio > 1 else (np.nan, np.nan))
    stalls, tried = on_path_stalls(model, track, spacing, TOLERANCE)
    return {"right_way": [not c.problem for c in checks], "problems": [c.problem for c in checks],
            "steps": steps, "verified": report.passed, "units": model.estimator.n_units,
            "timing": timing, "on_path": (tried - len(stalls), tried)}


def classes_table(seeds, shapes=(), size: float = 0.10) -> None:
    """The table of the README: one row per class and noise level (only ``shapes`` if
    given), the shapes ``size`` across."""
    directions = np.random.default_rng(0).normal(size=(8, 3))
    started = time.perf_counter()
    print("| class | shape | noise | right way fwd / rev | on-path starts move on | far starts "
          "back | median steps at DDR " + " / ".join(map(str, RATIOS)) + " | verified | speed "
          "corr. | mean speed |")
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    totals = {"right": 0, "cases": 0, "far": 0, "far_total": 0, "steps_1000": [],
              "moved": 0, "started": 0}
    for label, shape, speed_ratio in CASES:
        if shapes and shape not in shapes:
            continue
        for noise in NOISES:
            runs = [judge(shape, speed_ratio, noise, seed, directions, size) for seed in seeds]
            fwd = sum(r["right_way"][0] for r in runs)
            rev = sum(r["right_way"][1] for r in runs)
            back = sum(len(s) for r in runs for s in r["steps"].values())
            total = len(runs) * len(RATIOS) * len(directions)
            medians = " / ".join(
                f"{np.median(v):.0f}" if (v := [n for r in runs for n in r["steps"][k]]) else "-"
                for k in RATIOS)
            timing = "- | -"
            if speed_ratio > 1:
                corr = [r["timing"][0] for r in runs]
                means = [r["timing"][1] for r in runs]
                timing = (f"{np.mean(corr):.2f} (lowest {min(corr):.2f}) "
                          f"| {min(means):.2f}-{max(means):.2f}")
            verified = sum(r["verified"] for r in runs)
            moved, tried = (sum(r["on_path"][k] for r in runs) for k in (0, 1))
            print(f"| {label} | {shape} | {noise * 1000:.0f} mm | {fwd}/{len(runs)} / "
                  f"{rev}/{len(runs)} | {moved}/{tried} | {back}/{total} | {medians} "
                  f"| {verified}/{len(runs)} | {timing} |", flush=True)
            for r in runs:
                for problem in r["problems"]:
                    if problem:
                        print(f"    {shape} {noise * 1000:.0f} mm: {problem}")
            totals["right"] += fwd + rev
            totals["cases"] += 2 * len(runs)
            totals["far"] += back
            totals["far_total"] += total
            totals["steps_1000"] += [n for r in runs for n in r["steps"][1000]]
            totals["moved"] += moved
            totals["started"] += tried
    print(f"\nright way {totals['right']}/{totals['cases']}; on-path starts move on "
          f"{totals['moved']}/{totals['started']}; far starts back "
          f"{totals['far']}/{totals['far_total']} "
          f"({100 * totals['far'] / totals['far_total']:.1f} %); median steps at DDR 1000 "
          f"{np.median(totals['steps_1000']):.0f}; seeds {tuple(seeds)}; "
          f"{time.perf_counter() - started:.0f} s")


def approach_table(seeds, shapes=(), size: float = 0.10) -> None:
    """Table 2 with and without the support: for every class and noise level, the median
    steps from DDR 2, 10, 100, 1000 (8 directions) until the reproduction is within E_th
    (eq. 19, ``REACHED`` spacings) of the planted path, with the paper's completion
    everywhere (``support=None``) and with the default support
    (:class:`~ngpca.sequence.Reproducer`), and how many starts did not get there in 200
    steps."""
    directions = np.random.default_rng(0).normal(size=(8, 3))
    started = time.perf_counter()
    print("| class | shape | noise | paper's completion: median steps at DDR "
          + " / ".join(map(str, RATIOS)) + " (not reached) | with the support |")
    print("| --- | --- | ---: | ---: | ---: |")
    pooled = {None: [], SUPPORT: []}
    for label, shape, speed_ratio in CASES:
        if shapes and shape not in shapes:
            continue
        for noise in NOISES:
            steps = {support: {ratio: [] for ratio in RATIOS} for support in pooled}
            for seed in seeds:
                _, model, _, spacing, path, _ = trained(shape, speed_ratio, noise, seed, size)
                for support, ratio, direction in product(pooled, RATIOS, directions):
                    positions = rollout(model, start_at_ddr(path, ratio, direction), 200,
                                        support=support).positions
                    steps[support][ratio].append(steps_to_reach(positions, path,
                                                                REACHED * spacing))
            cells = []
            for support, per_ratio in steps.items():
                missed = sum(n is None for v in per_ratio.values() for n in v)
                pooled[support] += [n for n in per_ratio[1000] if n is not None]
                cells.append(" / ".join(
                    f"{np.median(r):.0f}" if (r := [n for n in v if n is not None]) else "-"
                    for v in per_ratio.values()) + f" ({missed})")
            print(f"| {label} | {shape} | {noise * 1000:.0f} mm | {cells[0]} | {cells[1]} |",
                  flush=True)
    print(f"\nmedian steps at DDR 1000: paper's completion {np.median(pooled[None]):.0f}, "
          f"with the support {np.median(pooled[SUPPORT]):.0f}; the paper's Table 2: 13 / 18 "
          f"/ 24 / 36; seeds {tuple(seeds)}; {time.perf_counter() - started:.0f} s")


def settings_table() -> None:
    """The older comparison: the paper's raw pairs and other settings against the defaults."""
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


INTROS = {
    "Reproduction, every class of motion": (
        "Each class of motion at 2 mm and 4 mm of hand noise, on held-out seeds, trained as "
        "the command line and the studio train it (`fit_verified`) and judged against the "
        "planted, noiseless path: the right way forward and reversed, starts on the path "
        "that move on, far starts at DDR 2, 10, 100 and 1000 in 8 directions that come back "
        "within E_th (eq. 19, 20), and the reproduced speed against the demonstrated one. "
        "The benchmark's docstring (`benchmarks/reproduction.py`) says exactly what each "
        "column counts."),
    "Far starts: Table 2": (
        "The paper's Table 2 for every class: the median number of steps from far starts at "
        "DDR 2, 10, 100 and 1000 (eq. 20, 8 directions) until the reproduction is within "
        "E_th of the planted path (eq. 19), with the paper's completion everywhere and with "
        "the reproduction's support (the default); in brackets the starts that did not get "
        "there in 200 steps. The paper's Table 2: 13 / 18 / 24 / 36."),
    "Settings compared": (
        "The paper's raw pairs and other settings against the defaults, on seeds 11-13."),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="one seed instead of three")
    parser.add_argument("--classes", nargs="+", default=(), metavar="SHAPE",
                        help="only the rows of these shapes (e.g. circle arc)")
    parser.add_argument("--seeds", nargs="+", type=int, default=HELD_OUT,
                        help=f"held-out seeds (default {' '.join(map(str, HELD_OUT))})")
    parser.add_argument("--size", type=float, default=0.10,
                        help="how large the shapes are, metres (default 0.10; the classes' "
                             "distances between branches scale with it)")
    parser.add_argument("--settings", action="store_true",
                        help="the older comparison of settings instead")
    parser.add_argument("--approach", action="store_true",
                        help="Table 2 (steps from far starts) with the paper's completion "
                             "and with the support instead")
    parser.add_argument("--markdown", type=Path, metavar="PATH",
                        help="also write the table as a Markdown page (the documentation's "
                             "Results pages)")
    args = parser.parse_args()
    seeds = args.seeds[:1] if args.quick else args.seeds
    table, title = ((settings_table, "Settings compared") if args.settings else
                    (lambda: approach_table(seeds, args.classes, args.size),
                     "Far starts: Table 2") if args.approach else
                    (lambda: classes_table(seeds, args.classes, args.size),
                     "Reproduction, every class of motion"))
    with markdown_copy(args.markdown, title, INTROS[title]):
        table()


if __name__ == "__main__":
    main()
