"""A built wheel, installed (not editable) into a fresh virtual environment, works from a
directory outside the checkout: the app serves with the square sample, train and reproduce
run on a shipped sample, and the DDR experiment runs."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # builds and installs the wheel in a fresh venv

ROOT = Path(__file__).resolve().parents[1]


def run(*args, cwd: Path, timeout: float = 300) -> subprocess.CompletedProcess:
    done = subprocess.run([str(a) for a in args], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout, env={**os.environ, "PYTHONPATH": ""})
    assert done.returncode == 0, f"{args} failed:\n{done.stdout}\n{done.stderr}"
    return done


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> tuple[Path, Path]:
    """The console script of a wheel installed into a new venv, and a folder outside."""
    base = tmp_path_factory.mktemp("install")
    run(sys.executable, "-m", "pip", "wheel", "--no-deps", "-q",
        "-w", base / "dist", ROOT, cwd=base)
    wheel = next((base / "dist").glob("ngpca_studio-*.whl"))
    # the dependencies come from this interpreter's site-packages; the project from the wheel
    run(sys.executable, "-m", "venv", "--system-site-packages", base / "venv", cwd=base)
    python = base / "venv" / "bin" / "python"
    run(python, "-m", "pip", "install", "-q", "--no-deps", "--force-reinstall", wheel, cwd=base)
    outside = base / "elsewhere"
    outside.mkdir()
    where = run(python, "-c", "import app, ngpca; print(app.__file__); print(ngpca.__file__)",
                cwd=outside).stdout.split()
    assert all(str(base / "venv") in w for w in where), where  # not the checkout
    return base / "venv" / "bin" / "ngpca-studio", outside


def test_the_wheel_ships_the_arm_and_the_samples(installed):
    script, outside = installed
    python = script.parent / "python"
    out = run(python, "-c", "from app.resources import miniarm_urdf, sample_path;"
              "print(miniarm_urdf()); print(sample_path('figure_eight'))", cwd=outside)
    urdf, sample = map(Path, out.stdout.split())
    assert urdf.is_file() and sample.is_file() and "site-packages" in str(urdf)


def test_train_and_reproduce_a_shipped_sample(installed):
    script, outside = installed
    run(script, "train", "square", "-o", "m.npz", "--iterations", "3000", cwd=outside)
    run(script, "reproduce", "m.npz", "--steps", "50", "--start", "0.25,0,0.2",
        "-o", "out.csv", cwd=outside)
    lines = (outside / "out.csv").read_text().splitlines()
    assert lines[0] == "t,x,y,z" and len(lines) == 52


def test_the_ddr_experiment(installed):
    script, outside = installed
    run(script, "experiment", "ddr", "--quick", "--out", "results", cwd=outside)
    assert (outside / "results" / "ddr.csv").stat().st_size > 0
    assert (outside / "results" / "ddr.png").stat().st_size > 0


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_the_app_serves_with_the_square_sample(installed):
    script, outside = installed
    port = free_port()
    server = subprocess.Popen([str(script), "--port", str(port), "--data-dir", "data"],
                              cwd=outside, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                              text=True, env={**os.environ, "PYTHONPATH": ""})
    try:
        deadline = time.monotonic() + 120
        while True:
            assert server.poll() is None, server.stdout.read()
            line = server.stdout.readline()
            if line.startswith("NGPCA Studio: open"):  # printed once the studio is up
                break
            assert time.monotonic() < deadline, "the app did not start"
        url = line.split()[3]  # the address with the access token, as printed
        assert url.startswith(f"http://127.0.0.1:{port}/?token="), line
        browser = urllib.request.build_opener(urllib.request.HTTPCookieProcessor())
        with browser.open(url, timeout=10) as page:  # the token sets a cookie, then to /
            assert page.status == 200 and page.url == f"http://127.0.0.1:{port}/"
        with pytest.raises(urllib.error.HTTPError, match="403"):  # no token: refused
            urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=10)
        session = json.loads((outside / "data" / "session.json").read_text())
        assert [d["name"] for d in session["demos"]] == ["Square"]
    finally:
        server.terminate()
        server.wait(timeout=30)
