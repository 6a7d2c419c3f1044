"""Hostile command lines: negative vectors, unbounded requests, dangerous outputs and write
failures give exit 2 and one clear message, and never touch an existing file (issue 10)."""

from __future__ import annotations

import errno
import io
import json
import os
import stat
import time

import numpy as np
import pytest

from app import cli
from app.cli import main
from app.resources import sample_path
from ngpca import NGPCA
from ngpca.io import STALE_TEMPORARY_SECONDS, atomic_write_bytes, load_demo, save_demo
from ngpca.limits import MAX_STEPS

QUICK = ["--iterations", "2000", "--units", "10", "--allow-unverified"]


@pytest.fixture(scope="module")
def model_path(tmp_path_factory):
    path = tmp_path_factory.mktemp("m") / "square.npz"
    assert main(["train", str(sample_path("square")), "-o", str(path), *QUICK]) == 0
    return path


def _fails(args, capsys, message) -> str:
    code = main([str(a) for a in args])
    err = capsys.readouterr().err
    assert code == 2, err
    assert message in err, err
    assert "Traceback" not in err
    return err


@pytest.mark.parametrize("form", [["--start=-0.05,0,0.2"], ["--start", "-0.05,0,0.2"],
                                  ["--start", " -0.05, 0, 0.2"], ["--start", "-5e-2,-0,0.2"],
                                  ["--start", "-0.05 0 0.2"], ["--start", "(-0.05, 0, 0.2)"],
                                  ["--start", "[-0.05,0,0.2]"], ["--start", "\u22120.05,0,0.2"],
                                  ["--sta", "-0.05,0,0.2"], ["--start", "-.05,0,.2"]])
def test_negative_start_coordinates_parse_in_every_form(model_path, tmp_path, form):
    out = tmp_path / "o.csv"
    assert main(["reproduce", str(model_path), "--steps", "5", *form, "-o", str(out)]) == 0
    t, X = load_demo(out)
    np.testing.assert_allclose(X[0], [-0.05, 0, 0.2])


def test_a_bom_demonstration_trains_in_the_cli(tmp_path):
    bom = tmp_path / "bom.csv"
    bom.write_bytes(b"\xef\xbb\xbf" + sample_path("square").read_bytes())
    assert main(["train", str(bom), "-o", str(tmp_path / "m.npz"), *QUICK]) == 0


@pytest.mark.parametrize(("extra", "message"), [
    (["--steps", str(MAX_STEPS + 1)], "n_steps must be at most"),
    (["--steps", "1000000000000"], "n_steps must be at most"),
    (["--steps", "-1"], "n_steps must be an integer >= 0"),
    (["--noise", "nan"], "noise"),
])
def test_unbounded_reproductions_are_refused(model_path, tmp_path, capsys, extra, message):
    args = ["reproduce", model_path, "--start", "0.2,0,0.2", "-o", tmp_path / "o.csv"]
    _fails(args + (extra if "--steps" in extra else ["--steps", "5", *extra]), capsys, message)
    assert not (tmp_path / "o.csv").exists()


@pytest.mark.parametrize(("extra", "message"), [
    (["--smoothing", "1e9"], "smoothing must lie in"),
    (["--smoothing", "nan"], "smoothing"),
    (["--spacing", "1e-7"], "at most 1000000 are allowed"),
    (["--spacing", "-1"], "spacing"),
    (["--sigma-floor", "-1"], "sigma_floor"),
    (["--sigma-floor", "nan"], "sigma_floor"),
    (["--sigma-floor", "inf"], "sigma_floor"),
    (["--units", "100000000"], "n_units must be at most"),
    (["--iterations", "100000000000"], "n_iter must be at most"),
    (["--window", "1"], "window"),
    (["--window", "1000"], "windows of 1000"),
    (["--window", "350", "--spacing", "0.0005"], "exceeds the limit of 1000"),
    (["--seed", "-1"], "seed"),
])
def test_unbounded_training_requests_are_refused(tmp_path, capsys, extra, message):
    out = tmp_path / "m.npz"
    _fails(["train", sample_path("square"), "-o", out, *extra], capsys, message)
    assert not out.exists()


