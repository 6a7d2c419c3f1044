"""Saving the studio's work to a data directory as it is made, and reopening it.

Layout of the data directory::

    session.json         the kept demonstrations in order (with the motion each shows), the
                         active one, the model's sources
    demos/<key>.csv      one demonstration each (t,x,y,z; ngpca.io format)
    model.npz            the last trained model (ngpca.io format)
    removed/<key>.csv    demonstrations removed (Undo, Remove, Clear): kept, never deleted
    *.damaged-<time>     a file that could not be read at start-up, moved aside

Every file is written atomically (temporary file + rename, :func:`ngpca.files.atomic_write_bytes`),
so a crash or a closed tab loses at most the step in progress, never a file. Reading is
forgiving: a missing file is skipped and a damaged one moved aside (renamed, never deleted);
both are reported in :attr:`Restored.problems`. Files inside the data directory are never read
through a symbolic link (a link to ``/etc/passwd`` would show its first line in the problem
reported): a link there is moved aside as damage, unread.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

from app.studio.document import AUTO, KINDS, Demonstration
from app.studio.uploads import model_from_upload
from ngpca._json import parse_json
from ngpca.files import atomic_write_bytes, read_regular_file
from ngpca.io import demo_to_csv, load_demo
from ngpca.model_file import read_file_bytes
from ngpca.sequence import SequenceModel

SESSION_FORMAT = "ngpca-studio-session"
SESSION_VERSION = 1
MAX_SESSION_BYTES = 2**20  # the index lists keys and names only: a few kB
MAX_KEY_CHARS = 64  # the studio's keys are 12 hex digits; a file name may have 255 bytes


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
    model : SequenceModel or None
    trained_on : list of str
        Keys of the demonstrations the model learned from.
    problems : list of str
        Human-readable reasons for anything that could not be read.
    """

    demos: list[Demonstration] = field(default_factory=list)
    active: int | None = None
    model: SequenceModel | None = None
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
        self.removed_dir = self.data_dir / "removed"

    def demo_file(self, demo: Demonstration) -> Path:
        """Where ``demo`` is stored."""
        return self.demo_dir / f"{demo.key}.csv"

    # -- writing ------------------------------------------------------------------------
    def save(self, demos: list[Demonstration], active: int | None,
             trained_on: list[str]) -> None:
        """Write new demonstrations and the session index; move files no longer listed
        into ``removed/`` (a restored demonstration's file comes back from there).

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
                kept = self.removed_dir / path.name
                if kept.is_file():
                    os.replace(kept, path)  # restored: the same file comes back
                else:
                    atomic_write_bytes(path, demo_to_csv(demo.t, demo.X).encode())
        index = {
            "format": SESSION_FORMAT,
            "version": SESSION_VERSION,
            "demos": [{"key": d.key, "name": d.name, "kind": d.kind, "motion": d.motion}
                      for d in demos],
            "active": None if active is None else demos[active].key,
            "trained_on": list(trained_on),
        }
        atomic_write_bytes(self.session_file, json.dumps(index, indent=1).encode())
        keep = {self.demo_file(d).name for d in demos}
        for path in self.demo_dir.glob("*.csv"):
            if path.name not in keep:
                self.removed_dir.mkdir(parents=True, exist_ok=True)
                os.replace(path, self.removed_dir / path.name)

    def save_model(self, model: SequenceModel) -> None:
        """Write the trained model (call :meth:`save` after it to record its sources)."""
        atomic_write_bytes(self.model_file, model.to_bytes())

    # -- reading ------------------------------------------------------------------------
    def restore(self) -> Restored:
        """Read what the data directory holds; never raises for bad content.

        A damaged session index, model or demonstration file is moved aside (renamed
        ``NAME.damaged-YYYYmmdd-HHMMSS``, kept for the user) and reported in
        :attr:`Restored.problems`; the studio then starts on what is left. If the index is
        damaged, the demonstration files it listed are recovered from ``demos/``.
        """
        out = Restored()
        if self.demo_dir.is_symlink():
            out.problems.append(self._link_moved(self.demo_dir, "The demonstrations folder"))
        if self.session_file.is_symlink():
            out.problems.append(self._link_moved(self.session_file, "The session index") +
                                " The saved demonstrations are recovered from their files.")
            self._recover_demos(out)
        elif self.session_file.exists():
            self._restore_demos(out)
        elif self.demo_dir.is_dir():
            self._recover_demos(out)
        if self.model_file.is_symlink():
            out.problems.append(self._link_moved(self.model_file, "The saved model") +
                                " Starting without a model.")
        elif self.model_file.exists():
            try:
                out.model = model_from_upload(read_file_bytes(self.model_file, "saved model"),
                                              str(self.model_file))
            except ValueError as exc:
                out.problems.append(f"The saved model could not be read ({exc}); "
                                    f"{self._move_aside(self.model_file)} Starting without a "
                                    "model.")
        if out.model is None:
            out.trained_on = []
        return out

    def _link_moved(self, path: Path, what: str) -> str:
        """Move a symbolic link aside unread; the sentence saying so."""
        return (f"{what} {path} is a symbolic link; files in the data directory are never "
                f"read through links: {self._move_aside(path)}")

    def _move_aside(self, path: Path) -> str:
        """Rename a damaged file (or a link, not its target) to ``NAME.damaged-TIMESTAMP``;
        a sentence saying where."""
        stamp = time.strftime("%Y%m%d-%H%M%S")
        target = path.with_name(f"{path.name}.damaged-{stamp}")
        for n in range(2, 100):
            if not os.path.lexists(target):
                break
            target = path.with_name(f"{path.name}.damaged-{stamp}-{n}")
        try:
            os.replace(path, target)
        except OSError as exc:
            return f"it could not be moved aside ({exc.strerror}) and was left as it is."
        return f"it was kept as {target}."

    def _restore_demos(self, out: Restored) -> None:
        try:
            raw = read_regular_file(self.session_file, "session index", MAX_SESSION_BYTES)
            index = parse_json(raw.decode("utf-8"), str(self.session_file))
            if not isinstance(index, dict) or index.get("format") != SESSION_FORMAT:
                raise ValueError("it is not an NGPCA Studio session file")
            entries = index.get("demos", [])
            if not isinstance(entries, list):
                raise ValueError("its 'demos' entry is not a list")
        except (UnicodeDecodeError, ValueError) as exc:
            out.problems.append(f"The session index {self.session_file} could not be read "
                                f"({exc}); {self._move_aside(self.session_file)} The saved "
                                "demonstrations are recovered from their files.")
            self._recover_demos(out)
            return
        for entry in entries:
            try:
                if not isinstance(entry, dict):
                    raise ValueError(f"bad entry {entry!r}"[:200])
                key, name, kind = str(entry["key"]), str(entry["name"]), str(entry["kind"])
                if kind not in KINDS or not key.isalnum() or len(key) > MAX_KEY_CHARS:
                    raise ValueError(f"bad entry {entry!r}"[:200])
            except (KeyError, ValueError) as exc:
                out.problems.append(f"A saved demonstration was skipped: {exc}")
                continue
            self._restore_demo(out, key, name, kind, entry.get("motion", AUTO))
        keys = [d.key for d in out.demos]
        active = index.get("active")
        if out.demos:
            out.active = keys.index(active) if active in keys else len(keys) - 1
        trained_on = index.get("trained_on", [])
        out.trained_on = [str(k) for k in trained_on] if isinstance(trained_on, list) else []

    def _restore_demo(self, out: Restored, key: str, name: str, kind: str,
                      motion: object = AUTO) -> None:
        """Keep the demonstration stored under ``key``; a ``motion`` that is not one
        (:class:`Demonstration`) is reported and left to the automatic grouping."""
        path = self.demo_dir / f"{key}.csv"
        if path.is_symlink():
            out.problems.append(self._link_moved(path, f"The saved demonstration {name!r}"))
            return
        try:
            t, X = load_demo(path)
        except ValueError as exc:
            moved = self._move_aside(path) if os.path.lexists(path) else "the file is missing."
            out.problems.append(f"The saved demonstration {name!r} could not be read ({exc}); "
                                f"{moved}")
            return
        try:
            demo = Demonstration(name=name, t=t, X=X, kind=kind, key=key, motion=motion)
        except ValueError as exc:
            out.problems.append(f"The motion of the saved demonstration {name!r} was not "
                                f"kept ({exc}); it is grouped automatically.")
            demo = Demonstration(name=name, t=t, X=X, kind=kind, key=key)
        out.demos.append(demo)

    def _recover_demos(self, out: Restored) -> None:
        """Keep every readable ``demos/*.csv`` (oldest first) when the index is lost."""
        if self.demo_dir.is_symlink() or not self.demo_dir.is_dir():
            return
        paths = sorted(self.demo_dir.glob("*.csv"), key=lambda p: p.lstat().st_mtime)
        for path in paths:
            if path.stem.isalnum() and len(path.stem) <= MAX_KEY_CHARS:
                self._restore_demo(out, path.stem, f"recovered {path.stem[:6]}", "file")
        if out.demos:
            out.active = len(out.demos) - 1
