"""A benchmark's printed tables, also written as a Markdown page (``--markdown PATH``).

The documentation's Results pages are these files, made by the benchmarks and committed, never
typed by hand. The page says how it was made: the command, the date, the machine and the
load average before and after.
"""

from __future__ import annotations

import contextlib
import datetime
import io
import os
import platform
import re
import sys
from collections.abc import Iterator
from pathlib import Path

from ngpca.files import atomic_write_bytes


class _Tee(io.TextIOBase):
    """Text written to the terminal and kept."""

    def __init__(self, terminal) -> None:
        self.terminal, self.kept = terminal, io.StringIO()

    def write(self, text: str) -> int:
        self.terminal.write(text)
        return self.kept.write(text)

    def flush(self) -> None:
        self.terminal.flush()


def page(title: str, intro: str, printed: str, command: str, load: tuple[float, float]) -> str:
    """The Markdown page: ``printed`` (already Markdown tables and lines) under a header
    that says what was run, when and where. Indented notes become a list at the end, and the
    printed headings move under the page's title."""
    lines = printed.rstrip().splitlines()
    body = [line for line in lines if not line.startswith("    ")]
    notes = [f"- {line.strip()}" for line in lines if line.startswith("    ")]
    if notes:  # the indented notes printed under a table row, as a list after the tables
        body += ["", "Problems seen:", "", *notes]
    levels = [len(m.group(1)) for line in body if (m := re.match(r"(#+) ", line))]
    if levels:  # the printed headings go under the page's title
        shift = 2 - min(levels)
        body = [re.sub(r"^(#+) ", lambda m: "#" * (len(m.group(1)) + shift) + " ", line)
                for line in body]
    when = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    machine = f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
    return "\n".join([
        f"# {title}", "", intro, "",
        f"Made by `{command}` on {when} ({machine}; load average {load[0]:.2f} before, "
        f"{load[1]:.2f} after). Do not edit: run the command again.", "",
        *body, ""])


@contextlib.contextmanager
def markdown_copy(path: Path | None, title: str, intro: str) -> Iterator[None]:
    """Print as usual and, if ``path`` is given, write what was printed as a Markdown page
    (atomically, when the block ends without an error)."""
    if path is None:
        yield
        return
    before = os.getloadavg()[0]
    tee = _Tee(sys.stdout)
    with contextlib.redirect_stdout(tee):
        yield
    command = " ".join(["python -m", f"benchmarks.{Path(sys.argv[0]).stem}", *sys.argv[1:]])
    text = page(title, intro, tee.kept.getvalue(), command, (before, os.getloadavg()[0]))
    atomic_write_bytes(Path(path), text.encode())
    print(f"wrote {path}")