@pytest.mark.parametrize(("extra", "message"), [
    (["--port", "99999"], "--port must be a TCP port"),
    (["--port", "-5"], "--port must be a TCP port"),
    (["--host", "8.8.8.8"], "--host must be localhost or a loopback"),
    (["--host", "0.0.0.0"], "--host must be localhost or a loopback"),
    (["--host", "example.org"], "--host must be localhost or a loopback"),
])
def test_bad_server_addresses_are_refused(tmp_path, capsys, extra, message):
    _fails(["serve", "--data-dir", tmp_path, *extra], capsys, message)


def test_train_checks_its_output_before_training(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(cli, "fit_motions",
                        lambda *a, **k: pytest.fail("trained before checking the output"))
    square = sample_path("square")
    _fails(["train", square, "-o", tmp_path], capsys, "it is a directory")
    _fails(["train", square, "-o", "/dev/null"], capsys, "it is a character device")
    _fails(["train", square, "-o", tmp_path / "missing" / "m.npz"], capsys, "does not exist")
    demo = tmp_path / "demo.csv"
    demo.write_bytes(square.read_bytes())
    _fails(["train", demo, "-o", demo], capsys, "is the input")
    assert demo.read_bytes() == square.read_bytes()

    def denied(*args, **kwargs):
        raise PermissionError(errno.EACCES, "Permission denied")

    monkeypatch.setattr("ngpca.files.tempfile.mkstemp", denied)
    _fails(["train", square, "-o", tmp_path / "m.npz"], capsys, "Permission denied")


def test_reproduce_never_overwrites_its_model(model_path, tmp_path, capsys):
    copy = tmp_path / "self.npz"
    copy.write_bytes(model_path.read_bytes())
    link = tmp_path / "link.npz"
    link.symlink_to(copy)
    for out in (copy, link):
        _fails(["reproduce", copy, "--steps", "5", "--start", "0.2,0,0.2", "-o", out], capsys,
               "is the input")
    assert copy.read_bytes() == model_path.read_bytes()


def test_a_symlink_output_is_written_through(tmp_path):
    target = tmp_path / "real.csv"
    target.write_text("old")
    link = tmp_path / "link.csv"
    link.symlink_to(target)
    save_demo(link, [0.0, 1.0, 2.0], np.zeros((3, 3)))
    assert link.is_symlink() and load_demo(target)[1].shape == (3, 3)


def test_a_full_disk_is_a_clear_error_and_keeps_the_old_file(model_path, tmp_path, capsys,
                                                            monkeypatch):
    out = tmp_path / "o.csv"
    out.write_text("previous")

    def full(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr("ngpca.files.os.fsync", full)
    _fails(["reproduce", model_path, "--steps", "5", "--start", "0.2,0,0.2", "-o", out], capsys,
           "No space left on device")
    assert out.read_text() == "previous"
    assert [p.name for p in tmp_path.iterdir()] == ["o.csv"]


def test_writes_keep_the_mode_of_a_replaced_file_and_new_files_follow_the_umask(tmp_path):
    old = os.umask(0o022)
    try:
        new = tmp_path / "new.bin"
        atomic_write_bytes(new, b"x")
        assert stat.S_IMODE(new.stat().st_mode) == 0o644
        shared = tmp_path / "shared.bin"
        shared.write_bytes(b"old")
        shared.chmod(0o664)
        atomic_write_bytes(shared, b"new")
        assert stat.S_IMODE(shared.stat().st_mode) == 0o664 and shared.read_bytes() == b"new"
    finally:
        os.umask(old)


def test_stale_temporaries_are_cleaned_by_the_next_write(tmp_path):
    stale = tmp_path / ".model.npz.ab12cd34.tmp"
    fresh = tmp_path / ".model.npz.zz99yy88.tmp"
    other = tmp_path / ".notes.tmp"
    for path in (stale, fresh, other):
        path.write_bytes(b"half")
    old = time.time() - STALE_TEMPORARY_SECONDS - 60
    os.utime(stale, (old, old))
    os.utime(other, (old, old))
    atomic_write_bytes(tmp_path / "demo.csv", b"t,x,y,z\n")
    assert not stale.exists() and fresh.exists() and other.exists()


@pytest.mark.parametrize("scale", [1e-135, 1e-100, 1e-3, 1e100, 1e149])
def test_learning_does_not_depend_on_the_unit_of_length(tmp_path, scale):
    t, X = load_demo(sample_path("square"))
    demo = tmp_path / "scaled.csv"
    save_demo(demo, t, X * scale)
    out, model = tmp_path / "out.csv", tmp_path / "m.npz"
    assert main(["train", str(demo), "-o", str(model), *QUICK]) == 0
    start = ",".join(f"{v:.9g}" for v in X[0] * scale)
    assert main(["reproduce", str(model), "--steps", "100", "--start", start,
                 "-o", str(out)]) == 0
    reference = tmp_path / "ref.npz"
    save_demo(tmp_path / "ref.csv", t, X)
    assert main(["train", str(tmp_path / "ref.csv"), "-o", str(reference), *QUICK]) == 0
    np.testing.assert_allclose(NGPCA.load(model).centers_ / scale,
                               NGPCA.load(reference).centers_, rtol=1e-6, atol=1e-9)
    assert np.isfinite(load_demo(out)[1]).all()


@pytest.mark.parametrize("scale", [1e200, 1e300, 1e308])
def test_scales_beyond_float64_variances_are_refused_naming_the_range(tmp_path, capsys, scale):
    t, X = load_demo(sample_path("square"))
    demo = tmp_path / "huge.csv"
    save_demo(demo, t, X * scale)
    _fails(["train", demo, "-o", tmp_path / "m.npz"], capsys, "1e+150")


def test_experiment_outputs_are_checked_before_the_sweep(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr("app.experiments.sweeps.fit_sequence",
                        lambda *a, **k: pytest.fail("ran before checking the output"))
    afile = tmp_path / "results"
    afile.write_text("not a directory")
    _fails(["experiment", "ddr", "--quick", "--out", afile], capsys, "is a file")
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "ddr.csv").mkdir()
    _fails(["experiment", "ddr", "--quick", "--out", tmp_path / "out"], capsys,
           "it is a directory")


def test_a_data_dir_that_is_a_file_is_refused(tmp_path, capsys):
    afile = tmp_path / "data"
    afile.write_text("x")
    _fails(["serve", "--port", "0", "--data-dir", afile], capsys, "cannot use")


def test_a_spread_below_the_limit_is_refused_naming_it(tmp_path, capsys):
    t, X = load_demo(sample_path("square"))
    demo = tmp_path / "tiny.csv"
    save_demo(demo, t, X * 1e-145)
    _fails(["train", demo, "-o", tmp_path / "m.npz"], capsys, "at least 1e-140")


def test_a_model_with_a_bad_window_names_the_file(model_path, tmp_path, capsys):
    with np.load(model_path) as npz:
        files = {k: npz[k] for k in npz.files}
    meta = json.loads(str(files["meta"]))
    meta["metadata"]["window"] = 0
    files["meta"] = np.array(json.dumps(meta))
    buffer = io.BytesIO()
    np.savez(buffer, **files)
    bad = tmp_path / "bad.npz"
    bad.write_bytes(buffer.getvalue())
    err = _fails(["reproduce", bad, "--steps", "5", "--start", "0.2,0,0.2", "-o",
                  tmp_path / "o.csv"], capsys, "is not a sequence model")
    assert str(bad) in err and "window" in err
