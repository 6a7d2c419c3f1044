"""The studio starts on damaged data directories and never reads through their links
(issue 28, security 5-6 and reliability).

The truth: a secret file's content never appears in what the studio reports, the damage is
found renamed aside (the link itself, its target untouched), and the studio starts.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from app.resources import sample_path
from app.studio.data_dir import SESSION_FORMAT, SESSION_VERSION, Session
from app.studio.robot_files import find_urdfs, robots_dir
from app.studio.server import start

SECRET = "root:x:0:0:the secret first line"


@pytest.fixture
def secret(tmp_path) -> Path:
    path = tmp_path / "outside" / "passwd"
    path.parent.mkdir()
    path.write_text(SECRET + "\nmore\n")
    return path


def session_index(keys: list[str]) -> bytes:
    return json.dumps({"format": SESSION_FORMAT, "version": SESSION_VERSION,
                       "demos": [{"key": k, "name": f"demo {k[:5]}", "kind": "file"}
                                 for k in keys],
                       "active": keys[0] if keys else None, "trained_on": []}).encode()


def data_dir_with(tmp_path: Path, damage: str, secret: Path) -> Path:
    data = tmp_path / "data"
    (data / "demos").mkdir(parents=True)
    good = "a1b2c3d4e5f6"
    (data / "demos" / f"{good}.csv").write_bytes(sample_path("square").read_bytes())
    keys = [good]
    demos = data / "demos"
    if damage == "a demonstration linked to a secret":
        (demos / "abc.csv").symlink_to(secret)
        keys.append("abc")
    elif damage == "an unlisted demonstration linked to a secret":
        (demos / "abc.csv").symlink_to(secret)
        keys = []  # no index: the files are recovered
    elif damage == "a dangling demonstration link":
        (demos / "gone.csv").symlink_to(tmp_path / "nowhere.csv")
        keys = []
    elif damage == "a 300-character key":
        keys.append("k" * 300)
    elif damage == "a demonstration link loop":
        (demos / "loop.csv").symlink_to(demos / "loop.csv")
        keys.append("loop")
    elif damage == "a session index link loop":
        (data / "session.json").symlink_to(data / "session.json")
    elif damage == "a session index linked to a secret":
        (data / "session.json").symlink_to(secret)
    elif damage == "a model linked to a secret":
        (data / "model.npz").symlink_to(secret)
    elif damage == "the demonstrations folder linked elsewhere":
        elsewhere = tmp_path / "elsewhere"
        demos.rename(elsewhere)
        demos.symlink_to(elsewhere)
    if keys and not (data / "session.json").is_symlink():
        (data / "session.json").write_bytes(session_index(keys))
    elif not keys and not (data / "session.json").is_symlink():
        pass  # recover from demos/
    return data


DAMAGES = ["a demonstration linked to a secret", "an unlisted demonstration linked to a secret",
           "a dangling demonstration link", "a 300-character key", "a demonstration link loop",
           "a session index link loop", "a session index linked to a secret",
           "a model linked to a secret", "the demonstrations folder linked elsewhere"]


@pytest.mark.parametrize("damage", DAMAGES)
def test_a_damaged_data_directory_is_restored_around_the_damage(tmp_path, secret, damage):
    data = data_dir_with(tmp_path, damage, secret)
    restored = Session(data).restore()
    told = " ".join(restored.problems)
    assert restored.problems, damage
    assert SECRET not in told and "more" not in told
    assert secret.read_text().startswith(SECRET)  # the target is untouched
    if damage != "the demonstrations folder linked elsewhere":
        assert [d.key for d in restored.demos] == ["a1b2c3d4e5f6"]
    assert not [p for p in data.rglob("*") if p.is_symlink()
                and ".damaged-" not in p.name], "a link was left in place"


def test_the_studio_starts_on_every_damage_at_once(tmp_path, secret, capsys):
    data = tmp_path / "data"
    (data / "demos").mkdir(parents=True)
    (data / "demos" / "abc.csv").symlink_to(secret)
    (data / "demos" / "gone.csv").symlink_to(tmp_path / "nowhere.csv")
    (data / "demos" / "loop.csv").symlink_to(data / "demos" / "loop.csv")
    (data / "session.json").write_bytes(session_index(["abc", "gone", "loop", "k" * 300]))
    (data / "model.npz").symlink_to(secret)
    robots_dir(data).mkdir()
    (robots_dir(data) / "root").symlink_to("/")
    studio = start(port=0, data_dir=data, fast_render=True)
    try:
        told = " ".join(studio.problems)
        assert "symbolic link" in told and SECRET not in told
        assert studio.state.demos  # started on the sample
        assert studio.robots.choices() == ["MiniARM (built in)"]
    finally:
        studio.stop()
    out = capsys.readouterr()
    assert SECRET not in out.out + out.err and "Traceback" not in out.err


def test_a_link_under_robots_is_not_followed(tmp_path):
    data = tmp_path / "data"
    robots_dir(data).mkdir(parents=True)
    (robots_dir(data) / "root").symlink_to("/")
    kept = robots_dir(data) / "mine" / "urdf"
    kept.mkdir(parents=True)
    (kept / "arm.urdf").write_text("<robot name='a'/>")
    (kept / "linked.urdf").symlink_to(kept / "arm.urdf")
    (kept / "up").symlink_to(tmp_path)
    began = time.perf_counter()
    assert find_urdfs(data) == [kept / "arm.urdf"]
    assert time.perf_counter() - began < 1.0  # no walking the disk


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(key=st.text(min_size=1, max_size=400))
def test_any_key_in_the_index_starts(tmp_path, key):
    data = tmp_path / f"d{abs(hash(key))}"
    (data / "demos").mkdir(parents=True)
    (data / "session.json").write_bytes(session_index([key]))
    restored = Session(data).restore()
    assert restored.demos == [] and len(restored.problems) == 1
    assert all(len(problem) < 600 for problem in restored.problems)
    assert os.path.isdir(data / "demos")
