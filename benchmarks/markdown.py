"""A benchmark's printed tables, also written as a Markdown page (``--markdown PATH``).

The documentation's Results pages are these files, made by the benchmarks and committed, never
typed by hand. The page says how it was made: the command, the date, the machine (its CPU
model and vector instructions, read from the host) and the load average before and after.
"""

from __future__ import annotations

import contextlib
import datetime
import io
import os
import platform
import re
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

from ngpca.files import atomic_write_bytes

#: Vector instruction sets, widest first, with the float64 lanes of one fused multiply-add.
VECTOR_LANES = (("avx512f", 8), ("avx2", 4), ("avx", 4), ("sse2", 2))
#: Fused multiply-add units per core: not readable from the host; two on the x86 server cores
#: these benchmarks run on (Skylake-SP and later Xeons, Zen EPYCs).
FMA_UNITS = 2


def cpu_info(text: str | None = None) -> dict[str, str]:
    """The first processor's fields of ``/proc/cpuinfo`` (``text`` instead, if given; empty
    where the host has none)."""
    if text is None:
        try:
            text = Path("/proc/cpuinfo").read_text()
        except OSError:
            return {}
    fields = {}
    for line in text.split("\n\n")[0].splitlines():
        key, _, value = line.partition(":")
        fields[key.strip()] = value.strip()
    return fields


def vector_isa(info: dict[str, str]) -> tuple[str, int]:
    """The widest vector instruction set the host has and its float64 lanes (``"none"``,
    1 if it names none)."""
    flags = set(info.get("flags", "").split())
    for name, lanes in VECTOR_LANES:
        if name in flags:
            return name, lanes
    return "none", 1


def peak_gflops(info: dict[str, str]) -> float | None:
    """One core's float64 peak, GFLOP/s, from the host: its clock (``cpu MHz``) x the lanes of
    its widest vector instructions x 2 (a multiply and an add) x ``FMA_UNITS`` where it has
    FMA (else one add and one multiply unit). None where the clock is not known."""
    try:
        ghz = float(info["cpu MHz"]) / 1e3
    except (KeyError, ValueError):
        return None
    _, lanes = vector_isa(info)
    units = FMA_UNITS if "fma" in info.get("flags", "").split() else 1
    return ghz * lanes * 2 * units


def machine(info: dict[str, str] | None = None) -> str:
    """The host in a few words: CPU model, cores, widest vector instructions, Python."""
    info = cpu_info() if info is None else info
    model = info.get("model name", platform.processor() or platform.machine())
    isa, _ = vector_isa(info)
    return (f"{model}, {os.cpu_count()} cores, {isa.upper()}, "
            f"Python {platform.python_version()}")


def commit() -> str:
    """The checkout's commit (short), "with uncommitted changes" if the tracked files differ
    from it; "an unknown commit" outside a git checkout."""
    here = Path(__file__).resolve().parent
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=here,
                              capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=here, capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return "an unknown commit"
    return f"{head} with uncommitted changes" if dirty.strip() else head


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
    return "\n".join([
        f"# {title}", "", intro, "",
        f"Made by `{command}` at commit {commit()} on {when} ({machine()}; load average "
        f"{load[0]:.2f} before, {load[1]:.2f} after). Do not edit: run the command again.", "",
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
