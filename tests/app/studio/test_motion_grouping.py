"""Which motion each demonstration shows, in the studio's document: set by "Record again" or
the Motion dropdown, kept through removal, restore and a restart."""

from __future__ import annotations

import json

import numpy as np
import pytest

from app.studio.data_dir import Session
from app.studio.document import AUTO, OWN, Demonstration, StudioState


def demo(name: str, motion: str = AUTO, kind: str = "recording") -> Demonstration:
    t = np.arange(20) * 0.08
    X = np.c_[np.linspace(0.2, 0.3, 20), np.zeros(20), np.full(20, 0.2)]
    return Demonstration(name=name, t=t, X=X, kind=kind, motion=motion)


def kept(*demos: Demonstration) -> StudioState:
    state = StudioState()
    for d in demos:
        state.add(d)
    return state


def test_a_new_demonstration_is_grouped_automatically():
    state = kept(demo("a"), demo("b"))
    assert state.motion_groups() == ([], [0, 1])
    assert state.motion_of(1) == [1]


def test_record_again_links_a_demonstration_to_another_and_chains_join():
    a = demo("a")
    b = demo("b", motion=a.key)
    c = demo("c", motion=b.key)  # recorded again from b: still a's motion
    state = kept(a, demo("other"), b, c)
    assert state.motion_groups() == ([[0, 2, 3]], [1])
    assert state.motion_of(3) == [0, 2, 3] and state.motion_of(1) == [1]


def test_own_motion_is_a_group_of_one_and_not_automatic():
    state = kept(demo("a"), demo("b", motion=OWN))
    assert state.motion_groups() == ([[1]], [0])


def test_set_motion_changes_only_that_demonstration_and_refuses_unknown_keys():
    state = kept(demo("a"), demo("b"), demo("c"))
    before = state.demos[0]
    state.set_motion(2, state.demos[0].key)
    assert state.demos[0] is before  # the target is not changed
    assert state.motion_groups() == ([[0, 2]], [1])
    with pytest.raises(ValueError, match="no kept demonstration"):
        state.set_motion(1, "deadbeef")
    with pytest.raises(ValueError, match="no demonstration number 4"):
        state.set_motion(3, OWN)
    assert state.motion_groups() == ([[0, 2]], [1])  # the last good grouping is kept
    state.set_motion(2, AUTO)
    assert state.motion_groups() == ([], [0, 1, 2])


def test_a_demonstration_is_not_the_same_motion_as_itself():
    d = demo("a")
    with pytest.raises(ValueError, match="itself"):
        Demonstration(name="a", t=d.t, X=d.X, key=d.key, motion=d.key)
    with pytest.raises(ValueError, match="motion must be"):
        demo("a", motion="not a key!")


def test_groups_are_limited_to_the_demonstrations_asked_for():
    a = demo("a")
    state = kept(a, demo("b", motion=a.key), demo("c"))
    assert state.motion_groups([1, 2]) == ([], [1, 2])  # b's link leads outside
    assert state.motion_groups([0, 1]) == ([[0, 1]], [])


def test_removing_the_linked_one_leaves_the_other_automatic_and_restore_relinks():
    a = demo("a")
    state = kept(a, demo("b", motion=a.key))
    state.remove(0)
    assert state.motion_groups() == ([], [0])
    state.restore_removed()
    assert [d.name for d in state.demos] == ["a", "b"]
    assert state.motion_groups() == ([[0, 1]], [])


def test_undo_of_a_recording_made_again_takes_its_link_with_it():
    a = demo("a", kind="sample")
    state = kept(a, demo("again", motion=a.key))
    state.undo_recording()
    assert state.motion_groups() == ([], [0])
    state.restore_removed()
    assert state.motion_groups() == ([[0, 1]], [])


def test_the_grouping_survives_a_restart(tmp_path):
    a = demo("a")
    demos = [a, demo("b", motion=a.key), demo("c", motion=OWN), demo("d")]
    Session(tmp_path).save(demos, 1, [])
    restored = Session(tmp_path).restore()
    assert restored.problems == []
    assert [d.motion for d in restored.demos] == [AUTO, a.key, OWN, AUTO]
    state = StudioState()
    state.reopen(restored.demos, restored.active)
    assert state.motion_groups() == ([[0, 1], [2]], [3])


