"""Compiled (numba) reproduction: one step with its memory test (:func:`complete_gated`) and
a whole closed loop of steps with the identity plant (:func:`rollout_steps`, Fig. 2), made of
the recall of :mod:`ngpca._kernels.recall` (eq. 8-11, 15). ``@njit(cache=True)`` in float64,
compiled on first use; :class:`ngpca.sequence.Reproducer` is the Python loop they equal, bit
for bit (``tests/ngpca/test_fused_recall.py``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .recall import _complete_packed, _finite, _units, _winner_into, pull_in


@njit(cache=True)
def complete_gated(p, packed, s, packed_current, s_current, start, stop, threshold, limit,
                   limit_current):
    """Two completions of eq. 9-11, 15 in one compiled call, and a test between them.

    The completion of ``p`` with the recall ``packed``, and the completion of
    ``p_current``, ``p`` with every entry outside ``start:stop`` set to 0, with the recall
    ``packed_current`` (both as :func:`pack`, of the same units). Where the winners'
    potentials differ by more than ``threshold`` (``not E - E_current <= threshold``) the
    second is returned, else the first: :meth:`ngpca.sequence.Reproducer.predict`'s memory
    test. Each completion is :func:`complete_one`'s, then :func:`pull_in` to ``limit`` (the
    first) or ``limit_current`` (the second).

    Returns
    -------
    z : ndarray, shape (d,)
    winner : int
        -1 if ``p`` is not finite (then ``z`` is undefined).
    """
    d = p.shape[0]
    m = _units(packed, d, s)
    Z = np.empty((1, d))
    winner = _gated(p, packed, s, packed_current, s_current, start, stop, threshold,
                    limit, limit_current, np.empty(d), Z[0], np.empty(m),
                    np.empty((d - min(s, s_current), m)))
    return Z[0], winner


@njit(cache=True)
def _gated(p, packed, s, packed_current, s_current, start, stop, threshold, limit,
           limit_current, p_current, z, energy, V):
    """:func:`complete_gated` into ``z`` (d,); returns the winner. ``p_current`` (d,),
    ``energy`` (m,) and ``V`` (d - min(s, s_current), m) are scratch space."""
    d = p.shape[0]
    if not _finite(p):
        return -1
    p_current[:] = 0.0
    p_current[start:stop] = p[start:stop]
    winner, energy_memory = _winner_into(p, packed, d, s, energy, V)
    winner_current, energy_current = _winner_into(p_current, packed_current, d, s_current,
                                                  energy, V)
    if not energy_memory - energy_current <= threshold:
        _complete_packed(p_current, packed_current, d, s_current, winner_current, z)
        pull_in(z, packed_current, d, s_current, winner_current, energy_current,
                limit_current)
        return winner_current
    _complete_packed(p, packed, d, s, winner, z)
    pull_in(z, packed, d, s, winner, energy_memory, limit)
    return winner


@njit(cache=True)
def rollout_steps(p, packed, s, packed_current, s_current, start, stop, threshold, limit,
                  limit_current, known_start, known_stop, free_start, reverse, offset, factors,
                  positions, targets, winners):
    """Closed-loop steps of a reproduction (Fig. 2) with the identity plant, all compiled:
    :meth:`ngpca.sequence.Reproducer.predict`, the plant, then ``observe``, per step.

    Parameters
    ----------
    p : ndarray, shape (d,)
        The reproducer's offset of eq. 9 (the memory in the known slots), updated in place.
    packed, s, packed_current, s_current, start, stop, threshold, limit, limit_current
        As :func:`complete_gated`; ``packed_current`` empty for a window of two points,
        whose step is :func:`complete_one` and :func:`pull_in` to ``limit``.
    known_start, known_stop, free_start : int
        Where the memory and the predicted point lie in the pattern.
    reverse : bool
        The newest point comes first in the memory (eq. 21), else last.
    offset : ndarray, shape (D,)
        ``P_d`` of eq. 13: added to the targets, taken off the measured positions.
    factors : ndarray, shape (n, D) or (0, D)
        Per step, the plant's ``1 + e (rand - 0.5)`` of eq. 18; empty for no noise.
    positions : ndarray, shape (n, D)
        The plant's measured positions.
    targets : ndarray, shape (n, D)
    winners : ndarray of int, shape (n,)

    Returns
    -------
    int
        The steps done: ``n``, or the first step whose ``p`` is not finite.
    """
    d = p.shape[0]
    D = offset.shape[0]
    gated = packed_current.shape[0] > 0
    noisy = factors.shape[0] > 0
    m = _units(packed, d, s)
    z = np.empty(d)
    p_current = np.empty(d)
    energy = np.empty(m)
    V = np.empty((d - min(s, s_current) if gated else d - s, m))
    for i in range(targets.shape[0]):
        if gated:
            winner = _gated(p, packed, s, packed_current, s_current, start, stop, threshold,
                            limit, limit_current, p_current, z, energy, V)
        elif _finite(p):
            winner, energy_winner = _winner_into(p, packed, d, s, energy, V)
            _complete_packed(p, packed, d, s, winner, z)
            pull_in(z, packed, d, s, winner, energy_winner, limit)
        else:
            winner = -1
        if winner < 0:
            return i
        winners[i] = winner
        for a in range(D):
            targets[i, a] = z[free_start + a] + offset[a]
            positions[i, a] = targets[i, a] * factors[i, a] if noisy else targets[i, a]
        if reverse:  # newest first: shift the memory towards the end
            for a in range(known_stop - 1, known_start + D - 1, -1):
                p[a] = p[a - D]
            for a in range(D):
                p[known_start + a] = positions[i, a] - offset[a]
        else:
            for a in range(known_start, known_stop - D):
                p[a] = p[a + D]
            for a in range(D):
                p[known_stop - D + a] = positions[i, a] - offset[a]
    return targets.shape[0]
