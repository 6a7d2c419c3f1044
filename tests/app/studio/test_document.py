"""The studio's shared document (app.studio.document)."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from app.studio.document import Demonstration, StudioState


def demo(name: str, kind: str = "recording", n: int = 20) -> Demonstration:
    t = np.arange(n) * 0.08
    X = np.c_[np.linspace(0.2, 0.3, n), np.zeros(n), np.full(n, 0.2)]
    return Demonstration(name=name, t=t, X=X, kind=kind)


def test_summary_gives_size_duration_and_extent():
    d = demo("line", n=11)
    assert d.summary() == "11 points, 0.8 s, extent 10.0 cm"


def test_unknown_kind_is_refused():
    with pytest.raises(ValueError, match="kind"):
        demo("x", kind="dream")


def test_adding_selects_the_new_demonstration():
    state = StudioState()
    state.add(demo("a"))
    state.add(demo("b"))
    assert state.active == 1 and state.active_demo.name == "b"
    assert state.names() == ["1. a", "2. b"]


def test_undo_removes_only_the_last_recording():
    state = StudioState()
    for d in (demo("rec1"), demo("square", "sample"), demo("rec2"), demo("up", "upload")):
        state.add(d)
    assert state.undo_recording().name == "rec2"
    assert [d.name for d in state.demos] == ["rec1", "square", "up"]
    assert state.active_demo.name == "up"
    assert state.undo_recording().name == "rec1"
    assert state.undo_recording() is None
    assert [d.name for d in state.demos] == ["square", "up"]


def test_undo_of_the_active_recording_selects_its_neighbour():
    state = StudioState()
    for d in (demo("square", "sample"), demo("rec"), demo("circle", "sample")):
        state.add(d)
    state.select(1)
    state.undo_recording()
    assert state.active_demo.name == "circle"


def test_clear_forgets_demonstrations_but_not_the_model():
    state = StudioState()
    state.add(demo("a"))
    state.learned = object()
    assert len(state.clear()) == 1
    assert state.demos == [] and state.active is None and state.active_demo is None
    assert state.learned is not None


def test_select_out_of_range_says_how_many_are_kept():
    state = StudioState()
    state.add(demo("a"))
    with pytest.raises(ValueError, match="1 are kept"):
        state.select(3)


def test_find_matches_name_and_kind():
    state = StudioState()
    state.add(demo("square", "sample"))
    assert state.find("square", "sample") == 0
    assert state.find("square", "upload") is None


def test_concurrent_adds_and_undos_keep_the_list_consistent():
    state = StudioState()

    def work():
        for _ in range(200):
            with state.lock:
                state.add(demo("r"))
                state.undo_recording()
                state.add(demo("r"))

    threads = [threading.Thread(target=work) for _ in range(4)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert len(state.demos) == 800 and state.active == 799
