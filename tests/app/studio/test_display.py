"""What the studio shows, without a browser: readable units, the moved motion's reach, the
training replay, the model's own paths on restart."""

from __future__ import annotations

import numpy as np
import pytest

from app.studio.panels.reproduce import ddr_from_slider, slider_from_ddr
from app.studio.server import start
from app.studio.texts import length, placement_status


@pytest.mark.parametrize(("metres", "text"), [(0.00041, "0.41 mm"), (0.0999, "99.90 mm"),
                                             (0.237, "23.7 cm"), (135.47626, "135.48 m"),
                                             (float("inf"), "∞")])
def test_distances_read_in_mm_cm_or_m(metres, text):
    assert length(metres) == text


def test_the_ddr_slider_is_log10_of_the_ddr():
    for ddr in (0.1, 1.0, 10.0, 1000.0):
        assert ddr_from_slider(slider_from_ddr(ddr)) == pytest.approx(ddr)
    assert slider_from_ddr(1e6) == 3.0 and slider_from_ddr(0.0) == -1.0


def test_a_path_moved_out_of_reach_is_marked_before_playing(trained_studio):
    trained_studio.relocation.move_to([0.0, 0.05, 0.03])
    assert trained_studio.scene.ghost_shown and trained_studio.scene.unreachable_shown == 0
    assert "reaches all of it" in trained_studio.panel.reproduce.place_status.content
    trained_studio.relocation.move_to([0.0, 0.0, 0.45])  # far above the arm
    path = trained_studio.state.learned.paths[0]
    assert trained_studio.scene.unreachable_shown == len(path) - 1
    assert "100% of the moved path is out of the arm's reach" in \
        trained_studio.panel.reproduce.place_status.content
    np.testing.assert_allclose(trained_studio.playback.reference_path(), path + [0.0, 0.0, 0.45])
    trained_studio.relocation.move_to(np.zeros(3))
    assert not trained_studio.scene.ghost_shown and not np.any(trained_studio.playback.offset)
    with pytest.raises(ValueError, match="offset P_d"):
        trained_studio.relocation.move_to([np.nan, 0.0, 0.0])


def test_placement_status_wording():
    assert "Drag" in placement_status(np.zeros(3), 0.0)
    assert "(+1.0, -2.0, +0.0) cm" in placement_status([0.01, -0.02, 0.0], 0.0)
    assert "25% of the moved path" in placement_status([0.01, 0.0, 0.0], 0.25)


def test_the_replay_redraws_a_snapshot_and_play_ends_on_the_trained_units(trained_studio):
    snapshots = trained_studio.replay.snapshots()
    assert len(snapshots) >= 2
    trained_studio.replay.show(0)
    np.testing.assert_allclose(trained_studio.scene.unit_centers, snapshots.centers[0][:, :3])
    assert trained_studio.panel.train.replay_slider.value == 1
    trained_studio.replay.show_trained()
    np.testing.assert_allclose(trained_studio.scene.unit_centers,
                               trained_studio.state.learned.model.estimator.centers_[:, :3],
                               atol=1e-5)


def test_a_restart_keeps_the_models_own_paths(tmp_path, trained_studio):
    own = [p.copy() for p in trained_studio.state.learned.paths]
    data_dir = trained_studio.session.data_dir
    trained_studio.demos.clear()  # the demonstration it learned is gone
    trained_studio.stop()
    again = start(port=0, data_dir=data_dir)
    try:
        paths = again.state.learned.paths
        assert len(paths) == 1
        np.testing.assert_allclose(paths[0], own[0])
        assert again.replay.snapshots() is not None
    finally:
        again.stop()
