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


#: Seconds between the lines of progress written where stderr is not a terminal (a pipe, a
#: CI log, ``2> log``), as tqdm does: a line at the start, one every this often, and the last.
LOG_EVERY = 5.0


def _is_terminal(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):  # no isatty, or a closed stream
        return False


def stderr_progress(label: str) -> Progress:
    """A ``progress(done, total)`` callback that draws a bar with the elapsed time on stderr.

    On a terminal the bar is redrawn in place; elsewhere (a pipe or a file) it is written as
    a line at the first call, then at most every :data:`LOG_EVERY` seconds, and at the end.
    """
    start = time.perf_counter()
    last_line: float | None = None

    def progress(done: int, total: int) -> None:
        nonlocal last_line
        now = time.perf_counter()
        bar = "#" * int(30 * done / max(total, 1))
        text = f"{label} [{bar:<30}] {done}/{total}, {now - start:.1f} s"
        finished = done >= total
        stream = sys.stderr
        if _is_terminal(stream):
            stream.write("\r" + text + ("\n" if finished else ""))
        elif finished or last_line is None or now - last_line >= LOG_EVERY:
            stream.write(text + "\n")
            last_line = now
        else:
            return
        stream.flush()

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
