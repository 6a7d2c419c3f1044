"""Source generator of the fused online kernels for one (d, q), unrolled over d and q.

``python -m ngpca._kernels.fused.codegen`` writes one module per shape of :data:`GENERATED`
into ``_generated/`` (e.g. :mod:`ngpca._kernels.fused._generated.d6q2`);
``tests/ngpca/test_fused.py`` checks that each committed file is what this module generates.
The generated functions are the two passes of :mod:`ngpca._kernels.fused.driver` over the
blocked state (its docstring gives the layout), the second one only for :data:`SHAPES`:

* ``deviations(x, A, n_blocks, volume)``: :func:`ngpca._kernels.generic._deviations` of every
  unit, without the cut-off level;
* ``update_blocks(x, A, n_blocks, floor, v_floor)`` and ``update_one(x, A, o, floor,
  v_floor)``: :func:`ngpca._kernels.generic._update` (eq. 1, 5, 4) fused with
  :func:`ngpca._kernels.generic._refresh` (bar the logarithm and exponential of the log
  volume, which are left to the driver where the eigenvalues or ``v_res`` changed), for
  every unit of ``n_blocks`` blocks or for the unit at offset ``o``.

Every entry is read and written through a named offset from its unit's first entry
(``A[o + AT_W1_3]``, :meth:`Rows.offset_name`), a module constant numba compiles in.

Each unit's entries are loaded into local variables once, every sum runs over ``i`` (or
``l``) in the order of :mod:`ngpca._kernels.generic`, and the results are stored once, so
the arithmetic is the same operation for operation (bit for bit) and the loop over a
block's lanes has one straight-line body that LLVM vectorises. Where RRLSA loses a
direction (the ``_keep_old_direction`` case) the unit keeps its state and is flagged in
row ``LOST``; the driver updates it with the scalar code of :mod:`ngpca._kernels.generic`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

LANES = 4  # units per block: one 256-bit vector of doubles


@dataclass(frozen=True)
class Shape:
    """One shape with generated kernels.

    Attributes
    ----------
    d, q : int
        Pattern dimension and principal components.
    updates : bool
        Both passes (the fused loop) or the distance pass alone, which the loop of the
        generic updates calls (``_ranked_steps`` of :mod:`ngpca._kernels.fused.driver`).
    why : str
        Who trains at this shape.
    """

    d: int
    q: int
    updates: bool
    why: str


#: Every shape with generated kernels: the one registry the generator, the driver and the
#: tests read. Any other shape trains with the generic loop (the driver logs it once).
#: d = 10, q = 7 has the distance pass alone: its updates as generated have 2,866 lines,
#: which numba takes 80 s to compile (50 s update_blocks, 28 s update_one); the distance
#: pass compiles in seconds and takes 1.8 us for 160 units instead of 4.2 us (the generic
#: pass keeps ``y`` in memory: three loads and a store per multiply-add). 160 units,
#: 300,000 steps at the kinematics' defaults: 1.46 s instead of 1.89 s
#: (benchmarks/online_kernel.py), the same model bit for bit. The training ladder's windows
#: of 6 points (d = 18, q = 2, :data:`ngpca.sequence.ladder.LADDER`) are not generated: the
#: rung is rare and a fused loop would compile for tens of seconds the first time it is
#: climbed; it runs the generic loop.
GENERATED = (
    Shape(6, 2, True, "the paper's pairs of 3-D points"),
    Shape(12, 2, True, "windows of 4 points of ngpca.sequence.fit_sequence"),
    Shape(10, 7, False, "the learned kinematics of app.arm.learned_kinematics"),
)
#: The shapes with both passes generated: the fused loop.
SHAPES = tuple((shape.d, shape.q) for shape in GENERATED if shape.updates)
#: The shapes with the distance pass alone.
RANKED_SHAPES = tuple((shape.d, shape.q) for shape in GENERATED if not shape.updates)


#: Names of the first five cached terms of :func:`ngpca._kernels.generic._refresh` (the
#: rest are ``1 / lambda_l``): the log volume of eq. 2, ``V^(2/d)`` of eq. 7, ``sigma^2`` of
#: eq. 3, and the two cut-off terms.
CACHED = ("LOG_VOLUME", "VOLUME_FACTOR", "SIGMA2", "SMALLEST_C2", "SMALLEST_LAMBDA_W")


class Rows:
    """Row indices of the per-unit entries in a block (see :mod:`ngpca._kernels.fused.driver`)."""

    def __init__(self, d: int, q: int):
        self.d, self.q = d, q
        self.C = 0  # centre, d rows
        self.W = d  # eigenvectors, row W + l d + i holds w_li
        self.L = d + q * d  # eigenvalues, q rows
        self.V = self.L + q  # v_res
        self.CACHE = self.V + 1  # the 5 + q cached terms of _refresh
        self.Y = self.CACHE + 5 + q  # y = W^T xi, q rows
        self.RESIDUAL = self.Y + q  # reconstruction error xi^T xi - y^T y
        self.XX = self.RESIDUAL + 1  # xi^T xi
        self.DIST = self.XX + 1  # ranking distance
        self.ALPHA = self.DIST + 1  # the unit's learning rate this step
        # 1 where RRLSA lost a direction, else 2 where the log volume (cache row 0, which
        # then keeps it) stays as it was, else 0 (cache row 0 holds the new product)
        self.LOST = self.ALPHA + 1
        self.COUNT = self.LOST + 1

    def offset_name(self, row: int) -> str:
        """The generated module's constant for entry ``row``'s offset from its unit's first
        entry (``row * LANES``): ``AT_C2`` for ``c_2``, ``AT_W1_3`` for ``w_13``, ..."""
        d = self.d
        if row < self.W:
            return f"AT_C{row}"
        if row < self.L:
            return f"AT_W{(row - self.W) // d}_{(row - self.W) % d}"
        if row < self.V:
            return f"AT_LAMBDA{row - self.L}"
        if row < self.Y:
            cached = row - self.CACHE
            return "AT_V_RES" if row == self.V else (
                f"AT_{CACHED[cached]}" if cached < len(CACHED) else f"AT_INV_LAMBDA{cached - 5}")
        if row < self.RESIDUAL:
            return f"AT_Y{row - self.Y}"
        return f"AT_{('RESIDUAL', 'XX', 'DIST', 'ALPHA', 'LOST')[row - self.RESIDUAL]}"


def _at(r: Rows, row: int) -> str:
    """Entry ``row`` of the unit at offset ``o``, by its named offset."""
    return f"A[o + {r.offset_name(row)}]"


def _sum(name: str, terms: list[str]) -> list[str]:
    """``name = 0.0 + t_0 + t_1 + ...`` as one statement per term (the same rounding)."""
    lines = [f"{name} = 0.0 + {terms[0]}"]
    lines += [f"{name} = {name} + {t}" for t in terms[1:]]
    return lines


def _deviations(r: Rows) -> list[str]:
    d, q = r.d, r.q
    body = [f"xi{i} = x{i} - {_at(r, r.C + i)}" for i in range(d)]
    body += _sum("xx", [f"xi{i} * xi{i}" for i in range(d)])
    for l in range(q):
        body += _sum(f"y{l}", [f"xi{i} * {_at(r, r.W + l * d + i)}" for i in range(d)])
    body += _sum("yy", [f"y{l} * y{l}" for l in range(q)])
    body += _sum("mahalanobis", [f"y{l} * y{l} * {_at(r, r.CACHE + 5 + l)}" for l in range(q)])
    body += [
        "residual = max(xx - yy, 0.0)",
        f"quadratic = mahalanobis + residual / {_at(r, r.CACHE + 2)}",
        "if volume:",
        f"    {_at(r, r.DIST)} = quadratic * {_at(r, r.CACHE + 1)}  # eq. 6-7",
        "else:",
        f"    {_at(r, r.DIST)} = quadratic + {_at(r, r.CACHE)}  # eq. 2",
    ]
    body += [f"{_at(r, r.Y + l)} = y{l}" for l in range(q)]
    body += [f"{_at(r, r.RESIDUAL)} = residual", f"{_at(r, r.XX)} = xx"]
    return body


def _update(r: Rows) -> list[str]:
    d, q = r.d, r.q
    body = [f"alpha = {_at(r, r.ALPHA)}", "keep = 1.0 - alpha"]
    for i in range(d):
        body += [f"c{i} = {_at(r, r.C + i)}", f"xi{i} = x{i} - c{i}",
                 f"c_new{i} = c{i} + alpha * xi{i}  # eq. 1"]
    for l in range(q):
        body += [f"y{l} = {_at(r, r.Y + l)}", f"lam{l} = {_at(r, r.L + l)}"]
        body += [f"w{l}_{i} = {_at(r, r.W + l * d + i)}" for i in range(d)]
    body.append("lost = False")
    for l in range(q):  # eq. 5 with interlocked Gram-Schmidt
        body += [f"t{l}_{i} = keep * lam{l} * w{l}_{i} + alpha * y{l} * xi{i}" for i in range(d)]
        body += _sum(f"norm{l}", [f"t{l}_{i} * t{l}_{i}" for i in range(d)])
        body += [f"norm{l} = np.sqrt(norm{l})", f"lam_new{l} = max(norm{l}, floor)"]
        if l < q - 1:  # deflate xi into x^(l+1)
            body += [f"xi{i} = xi{i} - y{l} * w{l}_{i}" for i in range(d)]
        for k in range(l):
            body += _sum("dot", [f"u{k}_{i} * t{l}_{i}" for i in range(d)])
            body += [f"t{l}_{i} = t{l}_{i} - dot * u{k}_{i}" for i in range(d)]
        if l > 0:
            body += _sum(f"norm{l}", [f"t{l}_{i} * t{l}_{i}" for i in range(d)])
            body.append(f"norm{l} = np.sqrt(norm{l})")
        body.append(f"lost = lost | (norm{l} < 1e-12 * max(lam_new{l}, 1e-300))")
        body += [f"u{l}_{i} = t{l}_{i} / norm{l}" for i in range(d)]
    for sweep in range(q - 1):  # stable sort by decreasing eigenvalue (bubble sort)
        for l in range(q - 1 - sweep):
            a, b = f"lam_new{l}", f"lam_new{l + 1}"
            body += [f"swap = {a} < {b}", f"{a}, {b} = ({b}, {a}) if swap else ({a}, {b})"]
            for i in range(d):
                a, b = f"u{l}_{i}", f"u{l + 1}_{i}"
                body.append(f"{a}, {b} = ({b}, {a}) if swap else ({a}, {b})")
    body += [
        f"v = {_at(r, r.V)}",
        f"v_new = max(v + alpha * ({_at(r, r.RESIDUAL)} - v), v_floor)  # eq. 4",
        f"sigma2 = v_new / {d - q}  # eq. 3",
        "smallest_c = np.inf",
    ]
    body += [f"smallest_c = min(smallest_c, c_new{i} * c_new{i})" for i in range(d)]
    body += ["smallest_c = smallest_c if v_new >= v_floor else 0.0", "smallest_w = np.inf"]
    body += [f"smallest_w = min(smallest_w, lam_new{l} * abs(u{l}_{i}))"
             for l in range(q) for i in range(d)]
    factors = [f"lam_new{l}" for l in range(q)] + ["sigma2"] * (d - q)
    body += [f"product = 1.0 * {factors[0]}"] + [f"product = product * {f}" for f in factors[1:]]
    same = " & ".join([f"(lam_new{l} == lam{l})" for l in range(q)] + ["(v_new == v)"])
    body.append("# the same eigenvalues and sigma^2: the same log volume (cache rows 0 and 1)")
    body.append(f"same = {same}")
    body.append("# a unit that lost a direction keeps its state (the driver redoes it)")
    body += [f"{_at(r, r.C + i)} = c{i} if lost else c_new{i}" for i in range(d)]
    for l in range(q):
        body.append(f"{_at(r, r.L + l)} = lam{l} if lost else lam_new{l}")
        body += [f"{_at(r, r.W + l * d + i)} = w{l}_{i} if lost else u{l}_{i}" for i in range(d)]
    body.append(f"{_at(r, r.V)} = v if lost else v_new")
    cached = {0: "product", 2: "sigma2", 3: "smallest_c", 4: "smallest_w"}
    cached.update({5 + l: f"1.0 / lam_new{l}" for l in range(q)})
    for row, value in sorted(cached.items()):
        keep = "lost | same" if row == 0 else "lost"
        body.append(f"{_at(r, r.CACHE + row)} = {_at(r, r.CACHE + row)} if {keep} else {value}")
    body.append(f"{_at(r, r.LOST)} = 1.0 if lost else 2.0 if same else 0.0")
    return body


def _indent(lines: list[str], depth: int) -> list[str]:
    return [" " * (4 * depth) + line for line in lines]


def module_source(d: int, q: int, updates: bool = True) -> str:
    """The source text of the fused kernels for ``d`` dimensions and ``q`` components (the
    distance pass alone without ``updates``)."""
    r = Rows(d, q)
    load_x = _indent([f"x{i} = x[{i}]" for i in range(d)], 1)
    block_loop = [
        "for b in range(n_blocks):",
        f"    for k in range({LANES}):",
        f"        o = b * {r.COUNT * LANES} + k",
    ]
    constants = [f"{name} = {getattr(r, name)}" for name in
                 ("C", "W", "L", "V", "CACHE", "Y", "RESIDUAL", "XX", "DIST", "ALPHA", "LOST",
                  "COUNT")]
    offsets = [f"{r.offset_name(row)} = {row * LANES}" for row in range(r.COUNT)]
    lines = [
        f'"""The fused online kernels for d = {d}, q = {q} (see',
        ":mod:`ngpca._kernels.fused.driver`).",
        "",
        "Generated by ``python -m ngpca._kernels.fused.codegen``; do not edit.",
        '"""',
        "",
        *(["import numpy as np"] if updates else []),
        "from numba import njit",
        "",
        f"D, Q, LANES = {d}, {q}, {LANES}",
        "# rows of a unit's entries in its block",
        *constants,
        "# offsets of a unit's entries from its first one, o (row * LANES)",
        *offsets,
        "",
        "",
        '@njit(cache=True, error_model="numpy", boundscheck=False)',
        "def deviations(x, A, n_blocks, volume):",
        '    """``xi = x - c``, ``y``, ``xi^T xi``, the residual and distance of every unit."""',
        *load_x,
        *_indent(block_loop, 1),
        *_indent(_deviations(r), 3),
        "",
    ]
    if not updates:
        return "\n".join(lines)
    lines += [
        "",
        '@njit(cache=True, error_model="numpy", boundscheck=False)',
        "def update_blocks(x, A, n_blocks, floor, v_floor):",
        '    """Eq. 1, 5, 4 and the cached terms of every unit; returns how many lost a',
        '    direction."""',
        *load_x,
        "    count = 0",
        *_indent(block_loop, 1),
        *_indent(_update(r), 3),
        "            count += lost",
        "    return count",
        "",
        "",
        '@njit(cache=True, error_model="numpy", boundscheck=False)',
        "def update_one(x, A, o, floor, v_floor):",
        '    """:func:`update_blocks` of the unit at offset ``o``; returns whether it lost a',
        '    direction."""',
        *load_x,
        *_indent(_update(r), 1),
        "    return lost",
        "",
    ]
    return "\n".join(lines)


def module_path(d: int, q: int) -> Path:
    """Where the generated kernels of ``(d, q)`` live."""
    return Path(__file__).parent / "_generated" / f"d{d}q{q}.py"


if __name__ == "__main__":
    for shape in GENERATED:
        module_path(shape.d, shape.q).write_text(
            module_source(shape.d, shape.q, updates=shape.updates))
