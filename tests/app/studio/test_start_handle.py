"""The arm's tip is the start handle: dragged anywhere, it is where Play starts."""

from __future__ import annotations

import numpy as np

from app.studio.panels.reproduce import START_FROM


def test_the_dragged_tip_is_where_the_next_reproduction_starts(trained_studio):
    studio = trained_studio
    studio.playback.play()
    studio.playback.pause()
    assert studio.playback.player is not None
    point = studio.arm.fk(studio.q) + np.array([0.0, 0.02, -0.01])
    studio.playback.start_from_tip(point)
    # the old reproduction is dropped; the panel says where the next one starts
    assert studio.playback.player is None and studio.playback.at_tip
    assert studio.panel.reproduce.start_from.value == START_FROM[2]
    assert "start at the arm's tip" in studio.panel.reproduce.play_status.content.lower()
    studio.playback.step()
    np.testing.assert_allclose(studio.playback.player.positions[0], point)
    # the panel's other starts still apply when chosen
    studio.playback.set_start(2.0, (1.0, 0.0, 1.0), False)
    assert not studio.playback.at_tip
    assert np.linalg.norm(studio.playback.start_point() - point) > 0.01


def test_the_tip_is_no_start_without_a_model(studio):
    studio.playback.start_from_tip(studio.arm.fk(studio.q))
    assert not studio.playback.at_tip and studio.playback.player is None
