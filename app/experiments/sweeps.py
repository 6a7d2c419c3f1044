"""The paper's experiments: far starts (Table 2, Fig. 9), feedback noise (Fig. 7) and the
learned kinematics (the abstract, Hoffmann 2003).

The sweeps return rows (one dict per configuration); :mod:`app.experiments.reports` makes
their tables, figures and CSV, and :mod:`app.experiments.registry` names the experiments
that ``ngpca-studio experiment ddr|noise|kinematics`` runs. The browser app's Experiments
panel calls :func:`ddr_sweep` and :func:`noise_sweep` itself.

Where the arm is measured. Eq. 18 perturbs the *feedback* ``theta``: the arm itself goes to
``theta_hat``, i.e. to the commanded target (within the IK tolerance); only what the pattern
constructor reads back (eq. 13) is off. The arm's trajectory is therefore the start point
followed by the targets the model commanded, and the steps to reach the path (eq. 19) and the
arm's distance to it are measured on that trajectory; the measured (fed-back) positions are
reported beside it in the noise sweep. On the measured positions, a 1 mm threshold (E_th)
would count the luck of a noise draw landing in a 1 mm tube, not the model's convergence.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from app.arm.kinematics import Arm
from app.arm.learned_kinematics import (
    KINEMATICS_DEFAULTS,
    KINEMATICS_SAMPLES,
    fit_kinematics,
    kinematics_errors,
    kinematics_patterns,
)
from app.arm.plant import ReachAwarePlant
from app.experiments.progress import Progress
from ngpca.preprocess import extent
from ngpca.sequence import (
    SUPPORT,
    Rollout,
    SequenceModel,
    coverage,
    distance_to_path,
    rollout,
    start_at_ddr,
    steps_to_reach,
)

#: Radius, as a fraction of the path's maximum dimension (eq. 20), within which the
#: reproduction must pass a point of the path for the point to count as covered.
COVERAGE_RADIUS = 0.05


# -- the sweeps -------------------------------------------------------------------------
class _CountingPlant(ReachAwarePlant):
    """A :class:`ReachAwarePlant` that counts the steps it spent out of the arm's reach."""

    def __init__(self, arm: Arm):
        super().__init__(arm)
        self.steps_outside = 0

    def __call__(self, target, noise: float = 0.0, rng=None) -> np.ndarray:
        measured = super().__call__(target, noise, rng)
        self.steps_outside += self.outside_reach
        return measured


def arm_trajectory(x0, result: Rollout) -> np.ndarray:
    """Where the arm actually was: ``x0`` then the commanded targets, shape (n_steps + 1, D)."""
    return np.vstack([np.asarray(x0, dtype=float), result.targets])