def test_an_old_session_file_without_motions_loads_as_automatic(tmp_path):
    Session(tmp_path).save([demo("a"), demo("b")], 0, [])
    index = json.loads((tmp_path / "session.json").read_text())
    for entry in index["demos"]:
        del entry["motion"]  # as written before motions were kept
    (tmp_path / "session.json").write_text(json.dumps(index))
    restored = Session(tmp_path).restore()
    assert restored.problems == [] and [d.motion for d in restored.demos] == [AUTO, AUTO]


def test_a_damaged_motion_entry_is_reported_and_the_demonstration_kept(tmp_path):
    Session(tmp_path).save([demo("a"), demo("b")], 0, [])
    index = json.loads((tmp_path / "session.json").read_text())
    index["demos"][1]["motion"] = ["not", "a", "key"]
    (tmp_path / "session.json").write_text(json.dumps(index))
    restored = Session(tmp_path).restore()
    assert [d.name for d in restored.demos] == ["a", "b"]
    assert restored.demos[1].motion == AUTO
    assert len(restored.problems) == 1 and "'b'" in restored.problems[0]


def record(studio, again: bool = False) -> None:
    """A short recording, the arm turned by hand meanwhile (Record or Record again)."""
    import time

    studio.recording.start(0.02, again=again)
    for _ in range(20):
        with studio.state.lock:
            q = studio.q.copy()
            q[0] += 0.01
            studio.plant.arm_plant.reset(q)
        time.sleep(0.01)
    time.sleep(0.2)
    studio.recording.stop()


def test_record_again_shows_the_selected_motion_once_more_and_survives_a_restart(studio):
    from app.studio.server import start

    record(studio)
    first = studio.state.active_demo
    assert first.motion == AUTO
    record(studio, again=True)
    again = studio.state.active_demo
    assert again.kind == "recording" and again.motion == first.key
    assert studio.state.motion_of(2) == [1, 2]
    assert "One motion with 2. Recording 1" in studio.panel.teach.demo_info.content
    assert studio.panel.teach.motion.value == "same as 2. Recording 1"
    assert len(studio.scene.demo_colors_shown) == 2  # both drawn, each in its own colour
    studio.demos.undo_recording()  # Undo drops it, its link with it
    assert studio.state.motion_groups() == ([], [0, 1])
    studio.demos.restore()
    assert studio.state.motion_of(2) == [1, 2]
    studio.stop()
    reopened = start(port=0, data_dir=studio.session.data_dir)
    try:
        assert reopened.state.motion_groups() == ([[1, 2]], [0])
    finally:
        reopened.stop()


def test_the_motion_dropdown_groups_and_a_bad_choice_keeps_the_grouping(studio):
    record(studio)
    record(studio)
    labels = list(studio.panel.teach.motion.options)
    assert labels[:2] == ["found when training", "its own"]
    studio.demos.set_motion(labels.index("same as 1. Square"))
    assert studio.state.motion_groups() == ([[0, 2]], [1])
    studio.demos.set_motion(99)
    assert studio.told[-1][0] == "Motion not changed"
    assert studio.state.motion_groups() == ([[0, 2]], [1])
    studio.demos.set_motion(1)  # its own
    assert studio.state.motion_groups() == ([[2]], [0, 1])
    assert studio.panel.teach.motion.value == "its own"


def test_record_again_needs_a_selected_demonstration(studio):
    studio.demos.clear()
    studio.recording.start(0.02, again=True)
    assert not studio.recording.running
    assert studio.told[-1][0] == "Nothing to record again"


def test_the_user_grouping_leaves_the_rest_to_the_automatic_one(tmp_path):
    from app.studio.actions.training import UserGrouping
    from ngpca.io import load_demo
    from tests.helpers.files import skill_demonstrations

    arcs = [Demonstration(path.name, *load_demo(path))
            for path in skill_demonstrations(tmp_path, k=3)]
    line = demo("line")
    demos = [line, *arcs]
    assert UserGrouping([], [0, 1, 2, 3]).groups(demos) is None  # all automatic
    # the line on its own; the three arcs found to be one motion
    assert UserGrouping([[0]], [1, 2, 3]).groups(demos) == [[0], [1, 2, 3]]
    # two arcs grouped by hand: the third left alone is a path
    assert UserGrouping([[1, 3]], [0, 2]).groups(demos) == [[0], [1, 3], [2]]


