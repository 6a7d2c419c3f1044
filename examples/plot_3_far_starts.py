"""
Far starts: DDR 2 to 1000
=========================

Start the reproduction far from the learned path, at a distance-over-dimension ratio
(DDR, eq. 20) of 2, 10, 100 and 1000, in a few directions, and count the steps until it is
within E_th = 1 mm of the path (eq. 19): the paper's Table 2. With the paper's completion
everywhere (``support=None``) a far start comes back over tens of steps; with the
reproduction's support (the default) a point beyond a unit's 99.9 % region is completed from
the region's edge and is by the path in a step or two.
"""

import matplotlib.pyplot as plt
import numpy as np

from app.resources import load_sample
from ngpca.sequence import (
    carried_paths,
    distance_to_path,
    fit_sequence,
    rollout,
    start_at_ddr,
    steps_to_reach,
)

t, X = load_sample("circle")
model = fit_sequence(X, t=t, seed=0)
path = carried_paths(model)[0]  # the prepared path the model learned
directions = np.random.default_rng(0).normal(size=(4, 3))
ratios = (2, 10, 100, 1000)

fig, axes = plt.subplots(1, 2, figsize=(9, 4), sharey=True)
for ax, support, name in zip(axes, (None, "default"), ("paper's completion", "with the support"),
                             strict=True):
    options = {"support": None} if support is None else {}
    for ratio, color in zip(ratios, plt.cm.viridis(np.linspace(0, 0.9, len(ratios))),
                            strict=True):
        steps = []
        for i, direction in enumerate(directions):
            run = rollout(model, start_at_ddr(path, ratio, direction), 60, **options)
            ax.semilogy(distance_to_path(run.positions, path), color=color, lw=0.8,
                        label=f"DDR {ratio}" if i == 0 else None)
            steps.append(steps_to_reach(run.positions, path))
        print(f"{name}, DDR {ratio}: steps to within E_th {steps}")
    ax.axhline(1e-3, color="k", ls=":", lw=1)
    ax.set(xlabel="step", title=name)
    ax.legend(fontsize=8)
axes[0].set_ylabel("distance to the path (m); E_th dotted")
plt.show()
