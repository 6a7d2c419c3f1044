"""What the panel says: the markdown lines of the studio, kept apart from what it does."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from app.studio.player import Player
from ngpca.messages import plural
from ngpca.sequence import E_TH, SequenceModel


def length(metres: float) -> str:
    """A distance in readable units: mm below 10 cm, cm below 1 m, then m."""
    if not math.isfinite(metres):
        return "∞"
    if metres < 0.1:
        return f"{metres * 1000:.2f} mm"
    if metres < 1.0:
        return f"{metres * 100:.1f} cm"
    return f"{metres:,.2f} m"


def offset_text(offset) -> str:
    """``P_d`` (eq. 13) as ``(dx, dy, dz) cm``."""
    return "(" + ", ".join(f"{v * 100:+.1f}" for v in np.asarray(offset, float)) + ") cm"


def placement_status(offset, out_of_reach: float) -> str:
    """The moved path's readout: where it is and how much of it the arm cannot reach."""
    if not np.any(offset):
        return "Drag the small handle on top of the learned path to play the motion elsewhere."
    line = f"Moved by P_d = {offset_text(offset)} (eq. 13)."
    if out_of_reach > 0:
        return (f"{line} **{out_of_reach:.0%} of the moved path is out of the arm's reach** "
                "(red): there the loop runs open.")
    return f"{line} The arm reaches all of it."


def model_summary(model: SequenceModel) -> str:
    """Units, components and demonstrations of a model, in one line."""
    demos = model.metadata.n_demonstrations
    return (f"{plural(len(model.estimator.centers_), 'unit')}, "
            f"{plural(model.estimator.components_.shape[2], 'component')}, "
            f"{plural(demos, 'demonstration')}")


def verification_status(model: SequenceModel) -> str:
    """The model's verification against its demonstrations (ngpca.sequence.verify), with a
    visible warning when it failed."""
    meta = model.metadata
    if meta.verified is None:
        return "Not checked against its demonstrations."
    if meta.verified:
        return f"✔ {meta.verification}"
    return f"⚠️ **Unverified — do not trust this model.** {meta.verification}"


def verification_detail(model: SequenceModel) -> str:
    """The verification in full, for the Train folder's fold-out: the grouping's reasons and
    every motion's detail (:meth:`~ngpca.sequence.MotionsReport.lines`) when it ran in this
    process (a loaded model keeps only its summary)."""
    report = model.report
    if report is None:
        return model.metadata.verification or "Not checked against its demonstrations."
    return "  \n".join(line.strip() for line in report.lines(verbose=True))


def playback_status(player: Player | None, playing: bool, start: float | str, trained: bool,
                    offset=(0.0, 0.0, 0.0), paths: Sequence[str] = ()) -> str:
    """The Reproduce folder's readout: state, start, step, distance to the (moved) path
    (eq. 19) and, when the model learned several, which path the reproduction is on.

    ``start`` is the start DDR (eq. 20) or where on the path it starts ("its first
    point"); ``paths`` names the learned paths in order.
    """
    moved = "" if not np.any(offset) else f" · moved by {offset_text(offset)}"
    begin = f"start DDR {start:.4g}" if not isinstance(start, str) else f"start at {start}"
    if player is None:
        ready = "Press **Play**." if trained else "Train a model first."
        return f"{begin[0].upper()}{begin[1:]}{moved}. {ready}"
    state = "▶ Playing" if playing else "❚❚ Paused"
    on = "" if len(paths) < 2 or player.nearest is None else \
        f" · on **{paths[player.nearest]}**"
    lines = [f"{state} · {begin}{moved} · step {player.steps} · "
             f"distance to path **{length(player.distance)}**{on}"]
    if player.goal_distance is not None:
        at_goal = player.goal_distance < E_TH
        lines.append(f"{'At rest at' if at_goal else 'Flowing to'} the goal: "
                     f"**{length(player.goal_distance)}** from it.")
    if player.reached_at is not None:
        lines.append(f"Reached the path (E < {E_TH * 1000:g} mm, eq. 19) after "
                     f"**{plural(player.reached_at, 'step')}**.")
    else:
        lines.append(f"Not within {E_TH * 1000:g} mm of the path yet.")
    if player.out_of_reach:
        lines.append("Open loop: the target is out of the arm's reach (orange marker).")
    return "  \n".join(lines)
