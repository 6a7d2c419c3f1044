"""The LASA handwriting benchmark, the project's skill beside the field's methods.

    python -m benchmarks.lasa                      # all 30 motions, every protocol, 2-D
    python -m benchmarks.lasa --quick              # 6 motions
    python -m benchmarks.lasa --motions Angle,Sine --protocol loo
    python -m benchmarks.lasa --variant 3d         # lifted into a tilted plane, 2 mm noise
    python -m benchmarks.lasa --variant 3d --noise-seed 1   # another draw of the noise
    python -m benchmarks.lasa --markdown results.md
    python -m benchmarks.lasa --protocol loo --training-seeds 1,2,3   # the skill's spread

Protocols (every method trained and run in this process on the same data, metres):

* ``all``: train on the 7 demonstrations, start at each one's start, judge against it;
* ``loo``: leave one out, all 7 in turn: train on 6, start at the 7th's start, judge
  against it (held out by construction);
* ``ring``: train on the 7, 36 starts on a ring around their mean start (12 directions at
  10, 20 and 30 % of the motion's extent), which must reach the goal; also counted: no step
  faster than twice the fastest demonstrated speed, and (3-D) not leaving the plane of the
  motion by more than 1 mm.

In the 3-D variant every method trains on the noisy demonstrations, starts at a noisy first
sample, and is judged against the demonstration without its noise.

Metrics (:mod:`ngpca.sequence.similarity`): DTW distance (mean matched distance of the two
curves resampled to 200 points by arc length), swept error area, discrete Fréchet distance,
final distance to the goal, reached (the last point within 1 mm of the goal), duration (time
to first come within 1 mm of the goal) over the demonstration's.

``--training-seeds`` repeats the skill's leave-one-out at other seeds of its training and
counts each against the peers' medians: a trained figure moves with the seed, and a count
of motions won is only as good as its spread over seeds.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from ngpca.sequence.similarity import discrete_frechet, dtw_distance, swept_error_area
from ngpca.sequence.skill import fit_skill

from .lasa_data import MOTIONS, Motion, lifted, load
from .markdown import commit, machine
from .peers import DMPPeer, GMRField, ProMPPeer

#: "Reached": the last point within this of the goal, metres.
REACHED = 1e-3
#: The ring's radii as shares of the motion's extent, and its directions per radius.
RING_RADII, RING_DIRECTIONS = (0.10, 0.20, 0.30), 12
#: No step faster than this times the fastest demonstrated speed.
SPEED_FACTOR = 2.0
#: The 3-D variant's runs leave the motion's plane by at most this, metres.
PLANE = 1e-3
QUICK = ("Angle", "CShape", "GShape", "Sine", "PShape", "Multi_Models_3")
TARGET_MOTIONS = 25


class SkillMethod:
    """The project's skill (:func:`ngpca.sequence.skill.fit_skill`) behind the peers'
    interface."""

    name = "NGPCA skill"

    def __init__(self, seed: int = 0):
        self.seed = seed

    def fit(self, demos, times) -> SkillMethod:
        self.skill = fit_skill(demos, times, seed=self.seed)
        return self

    def reproduce(self, start):
        return self.skill.reproduce(start)


METHODS = {"ngpca": SkillMethod, "dmp": DMPPeer, "promp": ProMPPeer, "gmr": GMRField}


@dataclass
class Run:
    """One reproduction judged."""

    motion: str
    method: str
    protocol: str
    final: float
    dtw: float = np.nan
    sea: float = np.nan
    frechet: float = np.nan
    duration_ratio: float = np.nan
    speed_ratio: float = np.nan
    off_plane: float = 0.0

    @property
    def reached(self) -> bool:
        return self.final <= REACHED


@dataclass
class Results:
    runs: list = field(default_factory=list)
    fit_seconds: dict = field(default_factory=dict)  # method -> list of seconds per fit


def arrival(positions: np.ndarray, times: np.ndarray, goal: np.ndarray) -> float:
    """Seconds until first within ``REACHED`` of the goal (inf if never)."""
    inside = np.flatnonzero(np.linalg.norm(positions - goal, axis=1) <= REACHED)
    return float(times[inside[0]] - times[0]) if len(inside) else np.inf


def fastest_speed(motion: Motion, clean: Motion) -> float:
    """The fastest demonstrated speed, m/s (of the clean demonstrations: the 3-D variant's
    per-sample noise would make every sample-to-sample speed fast)."""
    return max(float((np.linalg.norm(np.diff(X, axis=0), axis=1) / np.diff(t)).max())
               for X, t in zip(clean.demos, clean.times, strict=True))


def judge(motion: Motion, method: str, protocol: str, Y, T, reference, ref_times,
          top_speed: float) -> Run:
    """A run ``Y`` (n, D) at times ``T`` against the demonstration ``reference`` (or None)."""
    Y = np.asarray(Y, dtype=float)
    T = np.asarray(T, dtype=float)
    if not np.isfinite(Y).all():
        return Run(motion.name, method, protocol, final=np.inf, dtw=np.inf, sea=np.inf,
                   frechet=np.inf, duration_ratio=np.inf, speed_ratio=np.inf, off_plane=np.inf)
    speeds = np.linalg.norm(np.diff(Y, axis=0), axis=1) / np.maximum(np.diff(T), 1e-12)
    run = Run(motion.name, method, protocol, final=float(np.linalg.norm(Y[-1] - motion.goal)),
              speed_ratio=float(speeds.max() / top_speed) if len(speeds) else 0.0)
    if motion.normal is not None:
        run.off_plane = float(np.abs((Y - motion.goal) @ motion.normal).max())
    if reference is not None:
        run.dtw = dtw_distance(Y, reference)
        run.sea = swept_error_area(Y, reference)
        run.frechet = discrete_frechet(Y, reference)
        run.duration_ratio = arrival(Y, T, motion.goal) / arrival(reference, ref_times,
                                                                  motion.goal)
    else:
        durations = [arrival(X, t, motion.goal) for X, t in zip(motion.references or
                                                                motion.demos, motion.times,
                                                                strict=True)]
        run.duration_ratio = arrival(Y, T, motion.goal) / float(np.median(durations))
    return run


def fitted(results: Results, key: str, demos, times):
    began = time.perf_counter()
    method = METHODS[key]().fit(demos, times)
    results.fit_seconds.setdefault(key, []).append(time.perf_counter() - began)
    return method


def ring_starts(motion: Motion) -> np.ndarray:
    """36 starts around the demonstrations' mean start, in the motion's plane (the noisy
    variant's mean start moved into it)."""
    from ngpca.preprocess import extent

    starts = np.array([X[0] for X in motion.demos])
    center = starts.mean(axis=0)
    size = extent(np.vstack(motion.demos))
    D = center.shape[0]
    if motion.normal is None:
        u, v = np.eye(D)[0], np.eye(D)[1]
    else:  # around the mean start moved into the plane, along two directions of it
        center = center - ((center - motion.goal) @ motion.normal) * motion.normal
        u = np.cross(motion.normal, [0.0, 0.0, 1.0])
        u /= np.linalg.norm(u)
        v = np.cross(motion.normal, u)
    angles = 2 * np.pi * np.arange(RING_DIRECTIONS) / RING_DIRECTIONS
    return np.array([center + r * size * (np.cos(a) * u + np.sin(a) * v)
                     for r in RING_RADII for a in angles])


def seed_protocol(seed: int) -> str:
    """The protocol name of the skill's leave-one-out at another training seed."""
    return f"loo seed {seed}"


def run_motion(motion: Motion, clean: Motion, methods, protocols, results: Results,
               seeds=()) -> None:
    """Every method's runs on ``motion`` under the ``protocols``, and the skill's
    leave-one-out again at each training seed of ``seeds``, appended to ``results``."""
    top = fastest_speed(motion, clean)
    K = len(motion.demos)
    references = motion.references or motion.demos
    for key in methods:
        label = METHODS[key].name
        if "all" in protocols or "ring" in protocols:
            model = fitted(results, key, motion.demos, motion.times)
            if "all" in protocols:
                for k in range(K):
                    Y, T = model.reproduce(motion.demos[k][0])
                    results.runs.append(judge(motion, label, "all", Y, T, references[k],
                                              motion.times[k], top))
            if "ring" in protocols:
                for start in ring_starts(motion):
                    Y, T = model.reproduce(start)
                    results.runs.append(judge(motion, label, "ring", Y, T, None, None, top))
        if "loo" in protocols:
            leave_one_out(motion, label, "loo", lambda d, t, key=key: fitted(results, key, d, t),
                          top, results)
    for seed in seeds if "ngpca" in methods else ():
        leave_one_out(motion, SkillMethod.name, seed_protocol(seed),
                      lambda d, t, seed=seed: SkillMethod(seed).fit(d, t), top, results)


def leave_one_out(motion: Motion, label: str, protocol: str, fit, top: float,
                  results: Results) -> None:
    """Each demonstration left out in turn: ``fit(demos, times)`` on the others, played from
    its start and judged against it, appended to ``results`` under ``protocol``."""
    K = len(motion.demos)
    references = motion.references or motion.demos
    for k in range(K):
        keep = [i for i in range(K) if i != k]
        model = fit([motion.demos[i] for i in keep], [motion.times[i] for i in keep])
        Y, T = model.reproduce(motion.demos[k][0])
        results.runs.append(judge(motion, label, protocol, Y, T, references[k],
                                  motion.times[k], top))


def _median(values) -> float:
    values = np.asarray(list(values), dtype=float)
    return float(np.median(values)) if len(values) else np.nan


def summary_rows(results: Results, protocol: str, methods) -> list[list[str]]:
    rows = []
    for key in methods:
        label = METHODS[key].name
        runs = [r for r in results.runs if r.method == label and r.protocol == protocol]
        if not runs:
            continue
        reached = sum(r.reached for r in runs)
        fast = sum(r.speed_ratio > SPEED_FACTOR for r in runs)
        off = sum(r.off_plane > PLANE for r in runs)
        row = [label, f"{reached}/{len(runs)}"]
        if protocol == "ring":
            ok = sum(r.reached and r.off_plane <= PLANE for r in runs)
            row += [f"{ok}/{len(runs)}", f"{fast}", f"{off}",
                    f"{_median(r.final for r in runs) * 1e3:.2f}",
                    f"{_median(r.duration_ratio for r in runs):.2f}"]
        else:
            row += [f"{_median(r.dtw for r in runs) * 1e3:.2f}",
                    f"{_median(r.sea for r in runs) * 1e6:.1f}",
                    f"{_median(r.frechet for r in runs) * 1e3:.2f}",
                    f"{_median(r.final for r in runs) * 1e3:.2f}",
                    f"{_median(r.duration_ratio for r in runs):.2f}", f"{fast}"]
        rows.append(row)
    return rows


HEADERS = {
    "ring": ["method", "reached", "reached in plane", "steps > 2x speed", "runs off plane",
             "final mm (median)", "duration / demo"],
    "other": ["method", "reached", "DTW mm", "SEA mm^2", "Fréchet mm", "final mm",
              "duration / demo", "runs > 2x speed"],
}
TITLES = {"all": "Train on all 7, start at each one's start",
          "loo": "Leave one out, all 7 in turn (held out)",
          "ring": "Ring starts (36 per motion, 10-30 % of the extent from the mean start)"}


def per_motion_rows(results: Results, methods, skill_protocol: str = "loo"
                    ) -> tuple[list[list[str]], int, int]:
    """Leave-one-out median DTW per motion and method (the skill's from ``skill_protocol``'s
    runs); the project's wins over the best peer."""
    labels = [METHODS[k].name for k in methods]
    motions = list(dict.fromkeys(r.motion for r in results.runs if r.protocol == "loo"))
    rows, at_or_below, compared = [], 0, 0
    for name in motions:
        medians = {label: _median(r.dtw for r in results.runs if r.motion == name
                                  and r.method == label and r.protocol == (
                                      skill_protocol if label == SkillMethod.name else "loo"))
                   for label in labels}
        peers = [v for label, v in medians.items() if label != SkillMethod.name]
        best = min(peers) if peers else np.nan
        mark = ""
        if SkillMethod.name in medians and peers:
            compared += 1
            if medians[SkillMethod.name] <= best:
                at_or_below += 1
                mark = "yes"
            else:
                mark = "no"
        rows.append([name, *[f"{medians[label] * 1e3:.2f}" for label in labels], mark])
    return rows, at_or_below, compared


SEED_HEADERS = ["training seed", "reached", "DTW mm (median)", "motions at or below the best peer"]


def seed_rows(results: Results, methods, seeds) -> list[list[str]]:
    """The skill's leave-one-out at the default seed (0) and each of ``seeds``: runs that
    reach the goal, median DTW, and motions at or below the best peer's median."""
    rows = []
    for seed in (0, *seeds):
        protocol = "loo" if seed == 0 else seed_protocol(seed)
        runs = [r for r in results.runs if r.method == SkillMethod.name
                and r.protocol == protocol]
        _, at_or_below, compared = per_motion_rows(results, methods, protocol)
        rows.append([str(seed), f"{sum(r.reached for r in runs)}/{len(runs)}",
                     f"{_median(r.dtw for r in runs) * 1e3:.2f}",
                     f"{at_or_below} of {compared}"])
    return rows


def table(headers, rows) -> str:
    widths = [max(len(str(x)) for x in col) for col in zip(headers, *rows, strict=True)]
    line = "  ".join(h.ljust(w) for h, w in zip(headers, widths, strict=True))
    body = ["  ".join(str(x).ljust(w) for x, w in zip(row, widths, strict=True))
            for row in rows]
    return "\n".join([line, "-" * len(line), *body])


def markdown(headers, rows) -> str:
    out = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    out += ["| " + " | ".join(str(x) for x in row) + " |" for row in rows]
    return "\n".join(out)


def targets(results: Results, methods, at_or_below: int, compared: int, variant: str
            ) -> list[str]:
    """The issue's targets, each with what was measured and PASS / FAIL."""
    label = SkillMethod.name
    lines = []

    def mine(protocol):
        return [r for r in results.runs if r.method == label and r.protocol == protocol]

    loo = mine("loo")
    if loo:
        reached = sum(r.reached for r in loo)
        lines.append(f"loo reach the goal: {reached}/{len(loo)} (target 100 %) "
                     f"{'PASS' if reached == len(loo) else 'FAIL'}")
        ours = _median(r.dtw for r in loo)
        peer_medians = {METHODS[k].name: _median(r.dtw for r in results.runs
                                                 if r.method == METHODS[k].name
                                                 and r.protocol == "loo")
                        for k in methods if k != "ngpca"}
        if peer_medians:
            best_name = min(peer_medians, key=peer_medians.get)
            best = peer_medians[best_name]
            lines.append(f"loo median DTW: {ours * 1e3:.2f} mm against the best peer's "
                         f"({best_name}) {best * 1e3:.2f} mm "
                         f"{'PASS' if ours < best else 'FAIL'}")
            need = min(TARGET_MOTIONS, compared) if compared < 30 else TARGET_MOTIONS
            share = f"{need} of {compared}" if compared == 30 else \
                f"{TARGET_MOTIONS}/30 of {compared}, i.e. {TARGET_MOTIONS / 30 * compared:.1f}"
            lines.append(f"loo at or below the best peer on {at_or_below} of {compared} motions "
                         f"(target {share}) "
                         f"{'PASS' if at_or_below >= TARGET_MOTIONS / 30 * compared else 'FAIL'}")
    ring = mine("ring")
    if ring:
        ok = sum(r.reached and r.off_plane <= PLANE for r in ring)
        lines.append(f"ring starts reach the goal{' in the plane' if variant == '3d' else ''}: "
                     f"{ok}/{len(ring)} = {ok / len(ring):.1%} (target >= 95 %) "
                     f"{'PASS' if ok >= 0.95 * len(ring) else 'FAIL'}")
        fast = sum(r.speed_ratio > SPEED_FACTOR for r in ring)
        lines.append(f"ring runs with a step faster than 2x the fastest demonstrated speed: "
                     f"{fast} (target 0) {'PASS' if fast == 0 else 'FAIL'}")
    for key in methods:
        if key in results.fit_seconds:
            seconds = results.fit_seconds[key]
            lines.append(f"{METHODS[key].name} one fit: median {np.median(seconds):.3f} s, "
                         f"max {max(seconds):.3f} s")
    return lines


def cost(motion: Motion) -> tuple[float, bool]:
    """Seconds to train a skill on the 7 demonstrations and verify it (leave one out), and
    whether it verified."""
    from ngpca.sequence.skill_verify import fit_verified_skill

    began = time.perf_counter()
    _, report = fit_verified_skill(motion.demos, motion.times)
    return time.perf_counter() - began, report.passed


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--motions", help="comma-separated motion names (default: all 30)")
    parser.add_argument("--protocol", default="all,loo,ring",
                        help="comma-separated of all, loo, ring")
    parser.add_argument("--methods", default="ngpca,dmp,promp,gmr",
                        help="comma-separated of " + ", ".join(METHODS))
    parser.add_argument("--variant", choices=("2d", "3d"), default="2d")
    parser.add_argument("--noise-seed", type=int, default=0,
                        help="the 3-D variant's draw of hand noise (default 0)")
    parser.add_argument("--quick", action="store_true", help="6 motions: " + ", ".join(QUICK))
    parser.add_argument("--markdown", metavar="PATH", help="also write the tables as markdown")
    parser.add_argument("--training-seeds", default="", metavar="SEEDS",
                        help="comma-separated: the skill's leave-one-out again at these "
                             "training seeds (default: none; the tables use seed 0)")
    args = parser.parse_args(argv)
    names = (args.motions.split(",") if args.motions else list(QUICK if args.quick
                                                                else MOTIONS))
    protocols = [p for p in args.protocol.split(",") if p]
    methods = [m for m in args.methods.split(",") if m]
    for p in protocols:
        if p not in TITLES:
            parser.error(f"unknown protocol {p!r}")
    for m in methods:
        if m not in METHODS:
            parser.error(f"unknown method {m!r}")
    try:
        seeds = [int(x) for x in args.training_seeds.split(",") if x]
    except ValueError:
        parser.error(f"--training-seeds takes integers, not {args.training_seeds!r}")
    if seeds and ("loo" not in protocols or "ngpca" not in methods):
        parser.error("--training-seeds needs the loo protocol and the ngpca method")
    results = Results()
    began = time.perf_counter()
    costs = []
    for name in names:
        clean = load(name)
        motion = lifted(clean, args.noise_seed) if args.variant == "3d" else clean
        t0 = time.perf_counter()
        run_motion(motion, clean, methods, protocols, results, seeds)
        if "ngpca" in methods:
            costs.append(cost(motion))
        print(f"  {name}: {time.perf_counter() - t0:.1f} s", flush=True)
    load_avg = os.getloadavg()
    noise = f" (noise draw {args.noise_seed})" if args.variant == "3d" else ""
    header = (f"LASA handwriting, {args.variant}{noise}, {len(names)} motions; "
              f"{time.perf_counter() - began:.0f} s; load average {load_avg[0]:.2f} "
              f"{load_avg[1]:.2f} {load_avg[2]:.2f} on {machine()}")
    command = "python -m benchmarks.lasa " + " ".join(sys.argv[1:] if argv is None else argv)
    title = f"# LASA handwriting benchmark, {'2-D' if args.variant == '2d' else '3-D variant'}"
    text, md = [header, ""], [title, "", f"Made by `{command}` at commit {commit()}. _{header}_",
                              ""]
    for protocol in protocols:
        rows = summary_rows(results, protocol, methods)
        headers = HEADERS["ring" if protocol == "ring" else "other"]
        text += [TITLES[protocol], table(headers, rows), ""]
        md += [f"**{TITLES[protocol]}**", "", markdown(headers, rows), ""]
    at_or_below = compared = 0
    if "loo" in protocols:
        rows, at_or_below, compared = per_motion_rows(results, methods)
        headers = ["motion", *[f"{METHODS[k].name} DTW mm" for k in methods],
                   "skill at or below best peer"]
        text += ["Leave one out, median DTW per motion", table(headers, rows), ""]
        md += ["**Leave one out, median DTW per motion (mm)**", "", markdown(headers, rows),
               ""]
    if seeds:
        rows = seed_rows(results, methods, seeds)
        title = "Leave one out, the skill at other training seeds (peers as above)"
        text += [title, table(SEED_HEADERS, rows), ""]
        md += [f"**{title}**", "", markdown(SEED_HEADERS, rows), ""]
    lines = targets(results, methods, at_or_below, compared, args.variant)
    if costs:
        seconds = [c for c, _ in costs]
        verified = [name for name, (_, ok) in zip(names, costs, strict=True) if ok]
        lines.append(f"skill train + leave-one-out verification, 7 demonstrations: median "
                     f"{np.median(seconds):.2f} s, max {max(seconds):.2f} s (target <= 2 s on "
                     f"an idle machine) {'PASS' if np.median(seconds) <= 2.0 else 'FAIL'}")
        failed = [name for name in names if name not in verified]
        lines.append(f"skills that verify (leave one out): {len(verified)} of {len(names)}"
                     + (f"; not: {', '.join(failed)}" if failed else ""))
    text += ["Targets", *lines]
    md += ["**Targets**", "", *[f"- {line}" for line in lines]]
    print("\n".join(text))
    if args.markdown:
        from ngpca.files import atomic_write_bytes

        atomic_write_bytes(args.markdown, ("\n".join(md) + "\n").encode())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
