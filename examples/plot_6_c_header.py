"""
The C header driven from a small C program
==========================================

``ngpca-studio export`` (or :func:`ngpca.export_c.write_header`) writes a model as one C99
header: the model as constant tables, the reproduction as inline functions, no dynamic
memory, no I/O. Here a twenty-line C program includes it, plays the motion for 300 steps
with the identity plant and prints the positions; the Python reproduction gives the same
points. It is compiled with ``cc`` when there is one (without it, only the Python side is
drawn).
"""

import shutil
import subprocess
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from app.resources import load_sample
from ngpca.export_c import write_header
from ngpca.sequence import fit_sequence, rollout

PROGRAM = r"""
#include <stdio.h>
#include <stdlib.h>
#include "model.h"

int main(int argc, char **argv)
{
    ngpca_reproducer r;
    ngpca_real x[NGPCA_POINT];
    int i, step, steps = argc > 1 ? atoi(argv[1]) : 0;
    for (i = 0; i < NGPCA_POINT; ++i) x[i] = (ngpca_real)strtod(argv[2 + i], NULL);
    ngpca_reproducer_init(&r, x, 0);                /* 0: forward, 1: reversed (eq. 21) */
    for (step = 0; step < steps; ++step) {
        int winner = ngpca_reproducer_predict(&r, x); /* the next point, eq. 15 */
        ngpca_reproducer_observe(&r, x);              /* identity plant: measured = target */
        printf("%.17g %.17g %.17g %d %.6f\n", (double)x[0], (double)x[1], (double)x[2],
               winner, (double)ngpca_step_seconds(&r, winner));
    }
    return 0;
}
"""

t, X = load_sample("figure_eight")
model = fit_sequence(X, t=t, seed=0)
steps = 300
python = rollout(model, X[0], n_steps=steps).positions[1:]

compiler = shutil.which("cc")
if compiler:
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        write_header(model, folder / "model.h")
        (folder / "main.c").write_text(PROGRAM)
        subprocess.run([compiler, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic",
                        "main.c", "-o", "play"], cwd=folder, check=True)
        printed = subprocess.run([str(folder / "play"), str(steps), *(f"{v:.17g}" for v in X[0])],
                                 check=True, capture_output=True, text=True).stdout
    c = np.array([line.split()[:3] for line in printed.splitlines()], dtype=float)
    print(f"largest difference between C and Python over {steps} steps: "
          f"{np.abs(c - python).max():.1e} m")
else:
    c = None
    print("no C compiler (cc): only the Python reproduction is drawn")

# %%
fig, ax = plt.subplots(figsize=(6, 4))
ax.plot(python[:, 1], python[:, 2], color="tab:blue", lw=4, alpha=0.4, label="Python rollout")
if c is not None:
    ax.plot(c[:, 1], c[:, 2], color="k", lw=0.8, label="C header, cc -O2")
ax.set(xlabel="y (m)", ylabel="z (m)", aspect="equal", title="the same reproduction in C")
ax.legend(fontsize=8)
plt.show()
