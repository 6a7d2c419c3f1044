"""Progress on the terminal: the bar, and a slow start explained."""

from __future__ import annotations

import time

import numpy as np

from app.experiments.progress import slow_start_notice, stderr_progress


def test_the_bar_counts_up_and_ends_its_line(capsys):
    progress = stderr_progress("training")
    progress(5, 10)
    progress(10, 10)
    err = capsys.readouterr().err
    assert "training [###############               ] 5/10" in err
    assert f"training [{'#' * 30}] 10/10" in err and err.endswith(" s\n")


def test_a_slow_start_is_explained_once_and_a_prompt_one_is_not(capsys):
    with slow_start_notice("compiling", after=0.05):
        time.sleep(0.3)
    assert capsys.readouterr().err == "compiling\n"
    with slow_start_notice("compiling", after=0.2) as started:
        started()
        time.sleep(0.4)
    assert "compiling" not in capsys.readouterr().err


def test_a_run_that_ends_before_its_first_progress_leaves_no_notice(capsys):
    # an error before the first progress: nothing may be written after it
    try:
        with slow_start_notice("compiling", after=0.1):
            raise ValueError("bad file")
    except ValueError:
        pass
    time.sleep(0.3)
    assert capsys.readouterr().err == ""


def test_a_bar_written_to_a_file_is_a_line_every_few_seconds_and_a_last_one(capsys,
                                                                           monkeypatch):
    import app.experiments.progress as module

    clock = iter(np.arange(0.0, 1000.0, 0.1))  # each update 0.1 s after the last
    monkeypatch.setattr(module.time, "perf_counter", lambda: float(next(clock)))
    progress = stderr_progress("training")
    for done in range(1, 201):  # 200 updates over 20 s
        progress(done, 200)
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert "\r" not in err and err.endswith("200/200, 20.0 s\n")
    assert lines[0].startswith("training [") and " 1/200" in lines[0]
    assert 4 <= len(lines) <= 6  # the first, one every 5 s, the last: not 200


def test_on_a_terminal_the_bar_is_redrawn_in_place(monkeypatch):
    import io

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    terminal = Terminal()
    monkeypatch.setattr("sys.stderr", terminal)
    progress = stderr_progress("training")
    for done in range(1, 11):
        progress(done, 10)
    assert terminal.getvalue().count("\r") == 10 and terminal.getvalue().count("\n") == 1
