"""Saving and reopening the studio's work (app.studio.data_dir)."""

from __future__ import annotations

import json

from numpy.testing import assert_allclose

from app.studio.data_dir import Session, default_data_dir
from app.studio.document import Demonstration
from ngpca.datasets import make_demonstration
from ngpca.sequence import fit_sequence

T, X, _ = make_demonstration("circle", n_samples=300, seed=3)


def demo(name: str, kind: str = "recording") -> Demonstration:
    return Demonstration(name=name, t=T, X=X, kind=kind)


def small_model():
    return fit_sequence(X, n_units=6, n_iter=2000, backend="numpy")


def test_an_empty_data_dir_restores_nothing_without_problems(tmp_path):
    restored = Session(tmp_path / "new").restore()
    assert restored.demos == [] and restored.model is None and restored.problems == []


def test_demonstrations_and_active_survive_a_restart(tmp_path):
    demos = [demo("one"), demo("square", "sample"), demo("up.csv", "upload")]
    Session(tmp_path).save(demos, 1, [])
    restored = Session(tmp_path).restore()
    assert [(d.name, d.kind, d.key) for d in restored.demos] == \
        [(d.name, d.kind, d.key) for d in demos]
    assert restored.active == 1
    assert_allclose(restored.demos[0].X, X, atol=1e-8)
    assert_allclose(restored.demos[0].t, T, atol=1e-8)


def test_removed_demonstrations_lose_their_files(tmp_path):
    session = Session(tmp_path)
    a, b = demo("a"), demo("b")
    session.save([a, b], 1, [])
    session.save([a], 0, [])
    assert [p.name for p in (tmp_path / "demos").iterdir()] == [f"{a.key}.csv"]


def test_model_and_its_sources_survive_a_restart(tmp_path):
    d = demo("a")
    model = small_model()
    Session(tmp_path).save_model(model)
    Session(tmp_path).save([d], 0, [d.key])
    restored = Session(tmp_path).restore()
    assert restored.trained_on == [d.key]
    assert_allclose(restored.model.estimator.centers_, model.estimator.centers_)
    assert restored.model.metadata.window == model.metadata.window


def test_a_corrupted_model_is_reported_and_the_demos_still_load(tmp_path):
    d = demo("a")
    session = Session(tmp_path)
    session.save_model(small_model())
    session.save([d], 0, [d.key])
    session.model_file.write_bytes(b"PK\x03\x04 this is not a zip")
    restored = Session(tmp_path).restore()
    assert restored.model is None and restored.trained_on == []
    assert len(restored.demos) == 1
    assert len(restored.problems) == 1 and "saved model could not be read" in \
        restored.problems[0]


def test_a_corrupted_index_is_reported(tmp_path):
    session = Session(tmp_path)
    session.save([demo("a")], 0, [])
    session.session_file.write_text("{not json")
    restored = Session(tmp_path).restore()
    assert "could not be read" in restored.problems[0] and "kept as" in restored.problems[0]
    assert len(restored.demos) == 1 and restored.demos[0].kind == "file"  # from its file
    assert [p.read_text() for p in tmp_path.glob("session.json.damaged-*")] == ["{not json"]


def test_a_missing_or_broken_demo_file_is_skipped(tmp_path):
    a, b, c = demo("a"), demo("b"), demo("c")
    session = Session(tmp_path)
    session.save([a, b, c], 2, [])
    session.demo_file(a).unlink()
    session.demo_file(b).write_text("t,x,y,z\n0,1,2,nan\n1,1,2,3\n2,1,2,3\n")
    restored = Session(tmp_path).restore()
    assert [d.name for d in restored.demos] == ["c"] and restored.active == 0
    assert len(restored.problems) == 2


def test_writes_leave_no_temporary_files(tmp_path):
    session = Session(tmp_path)
    session.save([demo("a")], 0, [])
    session.save_model(small_model())
    leftovers = [p for p in tmp_path.rglob("*") if p.name.endswith(".tmp")]
    assert leftovers == []
    assert json.loads(session.session_file.read_text())["format"] == "ngpca-studio-session"


def test_default_data_dir_follows_xdg(monkeypatch, tmp_path):
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path))
    assert default_data_dir() == tmp_path / "ngpca-studio"
    monkeypatch.delenv("XDG_DATA_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    # the XDG base directory specification's default for an unset XDG_DATA_HOME
    assert default_data_dir() == tmp_path / "home" / ".local" / "share" / "ngpca-studio"
    monkeypatch.setenv("XDG_DATA_HOME", "")  # set but empty counts as unset
    assert default_data_dir() == tmp_path / "home" / ".local" / "share" / "ngpca-studio"
