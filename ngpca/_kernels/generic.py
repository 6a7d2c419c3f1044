"""The compiled (numba) online training of NGPCA, eq. 1-7 with RRLSA (eq. 5), and its cut-off.

:func:`online_steps` runs the steps of the numpy reference
:func:`ngpca._kernels.reference.online_steps` with each unit's arithmetic in the same order,
so the two agree to rounding. The loops run over the units, which numba vectorises.
Everything is ``@njit(cache=True)`` in float64 and compiles lazily on the first call
(importing this module compiles nothing).

The cut-off
-----------
Late in training the neighbourhood range ``rho`` is small and the learning rate
``alpha_r = eps exp(-r / rho)`` of eq. 1 falls below 1e-40 from rank 1 on. For unit ``j``
there is a level ``B_j`` (:func:`_deviations`) below which no ``alpha``-term of eq. 1, 4 and
5 can change a double of that unit: ``alpha |xi_i| < ulp(c_i) / 2`` for the centre,
``alpha |r - v| < ulp(v) / 2`` for the residual variance, and in eq. 5
``(1 - alpha) = 1`` and ``alpha y_l x_i < ulp(lambda_l w_li) / 2``. The step then
ranks only the ``K`` units whose rank weight lies above ``min_j B_j`` (a partial selection
instead of a full sort) and updates only them. The others are left as they are; the full
update would leave their centres and ``v_res`` unchanged too and only re-normalise their
eigenvectors, a change of a few ulps (``tests/test_cutoff.py`` bounds the difference).
Where the cut-off would skip fewer than half the units, the step runs untruncated.
``cutoff=False`` runs every unit as the reference does.

Layout: the state is copied into unit-last arrays, ``C`` (d, m), ``Wt`` (q, d, m), ``L``
(q, m). The units a step updates are gathered into the first ``n`` columns of block arrays
of the same layout, updated there (vectorised over the block) and scattered back. Shapes:
``m`` units, ``d`` dimensions, ``q`` principal components.

This loop serves every ``d`` and ``q``; for the shapes of
:data:`ngpca._kernels.fused.codegen.SHAPES` (d = 6, q = 2: pairs of 3-D points; d = 12,
q = 2: windows of 4 points) :func:`ngpca._kernels.fused.driver.online_steps`, the entry
point the estimator uses, runs a fused, unrolled loop instead, which gives the same result
bit for bit.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .reference import RANKINGS

_VOLUME = RANKINGS.index("volume")  # the int code of ``ranking`` seen by the compiled loop
_ALPHA_FLUSH = 1e-250  # smaller learning rates are set to 0 (see _rank_weights)
_PARTIAL = 32  # up to this many leading ranks by partial selection, more by a full sort
_COUNTED = 256  # up to this many units, a full ranking counts ranks instead of sorting
_RUN = 16  # the merge sort sorts runs of this many units by insertion, then merges them
_INSERTED = 12  # from 2 _SAMPLE units on, this many leading ranks by insertion, more by a sample
_SAMPLE = 32  # the threshold selection samples this many distances
# Fewer updated units go one by one (scalar loops), more as a block (vectorised). At d = 10,
# q = 7, m = 160 one unit costs 1.2 us alone and a block 3.3 us plus 0.6 us a unit.
_SCALAR = 6


def online_steps(P, order, eps_t, rho_t, centers, W, lam, v_res, floor: float, ranking: str,
                 cutoff: bool = True, rank_floor: float = 0.0):
    """Compiled :func:`ngpca._kernels.reference.online_steps`: the same signature, semantics and
    result.

    Parameters
    ----------
    P : ndarray, shape (N, d)
        Training patterns.
    order : ndarray of int, shape (n,)
        Indices into ``P`` of the patterns to present, in order.
    eps_t, rho_t : ndarray, shape (n,)
        Learning rate and neighbourhood range of eq. 1 at each step.
    centers : ndarray, shape (m, d), updated in place
    W : ndarray, shape (m, d, q), updated in place
    lam : ndarray, shape (m, q), updated in place
    v_res : ndarray, shape (m,), updated in place
    floor : float
        Smallest eigenvalue and ``sigma^2`` allowed.
    ranking : {"volume", "potential"}
        Rank units by eq. 6 or by eq. 2.
    cutoff : bool, default=True
        Skip the units whose rank weight cannot change them (see the module docstring).
    rank_floor : float, default=0.0
        Also skip the ranks ``r >= 1`` whose ``exp(-r / rho)`` is at most this (a truncated
        neighbourhood, as :func:`ngpca._kernels.reference.online_step`'s ``rank_floor``).

    Returns
    -------
    float
        Mean winner reconstruction error over these steps.
    """
    return _online_steps(*_arguments(P, order, eps_t, rho_t, centers, W, lam, v_res, floor,
                                     ranking, cutoff, rank_floor))


def _arguments(P, order, eps_t, rho_t, centers, W, lam, v_res, floor, ranking, cutoff,
               rank_floor):
    """The arguments of :func:`online_steps` checked and converted for the compiled loop."""
    if ranking not in RANKINGS:
        raise ValueError(f"ranking must be one of {list(RANKINGS)}; got {ranking!r}")
    for name, arr in (("centers", centers), ("W", W), ("lam", lam), ("v_res", v_res)):
        if arr.dtype != np.float64 or not arr.flags.c_contiguous:
            raise ValueError(f"{name} must be a C-contiguous float64 array (updated in place)")
    return (
        np.ascontiguousarray(P, dtype=np.float64),
        np.ascontiguousarray(order, dtype=np.int64),
        np.ascontiguousarray(eps_t, dtype=np.float64),
        np.ascontiguousarray(rho_t, dtype=np.float64),
        centers, W, lam, v_res, float(floor), RANKINGS.index(ranking), bool(cutoff),
        float(rank_floor),
    )


@njit(cache=True)
def _online_steps(P, order, eps_t, rho_t, centers, W, lam, v_res, floor, ranking, cutoff,
                  rank_floor):
    """The loop of :func:`online_steps`; ``ranking`` is the index of its name in RANKINGS.

    Besides the state, each unit keeps what its ranking distance needs and what changes
    only when the unit is updated (:func:`_refresh`). A step that updates every unit does
    so in place; one that updates the ``n < m`` leading ranks gathers them into blocks,
    updates the blocks with the same code and scatters them back.
    """
    m, d, q = W.shape
    C, Wt, L = _to_unit_last(centers, W, lam)
    v = v_res.copy()
    v_floor = floor * (d - q)
    cache = np.empty((5 + q, m))
    _refresh(C, Wt, L, v, v_floor, cache, m)
    xi, y, residual, W_new = _deviation_work(m, d, q)
    dist, top, buffer, keys, alpha = _ranking_work(m)
    work = _update_work(m, d, q)
    scratch = work[1]
    volume = ranking == _VOLUME
    total = 0.0
    for k in range(order.shape[0]):
        level = _deviations(P[order[k]], C, Wt, v, cache, volume, cutoff, xi, y, residual,
                            dist, scratch)
        n = _leading_ranks(eps_t[k], rho_t[k], level, rank_floor, dist, alpha, top, buffer,
                           keys)
        total += residual[top[0]]
        Wt, W_new = _update_leading(n, top, alpha, C, Wt, L, v, xi, y, residual, cache, floor,
                                    v_floor, W_new, work)
    _from_unit_last(C, Wt, L, centers, W, lam)
    v_res[:] = v
    return total / max(order.shape[0], 1)


@njit(cache=True, inline="always")
def _deviation_work(m, d, q):
    """The deviations of ``m`` units of shape (d, q) that a step's updates read, as
    :func:`_deviations` writes them (``xi``, ``y``, ``residual``), and the spare
    eigenvectors ``W_new`` of :func:`_update_leading`."""
    return np.empty((d, m)), np.empty((q, m)), np.empty(m), np.empty((q, d, m))


@njit(cache=True, inline="always")
def _ranking_work(m):
    """What a step's ranking of ``m`` units fills (:func:`_leading_ranks`): the distances,
    the leading ranks and a buffer, the sort keys and the learning rates."""
    return (np.empty(m), np.empty(m, np.int64), np.empty(m, np.int64), np.empty(2 * m),
            np.empty(m))


@njit(cache=True)
def _update_work(m, d, q):
    """The workspace of :func:`_update_leading` for ``m`` units of shape (d, q): learning
    rates by unit, scratch, and the block arrays of ``C``, ``Wt``, ``L``, ``v_res``, ``xi``,
    ``y``, ``residual`` and the cache."""
    return (np.empty(m), np.empty((3 * d + 2, m)),
            (np.empty((d, m)), np.empty((q, d, m)), np.empty((q, m)), np.empty(m),
             np.empty((d, m)), np.empty((q, m)), np.empty(m), np.empty((5 + q, m))))


@njit(cache=True)
def _update_leading(n, top, alpha, C, Wt, L, v, xi, y, residual, cache, floor, v_floor, W_new,
                    work):
    """Eq. 1, 5 and 4 on the units of the ``n`` leading ranks ``top[:n]`` with learning rates
    ``alpha[:n]``, and their cached terms: all units in place, fewer than ``_SCALAR`` one by
    one, others gathered into blocks and scattered back. ``xi``, ``y`` and ``residual`` hold
    those units' deviations (:func:`_deviations`). Returns the arrays of the eigenvectors
    and of the spare ``W_new`` (swapped where every unit was updated).
    """
    unit_alpha, scratch, (bC, bW, bL, bv, bxi, by, bres, bcache) = work
    m = C.shape[1]
    if n == m:
        for r in range(m):
            unit_alpha[top[r]] = alpha[r]
        _update(C, Wt, L, v, xi, y, residual, unit_alpha, m, floor, v_floor, W_new, scratch)
        _refresh(C, W_new, L, v, v_floor, cache, m)
        return W_new, Wt
    if n < _SCALAR:
        for r in range(n):
            _update_unit(top[r], C, Wt, L, v, xi, y, residual, alpha[r], floor, v_floor,
                         W_new, scratch)
            _refresh_unit(top[r], C, Wt, L, v, v_floor, cache)
        return Wt, W_new
    _gather(top, n, C, Wt, L, v, xi, y, residual, bC, bW, bL, bv, bxi, by, bres)
    _update(bC, bW, bL, bv, bxi, by, bres, alpha, n, floor, v_floor, W_new, scratch)
    _refresh(bC, W_new, bL, bv, v_floor, bcache, n)
    _scatter(top, n, bC, W_new, bL, bv, bcache, C, Wt, L, v, cache)
    return Wt, W_new


@njit(cache=True)
def _to_unit_last(centers, W, lam):
    """Copies of the state with the unit index last: C (d, m), Wt (q, d, m), L (q, m)."""
    m, d, q = W.shape
    C = np.empty((d, m))
    Wt = np.empty((q, d, m))
    L = np.empty((q, m))
    for j in range(m):
        for i in range(d):
            C[i, j] = centers[j, i]
            for l in range(q):
                Wt[l, i, j] = W[j, i, l]
        for l in range(q):
            L[l, j] = lam[j, l]
    return C, Wt, L


@njit(cache=True)
def _from_unit_last(C, Wt, L, centers, W, lam):
    """Write the unit-last copies back into ``centers`` (m, d), ``W`` (m, d, q), ``lam``."""
    m, d, q = W.shape
    for j in range(m):
        for i in range(d):
            centers[j, i] = C[i, j]
            for l in range(q):
                W[j, i, l] = Wt[l, i, j]
        for l in range(q):
            lam[j, l] = L[l, j]


@njit(cache=True)
def _refresh(C, Wt, L, v_res, v_floor, cache, n):
    """Recompute the cached terms of the first ``n`` units from their state.

    Rows of ``cache`` (5 + q, m): ``ln det Lambda + (d - q) ln sigma^2`` (eq. 2), ``V^(2/d)``
    (eq. 7), ``sigma^2`` (eq. 3), ``min_i c_i^2`` (0 while ``v_res`` lies below its floor,
    which the next update raises it to), ``min_{l,i} lambda_l |w_li|``, then
    ``1 / lambda_l``. The log volume is the log of the product where that product is a
    normal number (one logarithm instead of ``q + 1``), else the sum of the logs.
    """
    q, d, m = Wt.shape
    for j in range(n):
        cache[2, j] = v_res[j] / (d - q)
        cache[3, j] = np.inf
        cache[4, j] = np.inf
    for l in range(q):
        for j in range(n):
            cache[5 + l, j] = 1.0 / L[l, j]
    for i in range(d):
        for j in range(n):
            cache[3, j] = min(cache[3, j], C[i, j] * C[i, j])
    for l in range(q):
        for i in range(d):
            for j in range(n):
                cache[4, j] = min(cache[4, j], L[l, j] * abs(Wt[l, i, j]))
    for j in range(n):
        log_volume = _log_volume(L, j, cache[2, j], d)
        cache[0, j] = log_volume
        cache[1, j] = np.exp(log_volume / d)
        if not v_res[j] >= v_floor:
            cache[3, j] = 0.0


@njit(cache=True, inline="always")
def _log_volume(L, j, sigma2, d):
    """``ln det`` of unit ``j``'s covariance, ``sum ln lambda + (d - q) ln sigma^2`` (eq. 2),
    as one logarithm of the product where that cannot overflow or underflow."""
    q = L.shape[0]
    product = 1.0
    for l in range(q):
        product *= L[l, j]
    for _ in range(d - q):
        product *= sigma2
    if 1e-300 < product < 1e300:
        return np.log(product)
    log_volume = 0.0
    for l in range(q):
        log_volume += np.log(L[l, j])
    return log_volume + (d - q) * np.log(sigma2)


@njit(cache=True)
def _refresh_unit(j, C, Wt, L, v_res, v_floor, cache):
    """:func:`_refresh` of unit ``j`` alone, in scalar loops (the same arithmetic)."""
    q, d, m = Wt.shape
    sigma2 = v_res[j] / (d - q)
    cache[2, j] = sigma2
    smallest = np.inf
    for i in range(d):
        smallest = min(smallest, C[i, j] * C[i, j])
    cache[3, j] = smallest if v_res[j] >= v_floor else 0.0
    smallest = np.inf
    for l in range(q):
        cache[5 + l, j] = 1.0 / L[l, j]
        for i in range(d):
            smallest = min(smallest, L[l, j] * abs(Wt[l, i, j]))
    cache[4, j] = smallest
    log_volume = _log_volume(L, j, sigma2, d)
    cache[0, j] = log_volume
    cache[1, j] = np.exp(log_volume / d)


@njit(cache=True)
def _deviations(x, C, Wt, v_res, cache, volume, cutoff, xi, y, residual, dist, scratch):
    """Per unit: ``xi = x - c``, ``y = W^T xi``, reconstruction error and ranking distance.

    ``x`` (d,); writes ``xi`` (d, m), ``y`` (q, m), ``residual`` (m,)
    ``max(xi^T xi - y^T y, 0)`` and ``dist`` (m,): eq. 6 if ``volume`` else eq. 2, with
    ``sigma^2 = v_res / (d - q)`` (eq. 3). Uses three rows of ``scratch``.

    Returns
    -------
    float
        With ``cutoff``, the cut-off level ``min_j B_j``: a rank weight ``alpha <= B_j``
        leaves every double of unit ``j`` unchanged in eq. 1, 4 and 5 (bar the
        re-normalisation of its eigenvectors). With ``|x_i^(l)| <= q |xi|``,
        ``|y_l| <= |xi|`` and ``|r - v| <= max(|xi|^2, v)``: ``B_j = min(2^-54,
        2^-55 min|c| / |xi|, 2^-56 min(1, v / |xi|^2), 2^-57 min lambda |w| / (q |xi|^2))``.
        Without, -1.
    """
    q, d, m = Wt.shape
    xx, yy, mahalanobis = scratch[0], scratch[1], scratch[2]
    xx[:] = 0.0
    yy[:] = 0.0
    mahalanobis[:] = 0.0
    for i in range(d):
        for j in range(m):
            xi[i, j] = x[i] - C[i, j]
            xx[j] += xi[i, j] * xi[i, j]
    for l in range(q):
        y[l, :] = 0.0
        for i in range(d):
            for j in range(m):
                y[l, j] += xi[i, j] * Wt[l, i, j]
        for j in range(m):
            yy[j] += y[l, j] * y[l, j]
            mahalanobis[j] += y[l, j] * y[l, j] * cache[5 + l, j]
    for j in range(m):
        residual[j] = max(xx[j] - yy[j], 0.0)
        quadratic = mahalanobis[j] + residual[j] / cache[2, j]
        if volume:
            dist[j] = quadratic * cache[1, j]  # eq. 6-7
        else:
            dist[j] = quadratic + cache[0, j]  # eq. 2
    if not cutoff:
        return -1.0
    # per unit, with s = 1 / |xi|^2 and |r - v| <= max(|xi|^2, v): the three terms of B_j
    centre, eigen, variance = np.inf, np.inf, np.inf
    for j in range(m):
        s = 1.0 / max(xx[j], 1e-300)
        centre = min(centre, cache[3, j] * s)
        eigen = min(eigen, cache[4, j] * s)
        variance = min(variance, v_res[j] * s)
    return _cutoff_bound(centre, eigen, variance, q)


@njit(cache=True, inline="always")
def _cutoff_bound(centre, eigen, variance, q):
    """``min_j B_j`` of :func:`_deviations` from the units' smallest ``min c^2 / |xi|^2``,
    ``min lambda |w| / |xi|^2`` and ``v / |xi|^2`` (``centre``, ``eigen``, ``variance``)."""
    return min(2.0**-54, 2.0**-55 * np.sqrt(centre), 2.0**-57 / q * eigen,
               2.0**-56 * min(variance, 1.0))


@njit(cache=True, inline="always")
def _leading_ranks(eps, rho, level, rank_floor, dist, alpha, top, buffer, keys):
    """The ranks a step updates, from the cut-off ``level`` (-1 for none) and the
    ``rank_floor``: their weights into ``alpha`` (:func:`_rank_weights`), the units of the
    ``n`` leading ranks of ``dist`` into ``top`` (:func:`_select`). Returns ``n``."""
    truncated = rank_floor * eps if rank_floor > 0.0 else -1.0  # the floor's level
    n = _rank_weights(eps, rho, max(level, truncated), alpha)
    if 2 * n > dist.shape[0]:  # skipping fewer than half the units saves less than it costs
        n = _rank_weights(eps, rho, truncated, alpha)
    _select(dist, n, top, buffer, keys)
    return n


@njit(cache=True)
def _rank_weights(eps, rho, level, alpha):
    """``alpha_r = eps exp(-r / rho)`` of eq. 1 for the ranks above the cut-off ``level``.

    ``exp(-r / rho)`` is the running product of ``g = exp(-1 / rho)`` (one exponential a
    step; within ``r`` ulps of the exponential of each rank). Writes ``alpha[r]`` for
    ``r < n`` and returns ``n``: the first rank (at least 1) whose weight is ``<= level``,
    or ``m`` if there is none. An ``alpha`` below ``_ALPHA_FLUSH`` is set to 0: what it
    adds is far below the rounding of any state entry, but its products are subnormal
    numbers, which cost the CPU about a hundred times a normal operation.
    """
    m = alpha.shape[0]
    g = np.exp(-1.0 / rho)
    power = 1.0
    for r in range(m):
        a = eps * power
        if a < _ALPHA_FLUSH:
            a = 0.0
        if r > 0 and a <= level:
            return r
        alpha[r] = a
        power = power * g if a > 0.0 else 0.0
    return m


@njit(cache=True)
def _select(dist, n, top, buffer, keys):
    """The ``n`` units of smallest ``dist`` (m,) in increasing order into ``top[:n]``.

    Ties are broken by unit index (a stable order), as in :func:`ngpca._kernels.reference.ranks`:

    * up to ``_PARTIAL`` ranks (``_INSERTED`` from ``2 _SAMPLE`` units on), by insertion
      into a sorted list of ``n`` (``O(m n)`` compares and a few insertions);
    * more ranks but not all, by a selection: a threshold from a sample of the distances
      (:func:`_select_by_sample`), or for fewer than ``2 _SAMPLE`` units the ``n``-th
      smallest distance (numpy's introselect); the units up to the threshold gathered into
      ``buffer`` (m,) and their distances into ``keys`` (2m,), then ranked by counting;
    * every rank, by counting for up to ``_COUNTED`` units, else by a merge sort.

    Counting needs ``O(n^2)`` compares but no branch, so the CPU vectorises it. A NaN
    distance (which cannot be counted) sends the step to the merge sort.
    """
    m = dist.shape[0]
    if n < m and (n <= _PARTIAL if m < 2 * _SAMPLE else n <= _INSERTED):
        _insert_leading(dist, n, top)
    elif n < m:
        sampled = m >= 2 * _SAMPLE and _select_by_sample(dist, n, top, buffer, keys)
        if not sampled and not _select_by_threshold(dist, n, top, buffer, keys):
            _merge_sort(dist, top, buffer)
    elif m > _COUNTED or not _count_ranks(dist, m, keys):
        _merge_sort(dist, top, buffer)
    else:
        for j in range(m):
            top[int(keys[j])] = j


@njit(cache=True)
def _select_by_sample(dist, n, top, buffer, keys):
    """The ``n < m`` leading ranks into ``top[:n]`` from a threshold drawn from a sample.

    ``_SAMPLE`` distances, every ``m / _SAMPLE``-th, sorted by counting; the threshold is
    the smallest sampled distance ``t`` with at least ``n`` distances ``<= t`` (tried from
    the sample rank where about ``n`` are expected up); the units up to it, which hold the
    ``n`` leading ranks, are ranked by :func:`_rank_up_to`. Needs ``m >= 2 _SAMPLE``; returns
    False (``top`` untouched) on a NaN in the sample or if no sampled distance has ``n``
    distances up to it.
    """
    m = dist.shape[0]
    sample, ordered = keys[:_SAMPLE], keys[m : m + _SAMPLE]
    for i in range(_SAMPLE):
        sample[i] = dist[(i * m) // _SAMPLE]
    if not _count_ranks(sample, _SAMPLE, keys[_SAMPLE : 2 * _SAMPLE]):
        return False
    for i in range(_SAMPLE):
        ordered[int(keys[_SAMPLE + i])] = sample[i]
    r = (n * _SAMPLE + m - 1) // m - 1
    while True:
        threshold = ordered[r]
        count = 0
        for j in range(m):
            count += np.int64(dist[j] <= threshold)
        if count >= n:
            break
        r += 1
        if r == _SAMPLE:
            return False
    _rank_up_to(dist, threshold, n, top, buffer, keys)
    return True


@njit(cache=True)
def _select_by_threshold(dist, n, top, buffer, keys):
    """The ``n < m`` leading ranks into ``top[:n]`` from the ``n``-th smallest distance
    (:func:`_rank_up_to`). Returns False if that distance is NaN."""
    threshold = np.partition(dist, n - 1)[n - 1]
    if threshold != threshold:
        return False
    _rank_up_to(dist, threshold, n, top, buffer, keys)
    return True


@njit(cache=True)
def _rank_up_to(dist, threshold, n, top, buffer, keys):
    """The ``n`` leading ranks into ``top[:n]``, given a ``threshold`` with at least ``n``
    distances up to it: those units go into ``buffer`` (m,) in index order and their
    distances into ``keys`` (2m,), ranked by counting among themselves (``O(c^2)`` for ``c``
    units instead of ``O(m n)``), and the first ``n`` ranks are kept. A NaN distance is
    never up to the threshold."""
    m = dist.shape[0]
    count = 0
    for j in range(m):
        buffer[count] = j
        keys[count] = dist[j]
        count += np.int64(dist[j] <= threshold)
    _count_ranks(keys, count, keys[m:])
    for b in range(count):
        rank = int(keys[m + b])
        if rank < n:
            top[rank] = buffer[b]


@njit(cache=True)
def _insert_leading(dist, n, top):
    """The ``n`` leading ranks of ``dist`` into ``top[:n]`` by insertion, ties by index."""
    m = dist.shape[0]
    count = 0
    for j in range(m):
        if count == n and not dist[j] < dist[top[n - 1]]:
            continue
        k = min(count, n - 1)
        while k > 0 and dist[top[k - 1]] > dist[j]:
            top[k] = top[k - 1]
            k -= 1
        top[k] = j
        count = min(count + 1, n)


@njit(cache=True)
def _count_ranks(values, n, ranks):
    """The stable rank of each of ``values[:n]`` into ``ranks[:n]`` (as floats), by
    counting the values before it: ``values[k]`` comes before ``values[j]`` if it is
    smaller, or equal with ``k < j``. Returns False, with ``ranks`` invalid, on a NaN.

    First the smaller values alone, in loops of a fixed length (which the CPU vectorises);
    these ranks are distinct, and so a permutation of ``0..n-1`` with the sum
    ``n (n - 1) / 2``, unless values tie. Only then are the equal values before each
    counted too.
    """
    nan = 0
    for j in range(n):
        nan += np.int64(values[j] != values[j])
    if nan:
        return False
    total = 0
    for j in range(n):
        key = values[j]
        rank = 0
        for k in range(n):
            rank += np.int64(values[k] < key)
        ranks[j] = rank
        total += rank
    if total != n * (n - 1) // 2:
        for j in range(n):
            key = values[j]
            ties = 0
            for k in range(j):
                ties += np.int64(values[k] == key)
            ranks[j] += ties
    return True


@njit(cache=True)
def _merge_sort(dist, top, buffer):
    """All units into ``top`` (m,) by increasing ``dist``, stably: insertion-sorted runs of
    ``_RUN``, then merged (``buffer`` (m,) is the workspace)."""
    m = dist.shape[0]
    for start in range(0, m, _RUN):
        for j in range(start, min(start + _RUN, m)):
            k = j
            while k > start and dist[top[k - 1]] > dist[j]:
                top[k] = top[k - 1]
                k -= 1
            top[k] = j
    source, target = top, buffer
    in_buffer = False
    width = _RUN
    while width < m:
        for start in range(0, m, 2 * width):
            middle, stop = min(start + width, m), min(start + 2 * width, m)
            a, b = start, middle
            for out in range(start, stop):
                if b >= stop or (a < middle and not dist[source[b]] < dist[source[a]]):
                    target[out] = source[a]
                    a += 1
                else:
                    target[out] = source[b]
                    b += 1
        source, target = target, source
        in_buffer = not in_buffer
        width *= 2
    if in_buffer:
        top[:] = buffer


@njit(cache=True)
def _gather(top, n, C, Wt, L, v_res, xi, y, residual, bC, bW, bL, bv, bxi, by, bres):
    """Copy the state and deviations of units ``top[:n]`` into the first ``n`` block
    columns (the arrays prefixed ``b``, of the same shapes).

    Row by row: one row of a unit-last array holds an entry of every unit in a few cache
    lines, so the ``n`` units' entries of a row are read from those lines at once (unit by
    unit, each unit's entries would lie in as many lines as it has entries).
    """
    q, d, m = Wt.shape
    for b in range(n):
        bv[b] = v_res[top[b]]
        bres[b] = residual[top[b]]
    for i in range(d):
        for b in range(n):
            bC[i, b] = C[i, top[b]]
        for b in range(n):
            bxi[i, b] = xi[i, top[b]]
    for l in range(q):
        for b in range(n):
            bL[l, b] = L[l, top[b]]
        for b in range(n):
            by[l, b] = y[l, top[b]]
        for i in range(d):
            for b in range(n):
                bW[l, i, b] = Wt[l, i, top[b]]


@njit(cache=True)
def _scatter(top, n, bC, bW, bL, bv, bcache, C, Wt, L, v_res, cache):
    """Write the first ``n`` block columns of the state and cache back to units
    ``top[:n]``, row by row (as :func:`_gather` reads them)."""
    q, d, m = Wt.shape
    for b in range(n):
        v_res[top[b]] = bv[b]
    for i in range(d):
        for b in range(n):
            C[i, top[b]] = bC[i, b]
    for l in range(q):
        for b in range(n):
            L[l, top[b]] = bL[l, b]
        for i in range(d):
            for b in range(n):
                Wt[l, i, top[b]] = bW[l, i, b]
    for r in range(cache.shape[0]):
        for b in range(n):
            cache[r, top[b]] = bcache[r, b]


@njit(cache=True)
def _update(C, Wt, L, v_res, xi, y, residual, alpha, n, floor, v_floor, W_new, scratch):
    """Eq. 1, 5 and 4 on the first ``n`` units from the same ``xi = x - c``.

    Centres, eigenvalues and ``v_res`` are updated in place; the new eigenvectors go to
    ``W_new`` (``Wt`` is only read), and ``xi`` is overwritten (see :func:`_rrlsa`).
    """
    d = C.shape[0]
    for i in range(d):
        for j in range(n):
            C[i, j] += alpha[j] * xi[i, j]  # eq. 1
    _rrlsa(Wt, L, xi, y, alpha, n, floor, W_new, scratch)
    for j in range(n):
        v_res[j] += alpha[j] * (residual[j] - v_res[j])  # eq. 4
        v_res[j] = max(v_res[j], v_floor)


@njit(cache=True)
def _update_unit(j, C, Wt, L, v_res, xi, y, residual, alpha, floor, v_floor, W_new, scratch):
    """:func:`_update` of unit ``j`` alone with learning rate ``alpha``, in scalar loops.

    The arithmetic of :func:`_rrlsa` in the same order; ``W_new`` and ``scratch`` are used
    in column ``j`` only (rows ``0..d-1`` hold ``x^(l)``, ``d..2d-1`` the candidate ``w~``).
    Indexing instead of slicing keeps the loop free of array views.
    """
    q, d, m = Wt.shape
    for i in range(d):
        C[i, j] += alpha * xi[i, j]  # eq. 1
        scratch[i, j] = xi[i, j]
    for l in range(q):  # eq. 5
        s = 0.0
        for i in range(d):
            w = (1.0 - alpha) * L[l, j] * Wt[l, i, j] + alpha * y[l, j] * scratch[i, j]
            scratch[d + i, j] = w
            s += w * w
        norm = np.sqrt(s)
        L[l, j] = max(norm, floor)
        for i in range(d):
            scratch[i, j] = scratch[i, j] - y[l, j] * Wt[l, i, j]
        if l > 0:
            for k in range(l):
                dot = 0.0
                for i in range(d):
                    dot += W_new[k, i, j] * scratch[d + i, j]
                for i in range(d):
                    scratch[d + i, j] = scratch[d + i, j] - dot * W_new[k, i, j]
            s = 0.0
            for i in range(d):
                s += scratch[d + i, j] * scratch[d + i, j]
            norm = np.sqrt(s)
        if norm < 1e-12 * max(L[l, j], 1e-300):
            norm = _keep_old_direction(Wt, W_new, l, j, scratch[d : 2 * d])
        for i in range(d):
            W_new[l, i, j] = scratch[d + i, j] / norm
    _sort_eigenpairs(L, W_new, j, scratch[:d])  # by decreasing eigenvalue, stably
    for l in range(q):
        for i in range(d):
            Wt[l, i, j] = W_new[l, i, j]
    v_res[j] += alpha * (residual[j] - v_res[j])  # eq. 4
    v_res[j] = max(v_res[j], v_floor)


@njit(cache=True)
def _rrlsa(Wt, L, xi, y, alpha, n, floor, W_new, scratch):
    """One RRLSA step (eq. 5) with interlocked Gram-Schmidt on the first ``n`` units.

    The arithmetic of :func:`ngpca._kernels.reference.rrlsa_step` in unit-last layout: ``Wt``
    (q, d, m) the old eigenvectors, ``L`` (q, m) the eigenvalues (updated in place), ``xi``
    (d, m) the deviations from the old centres, deflated in place into the patterns
    ``x^(l)``, ``y`` (q, m) ``= W^T xi``, ``alpha`` (m,). The new eigenvectors, sorted by
    decreasing eigenvalue, go to ``W_new`` (q, d, m). ``scratch`` (3d + 2, m) is workspace
    for the candidates ``w~_l`` and their norms.
    """
    q, d, m = Wt.shape
    w = scratch[:d]
    column = scratch[d : 2 * d]
    norm = scratch[3 * d]
    dot = scratch[3 * d + 1]
    for l in range(q):
        for j in range(n):
            norm[j] = 0.0
        for i in range(d):
            for j in range(n):
                w[i, j] = (1.0 - alpha[j]) * L[l, j] * Wt[l, i, j] + alpha[j] * y[l, j] * xi[i, j]
                norm[j] += w[i, j] * w[i, j]
                xi[i, j] = xi[i, j] - y[l, j] * Wt[l, i, j]
        for j in range(n):
            norm[j] = np.sqrt(norm[j])
            L[l, j] = max(norm[j], floor)
        if l > 0:
            _orthogonalise(w, n, W_new, l, dot, norm)
        for j in range(n):
            if norm[j] < 1e-12 * max(L[l, j], 1e-300):
                norm[j] = _keep_old_direction(Wt, W_new, l, j, w)
        for i in range(d):
            for j in range(n):
                W_new[l, i, j] = w[i, j] / norm[j]
    for j in range(n):
        _sort_eigenpairs(L, W_new, j, column)


@njit(cache=True, inline="always")
def _orthogonalise(w, n, W_new, l, dot, norm):
    """Gram-Schmidt: remove from each of the first ``n`` columns of ``w`` (d, m) its parts
    along ``W_new[:l]`` (l, d, m), one vector after the other, and put the Euclidean norm of
    each result into ``norm`` (m,), summed over ``i`` in order. ``dot`` (m,) is scratch."""
    d = w.shape[0]
    for k in range(l):
        for j in range(n):
            dot[j] = 0.0
        for i in range(d):
            for j in range(n):
                dot[j] += W_new[k, i, j] * w[i, j]
        if k < l - 1:
            for i in range(d):
                for j in range(n):
                    w[i, j] = w[i, j] - dot[j] * W_new[k, i, j]
        else:  # the last vector: the norms in the same pass
            for j in range(n):
                norm[j] = 0.0
            for i in range(d):
                for j in range(n):
                    w[i, j] = w[i, j] - dot[j] * W_new[k, i, j]
                    norm[j] += w[i, j] * w[i, j]
    for j in range(n):
        norm[j] = np.sqrt(norm[j])


@njit(cache=True)
def _keep_old_direction(Wt, W_new, l, j, w):
    """Unit ``j``'s candidate vanished: use its old ``w_l`` orthogonalised instead.

    Overwrites column ``j`` of ``w`` (d, m) and returns its norm.
    """
    d = w.shape[0]
    for i in range(d):
        w[i, j] = Wt[l, i, j]
    for k in range(l):
        s = 0.0
        for i in range(d):
            s += W_new[k, i, j] * w[i, j]
        for i in range(d):
            w[i, j] = w[i, j] - s * W_new[k, i, j]
    s = 0.0
    for i in range(d):
        s += w[i, j] * w[i, j]
    return np.sqrt(s)


@njit(cache=True, inline="always")
def _sort_eigenpairs(L, W, j, column):
    """Stable insertion sort of unit ``j``'s eigenpairs by decreasing ``L[:, j]``.

    ``L`` (q, m); the vectors ``W[:, :, j]`` (q, d, m) move with their eigenvalues;
    ``column`` (d, m) is scratch (its column ``j`` is used).
    """
    q, d, m = W.shape
    for l in range(1, q):
        key = L[l, j]
        if not L[l - 1, j] < key:
            continue
        for i in range(d):
            column[i, j] = W[l, i, j]
        k = l
        while k > 0 and L[k - 1, j] < key:
            L[k, j] = L[k - 1, j]
            for i in range(d):
                W[k, i, j] = W[k - 1, i, j]
            k -= 1
        L[k, j] = key
        for i in range(d):
            W[k, i, j] = column[i, j]
