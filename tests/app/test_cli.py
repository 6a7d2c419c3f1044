"""The ngpca-studio command line: train and reproduce end to end, clear errors."""

from __future__ import annotations

import numpy as np
import pytest

from app.cli import main
from app.resources import sample_path
from ngpca.datasets import make_demonstration, true_path
from ngpca.io import load_demo, save_demo
from ngpca.preprocess import prepare
from ngpca.sequence import SequenceModel, carried_paths, distance_to_path
from ngpca.sequence.loops import arc_length


def test_train_then_reproduce_forward_and_reverse(tmp_path, capsys):
    model_path = tmp_path / "circle.npz"
    assert main(["train", str(sample_path("circle")), "-o", str(model_path)]) == 0
    assert "training [" in capsys.readouterr().err
    t_demo, X_demo = load_demo(sample_path("circle"))
    demo_speed = arc_length(prepare(X_demo)[0])[-1] / (t_demo[-1] - t_demo[0])
    model = SequenceModel.load(model_path)
    assert model.metadata.window == 4 and model.estimator.n_iter_ == model.estimator.n_iter
    path = true_path("circle")
    for flag in ([], ["--reverse"]):
        out = tmp_path / f"out{len(flag)}.csv"
        start = ",".join(f"{v:.4f}" for v in path[0])
        assert main(["reproduce", str(model_path), "--steps", "200", "--start", start,
                     "-o", str(out), *flag]) == 0
        t, X = load_demo(out)
        assert len(X) == 201
        # real time: the arm moves as fast as the hand did, not one step per 0.08 s
        assert arc_length(X)[-1] / t[-1] == pytest.approx(demo_speed, rel=0.15)
        assert distance_to_path(X, path).max() < 0.004


def test_a_far_start_comes_straight_back_unless_the_paper_completion_is_asked(tmp_path):
    model_path = tmp_path / "square.npz"
    assert main(["train", str(sample_path("square")), "-o", str(model_path)]) == 0
    path = true_path("square")
    first_steps = {}
    for flag in ([], ["--paper-completion"]):
        out = tmp_path / f"far{len(flag)}.csv"
        assert main(["reproduce", str(model_path), "--steps", "60", "--start", "0.25,5,5",
                     "-o", str(out), *flag]) == 0
        X = load_demo(out)[1]
        assert distance_to_path(X[-10:], path).max() < 0.004  # back on the square
        first_steps[bool(flag)] = distance_to_path(X[1:2], path)[0]
    assert first_steps[False] < 0.01 < 1.0 < first_steps[True]  # 7 m away at the start


def test_raw_pairs_fail_verification_but_are_saved_and_marked(tmp_path, capsys):
    out = tmp_path / "m.npz"
    args = ["train", str(sample_path("square")), "-o", str(out), "--solver", "batch",
            "--epochs", "5", "--raw", "--window", "2", "--units", "10"]
    assert main(args) == 1  # the paper's raw pairs stand still (README)
    captured = capsys.readouterr()
    assert "Not verified" in captured.out and "--allow-unverified" in captured.err
    model = SequenceModel.load(out)
    assert model.estimator.n_features_in_ == 6 and model.metadata.preprocessing is None
    assert model.metadata.verified is False
    assert model.metadata.verification.startswith("Not verified")
    assert main([*args, "--allow-unverified"]) == 0


def test_several_demonstrations_then_each_is_reproduced_from_its_start(tmp_path, capsys):
    model_path = tmp_path / "both.npz"
    t, X, _ = make_demonstration("figure_eight", seed=5, center=(0.25, 0.0, 0.34))
    save_demo(tmp_path / "eight.csv", t, X)
    demos = [sample_path("square"), tmp_path / "eight.csv"]
    assert main(["train", *map(str, demos), "-o", str(model_path)]) == 0
    assert "Verified" in capsys.readouterr().out
    for demo in demos:
        _, X = load_demo(demo)
        path = prepare(X)[0]
        out = tmp_path / f"{demo.stem}.csv"
        start = ",".join(f"{v:.4f}" for v in path[5])
        assert main(["reproduce", str(model_path), "--steps", "150", "--start", start,
                     "-o", str(out)]) == 0
        _, Y = load_demo(out)
        assert distance_to_path(Y, path).max() < 0.005
    # started on a demonstration by its number or name: its first point, its last reversed
    learned = carried_paths(SequenceModel.load(model_path))
    for which, flag, path in (("1", [], learned[0]), ("eight.csv", ["--reverse"], learned[1])):
        out = tmp_path / "on.csv"
        assert main(["reproduce", str(model_path), "--steps", "150", "--from", which,
                     "-o", str(out), *flag]) == 0
        _, Y = load_demo(out)
        assert np.linalg.norm(Y[0] - path[-1 if flag else 0]) < 1e-6  # printed to 1 um
        assert distance_to_path(Y, path).max() < 0.005
    assert main(["reproduce", str(model_path), "--steps", "5", "--from", "3",
                 "-o", str(tmp_path / "none.csv")]) == 2
    assert "learned 1 (square.csv), 2 (eight.csv)" in capsys.readouterr().err
    assert not (tmp_path / "none.csv").exists()


def test_bad_inputs_give_an_error_and_write_nothing(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,x,y\n0,1,2\n")
    assert main(["train", str(bad), "-o", str(tmp_path / "m.npz")]) == 2
    assert "lacks the column(s) z" in capsys.readouterr().err
    foreign = tmp_path / "foreign.npz"
    foreign.write_bytes(b"not a zip")
    assert main(["reproduce", str(foreign), "--steps", "5", "--start", "0,0,0",
                 "-o", str(tmp_path / "o.csv")]) == 2
    assert "not a readable .npz" in capsys.readouterr().err
    assert main(["train", str(sample_path("square")), "-o", str(tmp_path / "m.npz"),
                 "--units", "0"]) == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.csv", "foreign.npz"]


def test_experiment_runs_from_the_command_line(tmp_path, capsys):
    assert main(["experiment", "ddr", "--quick", "--out", str(tmp_path), "--seed", "3"]) == 0
    assert "| DDR |" in capsys.readouterr().out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ddr.csv", "ddr.png"]
