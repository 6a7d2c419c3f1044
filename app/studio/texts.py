"""What the panel says: the markdown lines of the studio, kept apart from what it does."""

from __future__ import annotations

import math

import numpy as np

from app.studio.player import Player
from ngpca import NGPCA
from ngpca.io import plural
from ngpca.sequence import E_TH, SequenceMetadata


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


def model_summary(model: NGPCA) -> str:
    """Units, components and demonstrations of a model, in one line."""
    demos = SequenceMetadata.from_dict(model.metadata_).n_demonstrations
    return (f"{plural(len(model.centers_), 'unit')}, "
            f"{plural(model.components_.shape[2], 'component')}, "
            f"{plural(demos, 'demonstration')}")


def verification_status(model: NGPCA) -> str:
    """The model's verification against its demonstrations (ngpca.sequence.verify), with a
    visible warning when it failed."""
    meta = SequenceMetadata.from_dict(model.metadata_)
    if meta.verified is None:
        return "Not checked against its demonstrations."
    if meta.verified:
        return f"✅ {meta.verification}"
    return f"⚠️ **Unverified — do not trust this model.** {meta.verification}"


def playback_status(player: Player | None, playing: bool, ddr: float, trained: bool,
                    offset=(0.0, 0.0, 0.0)) -> str:
    """The Reproduce folder's readout: state, step, distance to the (moved) path, eq. 19."""
    moved = "" if not np.any(offset) else f" · moved by {offset_text(offset)}"
    if player is None:
        ready = "Press **Play**." if trained else "Train a model first."
        return f"Start DDR {ddr:.4g}{moved}. {ready}"
    state = "▶ Playing" if playing else "❚❚ Paused"
    lines = [f"{state} · start DDR {ddr:.4g}{moved} · step {player.steps} · "
             f"distance to path **{length(player.distance)}**"]
    if player.reached_at is not None:
        lines.append(f"Reached the path (E < {E_TH * 1000:g} mm, eq. 19) after "
                     f"**{plural(player.reached_at, 'step')}**.")
    else:
        lines.append(f"Not within {E_TH * 1000:g} mm of the path yet.")
    if player.out_of_reach:
        lines.append("Open loop: the target is out of the arm's reach (orange marker).")
    return "  \n".join(lines)
