"""The online training of :mod:`ngpca._kernels.generic`, fused and unrolled for a few shapes.

:func:`online_steps`, the compiled training the estimator calls, runs this loop where the
units have one of the shapes of :data:`ngpca._kernels.fused.codegen.SHAPES` (d = 6, q = 2:
pairs of 3-D points; d = 12, q = 2: the windows of 4 points of
:func:`ngpca.sequence.fit_sequence`) and the generic loop of :mod:`ngpca._kernels.generic`
otherwise (logged once per shape); the result is bit for bit that of the generic loop
(``tests/ngpca/test_fused.py``). The generic loop makes a dozen passes over the units a step,
each with its own short inner loop and temporaries; here a step makes two: one for the
distances (``deviations`` of the shape's generated module, e.g.
:mod:`ngpca._kernels.fused._generated.d6q2`) and one that applies eq. 1, 5 and 4 and
recomputes the cached terms (``update_blocks``), each unit's entries held in local variables
in between. Those two are generated source (:mod:`ngpca._kernels.fused.codegen`), unrolled
over d and q so that LLVM vectorises them over the units.

Layout: one flat array ``A`` of blocks of ``LANES`` units. Entry ``r`` (a row index of
:class:`ngpca._kernels.fused.codegen.Rows`: centre, eigenvectors, eigenvalues, ``v_res``, the
cached terms of :func:`ngpca._kernels.generic._refresh`, then this step's ``y``, residual,
``xi^T xi``, distance, learning rate and lost flag) of unit ``j`` lies at
``_offset(j) + r * LANES``. Within a block the offsets of different entries differ by
constants, so LLVM proves the block's lanes independent without run-time checks. The
lanes past the last unit (``m`` rounded up to whole blocks) hold copies of it with
learning rate 0 and are never ranked.

A step ranks the units as the generic loop does (:func:`ngpca._kernels.generic._select`)
and then updates every unit in place, or gathers the ``n`` it updates into the blocks of
a second array, updates those and writes them back, or (fewer than ``_SCALAR``) updates
them one by one with the same code. The logarithm and exponential of the log volume, which
LLVM cannot vectorise, run afterwards in a scalar loop.

For the shapes of :data:`ngpca._kernels.fused.codegen.RANKED_SHAPES` (d = 10, q = 7: the
learned kinematics) only the distance pass is generated, and :func:`_ranked_steps` runs it over a
blocked copy of the state beside the generic loop's updates, packing the units it updated
back into the copy: the same result again, bit for bit.

One loop per shape: the functions of the loop below are templates, which :func:`_driver`
compiles once per shape with that shape's generated module (``kernels``) and sizes (``D``,
``Q``, ``BLOCK``, ``STATE``) as numba globals, that is as constants of the compiled code.
"""

from __future__ import annotations

import hashlib
import importlib
import logging
import types
from pathlib import Path

import numpy as np
from numba import njit

from .. import generic
from ..generic import (
    _VOLUME,
    _arguments,
    _cutoff_bound,
    _deviation_work,
    _from_unit_last,
    _leading_ranks,
    _ranking_work,
    _refresh,
    _refresh_unit,
    _to_unit_last,
    _update_leading,
    _update_unit,
    _update_work,
)
from . import codegen
from ._generated import d6q2 as kernels
from .codegen import LANES

# The templates read the generated ``kernels`` and the sizes of one shape as globals:
# these are d = 6, q = 2's; each shape's compiled copies have that shape's (see _driver).
D, Q = kernels.D, kernels.Q
BLOCK = kernels.COUNT * LANES  # entries of one block
STATE = kernels.CACHE + 5 + Q  # the rows a unit keeps from step to step: state and cache
_SCALAR = 4  # fewer updated units go one by one (update_one), more as blocks
_TEMPLATES: dict[str, dict] = {}  # the functions compiled per shape: name -> numba options
_DRIVERS: dict[tuple[int, int], types.SimpleNamespace] = {}  # (d, q) -> compiled functions
_GENERIC_SHAPES: set[tuple[int, int]] = set()  # the shapes whose fallback was logged
_LOG = logging.getLogger(__name__)


def online_steps(P, order, eps_t, rho_t, centers, W, lam, v_res, floor: float, ranking: str,
                 cutoff: bool = True, rank_floor: float = 0.0):
    """:func:`ngpca._kernels.generic.online_steps` (the same parameters and result), by the
    fused loop where ``W`` has the shape (m, d, q) of a generated module (or the generic
    updates beside its distance pass, :func:`_ranked_steps`)."""
    arguments = _arguments(P, order, eps_t, rho_t, centers, W, lam, v_res, floor, ranking,
                           cutoff, rank_floor)
    d, q = W.shape[1:]
    if (d, q) in codegen.SHAPES:
        return fused_loop(d, q)._online_steps(*arguments)
    if (d, q) in codegen.RANKED_SHAPES:
        return fused_loop(d, q)._ranked_steps(*arguments)
    if (d, q) not in _GENERIC_SHAPES:
        _GENERIC_SHAPES.add((d, q))
        _LOG.info("no generated kernels for d = %d, q = %d (ngpca._kernels.fused.codegen."
                  "GENERATED): training runs the generic compiled loop, the same result bit for "
                  "bit, more slowly", d, q)
    return generic._online_steps(*arguments)


