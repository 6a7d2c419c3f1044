"""Progress on the terminal for long runs (training, experiment sweeps)."""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable

Progress = Callable[[int, int], object]

#: Seconds without progress before a slow start is explained (:func:`stderr_progress`).
SLOW_START = 3.0


def stderr_progress(label: str, slow_start: str = "", after: float = SLOW_START) -> Progress:
    """A ``progress(done, total)`` callback that draws a bar with the elapsed time on stderr.

    ``slow_start``, if given, is written on a line of its own when ``after`` seconds pass
    before the first call: what the run is waiting for (a first training compiles its
    kernels for most of a minute, which would otherwise look like a hang).
    """
    start = time.perf_counter()
    notice = None
    if slow_start:
        notice = threading.Timer(after, lambda: print(slow_start, file=sys.stderr, flush=True))
        notice.daemon = True
        notice.start()

    def progress(done: int, total: int) -> None:
        if notice is not None:
            notice.cancel()
        bar = "#" * int(30 * done / max(total, 1))
        sys.stderr.write(f"\r{label} [{bar:<30}] {done}/{total}, "
                         f"{time.perf_counter() - start:.1f} s")
        if done >= total:
            sys.stderr.write("\n")
        sys.stderr.flush()

    return progress
