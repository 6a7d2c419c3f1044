"""Background jobs of the studio: one stoppable thread per kind of work.

Training, playback, recording and the experiment sweeps each run on a :class:`Worker`, so
the GUI callbacks return at once and the panel stays responsive.
"""

from __future__ import annotations

import threading
import time
import traceback
from collections.abc import Callable

Job = Callable[[threading.Event], None]


class Worker:
    """Runs one job at a time on a daemon thread; a job watches its stop event.

    Parameters
    ----------
    name : str
        Thread name (shows in tracebacks).
    on_error : callable, optional
        ``on_error(exception)`` if a job raises; the default prints the traceback.
    """

    def __init__(self, name: str, on_error: Callable[[BaseException], None] | None = None):
        self.name = name
        self.on_error = on_error
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()

    @property
    def running(self) -> bool:
        """Whether a job is running."""
        thread = self._thread
        return thread is not None and thread.is_alive()

    def start(self, job: Job) -> bool:
        """Start ``job(stop_event)`` unless one is running; returns whether it started."""
        with self._lock:
            if self.running:
                return False
            self._stop = threading.Event()
            self._thread = threading.Thread(target=self._run, args=(job, self._stop),
                                            name=self.name, daemon=True)
            self._thread.start()
            return True

    def _run(self, job: Job, stop: threading.Event) -> None:
        try:
            job(stop)
        except BaseException as exc:  # a background job must never die silently
            if self.on_error is None:
                traceback.print_exc()
            else:
                self.on_error(exc)

    def stop(self, wait: bool = False, timeout: float = 5.0) -> None:
        """Ask the running job to stop; optionally wait for it (not from the job itself)."""
        self._stop.set()
        thread = self._thread
        if wait and thread is not None and thread is not threading.current_thread():
            thread.join(timeout)


def repeat(stop: threading.Event, period: Callable[[], float], tick: Callable[[], bool]) -> None:
    """Call ``tick()`` every ``period()`` seconds until it returns False or ``stop`` is set.

    The period is read before every wait, so a speed slider takes effect at once; the time
    ``tick`` takes counts toward the period.
    """
    while not stop.is_set():
        started = time.perf_counter()
        if not tick():
            return
        stop.wait(max(0.0, period() - (time.perf_counter() - started)))