@pytest.mark.slow
def test_training_all_kept_learns_the_users_skill_beside_a_path_and_draws_both(studio,
                                                                               tmp_path):
    from app.studio.actions.training import TrainingSetup
    from tests.helpers.files import skill_demonstrations
    from tests.helpers.waiting import wait_trained

    files = skill_demonstrations(tmp_path, k=3)
    for path in files:
        studio.files.upload_demo(path.name, path.read_bytes())
    for index in (2, 3):  # the second and third arc: the same motion as the first
        studio.demos.select(index)
        studio.demos.set_motion(list(studio.panel.teach.motion.options).index(
            f"same as 2. {files[0].name}"))
    setup = studio.panel.train.training_setup()
    studio.training.start(TrainingSetup(setup.settings, {**setup.params, "n_iter": 3000},
                                        all_demos=True))
    wait_trained(studio)
    model = studio.state.learned.model
    assert [(m.kind, len(m.paths)) for m in model.motions] == [("path", 1), ("skill", 3)]
    skill = model.motions[1]
    assert skill.units is None  # kept beside the square's units, and drawn with them
    assert studio.scene.units_shown == len(model.estimator.centers_) + \
        len(skill.skill.model.centers_)
    keys = [d.key for d in studio.state.demos]
    assert studio.state.learned.trained_on == keys  # one per learned path, in their order
    assert "one skill, as given" in studio.panel.train.report.content
    # nothing is lost on a restart: the grouping, the skill beside the path, its tube
    from app.studio.server import start

    shown = studio.scene.units_shown
    studio.stop()
    reopened = start(port=0, data_dir=studio.session.data_dir)
    try:
        again = reopened.state.learned
        assert [(m.kind, len(m.paths)) for m in again.model.motions] == [("path", 1),
                                                                          ("skill", 3)]
        assert again.trained_on == keys and reopened.scene.units_shown == shown
        assert reopened.state.motion_groups() == ([[1, 2, 3]], [0])
    finally:
        reopened.stop()


def test_restore_takes_back_a_motion_change_and_then_the_removal_before_it():
    a = demo("a")
    state = kept(a, demo("b"), demo("c", motion=OWN))
    state.remove(1)  # b goes: [a, c]
    state.set_motion(1, a.key)  # c: its own -> same as a
    assert state.motion_groups() == ([[0, 1]], [])
    assert state.next_restore() == "motion"
    back = state.restore_removed()
    assert [d.name for d in back] == ["c"] and back[0].motion == OWN
    assert state.motion_groups() == ([[1]], [0]) and state.active == 1
    assert state.next_restore() == "removal"
    state.restore_removed()  # b comes back at its place
    assert [d.name for d in state.demos] == ["a", "b", "c"]
    assert state.next_restore() is None and state.restore_removed() == []


def test_setting_the_motion_a_demonstration_already_shows_leaves_nothing_to_take_back():
    state = kept(demo("a"), demo("b"))
    state.set_motion(1, AUTO)
    assert state.next_restore() is None


def test_a_motion_change_in_the_studio_is_undone_by_restore(studio, data_dir):
    studio.demos.load_sample("circle")
    square, circle = studio.state.demos
    studio.told.clear()
    studio.demos.set_motion(2)  # after "found when training" and "its own": "same as 1. Square"
    assert studio.state.active_demo.motion == square.key
    assert studio.panel.teach.motion.value == "same as 1. Square"
    assert studio.told[-1][0] == "Motion changed" and "Restore" in studio.told[-1][1]
    studio.demos.restore()
    assert studio.state.active_demo.key == circle.key
    assert studio.state.active_demo.motion == AUTO
    assert studio.panel.teach.motion.value == "found when training"
    assert studio.told[-1][0] == "Restored" and "from before" in studio.told[-1][1]
    saved = Session(data_dir).restore()
    assert [d.motion for d in saved.demos] == [AUTO, AUTO]  # the undo is saved too
