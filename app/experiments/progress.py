"""Progress on the terminal for long runs (training, experiment sweeps)."""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

Progress = Callable[[int, int], object]

#: Seconds without progress before a slow start is explained (:func:`slow_start_notice`).
SLOW_START = 3.0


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


@contextmanager
def slow_start_notice(text: str, after: float = SLOW_START) -> Iterator[Callable[[], None]]:
    """Write ``text`` on stderr, on a line of its own, if ``after`` seconds pass in the block
    before the ``started()`` it yields is called: what the run is waiting for (a first
    training compiles its kernels for most of a minute, which would otherwise look like a
    hang). Nothing is written once the block is left, however it is left.
    """
    notice = threading.Timer(after, lambda: print(text, file=sys.stderr, flush=True))
    notice.daemon = True
    notice.start()
    try:
        yield notice.cancel
    finally:
        notice.cancel()
