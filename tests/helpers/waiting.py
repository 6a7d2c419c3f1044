"""Polling helpers for tests that wait on a background thread (training, playing, a tab)."""

from __future__ import annotations

import time
from collections.abc import Callable


def wait_until(condition: Callable[[], object], timeout: float = 30.0,
               what: str = "condition") -> object:
    """Poll ``condition`` until it returns something truthy; fail after ``timeout`` s."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.02)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def wait_trained(studio, timeout: float = 180.0) -> None:
    """Wait until the studio holds a learned model and no training is running.

    The timeout only guards against a training that never ends: an unverified model climbs
    the whole retraining ladder, which on a loaded 2-core machine takes minutes."""
    wait_until(lambda: studio.state.learned is not None and not studio.training.running,
               timeout=timeout, what="training")


def train_quickly(studio, iterations: int = 3000) -> None:
    """Train the studio's current setup for ``iterations`` steps and wait for the model."""
    studio.panel.train.iterations.value = iterations
    studio.training.start(studio.panel.train.training_setup())
    wait_trained(studio)
