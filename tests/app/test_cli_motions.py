"""ngpca-studio train groups demonstrations into motions (and lets the user say otherwise),
reports in a few lines, and reproduce plays one motion; bad input is one line, exit 2."""

from __future__ import annotations

import numpy as np
import pytest

from app.cli import main, parse_groups
from ngpca.io import load_demo, save_demo
from ngpca.sequence import SequenceModel
from ngpca.sequence.metrics import E_TH
from tests.planted_skills import GOAL, demonstrations

Z = 0.2
GOAL3 = np.r_[GOAL, Z]


def written(folder, demos, times, stem="demo") -> list[str]:
    paths = []
    for k, (X, t) in enumerate(zip(demos, times, strict=True)):
        path = folder / f"{stem}{k + 1}.csv"
        save_demo(path, t, np.c_[X, np.full(len(X), Z)] if X.shape[1] == 2 else X)
        paths.append(str(path))
    return paths


def test_group_places_are_read_as_written():
    assert parse_groups(["1-4", "5,6"], 7) == [[0, 1, 2, 3], [4, 5]]
    assert parse_groups(["1-2,7"], 7) == [[0, 1, 6]]


@pytest.mark.parametrize(("spec", "message"), [
    ("3", "puts one demonstration in a skill"), ("2-9", "places run from 1 to 4"),
    ("a-b", "expected demonstrations by place"), ("4,4", "puts one demonstration")])
def test_a_bad_group_is_one_line_and_exit_2(tmp_path, capsys, spec, message):
    demos, times = demonstrations(k=4, seed=5)
    code = main(["train", *written(tmp_path, demos, times), "--group", spec,
                 "-o", str(tmp_path / "m.npz")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and message in err[0]


def test_one_demonstration_in_two_groups_is_refused(tmp_path, capsys):
    demos, times = demonstrations(k=4, seed=5)
    code = main(["train", *written(tmp_path, demos, times), "--group", "1-3", "--group", "3,4",
                 "-o", str(tmp_path / "m.npz")])
    assert code == 2 and "already in another group" in capsys.readouterr().err


def test_demonstrations_of_different_dimension_are_refused(tmp_path, capsys):
    """A demonstration file holds t,x,y,z: a planar one is refused as it is read (the
    library refuses mixed dimensions too: tests/ngpca/sequence/test_motions.py)."""
    demos, times = demonstrations(k=3, seed=5)
    paths = written(tmp_path, demos, times)
    (tmp_path / "flat.csv").write_text("t,x,y\n" + "\n".join(
        f"{t:.3f},{x:.5f},{y:.5f}" for t, (x, y) in zip(times[0], demos[0], strict=True)))
    code = main(["train", *paths, str(tmp_path / "flat.csv"), "-o", str(tmp_path / "m.npz")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "flat.csv lacks the column(s) z" in err[0]


def test_a_group_without_a_common_goal_is_refused(tmp_path, capsys):
    demos, times = demonstrations(k=3, seed=5, goal_offsets=[(0, 0), (0.05, 0), (0, 0.05)])
    code = main(["train", *written(tmp_path, demos, times), "--group", "1-3",
                 "-o", str(tmp_path / "m.npz")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "no common goal" in err[0]


def test_one_motion_shown_six_times_is_one_skill_in_a_short_report(tmp_path, capsys):
    demos, times = demonstrations(k=6, seed=5)
    model_path = tmp_path / "skill.npz"
    assert main(["train", *written(tmp_path, demos, times), "-o", str(model_path)]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) <= 15
    assert "1 motion (1 skill)" in out[0]
    grouped = [line for line in out if line.startswith("grouped:")]
    assert len(grouped) == 1 and "one skill" in grouped[0] and "demo6.csv" in grouped[0]
    assert any(line.startswith("skill ") and "Verified" in line for line in out)
    assert main(["train", *written(tmp_path, demos, times), "-o", str(model_path),
                 "--verbose"]) == 0
    assert len(capsys.readouterr().out.splitlines()) > len(out)
    # reproduce from a start the demonstrations never had: it flows to the goal and rests
    out_csv = tmp_path / "played.csv"
    start = ",".join(f"{v:.4f}" for v in GOAL3 + np.r_[-0.1, 0.006, 0.0])
    assert main(["reproduce", str(model_path), "--start", start, "-o", str(out_csv)]) == 0
    said = capsys.readouterr().out
    assert "playing motion 1" in said and "skill" in said and "from its goal" in said
    t, X = load_demo(out_csv)
    assert np.linalg.norm(X[-1] - GOAL3) <= E_TH and np.all(np.diff(t) > 0)


@pytest.mark.slow
def test_separate_trains_every_file_as_its_own_path(tmp_path, capsys):
    demos, times = demonstrations(k=3, seed=5, samples=200)
    model_path = tmp_path / "paths.npz"
    code = main(["train", *written(tmp_path, demos, times), "--separate", "-o",
                 str(model_path), "--allow-unverified"])
    out = capsys.readouterr().out.splitlines()
    assert code == 0 and "3 motions (3 paths)" in out[0] and len(out) <= 15
    assert [m.kind for m in SequenceModel.load(model_path).motions] == ["path"] * 3


@pytest.mark.slow
def test_lasa_angle_trains_and_verifies_as_one_skill(tmp_path, capsys):
    from benchmarks.lasa_data import load

    angle = load("Angle")
    paths = written(tmp_path, [np.c_[X, np.zeros(len(X))] for X in angle.demos], angle.times,
                    "angle")
    model_path = tmp_path / "angle.npz"
    code = main(["train", *paths, "-o", str(model_path)])
    out = capsys.readouterr().out.strip().splitlines()
    assert code == 0, "\n".join(out)
    assert len(out) <= 15 and "1 motion (1 skill)" in out[0]
    model = SequenceModel.load(model_path)
    assert model.verified and [m.kind for m in model.motions] == ["skill"]
