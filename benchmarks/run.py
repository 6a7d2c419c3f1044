"""Speed benchmarks of NGPCA Studio against a Gaussian-mixture peer; prints markdown tables.

Run as ``python -m benchmarks.run`` from the repository root (a few minutes; ``-m`` so that
the checkout's packages are measured, not an installed copy). The data is a planted
trajectory: a noisy 10 cm square (2 mm noise, 1000 samples,
:func:`ngpca.datasets.make_demonstration`) turned into the paper's pairs
``(x_i, x_{i+1})`` (eq. 12), so d = 6; the app's default runs on ``static/square.csv``.
Every figure is the best of a few repeats after a warm-up, so numba's compile time is
excluded. The peer is scikit-learn's ``GaussianMixture(20, covariance_type="full")`` with
Gaussian mixture regression (GMR) as its recall, precomputed and in numpy. The machine has
two cores shared with other work: the load average is printed first.
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable
from pathlib import Path

import numba
import numpy as np
import sklearn
from sklearn.mixture import GaussianMixture

from app.arm.kinematics import Arm
from app.arm.learned_kinematics import fit_kinematics, kinematics_errors, kinematics_patterns
from app.resources import sample_path
from benchmarks.markdown import cpu_info, machine, markdown_copy, peak_gflops
from ngpca import NGPCA
from ngpca._kernels import reference
from ngpca._kernels.fused import driver
from ngpca.datasets import make_demonstration
from ngpca.io import load_demo
from ngpca.sequence import Reproducer, fit_sequence, pairs, rollout

M_UNITS, Q = 20, 2
POINT = 3  # a pattern is two 3-D points
SQUARE = sample_path("square")


def best_time(fn: Callable[[], object], repeats: int = 5) -> float:
    """Smallest wall-clock time of ``repeats`` calls of ``fn``, seconds."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def square_pairs(n_pairs: int) -> np.ndarray:
    """Pairs of a noisy 10 cm square, 1000 samples per 4 laps; shape (n_pairs, 6)."""
    laps = 4.0 * (n_pairs + 1) / 1000
    _, X, _ = make_demonstration("square", n_samples=n_pairs + 1, laps=laps, seed=0)
    return pairs(X)


def online_schedule(P: np.ndarray, m: int, q: int, n_steps: int):
    """What every online-rate benchmark trains with: the presentation order, eps and rho of
    eq. 1 at each step (0.5 -> 0.001, 2.0 -> 0.01), the variance floor and a fresh state of
    ``m`` units with ``q`` components (always the same seeds)."""
    order = np.random.default_rng(0).integers(0, len(P), n_steps)
    t = np.arange(n_steps)
    eps_t = reference.Schedule(0.5, 0.001, n_steps)(t)
    rho_t = reference.Schedule(2.0, 0.01, n_steps)(t)
    floor = 1e-9 * float(P.var(axis=0).mean())
    return order, eps_t, rho_t, floor, reference.initial_units(P, m, q, np.random.default_rng(1))


def online_rate(P: np.ndarray, m: int, n_steps: int, steps, repeats: int = 5) -> float:
    """Training patterns per second of ``steps`` (an ``online_steps``) from a fresh state."""
    order, eps_t, rho_t, floor, start = online_schedule(P, m, Q, n_steps)

    def run():
        steps(P, order, eps_t, rho_t, *[a.copy() for a in start], floor, "volume")

    return n_steps / best_time(run, repeats)


def batch_time(P: np.ndarray, m: int, repeats: int = 5) -> float:
    """Seconds for ``NGPCA(solver="batch")`` to fit ``P`` (30 epochs, initialisation too)."""
    return best_time(lambda: NGPCA(n_units=m, n_components=Q, solver="batch").fit(P), repeats)


class GMR:
    """Gaussian mixture regression of the second point on the first, precomputed.

    For every component: the input block's precision and log normaliser, and the
    regression matrix ``S_oi S_ii^-1`` of the conditional mean.
    """

    def __init__(self, gmm: GaussianMixture, n_in: int):
        S = gmm.covariances_
        self.mu_in, self.mu_out = gmm.means_[:, :n_in], gmm.means_[:, n_in:]
        S_ii, S_oi = S[:, :n_in, :n_in], S[:, n_in:, :n_in]
        self.precision = np.linalg.inv(S_ii)
        self.gain = S_oi @ self.precision
        logdet = np.linalg.slogdet(S_ii)[1]
        self.log_norm = np.log(gmm.weights_) - 0.5 * logdet

    def step(self, x: np.ndarray) -> np.ndarray:
        """The conditional mean of the output given the input ``x`` (n_in,)."""
        diff = x - self.mu_in
        log_r = self.log_norm - 0.5 * np.einsum("kd,kde,ke->k", diff, self.precision, diff)
        r = np.exp(log_r - log_r.max())
        mean = self.mu_out + np.einsum("kod,kd->ko", self.gain, diff)
        return (r / r.sum()) @ mean


