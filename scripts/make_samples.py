"""Write the shipped sample demonstrations into static/ (square, circle, figure eight).

Each is 1000 samples at 0.08 s of four laps of a 10 cm shape in the vertical plane in front
of the MiniARM, with 2 mm noise in every coordinate (like the paper's Fig. 5).
Run: ``python scripts/make_samples.py``.
"""

from pathlib import Path

from ngpca.datasets import SHAPES, make_demonstration
from ngpca.io import save_demo

STATIC = Path(__file__).resolve().parents[1] / "static"

if __name__ == "__main__":
    for seed, shape in enumerate(SHAPES):
        t, X, _ = make_demonstration(shape, seed=seed)
        save_demo(STATIC / f"{shape}.csv", t, X)
        print(f"wrote {STATIC / f'{shape}.csv'} ({len(t)} samples)")
