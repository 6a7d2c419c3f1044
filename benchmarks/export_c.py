"""The exported C header: speed on this machine against Python, and its footprint on a
Cortex-M4.

Trains the app's default model (square sample, ``fit_sequence`` defaults: 30 units, d = 12,
windows of 4), exports it in double and in single precision, and

- times a reproduction step (predict + observe, identity plant, memory test included) of
  tests/c/harness.c built with ``cc -O2`` against ``ngpca.sequence.Reproducer``;
- builds a small translation unit with ``arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb
  -mfloat-abi=hard -mfpu=fpv4-sp-d16 -Os -c`` and prints ``.text``, ``.rodata``, ``.bss``
  (arm-none-eabi-size), an upper bound on the stack (-fstack-usage: every function's frame
  summed) and the external symbols it needs.

Run ``python benchmarks/export_c.py`` from the repository root (about 10 s).
"""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from ngpca.export_c import export_header
from ngpca.io import load_demo
from ngpca.sequence import Reproducer, fit_sequence

ROOT = Path(__file__).resolve().parents[1]
HARNESS = ROOT / "tests" / "c" / "harness.c"
C_STEPS = 200_000
PY_STEPS = 3_000
ARM_FLAGS = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16", "-Os",
             "-std=c99", "-Wall", "-Wextra", "-Wdouble-promotion", "-Werror", "-pedantic", "-c",
             "-fstack-usage"]
ARM_UNIT = """\
#include "model.h"
ngpca_reproducer ngpca_state;  /* the only RAM besides the stack (.bss) */

void start(const ngpca_real x0[NGPCA_POINT], int reverse)
{
    ngpca_reproducer_init(&ngpca_state, x0, reverse);
}

int step(ngpca_real next[NGPCA_POINT])  /* identity plant: observe what was predicted */
{
    const int winner = ngpca_reproducer_predict(&ngpca_state, next);
    ngpca_reproducer_observe(&ngpca_state, next);
    return winner;
}

ngpca_real seconds(int winner)  /* the step's demonstrated duration */
{
    return ngpca_step_seconds(&ngpca_state, winner);
}

int complete(const ngpca_real p[NGPCA_DIM], const unsigned char known[NGPCA_DIM],
             ngpca_real z[NGPCA_DIM])
{
    return ngpca_complete(p, known, z);
}
"""


def python_us_per_step(model, x0) -> float:
    """Microseconds per predict + observe of :class:`Reproducer` (compiled recall)."""
    reproducer = Reproducer(model, x0)
    for _ in range(100):  # warm-up (numba compilation, caches)
        reproducer.observe(reproducer.predict()[0])
    best = np.inf
    for _ in range(3):
        start = time.perf_counter()
        for _ in range(PY_STEPS):
            reproducer.observe(reproducer.predict()[0])
        best = min(best, time.perf_counter() - start)
    return best / PY_STEPS * 1e6


def c_us_per_step(header: str, folder: Path, x0) -> tuple[float, int]:
    """Microseconds per step of the harness built with cc -O2, and sizeof(ngpca_reproducer)."""
    (folder / "model.h").write_text(header)
    exe = folder / "harness"
    subprocess.run(["cc", "-std=c99", "-O2", "-I", str(folder), "-o", str(exe), str(HARNESS)],
                   check=True)
    args = [str(exe), "time", str(C_STEPS), *(repr(float(v)) for v in x0)]
    seconds = min(float(subprocess.run(args, check=True, capture_output=True,
                                       text=True).stdout) for _ in range(3))
    size = int(subprocess.run([str(exe), "sizes"], check=True, capture_output=True,
                              text=True).stdout)
    return seconds * 1e6, size


def arm_footprint(header: str, folder: Path) -> dict:
    """Section sizes, stack bound and undefined symbols of the Cortex-M4 object."""
    (folder / "model.h").write_text(header)
    (folder / "unit.c").write_text(ARM_UNIT)
    obj = folder / "unit.o"
    subprocess.run(["arm-none-eabi-gcc", *ARM_FLAGS, "-I", str(folder), "-o", str(obj),
                    str(folder / "unit.c")], check=True, cwd=folder)
    table = subprocess.run(["arm-none-eabi-size", "-A", str(obj)], check=True,
                           capture_output=True, text=True).stdout
    sections = {m[1]: int(m[2]) for m in re.finditer(r"^(\.\w+)\s+(\d+)", table, re.M)}
    frames = [int(line.split("\t")[1]) for line in (folder / "unit.su").read_text().splitlines()]
    undefined = subprocess.run(["arm-none-eabi-nm", "-u", str(obj)], check=True,
                               capture_output=True, text=True).stdout.split()
    return {"text": sections.get(".text", 0), "rodata": sections.get(".rodata", 0),
            "bss": sections.get(".bss", 0), "data": sections.get(".data", 0),
            "stack": sum(frames), "undefined": [s for s in undefined if s != "U"]}


def main() -> None:
    _, X = load_demo(ROOT / "static" / "square.csv")
    model = fit_sequence(X)
    x0 = X[0]
    estimator = model.estimator
    print(f"default model: m = {estimator.n_units}, d = {estimator.n_features_in_}, "
          f"q = {estimator.n_components}, window {model.window}")
    py = python_us_per_step(model, x0)
    print(f"Python Reproducer: {py:.2f} us/step")
    arm = shutil.which("arm-none-eabi-gcc") is not None
    with tempfile.TemporaryDirectory() as tmp:
        for float32 in (False, True):
            name = "float32" if float32 else "double"
            header = export_header(model, float32)
            folder = Path(tmp) / name
            folder.mkdir()
            us, size = c_us_per_step(header, folder, x0)
            print(f"C ({name}, cc -O2): {us:.3f} us/step, {py / us:.0f}x Python; "
                  f"sizeof(ngpca_reproducer) = {size} B")
            if not arm:
                continue
            fp = arm_footprint(header, folder)
            flash = fp["text"] + fp["rodata"] + fp["data"]
            ram = fp["bss"] + fp["data"] + fp["stack"]
            print(f"Cortex-M4 -Os ({name}): .text {fp['text']} B, .rodata {fp['rodata']} B, "
                  f".bss {fp['bss']} B, .data {fp['data']} B, stack <= {fp['stack']} B; "
                  f"flash {flash} B, RAM {ram} B; fits 64 KB / 20 KB: "
                  f"{flash <= 65536 and ram <= 20480}; needs {' '.join(fp['undefined'])}")
    if not arm:
        print("arm-none-eabi-gcc not found: no Cortex-M4 sizes (apt-get install "
              "gcc-arm-none-eabi)")


if __name__ == "__main__":
    main()