def per_call(fn: Callable[[], object], n: int) -> float:
    """Best seconds per call over ``n`` calls."""
    return best_time(lambda: [fn() for _ in range(n)]) / n


# floating-point operations (additions and multiplications; a division, square root,
# logarithm or exponential counts as one), per unit unless noted, d = 6, q = 2
RANKING_FLOPS = 55  # xi, xi^T xi, y = W^T xi, y^T y, y^T Lambda^-1 y, eq. 6 (2d + 2qd + ...)
UPDATE_FLOPS = 205  # eq. 1, RRLSA with Gram-Schmidt (eq. 5), eq. 4, the cached log volume


def online_flops(m: int) -> int:
    """Operations of one untruncated online step at d = 6, q = 2 (every unit updated)."""
    return m * (RANKING_FLOPS + UPDATE_FLOPS)


def recall_flops(m: int, d: int, s: int) -> int:
    """Operations of one completion: ``N^T p`` (2 r d), per unit ``v`` and ``v^T H v``
    (r + 3 r (r + 1) / 2), the completed row (3 s d); r = d - s."""
    r = d - s
    return 2 * r * d + m * (r + 3 * r * (r + 1) // 2) + 3 * s * d


def main_table(P: np.ndarray) -> list[str]:
    """This project's figures on the 999 square pairs, and the peer's as ratios."""
    n_pairs = len(P)
    rate_numpy = online_rate(P, M_UNITS, 2_000, reference.online_steps)
    rate_kernel = online_rate(P, M_UNITS, 200_000, driver.online_steps)
    rate_untruncated = online_rate(
        P, M_UNITS, 200_000,
        lambda *a: driver.online_steps(*a, cutoff=False), repeats=3)
    t_batch = batch_time(P, M_UNITS)
    t_online_fit = best_time(lambda: NGPCA(n_units=M_UNITS, n_components=Q).fit(P))
    P_big = square_pairs(100_000)
    t_batch_big = batch_time(P_big, M_UNITS, repeats=2)

    model = NGPCA(n_units=M_UNITS, n_components=Q).fit(P)
    M = np.eye(2 * POINT)[:, POINT:]
    known = np.arange(2 * POINT) < POINT
    recall = model.recall(M)
    p = np.r_[P[0, :POINT], np.zeros(POINT)]
    t_one = per_call(lambda: recall.complete_one(p), 20_000)
    t_public = per_call(lambda: model.complete(p, M), 20_000)
    t_masked = per_call(lambda: model.complete_masked(P[0], known), 20_000)
    rng = np.random.default_rng(2)
    many = np.c_[P[rng.integers(0, n_pairs, 100_000), :POINT], np.zeros((100_000, POINT))]
    t_many = best_time(lambda: recall.complete(many))
    t_rollout = best_time(lambda: rollout(model, P[0, :POINT], 1_000))
    model_bytes = sum(a.nbytes for a in (model.centers_, model.components_,
                                         model.eigenvalues_, model.sigma2_))
    cache_bytes = sum(r.packed.nbytes + r.G.nbytes for r in model._recall_cache.values())

    _, demo = load_demo(SQUARE)
    t_default_fit = best_time(lambda: fit_sequence(demo), repeats=5)
    default_model = fit_sequence(demo)
    t_default_rollout = best_time(lambda: rollout(default_model, demo[0], 1_000))
    reproducer = Reproducer(default_model, demo[0])
    t_predict = per_call(reproducer.predict, 5_000)
    t_predict_reference = per_call(reproducer.predict_reference, 5_000)

    gmm = GaussianMixture(M_UNITS, covariance_type="full", random_state=0)
    t_gmm = best_time(lambda: gmm.fit(P))
    gmr = GMR(gmm, POINT)
    x = P[0, :POINT]
    t_gmr = per_call(lambda: gmr.step(x), 20_000)

    flops = online_flops(M_UNITS)
    recall_ops = recall_flops(M_UNITS, 2 * POINT, POINT)
    default_d = default_model.estimator.n_features_in_
    default_m = default_model.estimator.n_units
    gated_ops = recall_flops(default_m, default_d, POINT) + recall_flops(
        default_m, default_d, default_d - POINT)
    host_peak = peak_gflops(cpu_info())
    peak = "unknown" if host_peak is None else f"{host_peak:.0f}"
    return [
        f"### This project (m = {M_UNITS}, d = 6, q = {Q}, N = {n_pairs} pairs)",
        "",
        "| measure | figure | target |",
        "| --- | ---: | ---: |",
        f"| online training, numpy reference | {rate_numpy:,.0f} patterns/s | |",
        f"| online training, numba kernel, untruncated | {rate_untruncated:,.0f} patterns/s | |",
        f"| online training, numba kernel with the cut-off | {rate_kernel:,.0f} patterns/s "
        "| >= 1,000,000 |",
        f"| batch training, 30 epochs | {n_pairs * 30 / t_batch:,.0f} patterns/s "
        f"({t_batch:.3f} s) | |",
        f"| batch training, N = 100,000, 30 epochs | {t_batch_big:.2f} s | < 1 s |",
        f"| online fit, 30,000 steps (kernel, end to end) | {t_online_fit:.3f} s | |",
        f"| recall, `complete_one` | {t_one * 1e6:.2f} us/step | |",
        f"| recall, `model.complete(p, M)` once per step | {t_public * 1e6:.2f} us/step "
        "| <= 5 us |",
        f"| recall, `model.complete_masked(x, known)` once per step | {t_masked * 1e6:.2f} "
        "us/step | <= 5 us |",
        f"| recall, batch `complete` of 100,000 | {1e5 / t_many:,.0f} completions/s | |",
        f"| rollout, 1,000 steps, pairs (`ngpca.sequence.rollout`) | {t_rollout * 1e3:.1f} ms "
        "| |",
        f"| memory, model arrays + recall cache | {model_bytes:,} + {cache_bytes:,} bytes | |",
        f"| the app's default: `fit_sequence` on static/square.csv ({default_m} units, windows "
        f"of 4, d = {default_d}, 20,000 steps, preprocessing included) | {t_default_fit:.3f} s "
        "| <= 0.05 s |",
        f"| the app's default: 1,000-step rollout (fused memory test) "
        f"| {t_default_rollout * 1e3:.2f} ms | <= 5 ms |",
        f"| the app's default: one step, fused / two recalls (`predict_reference`) "
        f"| {t_predict * 1e6:.2f} / {t_predict_reference * 1e6:.2f} us | |",
        "",
        "### Peer: scikit-learn GaussianMixture(20, full) + GMR",
        "",
        "| measure | peer | this project | peer / this project |",
        "| --- | ---: | ---: | ---: |",
        f"| fit on the {n_pairs} pairs vs online NGPCA fit | {t_gmm:.3f} s "
        f"| {t_online_fit:.3f} s | {t_gmm / t_online_fit:.2f} (target >= 1.5) |",
        f"| fit on the {n_pairs} pairs vs batch NGPCA fit | {t_gmm:.3f} s "
        f"| {t_batch:.3f} s | {t_gmm / t_batch:.2f} |",
        f"| one recall step (GMR, precomputed numpy) vs `model.complete` | {t_gmr * 1e6:.2f} us "
        f"| {t_public * 1e6:.2f} us | {t_gmr / t_public:.2f} |",
        "",
        "### Floating-point operations",
        "",
        "| operation | flops | achieved | GFLOP/s | one core's peak (this host) |",
        "| --- | ---: | ---: | ---: | ---: |",
        f"| online step, untruncated (m = {M_UNITS}: {RANKING_FLOPS} ranking + {UPDATE_FLOPS} "
        f"update per unit) | {flops:,} | {rate_untruncated:,.0f} /s "
        f"| {flops * rate_untruncated / 1e9:.2f} | {peak} |",
        f"| online step with the cut-off, counted as untruncated | {flops:,} "
        f"| {rate_kernel:,.0f} /s | {flops * rate_kernel / 1e9:.2f} (effective) "
        f"| {peak} |",
        f"| one recall (m = {M_UNITS}, d = 6, s = 3) | {recall_ops:,} | {1 / t_one:,.0f} /s "
        f"| {recall_ops / t_one / 1e9:.2f} | {peak} |",
        f"| one fused step of the app's default (m = {default_m}, d = {default_d}, two "
        f"completions) | {gated_ops:,} | {1 / t_predict:,.0f} /s "
        f"| {gated_ops / t_predict / 1e9:.2f} | {peak} |",
    ]


def kinematics_table() -> list[str]:
    """The 160-unit learned kinematics trained for 300,000 steps: time (the best of three
    trainings, which give the same model) and errors."""
    arm = Arm.load()
    fit_kinematics(arm, n_units=160, n_iter=2_000)  # compile
    trained = []
    seconds = best_time(lambda: trained.append(
        fit_kinematics(arm, n_units=160, n_iter=300_000, callback_every=15_000)), repeats=3)
    learned = trained[-1]
    q_test = kinematics_patterns(arm, 2000, np.random.default_rng([0, 3]))[:, :arm.n_joints]
    fk, ik = kinematics_errors(learned, arm, q_test)
    return [
        "### Learned kinematics (160 units, q = 7, d = 10, 300,000 steps)",
        "",
        "| training | FK mean | IK mean | targets |",
        "| ---: | ---: | ---: | ---: |",
        f"| {seconds:.2f} s | {fk.mean() * 1e3:.2f} mm | {ik.mean() * 1e3:.2f} mm "
        "| <= 2 s, <= 1.45 mm |",
    ]


def scaling_table() -> list[str]:
    """Kernel training rate and batch time as N (m = 20) and m (N = 1000) grow."""
    lines = [
        "### How cost grows",
        "",
        "| N | m | online kernel, patterns/s | us per step / m | batch, 30 epochs |",
        "| ---: | ---: | ---: | ---: | ---: |",
    ]
    for n_pairs, m in [(1_000, 20), (10_000, 20), (100_000, 20), (1_000, 10), (1_000, 40),
                       (1_000, 80), (1_000, 160)]:
        P = square_pairs(n_pairs)
        rate = online_rate(P, m, 50_000, driver.online_steps, repeats=3)
        lines.append(f"| {n_pairs:,} | {m} | {rate:,.0f} | {1e6 / rate / m:.3f} "
                     f"| {batch_time(P, m, 2):.3f} s |")
    return lines


def warm_up(P: np.ndarray) -> None:
    """Compile (or load from numba's cache) every kernel once."""
    model = NGPCA(n_units=4, n_components=Q, n_iter=50).fit(P[:50])
    recall = model.recall(np.eye(2 * POINT)[:, POINT:])
    recall.complete_one(P[0])
    recall.complete(P[:10])
    NGPCA(n_units=4, n_components=Q, n_epochs=2, solver="batch").fit(P[:50])
    window = fit_sequence(P[:200, :POINT], n_iter=100, n_units=4)
    Reproducer(window, P[0, :POINT]).predict()
    rollout(window, P[0, :POINT], 2)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--markdown", type=Path, metavar="PATH",
                        help="also write the tables as a Markdown page (the documentation's "
                             "Results pages)")
    args = parser.parse_args()
    with markdown_copy(args.markdown, "Speed against a Gaussian-mixture peer", INTRO):
        tables()


INTRO = ("Training and recall of this project against scikit-learn's "
         "`GaussianMixture(20, full)` with Gaussian mixture regression as its recall, on the "
         "pairs of a noisy 10 cm square (d = 6), the best of a few repeats after a warm-up "
         "(numba's compile time excluded). The machine has two cores shared with other "
         "work: the load average is part of every figure.")


def tables() -> None:
    """Print every table of the benchmark (a few minutes)."""
    start = time.perf_counter()
    load_before = os.getloadavg()[0]
    P = square_pairs(999)
    warm_up(P)
    print(f"{machine()}; numpy {np.__version__}, "
          f"numba {numba.__version__}, scikit-learn {sklearn.__version__}")
    print()
    print(f"load average at the start: {load_before:.2f}")
    print()
    print("\n".join(main_table(P)))
    print()
    print("\n".join(scaling_table()))
    print()
    print("\n".join(kinematics_table()))
    print()
    print(f"(whole run: {time.perf_counter() - start:.0f} s; load average before and after: "
          f"{load_before:.2f}, {os.getloadavg()[0]:.2f})")


if __name__ == "__main__":
    main()
