"""Speed benchmarks of NGPCA Studio against a Gaussian-mixture peer; prints markdown tables.

Run as ``python benchmarks/run.py`` (about a minute). The data is a planted trajectory: a
noisy 10 cm square (2 mm noise, 1000 samples, :func:`ngpca.datasets.make_demonstration`)
turned into the paper's pairs ``(x_i, x_{i+1})`` (eq. 12), so d = 6. Every figure is the
best of a few repeats after a warm-up, so numba's compile time is excluded. The peer is
scikit-learn's ``GaussianMixture(20, covariance_type="full")`` with Gaussian mixture
regression (GMR) as its recall, precomputed and in numpy.
"""

from __future__ import annotations

import os
import platform
import time
from collections.abc import Callable

import numba
import numpy as np
import sklearn
from sklearn.mixture import GaussianMixture

from ngpca import NGPCA, _online_kernel, online
from ngpca.datasets import make_demonstration
from ngpca.sequence import fit_sequence, pairs, rollout

M_UNITS, Q = 20, 2
POINT = 3  # a pattern is two 3-D points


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


def online_rate(P: np.ndarray, m: int, n_steps: int, steps, repeats: int = 5) -> float:
    """Training patterns per second of ``steps`` (an ``online_steps``) from a fresh state."""
    rng = np.random.default_rng(0)
    order = rng.integers(0, len(P), n_steps)
    t = np.arange(n_steps)
    eps_t = online.Schedule(0.5, 0.001, n_steps)(t)
    rho_t = online.Schedule(2.0, 0.01, n_steps)(t)
    floor = 1e-9 * float(P.var(axis=0).mean())
    start = online.initial_units(P, m, Q, np.random.default_rng(1))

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


def main_table(P: np.ndarray) -> list[str]:
    """This project's figures on the 999 square pairs, and the peer's as ratios."""
    n_pairs = len(P)
    rate_numpy = online_rate(P, M_UNITS, 2_000, online.online_steps)
    rate_kernel = online_rate(P, M_UNITS, 200_000, _online_kernel.online_steps)
    t_batch = batch_time(P, M_UNITS)
    t_online_fit = best_time(lambda: NGPCA(n_units=M_UNITS, n_components=Q).fit(P))

    model = NGPCA(n_units=M_UNITS, n_components=Q).fit(P)
    M = np.eye(2 * POINT)[:, POINT:]
    recall = model.recall(M)
    p = np.r_[P[0, :POINT], np.zeros(POINT)]
    t_one = per_call(lambda: recall.complete_one(p), 20_000)
    rng = np.random.default_rng(2)
    many = np.c_[P[rng.integers(0, n_pairs, 100_000), :POINT], np.zeros((100_000, POINT))]
    t_many = best_time(lambda: recall.complete(many))
    t_rollout = best_time(lambda: rollout(model, P[0, :POINT], 1_000))
    model_bytes = sum(a.nbytes for a in (model.centers_, model.components_,
                                         model.eigenvalues_, model.sigma2_))
    cache_bytes = sum(a.nbytes for r in model._recall_cache.values()
                      for a in (r.A, r.G, r.log_terms, r.centers, r.M))

    _, demo, _ = make_demonstration("square", seed=0)
    t_default_fit = best_time(lambda: fit_sequence(demo), repeats=3)
    default_model = fit_sequence(demo)
    t_default_rollout = best_time(lambda: rollout(default_model, demo[0], 1_000))

    gmm = GaussianMixture(M_UNITS, covariance_type="full", random_state=0)
    t_gmm = best_time(lambda: gmm.fit(P))
    gmr = GMR(gmm, POINT)
    x = P[0, :POINT]
    t_gmr = per_call(lambda: gmr.step(x), 20_000)

    return [
        f"### This project (m = {M_UNITS}, d = 6, q = {Q}, N = {n_pairs} pairs)",
        "",
        "| measure | figure | target |",
        "| --- | ---: | ---: |",
        f"| online training, numpy reference | {rate_numpy:,.0f} patterns/s | |",
        f"| online training, numba kernel | {rate_kernel:,.0f} patterns/s | >= 200,000 |",
        f"| batch training, 30 epochs | {n_pairs * 30 / t_batch:,.0f} patterns/s "
        f"({t_batch:.3f} s) | < 0.2 s |",
        f"| online fit, 30,000 steps (kernel, end to end) | {t_online_fit:.3f} s | |",
        f"| recall, `complete_one` | {t_one * 1e6:.2f} us/step | < 10 us |",
        f"| recall, batch `complete` of 100,000 | {1e5 / t_many:,.0f} completions/s "
        "| > 2,000,000 |",
        f"| rollout, 1,000 steps (`ngpca.sequence.rollout`) | {t_rollout * 1e3:.1f} ms | |",
        f"| memory, model arrays + recall cache | {model_bytes:,} + {cache_bytes:,} bytes | |",
        f"| the app's default: `fit_sequence` on the square sample (30 units, windows of 4, "
        f"d = 12, 20,000 steps, preprocessing included) | {t_default_fit:.3f} s | < 0.5 s |",
        f"| the app's default: 1,000-step rollout (memory gate: two recalls a step) "
        f"| {t_default_rollout * 1e3:.1f} ms | |",
        "",
        "### Peer: scikit-learn GaussianMixture(20, full) + GMR",
        "",
        "| measure | peer | this project | peer / this project |",
        "| --- | ---: | ---: | ---: |",
        f"| fit on the {n_pairs} pairs vs online NGPCA fit | {t_gmm:.3f} s "
        f"| {t_online_fit:.3f} s | {t_gmm / t_online_fit:.2f} |",
        f"| fit on the {n_pairs} pairs vs batch NGPCA fit | {t_gmm:.3f} s "
        f"| {t_batch:.3f} s | {t_gmm / t_batch:.2f} |",
        f"| one recall step (GMR, precomputed numpy) vs `complete_one` | {t_gmr * 1e6:.2f} us "
        f"| {t_one * 1e6:.2f} us | {t_gmr / t_one:.2f} |",
    ]


