"""
The ellipsoids of a learned figure eight
========================================

Train a sequence model on the shipped figure eight and draw each unit as the studio does:
the 2-sigma ellipse of its Gaussian over the current point (the top-left block of
``C_j = W_j Lambda_j W_j^T + sigma_j^2 (I - W_j W_j^T)``, the inverse of eq. 11's
``D_j``), with an arrow from the centre's current point ``c_in`` to its next point
``c_out``: where the unit moves a point in one step (eq. 15).
"""

import matplotlib.pyplot as plt
import numpy as np

from app.resources import load_sample
from ngpca.sequence import fit_sequence, point_dim

t, X = load_sample("figure_eight")  # seconds, metres: the studio's sample
model = fit_sequence(X, t=t, seed=0)  # smoothing, resampling, windows of 4 points, eq. 1-7
estimator = model.estimator  # the NGPCA the sequence model holds
print(f"{estimator.n_units} units, d = {estimator.centers_.shape[1]}, "
      f"q = {estimator.n_components}")

# %%
# The demonstration lies in a vertical plane in front of the arm (x fixed): draw y and z.
k = point_dim(model)  # 3: the coordinates of one point
W, lam, sigma2 = estimator.components_, estimator.eigenvalues_, estimator.sigma2_
C = (W * lam[:, None, :]) @ W.transpose(0, 2, 1)
C += sigma2[:, None, None] * (np.eye(W.shape[1]) - W @ W.transpose(0, 2, 1))
plane = [1, 2]  # y, z
fig, ax = plt.subplots(figsize=(6, 5))
ax.plot(X[:, 1], X[:, 2], color="0.6", lw=1, label="demonstration")
angle = np.linspace(0, 2 * np.pi, 100)
for c, cov in zip(estimator.centers_, C, strict=True):
    block = cov[np.ix_(plane, plane)]
    values, vectors = np.linalg.eigh(block)
    ellipse = vectors @ (2 * np.sqrt(values)[:, None] * [np.cos(angle), np.sin(angle)])
    ax.plot(c[plane[0]] + ellipse[0], c[plane[1]] + ellipse[1], color="tab:blue", lw=0.8)
    start, end = c[plane], c[[k + plane[0], k + plane[1]]]
    ax.annotate("", end, start, arrowprops={"arrowstyle": "->", "color": "tab:red"})
ax.set(xlabel="y (m)", ylabel="z (m)", aspect="equal",
       title=f"{estimator.n_units} units: 2-sigma ellipses and one step each")
ax.legend(loc="upper right")
plt.show()
