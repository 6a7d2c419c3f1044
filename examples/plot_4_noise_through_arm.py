"""
Feedback noise e through the arm
================================

The closed loop of Fig. 2: the model's next point goes to the arm's inverse kinematics, the
commanded joint values ``theta_hat`` are perturbed, ``theta = theta_hat (1 + e (rand - 1/2))``
(eq. 18), and the forward kinematics of ``theta`` is the measured position fed back. The
model keeps the arm on the motion up to a large ``e``: the paper's Fig. 7.
"""

import matplotlib.pyplot as plt
import numpy as np

from app.arm.kinematics import Arm
from app.arm.plant import ArmPlant
from app.resources import load_sample
from ngpca.sequence import distance_to_path, fit_sequence, rollout

t, X = load_sample("figure_eight")  # placed in front of the shipped MiniARM
model = fit_sequence(X, t=t, seed=0)
arm = Arm.load()  # the MiniARM

fig, axes = plt.subplots(1, 3, figsize=(11, 3.8), sharey=True)
for ax, e in zip(axes, (0.0, 0.05, 0.2), strict=True):
    run = rollout(model, X[0], n_steps=250, plant=ArmPlant(arm), noise=e,
                  rng=np.random.default_rng(0))
    error = 1000 * np.median(distance_to_path(run.positions, X))
    ax.plot(X[:, 1], X[:, 2], color="0.75", lw=3)
    ax.plot(run.positions[:, 1], run.positions[:, 2], color="tab:purple", lw=0.8)
    ax.set(xlabel="y (m)", aspect="equal", title=f"e = {e}: median {error:.1f} mm off")
    print(f"e = {e}: median distance from the demonstration {error:.2f} mm")
axes[0].set_ylabel("z (m)")
plt.show()
