"""
A skill from several demonstrations
===================================

The same motion shown five times, from different starts, to one goal: a hand's arc of 12 cm
in a plane, each take a little off the others near its start and at rest at both ends.
:func:`~ngpca.sequence.fit_motions` groups the five into one *skill* (it says why), trains
one NGPCA on all of them, so its units' ellipsoids span the tube where the takes agree, and
verifies it by leaving one take out at a time. Played from starts none of the takes began
at, the reproduction flows along the motion and comes to rest at the goal.
"""

import matplotlib.pyplot as plt
import numpy as np

from ngpca.sequence import fit_motions, rollout

rng = np.random.default_rng(3)
goal = np.array([0.30, 0.05, 0.0])
tau = np.linspace(0.0, 1.0, 300)
s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5  # minimum-jerk timing: at rest at both ends
demos, times = [], []
for _ in range(5):
    offset = np.r_[rng.uniform(-0.012, 0.012, 2), 0.0]  # each take starts a little apart
    arc = np.c_[-0.10 * (1 - s), 0.04 * np.sin(np.pi * s), np.zeros_like(s)]
    demos.append(goal + arc + offset * (1 - s)[:, None] ** 2)
    times.append(2.0 * tau * rng.uniform(0.9, 1.1))  # seconds

model = fit_motions(demos, times=times, names=[f"take {k + 1}" for k in range(5)])
print("\n".join(model.report.lines()))
skill = model.motions[0]
print(f"{skill.kind}: {len(skill.paths)} demonstrations, goal {np.round(skill.goal, 3)} m")

# %%
# Starts off every take, on a ring around their mean start, played until they rest.
centre = np.mean([X[0] for X in demos], axis=0)
angles = np.linspace(0.0, 2 * np.pi, 8, endpoint=False)
starts = centre + 0.015 * np.c_[np.cos(angles), np.sin(angles), np.zeros_like(angles)]
runs = [rollout(model, x0, n_steps=400) for x0 in starts]
ends = [1000 * np.linalg.norm(run.positions[-1] - goal) for run in runs]
print(f"ring starts end {min(ends):.2f}-{max(ends):.2f} mm from the goal")

# %%
# The skill's units (their position part, 2-sigma ellipses) are the tube of the takes.
estimator = model.estimator
fig, ax = plt.subplots(figsize=(7, 4))
t = np.linspace(0, 2 * np.pi, 60)
for c, W, lam, s2 in zip(estimator.centers_, estimator.components_, estimator.eigenvalues_,
                         estimator.sigma2_, strict=True):
    C = W @ np.diag(lam) @ W.T + s2 * (np.eye(len(c)) - W @ W.T)
    values, vectors = np.linalg.eigh(C[:2, :2])  # the current point's x, y
    ellipse = vectors @ (2 * np.sqrt(np.maximum(values, 0))[:, None] * [np.cos(t), np.sin(t)])
    ax.plot(c[0] + ellipse[0], c[1] + ellipse[1], color="tab:blue", lw=0.6, alpha=0.6)
for X in demos:
    ax.plot(X[:, 0], X[:, 1], color="0.6", lw=1.5)
for run in runs:
    ax.plot(run.positions[:, 0], run.positions[:, 1], color="tab:green", lw=1)
    ax.plot(*run.positions[0, :2], "k.", ms=6)
ax.plot(*goal[:2], "r*", ms=12, label="goal")
ax.set(xlabel="x (m)", ylabel="y (m)", aspect="equal",
       title="five takes (grey), the skill's units (blue), runs from new starts (green)")
ax.legend(loc="lower right", fontsize=8)
plt.show()
