"""Numbers in messages: counts with their noun (:func:`plural`), and kept short: ``1e150``
is not shown as its 151 digits.

A message formats its numbers with a fixed count of decimals (``f"{x:.4f}"``), which suits
the sizes a user means (metres, millimetres). An extreme input (``--start 1e150,0,0``) would
then print 150-300 digits; :func:`number` switches to four significant digits beyond human
sizes, and :func:`short_numbers` shortens any such run in a finished message (the command
line and the studio pass every error through it).
"""

from __future__ import annotations

import re

#: Beyond this magnitude (or, nonzero, below its inverse) a number is shown as ``1.234e+150``.
HUMAN_MAGNITUDE = 1e6

_LONG_NUMBER = re.compile(r"-?\d{16,}(?:\.\d+)?(?:e[+-]?\d+)?|-?\d+\.\d{16,}")


def number(value: float, decimals: int = 4) -> str:
    """``value`` with ``decimals`` decimals when it is of human size, else ``%.4g``."""
    value = float(value)
    magnitude = abs(value)
    if magnitude != 0 and not 1 / HUMAN_MAGNITUDE <= magnitude < HUMAN_MAGNITUDE:
        return f"{value:.4g}"
    return f"{value:.{decimals}f}"


def short_numbers(text: str) -> str:
    """``text`` with every number of more than 15 digits in four significant digits."""
    return _LONG_NUMBER.sub(lambda match: f"{float(match.group()):.4g}", text)


def plural(n: int, word: str) -> str:
    """A count for messages: ``1 point``, ``1,000 points``."""
    return f"{n:,} {word}{'' if n == 1 else 's'}"
