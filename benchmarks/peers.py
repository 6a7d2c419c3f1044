"""The field's methods for one motion shown several times, run in the same process on the same
data as the project (``benchmarks/lasa.py``).

* :class:`GMRField`: ``gmr``'s Gaussian mixture over (x, xdot), regressed as a velocity field
  x -> xdot (GMR) and integrated (the SEDS family without its stability constraints);
* :class:`DMPPeer`: ``movement_primitives``' DMP trained on the demonstrations' mean, run from
  the new start to the goal;
* :class:`ProMPPeer`: ``movement_primitives``' ProMP trained on the demonstrations and
  conditioned on the start.

Each has ``fit(demos, times)`` and ``reproduce(start) -> (positions (n, D), times (n,))``.
"""

from __future__ import annotations

import numpy as np

#: Every peer sees the demonstrations thinned to every this many samples (LASA has 1000 per
#: demonstration; a mixture's EM on 7000 points takes 5 s on this machine, on 700 about 1).
THIN = 10
#: At most this many EM steps, from k-means++ centres (gmr's default: 100 from random ones,
#: 55 s of a benchmark run's 84 on one motion under load).
EM_ITERATIONS = 30
#: Integration and output period of the peers, seconds (the demonstrations' is about 3 ms).
PERIOD = 0.01
#: A run lasts this many times the demonstrations' longest duration.
RUN_TIME = 1.5


def time_normalised(demos, times, n: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """Every demonstration resampled at ``n`` equal fractions of its own duration, shape
    (K, n, D), and the mean duration."""
    out = []
    for X, t in zip(demos, times, strict=True):
        u = (t - t[0]) / (t[-1] - t[0])
        grid = np.linspace(0.0, 1.0, n)
        out.append(np.column_stack([np.interp(grid, u, X[:, k]) for k in range(X.shape[1])]))
    return np.array(out), float(np.mean([t[-1] - t[0] for t in times]))


class GMRField:
    """GMM + GMR velocity field (``gmr``), integrated by Euler steps of ``PERIOD``."""

    name = "GMM+GMR"

    def __init__(self, n_components: int = 10, seed: int = 0):
        self.n_components, self.seed = n_components, seed

    def fit(self, demos, times) -> GMRField:
        from gmr import GMM

        X, V = [], []
        for P, t in zip(demos, times, strict=True):
            X.append(P[::THIN])
            V.append(np.gradient(P, t, axis=0)[::THIN])
        X, V = np.vstack(X), np.vstack(V)
        self.D = X.shape[1]
        self.gmm = GMM(n_components=self.n_components, random_state=self.seed)
        self.gmm.from_samples(np.hstack([X, V]), n_iter=EM_ITERATIONS,
                              init_params="kmeans++")
        self.duration = RUN_TIME * max(t[-1] - t[0] for t in times)
        self._regression()
        return self

    def _regression(self) -> None:
        """The mixture's per-component pieces of GMR, computed once: the weights' Gaussians
        over x and each component's linear regression of xdot on x (what ``gmm.predict``
        computes at every call, 40 times slower)."""
        D = self.D
        means, covs = self.gmm.means, self.gmm.covariances
        self._mx, self._mv = means[:, :D], means[:, D:]
        Sxx, Svx = covs[:, :D, :D], covs[:, D:, :D]
        self._Pxx = np.linalg.inv(Sxx)
        self._B = Svx @ self._Pxx
        self._log_norm = (np.log(self.gmm.priors) - 0.5 * np.linalg.slogdet(Sxx)[1])

    def velocity(self, x: np.ndarray) -> np.ndarray:
        """GMR's conditional mean of xdot given x (D,)."""
        dx = x[None] - self._mx
        log_w = self._log_norm - 0.5 * np.einsum("ki,kij,kj->k", dx, self._Pxx, dx)
        w = np.exp(log_w - log_w.max())
        w /= w.sum()
        return w @ (self._mv + np.einsum("kij,kj->ki", self._B, dx))

    def reproduce(self, start) -> tuple[np.ndarray, np.ndarray]:
        n = int(round(self.duration / PERIOD))
        Y = np.empty((n + 1, self.D))
        Y[0] = start
        for i in range(n):
            Y[i + 1] = Y[i] + PERIOD * self.velocity(Y[i])
        return Y, np.arange(n + 1) * PERIOD


class DMPPeer:
    """A DMP (``movement_primitives``) imitating the mean of the time-normalised
    demonstrations, started at the new start with the demonstrations' goal."""

    name = "DMP"

    def __init__(self, n_weights_per_dim: int = 50):
        self.n_weights = n_weights_per_dim

    def fit(self, demos, times) -> DMPPeer:
        from movement_primitives.dmp import DMP

        Y, duration = time_normalised(demos, times)
        mean = Y.mean(axis=0)
        self.goal = np.mean([X[-1] for X in demos], axis=0)
        self.duration = duration
        self.dmp = DMP(n_dims=mean.shape[1], execution_time=duration, dt=PERIOD,
                       n_weights_per_dim=self.n_weights)
        self.dmp.imitate(np.linspace(0.0, duration, len(mean)), mean)
        return self

    def reproduce(self, start) -> tuple[np.ndarray, np.ndarray]:
        self.dmp.configure(start_y=np.asarray(start, dtype=float), goal_y=self.goal)
        # run for the execution time it was trained for: beyond it this version's
        # integration of the forcing term leaves the goal again (Angle: 18 mm off at 4 s)
        T, Y = self.dmp.open_loop()
        return np.asarray(Y), np.asarray(T)


class ProMPPeer:
    """A ProMP (``movement_primitives``) over the time-normalised demonstrations,
    conditioned on the start at phase 0; its mean trajectory, over the mean duration."""

    name = "ProMP"

    def __init__(self, n_weights_per_dim: int = 20):
        self.n_weights = n_weights_per_dim

    def fit(self, demos, times) -> ProMPPeer:
        from movement_primitives.promp import ProMP

        Y, duration = time_normalised(demos, times)
        self.duration = duration
        self.T = np.linspace(0.0, 1.0, Y.shape[1])
        self.promp = ProMP(n_dims=Y.shape[2], n_weights_per_dim=self.n_weights)
        self.promp.imitate(np.tile(self.T, (len(Y), 1)), Y)
        return self

    def reproduce(self, start) -> tuple[np.ndarray, np.ndarray]:
        D = len(start)
        conditioned = self.promp.condition_position(np.asarray(start, dtype=float),
                                                    y_cov=1e-10 * np.eye(D), t=0.0, t_max=1.0)
        return conditioned.mean_trajectory(self.T), self.T * self.duration


PEERS = {"gmr": GMRField, "dmp": DMPPeer, "promp": ProMPPeer}
