"""Progress on the terminal for long runs (training, experiment sweeps)."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable

Progress = Callable[[int, int], object]


def stderr_progress(label: str) -> Progress:
    """A ``progress(done, total)`` callback that draws a bar with the elapsed time on stderr."""
    start = time.perf_counter()

    def progress(done: int, total: int) -> None:
        bar = "#" * int(30 * done / max(total, 1))
        sys.stderr.write(f"\r{label} [{bar:<30}] {done}/{total}, "
                         f"{time.perf_counter() - start:.1f} s")
        if done >= total:
            sys.stderr.write("\n")
        sys.stderr.flush()

    return progress
