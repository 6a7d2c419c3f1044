"""Progress on the terminal: the bar, and a slow start explained."""

from __future__ import annotations

import time

from app.experiments.progress import stderr_progress


def test_the_bar_counts_up_and_ends_its_line(capsys):
    progress = stderr_progress("training")
    progress(5, 10)
    progress(10, 10)
    err = capsys.readouterr().err
    assert "training [###############               ] 5/10" in err
    assert f"training [{'#' * 30}] 10/10" in err and err.endswith(" s\n")


def test_a_slow_start_is_explained_once_and_a_prompt_one_is_not(capsys):
    stderr_progress("training", slow_start="compiling", after=0.05)
    time.sleep(0.3)
    assert capsys.readouterr().err == "compiling\n"
    prompt = stderr_progress("training", slow_start="compiling", after=0.2)
    prompt(1, 10)
    time.sleep(0.4)
    assert "compiling" not in capsys.readouterr().err
