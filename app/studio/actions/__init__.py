"""The studio's controller, one part per thing the user does.

Each part takes the document's lock itself in its public methods; helpers that must run
under it are marked :func:`~app.studio.document.holding_lock` and refuse to run without it.
"""

from __future__ import annotations

from dataclasses import dataclass

from app.studio.actions.demos import Demonstrations
from app.studio.actions.experiments import Experiments
from app.studio.actions.files import Files
from app.studio.actions.playback import Playback
from app.studio.actions.recording import Recording
from app.studio.actions.relocation import Relocation
from app.studio.actions.replay import Replay
from app.studio.actions.robot import Robots
from app.studio.actions.training import Training


@dataclass(frozen=True)
class StudioActions:
    """The narrow interface the panel talks to: one part per folder of the panel."""

    demos: Demonstrations
    recording: Recording
    training: Training
    playback: Playback
    relocation: Relocation
    replay: Replay
    files: Files
    experiments: Experiments
    robots: Robots
