"""Progress on the terminal: the bar, and a slow start explained."""

from __future__ import annotations

import time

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