def fused_loop(d: int, q: int) -> types.SimpleNamespace:
    """The compiled functions of the fused loop for ``d`` dimensions and ``q`` components.

    Built on the first call for a shape and kept; compiled (or loaded from numba's cache)
    on their first call. ``_online_steps`` among them is
    :func:`ngpca._kernels.generic._online_steps` for that shape (the same arguments), and so
    is ``_ranked_steps``, the only one a shape of
    :data:`~ngpca._kernels.fused.codegen.RANKED_SHAPES` has the kernels for.
    """
    if (d, q) not in _DRIVERS:
        name = codegen.module_path(d, q).stem
        _DRIVERS[d, q] = _driver(importlib.import_module(f"._generated.{name}", __package__))
    return _DRIVERS[d, q]


def _driver(kernels: types.ModuleType) -> types.SimpleNamespace:
    """The template functions compiled for the generated ``kernels`` of one shape.

    Each template is re-created with its own globals, this module's with ``kernels``, the
    sizes of its shape and the other templates' compiled copies put in, so numba compiles
    them in as constants. The copies' names carry the shape (``_online_steps_d12q2``), which
    keeps the shapes apart in numba's on-disk cache (a cache file is named by the function's
    name), and a digest of the sources they compile in, the generated module's and
    :mod:`ngpca._kernels.generic`'s: numba renews a cached function when the file that
    defines it changes, which for these copies is this file, and not when a function it
    calls changes, so a regenerated module or an edited kernel gets copies of another name
    instead of the stale ones.
    """
    sources = (Path(kernels.__file__), Path(generic.__file__))
    digest = hashlib.sha1(b"".join(path.read_bytes() for path in sources)).hexdigest()[:10]
    namespace = dict(globals(), kernels=kernels, D=kernels.D, Q=kernels.Q,
                     BLOCK=kernels.COUNT * LANES, STATE=kernels.CACHE + 5 + kernels.Q)
    for name, options in _TEMPLATES.items():
        template = globals()[name]
        function = types.FunctionType(template.__code__, namespace, name)
        function.__qualname__ = f"{name}_d{kernels.D}q{kernels.Q}_{digest}"
        function.__doc__ = template.__doc__
        namespace[name] = njit(cache=True, **options)(function)
    return types.SimpleNamespace(**{name: namespace[name] for name in _TEMPLATES})


def _template(**options):
    """Make the decorated function a template of :func:`_driver` (compiled with the numba
    ``options`` besides ``cache=True``)."""

    def register(function):
        _TEMPLATES[function.__name__] = options
        return function

    return register


