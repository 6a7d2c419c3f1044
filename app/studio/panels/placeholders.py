"""What a widget of the panel shows before it has content of its own."""

from __future__ import annotations

import numpy as np

#: An empty dropdown's only option (no demonstration, motion or arm to choose yet).
NO_DEMO = "(none)"
#: viser 1.1.1's client never draws a plot that was created with no points, even after its
#: data is set: start with one missing value instead.
EMPTY_PLOT = (np.array([0.0]), np.array([np.nan]))
