"""The IK and the closed loop on several arms: the MiniARM and published ones.

For each arm: the end effector chosen (the tip of the longest actuated chain), the square the
samples are drawn on (:func:`app.arm.workspace.workspace_placement`), then

* IK on random reachable targets (``fk`` of uniform configurations within the limits,
  continuous joints over one turn): success rate (error <= 0.1 mm), mean error, time per
  target; from ``home`` (cold) and from the true configuration perturbed by 0.3 rad (warm,
  as when following a path);
* the noise experiment (Fig. 7, ``ngpca-studio experiment noise --urdf ...``): the square
  sample placed for the arm, learned with the defaults, reproduced for 400 steps through
  the arm with e = 0 and e = 0.1 (eq. 18 on the joints); the arm's mean distance from the
  path, forward and reversed averaged.

The published arms come from the ``example-robot-data`` wheel (a test extra). Run
``PYTHONPATH=. python benchmarks/arms.py`` from the repository root.
"""

from __future__ import annotations

import importlib.metadata
import time
from pathlib import Path

import numpy as np

from app.arm.kinematics import Arm
from app.arm.workspace import placed_sample, sample_placement
from app.experiments.sweeps import noise_sweep
from app.resources import miniarm_urdf
from ngpca.preprocess import prepare
from ngpca.sequence import SequenceSettings, fit_sequence

N_TARGETS = 300
TOL = 1e-4
PUBLISHED = {"Franka Panda": "panda_description/urdf/panda.urdf",
             "UR5": "ur_description/urdf/ur5_robot.urdf",
             "xArm7": "xarm_description/urdf/xarm7.urdf",
             "Kinova Jaco2 (6 DOF)": "kinova_description/robots/kinova.urdf"}


def arms() -> dict[str, Path]:
    """The MiniARM, and the published arms if example-robot-data is installed."""
    out = {"MiniARM": miniarm_urdf()}
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        print("example-robot-data is not installed: the MiniARM only")
        return out
    root = Path(dist.locate_file("cmeel.prefix/share/example-robot-data/robots"))
    return out | {name: root / file for name, file in PUBLISHED.items()}


def ik_benchmark(arm: Arm, warm: bool, seed: int = 0) -> tuple[float, float, float]:
    """Success rate, mean error (m) and mean solve time (s) on random reachable targets."""
    rng = np.random.default_rng(seed)
    low, high = arm.sampling_bounds()
    Q = rng.uniform(low, high, size=(N_TARGETS, arm.n_joints))
    targets = arm.fk(Q)
    starts = np.clip(Q + rng.uniform(-0.3, 0.3, Q.shape), arm.lower, arm.upper) if warm \
        else [None] * N_TARGETS
    errors, start = [], time.perf_counter()
    for target, q0 in zip(targets, starts, strict=True):
        errors.append(arm.ik(target, q0, tol=TOL).error)
    elapsed = (time.perf_counter() - start) / N_TARGETS
    errors = np.array(errors)
    return float(np.mean(errors <= TOL)), float(errors.mean()), elapsed


def noise_distances(arm: Arm) -> dict[float, float]:
    """The arm's mean distance from the square sample's path at e = 0 and 0.1, metres."""
    _, X = placed_sample("square", sample_placement(arm))
    model = fit_sequence(X, seed=0)
    path = prepare(X, SequenceSettings().preprocessing)[0]
    rows = noise_sweep(model, path, levels=(0.0, 0.1), arm=arm, seed=0)
    return {e: float(np.mean([r["mean_dist_m"] for r in rows if r["noise"] == e]))
            for e in (0.0, 0.1)}


def main() -> None:
    print("| arm | n | end effector | square (cm) | IK cold: success, mean err (mm), ms | "
          "IK warm: success, mean err (mm), ms | path dist e=0 / e=0.1 (mm) |")
    print("|---|---:|---|---:|---|---|---|")
    for name, path in arms().items():
        arm = Arm.load(path)
        placement = sample_placement(arm)
        cells = []
        for warm in (False, True):
            rate, err, dt = ik_benchmark(arm, warm)
            cells.append(f"{rate * 100:.1f} %, {err * 1000:.2f}, {dt * 1000:.2f}")
        dist = noise_distances(arm)
        print(f"| {name} | {arm.n_joints} | `{arm.ee_link}` | {placement.size * 100:.1f} | "
              f"{cells[0]} | {cells[1]} | {dist[0.0] * 1000:.2f} / {dist[0.1] * 1000:.2f} |",
              flush=True)


if __name__ == "__main__":
    main()