def unit_directions(n: int, dim: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` directions uniform on the unit sphere in ``dim`` dimensions, shape (n, dim)."""
    v = rng.standard_normal((n, dim))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def ddr_sweep(model: SequenceModel, path, ratios: Sequence[float] = (2, 10, 100, 1000),
              n_directions: int = 8, noise: float = 0.1, arm: Arm | None = None, seed: int = 0,
              n_steps: int = 300, progress: Progress | None = None,
              support: float | None = SUPPORT) -> list[dict]:
    """Table 2 / Fig. 9: steps to reach the path from far starts, noiseless and noisy.

    For every ratio, ``n_directions`` start points at that DDR (eq. 20) in random directions
    (the same for every ratio, fixed by ``seed``) are reproduced forward for ``n_steps``
    steps, without feedback noise (the paper's ``n``) and with ``e = noise`` (``n10``,
    eq. 18). A start reaches the path when the arm comes within E_th of it (eq. 19). With
    the reproduction's ``support`` (the default) a far start comes straight back, in a step
    or two from any DDR; ``support=None`` is the paper's completion everywhere, whose steps
    grow with the distance as Table 2's.

    Parameters
    ----------
    model : SequenceModel
        A sequence model (:func:`ngpca.sequence.fit_sequence`).
    path : array-like, shape (N, D)
        The learned path (:func:`ngpca.preprocess.prepare` of the demonstration).
    ratios : sequence of float
        DDR values.
    n_directions : int
    noise : float
        ``e`` of eq. 18 for the noisy runs.
    arm : Arm, optional
        Reproduce through :class:`app.arm.plant.ReachAwarePlant` (open loop while out of reach,
        eq. 18 on the joints inside it); default the identity plant.
    seed : int
    n_steps : int
    progress : callable, optional
        ``progress(done, total)`` after every reproduction.
    support : float or None
        :class:`~ngpca.sequence.Reproducer`'s.

    Returns
    -------
    list of dict
        One row per (ratio, noise): ``ddr``, ``noise``, ``steps_mean`` (over the starts that
        reached; NaN if none), ``steps_min``, ``steps_max``, ``reached`` (fraction of starts),
        ``n_starts``, ``outside_reach_mean`` (steps the target was out of the arm's reach,
        0 without an arm).
    """
    path = np.asarray(path, dtype=float)
    directions = unit_directions(n_directions, path.shape[1], np.random.default_rng([seed, 0]))
    levels = (0.0, float(noise))
    total, done, rows = len(ratios) * len(levels) * n_directions, 0, []
    for i, ratio in enumerate(ratios):
        for k, e in enumerate(levels):
            steps, outside = [], []
            for j, direction in enumerate(directions):
                x0 = start_at_ddr(path, ratio, direction)
                plant = None if arm is None else _CountingPlant(arm)
                result = rollout(model, x0, n_steps, plant=plant, noise=e,
                                 rng=np.random.default_rng([seed, 1, i, k, j]),
                                 support=support)
                steps.append(steps_to_reach(arm_trajectory(x0, result), path))
                outside.append(0 if plant is None else plant.steps_outside)
                done += 1
                if progress is not None:
                    progress(done, total)
            rows.append({"ddr": float(ratio), "noise": e, **_steps_summary(steps),
                         "outside_reach_mean": float(np.mean(outside))})
    return rows


def _steps_summary(steps: list[int | None]) -> dict:
    """Mean, min, max of the reached starts' steps, the fraction reached and the count."""
    reached = np.array([s for s in steps if s is not None], dtype=float)
    if len(reached) == 0:
        reached = np.array([np.nan])
    return {"steps_mean": float(np.mean(reached)), "steps_min": float(np.min(reached)),
            "steps_max": float(np.max(reached)),
            "reached": sum(s is not None for s in steps) / len(steps), "n_starts": len(steps)}


def noise_sweep(model: SequenceModel, path, levels: Sequence[float] = (0.0, 0.05, 0.1, 0.15),
                arm: Arm | None = None, seed: int = 0, n_steps: int = 400,
                progress: Progress | None = None) -> list[dict]:
    """Fig. 7: reproduction under feedback noise, forward (eq. 16-17) and reversed (eq. 21).

    Every reproduction starts at the path's first point and runs ``n_steps`` steps with
    feedback error ``e`` (eq. 18).

    Parameters
    ----------
    model : SequenceModel
    path : array-like, shape (N, D)
        The learned path.
    levels : sequence of float
        Values of ``e``.
    arm : Arm, optional
        Reproduce through :class:`app.arm.plant.ReachAwarePlant` (eq. 18 on the joints); default
        the identity plant (eq. 18 on the position).
    seed : int
    n_steps : int
    progress : callable, optional
        ``progress(done, total)`` after every reproduction.

    Returns
    -------
    list of dict
        One row per (level, direction): ``noise``, ``direction`` ("forward" or "reverse"),
        ``mean_dist_m`` and ``max_dist_m`` (the arm's distance to the path), the same of the
        measured positions (``mean_measured_m``, ``max_measured_m``), and ``coverage``: the
        fraction of the path passed within :data:`COVERAGE_RADIUS` of its size by the second
        half of the arm's trajectory (near 1: it kept going round).
    """
    path = np.asarray(path, dtype=float)
    radius = COVERAGE_RADIUS * extent(path)
    total, done, rows = 2 * len(levels), 0, []
    for i, e in enumerate(levels):
        for k, direction in enumerate(("forward", "reverse")):
            result = rollout(model, path[0], n_steps, reverse=direction == "reverse",
                             plant=None if arm is None else ReachAwarePlant(arm),
                             noise=float(e),
                             rng=np.random.default_rng([seed, 2, i, k]))
            traj = arm_trajectory(path[0], result)
            dist = distance_to_path(traj, path)
            measured = distance_to_path(result.positions, path)
            rows.append({"noise": float(e), "direction": direction,
                         "mean_dist_m": float(dist.mean()), "max_dist_m": float(dist.max()),
                         "mean_measured_m": float(measured.mean()),
                         "max_measured_m": float(measured.max()),
                         "coverage": coverage(traj[len(traj) // 2:], path, radius)})
            done += 1
            if progress is not None:
                progress(done, total)
    return rows


def kinematics_sweep(arm: Arm, unit_counts: Sequence[int] = (10, 40, 160),
                     n_samples: int = KINEMATICS_SAMPLES, n_test: int = 2000,
                     n_iter: int = KINEMATICS_DEFAULTS["n_iter"], seed: int = 0,
                     progress: Progress | None = None) -> list[dict]:
    """Learned forward and inverse kinematics errors against the number of units.

    For each unit count, :func:`app.arm.learned_kinematics.fit_kinematics` learns ``(theta, x)``
    from ``n_samples`` configurations; the errors are measured on ``n_test`` held-out ones
    (:func:`app.arm.learned_kinematics.kinematics_errors`).

    Parameters
    ----------
    arm : Arm
    unit_counts : sequence of int
    n_samples, n_test, n_iter : int
        Training patterns, test configurations, NGPCA training steps.
    seed : int
    progress : callable, optional
        ``progress(done, total)`` in training steps, over all unit counts.

    Returns
    -------
    list of dict
        One row per unit count: ``n_units``, ``fk_mean_m``, ``fk_p95_m``, ``ik_mean_m``,
        ``ik_p95_m`` (metres; p95 the 95th percentile).
    """
    q_test = kinematics_patterns(arm, n_test, np.random.default_rng([seed, 3]))[:, :arm.n_joints]
    total, rows = n_iter * len(unit_counts), []
    for i, m in enumerate(unit_counts):
        def callback(step, _model, base=i * n_iter):
            if progress is not None:
                progress(base + step, total)

        learned = fit_kinematics(arm, n_units=m, n_samples=n_samples, seed=seed, n_iter=n_iter,
                                 callback=callback, callback_every=max(n_iter // 20, 1))
        fk, ik = kinematics_errors(learned, arm, q_test)
        rows.append({"n_units": int(m), "fk_mean_m": float(fk.mean()),
                     "fk_p95_m": float(np.percentile(fk, 95)), "ik_mean_m": float(ik.mean()),
                     "ik_p95_m": float(np.percentile(ik, 95))})
    return rows
