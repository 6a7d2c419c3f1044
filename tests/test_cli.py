"""The ngpca-studio command line: train and reproduce end to end, clear errors."""

from __future__ import annotations

import numpy as np

from app.cli import main
from app.resources import sample_path
from ngpca import NGPCA
from ngpca.datasets import true_path
from ngpca.io import load_demo
from ngpca.sequence import distance_to_path


def test_train_then_reproduce_forward_and_reverse(tmp_path, capsys):
    model_path = tmp_path / "circle.npz"
    assert main(["train", str(sample_path("circle")), "-o", str(model_path)]) == 0
    assert "training [" in capsys.readouterr().err
    model = NGPCA.load(model_path)
    assert model.metadata_["window"] == 4 and model.n_iter_ == model.n_iter
    path = true_path("circle")
    for flag in ([], ["--reverse"]):
        out = tmp_path / f"out{len(flag)}.csv"
        start = ",".join(f"{v:.4f}" for v in path[0])
        assert main(["reproduce", str(model_path), "--steps", "200", "--start", start,
                     "-o", str(out), *flag]) == 0
        t, X = load_demo(out)
        assert len(X) == 201 and np.allclose(np.diff(t), 0.08)
        assert distance_to_path(X, path).max() < 0.004


def test_train_with_the_batch_solver_and_raw_pairs(tmp_path):
    out = tmp_path / "m.npz"
    assert main(["train", str(sample_path("square")), "-o", str(out), "--solver", "batch",
                 "--epochs", "5", "--raw", "--window", "2", "--units", "10"]) == 0
    model = NGPCA.load(out)
    assert model.n_features_in_ == 6 and model.metadata_["preprocessing"] is None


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
