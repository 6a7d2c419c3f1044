"""The studio against hostile files: damaged data directories start, refused uploads say
what the file is not (and only that), and removing demonstrations can be taken back
(issue 10)."""

from __future__ import annotations

import numpy as np
import pytest

from app.resources import load_sample
from app.studio.data_dir import Session
from app.studio.document import Demonstration
from app.studio.server import start
from app.studio.upload_toasts import UploadToasts
from tests.helpers.waiting import wait_trained, wait_until


def _square() -> Demonstration:
    t, X = load_sample("square")
    return Demonstration(name="my take", t=t, X=X, kind="recording")


def _saved_data_dir(path) -> Session:
    first = start(port=0, data_dir=path)
    try:
        first.demos.load_sample("circle")
        first.training.start(first.panel.train.training_setup())
        wait_until(lambda: first.state.learned is not None and not first.training.running,
                   what="training")
    finally:
        first.server.stop()
    return Session(path)


DAMAGE = {
    "random bytes": lambda p: p.write_bytes(np.random.default_rng(0).bytes(3000)),
    "truncated": lambda p: p.write_bytes(p.read_bytes()[: len(p.read_bytes()) // 2]),
    "deep json": lambda p: p.write_text("[" * 100_000 + "]" * 100_000),
    "a list": lambda p: p.write_text("[1, 2, 3]"),
    "empty": lambda p: p.write_bytes(b""),
}


@pytest.mark.parametrize("damage", sorted(DAMAGE))
@pytest.mark.parametrize("which", ["model_file", "session_file"])
def test_a_damaged_data_directory_file_is_moved_aside_and_the_studio_starts(
        tmp_path, which, damage):
    session = _saved_data_dir(tmp_path / "data")
    target = getattr(session, which)
    DAMAGE[damage](target)
    broken = target.read_bytes()
    studio = start(port=0, data_dir=tmp_path / "data")
    try:
        assert any("kept as" in p for p in studio.problems), studio.problems
        aside = list(target.parent.glob(f"{target.name}.damaged-*"))
        assert [p.read_bytes() for p in aside] == [broken]
        assert len(studio.state.demos) == 2  # the index lost: recovered from the files
        if which == "model_file":
            assert studio.state.learned is None
    finally:
        studio.stop()


def test_a_damaged_demonstration_is_moved_aside_and_the_rest_kept(tmp_path):
    session = _saved_data_dir(tmp_path / "data")
    csv = sorted(session.demo_dir.glob("*.csv"))[0]
    csv.write_text("t,x,y,z\n0,1,2,nan\n")
    studio = start(port=0, data_dir=tmp_path / "data")
    try:
        assert len(studio.state.demos) == 1 and any("kept as" in p for p in studio.problems)
        assert len(list(session.demo_dir.glob("*.damaged-*"))) == 1
    finally:
        studio.stop()


@pytest.mark.parametrize("content", [np.random.default_rng(1).bytes(500), b"PK\x03\x04junk",
                                     b"\x93NUMPY\x01\x00v\x00{'descr': '|O'"])
def test_random_bytes_as_a_model_say_what_the_file_is_not(studio, content):
    studio.files.upload_model("model.npz", content)
    title, body = studio.told[-1]
    assert title == "Upload refused" and "model.npz" in body
    assert "allow_pickle" not in body and "pickle" not in body


def test_a_refused_upload_hides_viser_s_success_toast():
    sent = []

    class Server:
        class _websock_server:  # noqa: N801 - stands in for viser's attribute
            register_handler = staticmethod(lambda cls, handler: sent.append(handler))

    class Client:
        client_id = 7

        class _websock_connection:  # noqa: N801
            queue_message = staticmethod(sent.append)

    toasts = UploadToasts(Server())
    started = sent.pop()

    class Start:
        transfer_uuid = "abc"

    started(7, Start())
    toasts.dismiss(Client())
    assert sent[-1].uuid == "upload-abc"
    toasts.dismiss(Client())  # only once
    assert len(sent) == 1


def test_clear_and_remove_can_be_restored_and_files_are_kept(studio):
    studio.demos.load_sample("circle")
    session = studio.session
    names = [d.name for d in studio.state.demos]
    studio.demos.clear()
    assert studio.state.demos == [] and "Restore" in studio.told[-1][1]
    assert len(list(session.removed_dir.glob("*.csv"))) == 2
    studio.demos.restore()
    assert [d.name for d in studio.state.demos] == names
    assert len(list(session.demo_dir.glob("*.csv"))) == 2
    studio.demos.select(0)
    studio.demos.remove_selected()
    assert [d.name for d in studio.state.demos] == names[1:]
    studio.demos.restore()
    assert [d.name for d in studio.state.demos] == names


def test_removing_what_the_model_learned_from_is_said(studio):
    studio.demos.keep(_square())
    studio.panel.train.iterations.value = 2000
    studio.training.start(studio.panel.train.training_setup())
    wait_trained(studio)
    studio.demos.undo_recording()
    assert "trained on 'my take'" in studio.told[-1][1]
    assert "no longer kept" in studio.panel.teach.demo_info.content
    studio.demos.restore()
    assert "no longer kept" not in studio.panel.teach.demo_info.content


def test_train_settings_beyond_a_limit_are_refused_with_a_notification(studio):
    studio.panel.train.smoothing.value = 5000.0
    studio.panel.train.start_training(studio.training)
    assert studio.told[-1][0] == "Training settings refused"
    assert "smoothing must be 0 (none) or lie in" in studio.told[-1][1]
    assert not studio.training.running
