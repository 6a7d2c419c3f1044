"""Fixtures shared by the whole suite: an in-process studio (trained or not) and the shipped
square learned once per session. Helpers that are not fixtures live in ``tests/helpers``."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from app.resources import load_sample
from app.studio.app import Studio
from app.studio.server import start
from ngpca.sequence import SequenceModel, fit_sequence
from tests.helpers.waiting import train_quickly


@pytest.fixture
def data_dir(tmp_path) -> Path:
    """A data directory that does not exist yet: the studio makes it."""
    return tmp_path / "data"


@pytest.fixture
def studio(data_dir, request) -> Iterator[Studio]:
    """The studio on a free port over ``data_dir``; stopped after the test.

    Every notification it shows is also kept as ``(title, body)`` in ``studio.told``. In
    tests marked ``browser`` it renders without environment map or shadows, which software
    WebGL draws slowly."""
    running = start(port=0, data_dir=data_dir,
                    fast_render=request.node.get_closest_marker("browser") is not None)
    told: list[tuple[str, str]] = []
    notify = running.ctx.notify

    def keep(client, title, body, error=False):
        told.append((title, body))
        return notify(client, title, body, error=error)

    running.ctx.notify = keep
    running.told = told
    yield running
    running.stop()


@pytest.fixture
def trained_studio(studio) -> Studio:
    """The studio after a short training (3,000 steps) on its starting square."""
    train_quickly(studio)
    return studio


@pytest.fixture(scope="session")
def trained_square() -> SequenceModel:
    """The shipped square learned with ``fit_sequence``'s defaults (do not modify it)."""
    return fit_sequence(load_sample("square")[1])