@_template(inline="always")
def _offset(j):
    """Where unit (or block lane) ``j``'s entries start in the flat array."""
    return (j // LANES) * BLOCK + j % LANES


@_template()
def _pack(C, Wt, L, v_res, cache, j, A, unit):
    """Write unit ``j`` of the unit-last arrays (as in :mod:`ngpca._kernels.generic`) and its
    cached terms into lane ``unit`` of ``A``."""
    o = _offset(unit)
    for i in range(D):
        A[o + (kernels.C + i) * LANES] = C[i, j]
    for l in range(Q):
        A[o + (kernels.L + l) * LANES] = L[l, j]
        for i in range(D):
            A[o + (kernels.W + l * D + i) * LANES] = Wt[l, i, j]
    A[o + kernels.V * LANES] = v_res[j]
    for r in range(5 + Q):
        A[o + (kernels.CACHE + r) * LANES] = cache[r, j]


@_template()
def _unpack(A, unit, C, Wt, L, v_res, cache, j):
    """The inverse of :func:`_pack`: lane ``unit`` of ``A`` into unit ``j`` of the arrays."""
    o = _offset(unit)
    for i in range(D):
        C[i, j] = A[o + (kernels.C + i) * LANES]
    for l in range(Q):
        L[l, j] = A[o + (kernels.L + l) * LANES]
        for i in range(D):
            Wt[l, i, j] = A[o + (kernels.W + l * D + i) * LANES]
    v_res[j] = A[o + kernels.V * LANES]
    for r in range(5 + Q):
        cache[r, j] = A[o + (kernels.CACHE + r) * LANES]


@_template()
def _log_volume(A, unit):
    """Turn the product left in cache row 0 by the update into the log volume and
    ``V^(2/d)`` (rows 0 and 1), as :func:`ngpca._kernels.generic._log_volume` does."""
    o = _offset(unit)
    product = A[o + kernels.CACHE * LANES]
    if 1e-300 < product < 1e300:
        log_volume = np.log(product)
    else:
        log_volume = 0.0
        for l in range(Q):
            log_volume += np.log(A[o + (kernels.L + l) * LANES])
        log_volume = log_volume + (D - Q) * np.log(A[o + (kernels.CACHE + 2) * LANES])
    A[o + kernels.CACHE * LANES] = log_volume
    A[o + (kernels.CACHE + 1) * LANES] = np.exp(log_volume / D)


@_template()
def _redo_lost(x, A, unit, floor, v_floor, work):
    """Update lane ``unit``, which kept its state because RRLSA lost a direction, by the
    scalar :func:`ngpca._kernels.generic._update_unit` (``work``: its one-unit arrays)."""
    C, Wt, L, v_res, cache, xi, y, residual, W_new, scratch = work
    _unpack(A, unit, C, Wt, L, v_res, cache, 0)
    o = _offset(unit)
    for i in range(D):
        xi[i, 0] = x[i] - C[i, 0]
    for l in range(Q):
        y[l, 0] = A[o + (kernels.Y + l) * LANES]
    residual[0] = A[o + kernels.RESIDUAL * LANES]
    alpha = A[o + kernels.ALPHA * LANES]
    _update_unit(0, C, Wt, L, v_res, xi, y, residual, alpha, floor, v_floor, W_new, scratch)
    _refresh_unit(0, C, Wt, L, v_res, v_floor, cache)
    _pack(C, Wt, L, v_res, cache, 0, A, unit)


@_template()
def _finish(x, A, n, lost, floor, v_floor, work):
    """After an update of lanes ``0..n-1``: their log volumes where their eigenvalues or
    ``v_res`` changed (over the schedule of the benchmarks, 30 % of the updated units at
    m = 160 and 12 % at m = 20 keep them: their learning rate is too small to move them),
    then the lost ones redone."""
    for unit in range(n):
        if A[_offset(unit) + kernels.LOST * LANES] != 2.0:
            _log_volume(A, unit)
    if lost:
        for unit in range(n):
            if A[_offset(unit) + kernels.LOST * LANES] == 1.0:
                _redo_lost(x, A, unit, floor, v_floor, work)


@_template()
def _cutoff_level(A, m):
    """The cut-off level ``min_j B_j`` of :func:`ngpca._kernels.generic._deviations`."""
    centre, eigen, variance = np.inf, np.inf, np.inf
    for j in range(m):
        o = _offset(j)
        s = 1.0 / max(A[o + kernels.XX * LANES], 1e-300)
        centre = min(centre, A[o + (kernels.CACHE + 3) * LANES] * s)
        eigen = min(eigen, A[o + (kernels.CACHE + 4) * LANES] * s)
        variance = min(variance, A[o + kernels.V * LANES] * s)
    return _cutoff_bound(centre, eigen, variance, Q)


@_template()
def _blocked_state(centers, W, lam, v_res, floor):
    """The state in the unit-last arrays of :mod:`ngpca._kernels.generic` (``C``, ``Wt``,
    ``L``, ``v_res``) with its cache, and packed into the blocks of ``A`` (the lanes past
    the last unit copy it)."""
    m = W.shape[0]
    C, Wt, L = _to_unit_last(centers, W, lam)
    v = v_res.copy()
    cache = np.empty((5 + Q, m))
    _refresh(C, Wt, L, v, floor * (D - Q), cache, m)
    n_blocks = (m + LANES - 1) // LANES
    A = np.zeros(n_blocks * BLOCK)
    for unit in range(n_blocks * LANES):
        _pack(C, Wt, L, v, cache, min(unit, m - 1), A, unit)
    return C, Wt, L, v, cache, A


@_template()
def _rank(x, A, m, n_blocks, volume, cutoff, eps, rho, rank_floor, dist, alpha, top, buffer,
          keys):
    """One step's ranking: the distances of every unit (``kernels.deviations``), the rank
    weights above the cut-off (and the rank floor) into ``alpha``, the ``n`` leading ranks
    into ``top``. Returns ``n``."""
    kernels.deviations(x, A, n_blocks, volume)
    for j in range(m):
        dist[j] = A[_offset(j) + kernels.DIST * LANES]
    level = _cutoff_level(A, m) if cutoff else -1.0
    return _leading_ranks(eps, rho, level, rank_floor, dist, alpha, top, buffer, keys)


@_template()
def _ranked_steps(P, order, eps_t, rho_t, centers, W, lam, v_res, floor, ranking, cutoff,
                  rank_floor):
    """:func:`ngpca._kernels.generic._online_steps` with the distances of the generated pass
    (``kernels.deviations`` over a blocked copy of the state) and the updates of the generic
    loop, for shapes whose generated updates take too long to compile (the same result)."""
    m = W.shape[0]
    C, Wt, L, v, cache, A = _blocked_state(centers, W, lam, v_res, floor)
    v_floor = floor * (D - Q)
    n_blocks = A.shape[0] // BLOCK
    xi, y, residual, W_new = _deviation_work(m, D, Q)
    dist, top, buffer, keys, alpha = _ranking_work(m)
    work = _update_work(m, D, Q)
    volume = ranking == _VOLUME
    total = 0.0
    for k in range(order.shape[0]):
        x = P[order[k]]
        n = _rank(x, A, m, n_blocks, volume, cutoff, eps_t[k], rho_t[k], rank_floor, dist,
                  alpha, top, buffer, keys)
        total += A[_offset(top[0]) + kernels.RESIDUAL * LANES]
        for r in range(n):  # the deviations the updates read, as _deviations writes them
            j, o = top[r], _offset(top[r])
            for i in range(D):
                xi[i, j] = x[i] - C[i, j]
            for l in range(Q):
                y[l, j] = A[o + (kernels.Y + l) * LANES]
            residual[j] = A[o + kernels.RESIDUAL * LANES]
        Wt, W_new = _update_leading(n, top, alpha, C, Wt, L, v, xi, y, residual, cache, floor,
                                    v_floor, W_new, work)
        for r in range(n):
            _pack(C, Wt, L, v, cache, top[r], A, top[r])
    _from_unit_last(C, Wt, L, centers, W, lam)
    v_res[:] = v
    return total / max(order.shape[0], 1)


@_template()
def _online_steps(P, order, eps_t, rho_t, centers, W, lam, v_res, floor, ranking, cutoff,
                  rank_floor):
    """:func:`ngpca._kernels.generic._online_steps` for units of shape (``D``, ``Q``) (the same
    arguments)."""
    m = W.shape[0]
    C, Wt, L, v, cache, A = _blocked_state(centers, W, lam, v_res, floor)
    v_floor = floor * (D - Q)
    n_blocks = A.shape[0] // BLOCK
    gathered = A.copy()
    work = (np.empty((D, 1)), np.empty((Q, D, 1)), np.empty((Q, 1)), np.empty(1),
            np.empty((5 + Q, 1)), np.empty((D, 1)), np.empty((Q, 1)), np.empty(1),
            np.empty((Q, D, 1)), np.empty((3 * D + 2, 1)))
    dist, top, buffer, keys, alpha = _ranking_work(m)
    volume = ranking == _VOLUME
    total = 0.0
    for k in range(order.shape[0]):
        x = P[order[k]]
        n = _rank(x, A, m, n_blocks, volume, cutoff, eps_t[k], rho_t[k], rank_floor, dist,
                  alpha, top, buffer, keys)
        total += A[_offset(top[0]) + kernels.RESIDUAL * LANES]
        if n == m:
            for r in range(m):
                A[_offset(top[r]) + kernels.ALPHA * LANES] = alpha[r]
            lost = kernels.update_blocks(x, A, n_blocks, floor, v_floor)
            _finish(x, A, m, lost, floor, v_floor, work)
        elif n < _SCALAR:
            for r in range(n):
                o = _offset(top[r])
                A[o + kernels.ALPHA * LANES] = alpha[r]
                if kernels.update_one(x, A, o, floor, v_floor):
                    _redo_lost(x, A, top[r], floor, v_floor, work)
                elif A[o + kernels.LOST * LANES] != 2.0:
                    _log_volume(A, top[r])
        else:
            g_blocks = (n + LANES - 1) // LANES
            for b in range(g_blocks * LANES):  # lanes past n: learning rate 0
                o, rate = _offset(b), 0.0
                if b < n:
                    o_unit, rate = _offset(top[b]), alpha[b]
                    for row in range(kernels.CACHE + 2):  # the state, the log volume, V^(2/d)
                        gathered[o + row * LANES] = A[o_unit + row * LANES]
                    for row in range(kernels.Y, kernels.XX):  # y and the residual
                        gathered[o + row * LANES] = A[o_unit + row * LANES]
                gathered[o + kernels.ALPHA * LANES] = rate
            lost = kernels.update_blocks(x, gathered, g_blocks, floor, v_floor)
            _finish(x, gathered, n, lost, floor, v_floor, work)
            for b in range(n):
                o, o_unit = _offset(b), _offset(top[b])
                for row in range(STATE):
                    A[o_unit + row * LANES] = gathered[o + row * LANES]
    for j in range(m):
        _unpack(A, j, C, Wt, L, v, cache, j)
    _from_unit_last(C, Wt, L, centers, W, lam)
    v_res[:] = v
    return total / max(order.shape[0], 1)
