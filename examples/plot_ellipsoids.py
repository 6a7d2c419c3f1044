"""
The ellipsoids of a learned figure eight
========================================

Train on the shipped figure eight.
"""

import matplotlib.pyplot as plt

plt.plot([0, 1], [0, 1])