def scaling_table() -> list[str]:
    """Kernel training rate and batch time as N (m = 20) and m (N = 1000) grow."""
    lines = [
        "### How cost grows",
        "",
        "| N | m | online kernel, patterns/s | batch, 30 epochs |",
        "| ---: | ---: | ---: | ---: |",
    ]
    for n_pairs, m in [(1_000, 20), (10_000, 20), (100_000, 20), (1_000, 10), (1_000, 40),
                       (1_000, 160)]:
        P = square_pairs(n_pairs)
        rate = online_rate(P, m, 50_000, _online_kernel.online_steps, repeats=3)
        lines.append(f"| {n_pairs:,} | {m} | {rate:,.0f} | {batch_time(P, m, 3):.3f} s |")
    return lines


def warm_up(P: np.ndarray) -> None:
    """Compile (or load from numba's cache) every kernel once."""
    model = NGPCA(n_units=4, n_components=Q, n_iter=50).fit(P[:50])
    recall = model.recall(np.eye(2 * POINT)[:, POINT:])
    recall.complete_one(P[0])
    recall.complete(P[:10])


def main() -> None:
    start = time.perf_counter()
    load_before = os.getloadavg()[0]
    P = square_pairs(999)
    warm_up(P)
    print("## NGPCA Studio benchmarks")
    print()
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs; "
          f"python {platform.python_version()}, numpy {np.__version__}, "
          f"numba {numba.__version__}, scikit-learn {sklearn.__version__}")
    print()
    print("\n".join(main_table(P)))
    print()
    print("\n".join(scaling_table()))
    print()
    print(f"(whole run: {time.perf_counter() - start:.0f} s; load average before and after: "
          f"{load_before:.2f}, {os.getloadavg()[0]:.2f})")


if __name__ == "__main__":
    main()
