"""Saving the studio's work to a data directory as it is made, and reopening it.

Layout of the data directory::

    session.json         the kept demonstrations in order, the active one, the model's sources
    demos/<key>.csv      one demonstration each (t,x,y,z; ngpca.io format)
    model.npz            the last trained model (ngpca.io format)

Every file is written atomically (temporary file + rename, :func:`ngpca.io.atomic_write_bytes`),
so a crash or a closed tab loses at most the step in progress, never a file. Reading is
forgiving: a missing or corrupted file is reported in :attr:`Restored.problems` and skipped.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

from app.studio.document import KINDS, Demonstration
from ngpca import NGPCA
from ngpca.io import atomic_write_bytes, demo_to_csv, load_demo

SESSION_FORMAT = "ngpca-studio-session"
SESSION_VERSION = 1


def default_data_dir() -> Path:
    """``$XDG_DATA_HOME/ngpca-studio``, or ``~/.local/share/ngpca-studio``."""
    base = os.environ.get("XDG_DATA_HOME") or Path.home() / ".local" / "share"
    return Path(base) / "ngpca-studio"


@dataclass
class Restored:
    """What a data directory held.

    Attributes
    ----------
    demos : list of Demonstration
    active : int or None
    model : NGPCA or None
    trained_on : list of str
        Keys of the demonstrations the model learned from.
    problems : list of str
        Human-readable reasons for anything that could not be read.
    """

    demos: list[Demonstration] = field(default_factory=list)
    active: int | None = None
    model: NGPCA | None = None
    trained_on: list[str] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)


class Session:
    """Reads and writes one data directory.

    Parameters
    ----------
    data_dir : Path
        Created on first write.
    """

    def __init__(self, data_dir: Path):
        self.data_dir = Path(data_dir)
        self.session_file = self.data_dir / "session.json"
        self.model_file = self.data_dir / "model.npz"
        self.demo_dir = self.data_dir / "demos"

    def demo_file(self, demo: Demonstration) -> Path:
        """Where ``demo`` is stored."""
        return self.demo_dir / f"{demo.key}.csv"

    # -- writing ------------------------------------------------------------------------
    def save(self, demos: list[Demonstration], active: int | None,
             trained_on: list[str]) -> None:
        """Write new demonstrations and the session index; drop files no longer listed.

        Parameters
        ----------
        demos : list of Demonstration
            All kept demonstrations, in panel order.
        active : int or None
            Index of the selected one.
        trained_on : list of str
            Keys of the demonstrations the saved model learned from.
        """
        for demo in demos:
            path = self.demo_file(demo)
            if not path.exists():
                atomic_write_bytes(path, demo_to_csv(demo.t, demo.X).encode())
        index = {
            "format": SESSION_FORMAT,
            "version": SESSION_VERSION,
            "demos": [{"key": d.key, "name": d.name, "kind": d.kind} for d in demos],
            "active": None if active is None else demos[active].key,
            "trained_on": list(trained_on),
        }
        atomic_write_bytes(self.session_file, json.dumps(index, indent=1).encode())
        keep = {self.demo_file(d).name for d in demos}
        for path in self.demo_dir.glob("*.csv"):
            if path.name not in keep:
                path.unlink(missing_ok=True)

    def save_model(self, model: NGPCA) -> None:
        """Write the trained model (call :meth:`save` after it to record its sources)."""
        atomic_write_bytes(self.model_file, model.to_bytes())

    # -- reading ------------------------------------------------------------------------
    def restore(self) -> Restored:
        """Read what the data directory holds; never raises for bad content."""
        out = Restored()
        if self.session_file.exists():
            self._restore_demos(out)
        if self.model_file.exists():
            try:
                out.model = NGPCA.load(self.model_file)
            except ValueError as exc:
                out.problems.append(f"The saved model could not be read ({exc}); starting "
                                    "without a model.")
        if out.model is None:
            out.trained_on = []
        return out

    def _restore_demos(self, out: Restored) -> None:
        try:
            index = json.loads(self.session_file.read_text())
            if not isinstance(index, dict) or index.get("format") != SESSION_FORMAT:
                raise ValueError("it is not an NGPCA Studio session file")
            entries = list(index.get("demos", []))
        except (OSError, UnicodeDecodeError, ValueError, TypeError) as exc:
            out.problems.append(f"The session index {self.session_file} could not be read "
                                f"({exc}); starting with no demonstrations.")
            return
        for entry in entries:
            try:
                key, name, kind = str(entry["key"]), str(entry["name"]), str(entry["kind"])
                if kind not in KINDS or not key.isalnum():
                    raise ValueError(f"bad entry {entry!r}")
                t, X = load_demo(self.demo_dir / f"{key}.csv")
            except (KeyError, TypeError, ValueError) as exc:
                out.problems.append(f"A saved demonstration was skipped: {exc}")
                continue
            out.demos.append(Demonstration(name=name, t=t, X=X, kind=kind, key=key))
        keys = [d.key for d in out.demos]
        active = index.get("active")
        if out.demos:
            out.active = keys.index(active) if active in keys else len(keys) - 1
        trained_on = index.get("trained_on", [])
        out.trained_on = [str(k) for k in trained_on] if isinstance(trained_on, list) else []
