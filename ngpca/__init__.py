"""ngpca: Neural Gas with local PCA for learning and reproducing sequences.

The paper's method (Arena et al., "Learning sequences with neural gas for robot motion
planning"): :class:`NGPCA` learns a distribution of patterns with hyper-ellipsoid units and
completes any part of a pattern from the rest; :mod:`ngpca.sequence` turns that into motion
reproduction, forward and reversed.
"""

from .model import NGPCA

__all__ = ["NGPCA"]
__version__ = "0.1.0"
