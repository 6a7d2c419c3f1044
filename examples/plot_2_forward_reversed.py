"""
Forward and reversed from one model
===================================

One model plays the motion both ways: forward, each step completes the next point from the
current ones (eq. 15-17); reversed, the constraint is turned round and it completes the
previous point (eq. 21). The reproduction runs in real time: every step takes the time the
demonstration took there (``Rollout.times``).
"""

import matplotlib.pyplot as plt

from app.resources import load_sample
from ngpca.sequence import distance_to_path, fit_sequence, rollout

t, X = load_sample("square")
model = fit_sequence(X, t=t, seed=0)
forward = rollout(model, X[0], n_steps=200)
backward = rollout(model, X[0], n_steps=200, reverse=True)
print(f"forward: {forward.times[-1]:.1f} s for 200 steps; the demonstration took "
      f"{t[-1]:.1f} s for {len(t)} samples")
print(f"largest distance from the demonstration: forward "
      f"{1000 * distance_to_path(forward.positions, X).max():.1f} mm, reversed "
      f"{1000 * distance_to_path(backward.positions, X).max():.1f} mm")

# %%
fig, axes = plt.subplots(1, 2, figsize=(9, 4.2), sharey=True)
for ax, run, name in zip(axes, (forward, backward), ("forward", "reversed"), strict=True):
    ax.plot(X[:, 1], X[:, 2], color="0.75", lw=3, label="demonstration")
    ax.plot(run.positions[:, 1], run.positions[:, 2], color="tab:green", lw=1, label=name)
    step = 12  # an arrow every 12 steps shows the direction
    for a, b in zip(run.positions[:-step:step], run.positions[step::step], strict=True):
        ax.annotate("", b[1:], a[1:], arrowprops={"arrowstyle": "->", "color": "tab:green"})
    ax.plot(*run.positions[0, 1:], "ko", label="start")
    ax.set(xlabel="y (m)", aspect="equal", title=name)
    ax.legend(loc="lower right", fontsize=8)
axes[0].set_ylabel("z (m)")
plt.show()
