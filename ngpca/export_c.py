"""A sequence model as one self-contained C99 header, for a microcontroller.

The paper runs the sequence control on a computer above a 32-bit microcontroller (section 4)
and notes that recall is "possible to implement also in a common microcontroller-based
platform" (section 6). :func:`export_header` writes the model's
constants as ``static const`` arrays and the recall as ``static inline`` functions: no
dynamic memory, no I/O, only ``<string.h>``.

The C recall uses each unit's Gaussian in low-rank form instead of the dense per-``M``
matrices of :class:`ngpca.recall.ConstrainedRecall`. A unit's covariance is
``C = sigma^2 I + U U^T`` with ``U = W (Lambda - sigma^2 I)^(1/2)`` (d, q) (the recall
eigenvalues are floored at ``sigma^2``, :meth:`NGPCA.recall_parameters`). For a set ``K``
of known coordinates and ``pi = p - c`` (eq. 10), with ``S = sigma^2 I_q + U_K^T U_K`` and
``v = S^-1 U_K^T pi_K`` (Woodbury):

- the potential of eq. 8 at the minimiser of eq. 10-11 is
  ``|pi_K - U_K v|^2 / sigma^2 + |v|^2 + ln det Lambda + (d - q) ln sigma^2`` (a sum of
  squares, without the cancellation of ``pi^T D pi``);
- the completed free coordinates (eq. 15) are ``z_F = c_F + U_F v``, the conditional mean.

Both equal ConstrainedRecall's to rounding. ``S^-1`` is precomputed for the four ``K`` of a
reproduction (forward, reversed, and the current point alone of the memory test of
:class:`ngpca.sequence.Reproducer` in both directions); :c:func:`ngpca_complete` with any
other mask solves the q x q system per unit (LDL^T, no square root). A reproduction step
pulls a point beyond the winner's support in to its contour as the Reproducer does (its
default ``support``; the header has no switch for the paper's unbounded completion). A
step then costs
``O(m d q)`` operations and the model ``m (d q + d + 2 + 4 q^2)`` numbers.
"""

from __future__ import annotations

import numpy as np

from .io import atomic_write_bytes
from .model import NGPCA
from .sequence import Reproducer, SequenceModel, as_sequence_model, step_constraint

#: Largest pattern dimension ``d`` exported: a reproduction step keeps a few (d,) arrays on
#: the stack (about ``6 d`` reals and ``d`` ints, 3.3 KB in double at the limit), which a
#: small microcontroller's stack must hold.
MAX_DIM = 64
#: Largest number of principal components ``q`` exported (the q x q solve is unrolled by
#: the compiler for small q; the stack holds ``q^2`` more reals).
MAX_COMPONENTS = 8


def export_header(model: SequenceModel, float32: bool = False) -> str:
    """The C99 header of a sequence model.

    Parameters
    ----------
    model : SequenceModel
        A fitted sequence model whose metadata records its window (as
        :func:`~ngpca.sequence.fit_sequence` makes), ``d <= MAX_DIM``,
        ``q <= MAX_COMPONENTS``.
    float32 : bool
        ``typedef float ngpca_real`` and single-precision constants (for an FPU such as the
        Cortex-M4's, which has no double precision); double by default.

    Returns
    -------
    str
        The header's text.

    Raises
    ------
    ValueError
        If the model is not fitted, is not a sequence model or exceeds the limits.
    """
    return _render(_tables(model), bool(float32))


def write_header(model: SequenceModel, path, float32: bool = False) -> None:
    """Write :func:`export_header` to ``path`` atomically (nothing is written on error)."""
    atomic_write_bytes(path, export_header(model, float32).encode("ascii"))


# -- the numbers ------------------------------------------------------------------------
def _check_exportable(model: SequenceModel | NGPCA) -> tuple[int, int]:
    """Window ``k`` and point dimension ``D`` of an exportable model, else ValueError."""
    model = as_sequence_model(model)
    if not model.records_metadata:
        raise ValueError("model is not a sequence model: its metadata has no 'window' "
                         "(train it with ngpca.sequence.fit_sequence)")
    k, D = model.window, model.point_dim
    estimator = model.estimator
    d, q = estimator.n_features_in_, estimator.n_components
    if d > MAX_DIM:
        raise ValueError(f"model dimension d={d} exceeds the export limit MAX_DIM={MAX_DIM}")
    if q > MAX_COMPONENTS:
        raise ValueError(f"model has q={q} components; the export limit is "
                         f"MAX_COMPONENTS={MAX_COMPONENTS}")
    params = estimator.recall_parameters()
    if not all(np.isfinite(a).all() for a in params):
        raise ValueError("model parameters must be finite to export")
    return k, D


def _tables(model: SequenceModel) -> dict:
    """Every constant of the header, computed in double."""
    k, D = _check_exportable(model)
    centers, W, lam, sigma2 = as_sequence_model(model).estimator.recall_parameters()
    m, d, q = W.shape
    basis = W * np.sqrt(lam - sigma2[:, None])[:, None, :]  # U_j, (m, d, q)
    log_terms = np.log(lam).sum(axis=1) + (d - q) * np.log(sigma2)  # as ConstrainedRecall
    arrays = {"center": centers, "basis": basis, "sigma2": sigma2, "log_terms": log_terms}
    step_bounds = None  # the loop in real time: paced steps, else one duration per unit
    for reverse in (False, True):
        timing = Reproducer(model, centers[0, :D], reverse=reverse, motion="any")
        suffix = "_reverse" if reverse else ""
        paces = timing.paces
        if paces is not None:
            arrays[f"step_pace{suffix}"] = paces
            step_bounds = (timing.min_step, timing.max_step)
        else:
            arrays[f"step_seconds{suffix}"] = timing.seconds(np.arange(m), np.zeros(m))
    for name, known in _constraints(d, D, k).items():
        U = basis[:, known, :]
        S = sigma2[:, None, None] * np.eye(q) + np.einsum("mkq,mkr->mqr", U, U)
        arrays[f"known_{name}"] = known.astype(np.uint8)
        arrays[f"sinv_{name}"] = np.linalg.inv(S)
    threshold = timing.memory_threshold if k > 2 else None
    return {"units": m, "dim": d, "point": D, "window": k, "components": q,
            "threshold": threshold, "step_bounds": step_bounds, "arrays": arrays,
            "support": timing.support, "limits": (timing.limit, timing.limit_current)}


def _constraints(d: int, D: int, k: int) -> dict[str, np.ndarray]:
    """Known-coordinate masks of a reproduction step (eq. 16-17, 21) and, for ``k > 2``,
    of the memory test's completion from the current point alone (eq. 9)."""
    masks = {"forward": step_constraint(d, D, False)[0], "reverse": step_constraint(d, D, True)[0]}
    if k > 2:
        for name, slot in (("current_forward", k - 2), ("current_reverse", 1)):
            known = np.zeros(d, dtype=bool)
            known[slot * D:(slot + 1) * D] = True
            masks[name] = known
    return masks


# -- the text ---------------------------------------------------------------------------
def _literal(x: float, float32: bool) -> str:
    """A C literal that reads back as ``x`` (double) or as ``float32(x)``."""
    if not float32:
        return repr(float(x))
    text = f"{float(np.float32(x)):.9g}"
    if not any(ch in text for ch in ".e"):
        text += ".0"
    return text + "f"


def _array(name: str, values: np.ndarray, size: str, float32: bool) -> str:
    """``static const`` definition of a flat array, six numbers a line."""
    flat = values.reshape(-1)
    if values.dtype == np.uint8:
        ctype, items = "unsigned char", [str(int(v)) for v in flat]
    else:
        ctype, items = "ngpca_real", [_literal(v, float32) for v in flat]
    lines = [", ".join(items[i:i + 6]) for i in range(0, len(items), 6)]
    body = ",\n    ".join(lines)
    return f"static const {ctype} ngpca__{name}[{size}] = {{\n    {body}\n}};\n"


def _size(name: str) -> str:
    """The C length of table ``name``."""
    if name.startswith("known_"):
        return "NGPCA_DIM"
    if name.startswith("sinv_"):
        return "NGPCA_UNITS * NGPCA_COMPONENTS * NGPCA_COMPONENTS"
    return {"center": "NGPCA_UNITS * NGPCA_DIM", "sigma2": "NGPCA_UNITS",
            "basis": "NGPCA_UNITS * NGPCA_DIM * NGPCA_COMPONENTS",
            "log_terms": "NGPCA_UNITS", "step_seconds": "NGPCA_UNITS",
            "step_seconds_reverse": "NGPCA_UNITS", "step_pace": "NGPCA_UNITS",
            "step_pace_reverse": "NGPCA_UNITS"}[name]


def _render(t: dict, float32: bool) -> str:
    """The header's text from the tables of :func:`_tables`."""
    arrays = "\n".join(_array(name, values, _size(name), float32)
                       for name, values in t["arrays"].items())
    memory = t["window"] > 2
    threshold = ("/* Largest accepted potential excess of the memory: chi-square 99.9 % with\n"
                 "   (k - 2) D degrees of freedom (ngpca.sequence.Reproducer). */\n"
                 "#define NGPCA_MEMORY_THRESHOLD "
                 f"((ngpca_real){_literal(t['threshold'], float32)})\n") if memory else ""
    limits = [("", t["limits"][0], "(k - 1) D")]
    if memory:
        limits.append(("_CURRENT", t["limits"][1], "D (the current point alone)"))
    threshold += "".join(
        f"/* Support of a step: chi-square {100 * t['support']:g} % with {dof} degrees of "
        f"freedom\n   (ngpca.sequence.Reproducer's support). */\n"
        f"#define NGPCA_SUPPORT_LIMIT{name} ((ngpca_real){_literal(value, float32)})\n"
        for name, value, dof in limits)
    paced = t["step_bounds"] is not None
    if paced:
        threshold += ("/* A paced step is timed as if at least NGPCA_MIN_STEP and at most "
                      "NGPCA_MAX_STEP long, metres\n   (ngpca.sequence.reproduce.MIN_STEP and "
                      "MAX_STEP spacings). */\n"
                      + "".join(f"#define NGPCA_{name}_STEP ((ngpca_real){_literal(v, float32)})\n"
                                for name, v in zip(("MIN", "MAX"), t["step_bounds"],
                                                   strict=True)))
    text = _TEMPLATE.format(
        dim=t["dim"], point=t["point"], window=t["window"], units=t["units"],
        components=t["components"], real="float" if float32 else "double",
        precision="single" if float32 else "double", threshold=threshold, arrays=arrays,
        memory=_MEMORY_TEST if memory else "", shift=_SHIFT if memory else "",
        sqrt=_SQRT, pull_in=_PULL_IN, step=_STEP_LENGTH if paced else "",
        seconds=_PACED_SECONDS if paced else _UNIT_SECONDS)
    return text.replace("ZERO", "0.0f" if float32 else "0.0")


_SQRT = """\
/* Square root without <math.h>: x scaled by powers of 4 into [1/4, 4] (exact), then Newton's
   iteration from (1 + x) / 2, six steps (quadratic convergence to the last bit). */
static inline ngpca_real ngpca__sqrt(ngpca_real x)
{
    ngpca_real scale = (ngpca_real)1, y;
    int i;
    if (!(x - x == ZERO)) return x;  /* inf, nan */
    if (!(x > ZERO)) return ZERO;
    while (x > (ngpca_real)4) {
        x *= (ngpca_real)0.25;
        scale *= (ngpca_real)2;
    }
    while (x < (ngpca_real)0.25) {
        x *= (ngpca_real)4;
        scale *= (ngpca_real)0.5;
    }
    y = (x + (ngpca_real)1) * (ngpca_real)0.5;
    for (i = 0; i < 6; ++i) y = (ngpca_real)0.5 * (y + x / y);
    return y * scale;
}

"""

_STEP_LENGTH = """\
    {
        /* The step's length, from the current point to the prediction: paced timing. */
        const int out = r->reverse ? 0 : (NGPCA_WINDOW - 1) * NGPCA_POINT;
        ngpca_real length2 = ZERO;
        for (s = 0; s < NGPCA_POINT; ++s) {
            const ngpca_real dx = z[out + s] - r->recent[NGPCA_WINDOW - 2][s];
            length2 += dx * dx;
        }
        r->step = ngpca__sqrt(length2);
    }
"""

_PACED_SECONDS = """\
/* Seconds the step r last predicted (with unit winner, as ngpca_reproducer_predict returned)
   takes, as demonstrated there: its length (within NGPCA_MIN_STEP .. NGPCA_MAX_STEP) times
   the unit's pace, seconds per metre, forward or reversed (ngpca.sequence.Reproducer.duration).
   Call it after predict (observe does not change it). */
static inline ngpca_real ngpca_step_seconds(const ngpca_reproducer *r, int winner)
{
    const ngpca_real longer = r->step > NGPCA_MIN_STEP ? r->step : NGPCA_MIN_STEP;
    const ngpca_real length = longer < NGPCA_MAX_STEP ? longer : NGPCA_MAX_STEP;
    return (r->reverse ? ngpca__step_pace_reverse : ngpca__step_pace)[winner] * length;
}
"""

_UNIT_SECONDS = """\
/* Seconds the step r predicted with unit winner takes, as demonstrated there, forward or
   reversed (the motion in real time; ngpca.sequence.Reproducer.duration). */
static inline ngpca_real ngpca_step_seconds(const ngpca_reproducer *r, int winner)
{
    return (r->reverse ? ngpca__step_seconds_reverse : ngpca__step_seconds)[winner];
}
"""

_SHIFT = "    memmove(r->recent[0], r->recent[1], (NGPCA_WINDOW - 2) * sizeof r->recent[0]);\n"

_MEMORY_TEST = """\
    {
        /* The memory test: complete from the current point alone (another M, eq. 9) and
           keep the memory's completion only if its potential excess passes chi-square. */
        ngpca_real pc[NGPCA_DIM], zc[NGPCA_DIM], ec;
        const int cur = (r->reverse ? 1 : NGPCA_WINDOW - 2) * NGPCA_POINT;
        int i, wc;
        for (i = 0; i < NGPCA_DIM; ++i) pc[i] = ZERO;
        for (i = cur; i < cur + NGPCA_POINT; ++i) pc[i] = p[i];
        wc = ngpca__recall(pc, r->reverse ? ngpca__known_current_reverse
                                          : ngpca__known_current_forward,
                           r->reverse ? ngpca__sinv_current_reverse
                                      : ngpca__sinv_current_forward, zc, &ec);
        if (!(e - ec <= NGPCA_MEMORY_THRESHOLD)) {
            winner = wc;
            e = ec;
            limit = NGPCA_SUPPORT_LIMIT_CURRENT;
            memcpy(z, zc, sizeof z);
        }
    }
"""

_PULL_IN = """\
    {
        /* Beyond the winner's support (its squared Mahalanobis distance over the known
           coordinates above the limit), complete the point pulled in to the contour. */
        const ngpca_real excess = e - ngpca__log_terms[winner];
        if (excess > limit) {
            const ngpca_real alpha = ngpca__sqrt(limit / excess);
            const ngpca_real *c = ngpca__center + winner * NGPCA_DIM;
            for (s = 0; s < NGPCA_DIM; ++s) z[s] = c[s] + alpha * (z[s] - c[s]);
        }
    }
"""

_TEMPLATE = """\
/* A sequence model learned with NGPCA (Neural Gas with local PCA), generated by
   ngpca.export_c (ngpca-studio export). Self-contained C99: static const tables and
   static inline functions, no dynamic memory, no I/O. Include it in one translation unit.

   Recall (eq. 8-11, 15) in low-rank form: unit j is the Gaussian with centre c_j and
   covariance sigma_j^2 I + U_j U_j^T. Reproduction (eq. 15-17, 21) as
   ngpca.sequence.Reproducer's: the memory test for windows longer than two points, and a
   point beyond the winner's support completed from the support's contour.

   Use, with the identity plant or a real one:
       ngpca_reproducer r;  ngpca_real next[NGPCA_POINT];
       ngpca_reproducer_init(&r, x0, 0);              (1: reversed, eq. 21)
       ngpca_reproducer_set_offset(&r, p_d);          (optional: the motion moved, eq. 13)
       for (;;) {{ int j = ngpca_reproducer_predict(&r, next);
                  move there in ngpca_step_seconds(&r, j) seconds (demonstrated speed:
                  the step's length times unit j's pace, for a model that records paces);
                  ngpca_reproducer_observe(&r, measured position); }}

   Precision: {precision}. */
#ifndef NGPCA_MODEL_H
#define NGPCA_MODEL_H

#include <string.h>

#define NGPCA_DIM {dim}
#define NGPCA_POINT {point}
#define NGPCA_WINDOW {window}
#define NGPCA_UNITS {units}
#define NGPCA_COMPONENTS {components}
typedef {real} ngpca_real;
{threshold}
{arrays}
{sqrt}/* Solve S v = u for one unit's S = sigma^2 I + U_K^T U_K (symmetric positive definite)
   by LDL^T without square roots; K holds the nk known coordinates. */
static inline void ngpca__solve(int j, const int K[NGPCA_DIM], int nk,
                                const ngpca_real u[NGPCA_COMPONENTS],
                                ngpca_real v[NGPCA_COMPONENTS])
{{
    const ngpca_real *U = ngpca__basis + j * NGPCA_DIM * NGPCA_COMPONENTS;
    ngpca_real S[NGPCA_COMPONENTS][NGPCA_COMPONENTS];
    int a, b, i;
    for (a = 0; a < NGPCA_COMPONENTS; ++a) {{
        for (b = 0; b <= a; ++b) {{
            ngpca_real s = a == b ? ngpca__sigma2[j] : ZERO;
            for (i = 0; i < nk; ++i)
                s += U[K[i] * NGPCA_COMPONENTS + a] * U[K[i] * NGPCA_COMPONENTS + b];
            S[a][b] = s;
        }}
    }}
    for (a = 0; a < NGPCA_COMPONENTS; ++a) {{  /* L below the diagonal, D on it */
        for (b = 0; b < a; ++b) {{
            ngpca_real s = S[a][b];
            for (i = 0; i < b; ++i) s -= S[a][i] * S[b][i] * S[i][i];
            S[a][b] = s / S[b][b];
        }}
        for (i = 0; i < a; ++i) S[a][a] -= S[a][i] * S[a][i] * S[i][i];
    }}
    for (a = 0; a < NGPCA_COMPONENTS; ++a) {{
        v[a] = u[a];
        for (b = 0; b < a; ++b) v[a] -= S[a][b] * v[b];
    }}
    for (a = NGPCA_COMPONENTS - 1; a >= 0; --a) {{
        v[a] /= S[a][a];
        for (b = a + 1; b < NGPCA_COMPONENTS; ++b) v[a] -= S[b][a] * v[b];
    }}
}}

/* Potential of eq. 8 of unit j at its minimiser in z = M eta + p (eq. 10-11), for the nk
   known coordinates K; v receives S^-1 U_K^T (p - c_j)_K. sinv is the unit's precomputed
   S^-1 (q x q) or NULL to solve for it. */
static inline ngpca_real ngpca__unit(int j, const ngpca_real p[NGPCA_DIM],
                                     const int K[NGPCA_DIM], int nk, const ngpca_real *sinv,
                                     ngpca_real v[NGPCA_COMPONENTS])
{{
    const ngpca_real *c = ngpca__center + j * NGPCA_DIM;
    const ngpca_real *U = ngpca__basis + j * NGPCA_DIM * NGPCA_COMPONENTS;
    ngpca_real u[NGPCA_COMPONENTS], pi[NGPCA_DIM], energy = ZERO;
    int a, b, i;
    for (a = 0; a < NGPCA_COMPONENTS; ++a) u[a] = ZERO;
    for (i = 0; i < nk; ++i) {{
        pi[i] = p[K[i]] - c[K[i]];
        for (a = 0; a < NGPCA_COMPONENTS; ++a) u[a] += U[K[i] * NGPCA_COMPONENTS + a] * pi[i];
    }}
    if (sinv) {{
        for (a = 0; a < NGPCA_COMPONENTS; ++a) {{
            v[a] = ZERO;
            for (b = 0; b < NGPCA_COMPONENTS; ++b) v[a] += sinv[a * NGPCA_COMPONENTS + b] * u[b];
        }}
    }} else {{
        ngpca__solve(j, K, nk, u, v);
    }}
    for (i = 0; i < nk; ++i) {{
        ngpca_real res = pi[i];
        for (a = 0; a < NGPCA_COMPONENTS; ++a) res -= U[K[i] * NGPCA_COMPONENTS + a] * v[a];
        energy += res * res;
    }}
    energy /= ngpca__sigma2[j];
    for (a = 0; a < NGPCA_COMPONENTS; ++a) energy += v[a] * v[a];
    return energy + ngpca__log_terms[j];
}}

/* The winner of eq. 15 (the first of equal potentials), its potential in *energy and the
   completed pattern z: the known coordinates of p, the winner's conditional mean on the
   others. z may be p. */
static inline int ngpca__recall(const ngpca_real p[NGPCA_DIM],
                                const unsigned char known[NGPCA_DIM], const ngpca_real *sinv,
                                ngpca_real z[NGPCA_DIM], ngpca_real *energy)
{{
    ngpca_real v[NGPCA_COMPONENTS], best_v[NGPCA_COMPONENTS], best_e = ZERO;
    const ngpca_real *c, *U;
    int K[NGPCA_DIM];
    int j, i, a, nk = 0, best = 0;
    for (i = 0; i < NGPCA_DIM; ++i)
        if (known[i]) K[nk++] = i;
    for (a = 0; a < NGPCA_COMPONENTS; ++a) best_v[a] = ZERO;
    for (j = 0; j < NGPCA_UNITS; ++j) {{
        const ngpca_real *s = sinv ? sinv + j * NGPCA_COMPONENTS * NGPCA_COMPONENTS : NULL;
        const ngpca_real e = ngpca__unit(j, p, K, nk, s, v);
        if (j == 0 || e < best_e) {{
            best = j;
            best_e = e;
            memcpy(best_v, v, sizeof v);
        }}
    }}
    c = ngpca__center + best * NGPCA_DIM;
    U = ngpca__basis + best * NGPCA_DIM * NGPCA_COMPONENTS;
    for (i = 0; i < NGPCA_DIM; ++i) {{
        if (known[i]) {{
            z[i] = p[i];
        }} else {{
            z[i] = c[i];
            for (a = 0; a < NGPCA_COMPONENTS; ++a) z[i] += U[i * NGPCA_COMPONENTS + a] * best_v[a];
        }}
    }}
    *energy = best_e;
    return best;
}}

/* Constrained completion (eq. 9-11, 15): known[i] != 0 marks the known components of p;
   z receives the whole completed pattern; returns the winning unit. With every component
   known z = p; with none z is the centre of the unit with the smallest log-volume term. */
static inline int ngpca_complete(const ngpca_real p[NGPCA_DIM],
                                 const unsigned char known[NGPCA_DIM], ngpca_real z[NGPCA_DIM])
{{
    ngpca_real energy;
    return ngpca__recall(p, known, NULL, z, &energy);
}}

/* The reproduction loop of ngpca.sequence: the last NGPCA_WINDOW - 1 points, oldest
   first, in the model's frame; the direction; the offset P_d of eq. 13. */
typedef struct {{
    ngpca_real recent[NGPCA_WINDOW - 1][NGPCA_POINT];
    int reverse;
    ngpca_real offset[NGPCA_POINT];
    ngpca_real step;  /* length of the last predicted step, metres (paced timing) */
}} ngpca_reproducer;

/* Start from x0 with the memory filled with it; reverse != 0 reproduces backwards. */
static inline void ngpca_reproducer_init(ngpca_reproducer *r, const ngpca_real x0[NGPCA_POINT],
                                         int reverse)
{{
    int s;
    for (s = 0; s < NGPCA_WINDOW - 1; ++s) memcpy(r->recent[s], x0, sizeof r->recent[s]);
    for (s = 0; s < NGPCA_POINT; ++s) r->offset[s] = ZERO;
    r->reverse = reverse != 0;
    r->step = ZERO;
}}

/* Reproduce the motion moved by offset (P_d of eq. 13, a translation): the model recalls in
   its own frame, x0, predict and observe are in the moved one. Call after init (the memory
   keeps its place in the moved frame). */
static inline void ngpca_reproducer_set_offset(ngpca_reproducer *r,
                                               const ngpca_real offset[NGPCA_POINT])
{{
    int s, i;
    for (s = 0; s < NGPCA_WINDOW - 1; ++s)
        for (i = 0; i < NGPCA_POINT; ++i) r->recent[s][i] += r->offset[i] - offset[i];
    memcpy(r->offset, offset, sizeof r->offset);
}}

{seconds}
/* The next point of the sequence (the previous one reversed, eq. 21); returns the winner. */
static inline int ngpca_reproducer_predict(ngpca_reproducer *r, ngpca_real next[NGPCA_POINT])
{{
    ngpca_real p[NGPCA_DIM], z[NGPCA_DIM], e, limit = NGPCA_SUPPORT_LIMIT;
    int s, winner;
    for (s = 0; s < NGPCA_DIM; ++s) p[s] = ZERO;
    for (s = 0; s < NGPCA_WINDOW - 1; ++s) {{  /* reversed, the newest point comes first */
        const int slot = r->reverse ? NGPCA_WINDOW - 1 - s : s;
        memcpy(p + slot * NGPCA_POINT, r->recent[s], sizeof r->recent[s]);
    }}
    winner = ngpca__recall(p, r->reverse ? ngpca__known_reverse : ngpca__known_forward,
                           r->reverse ? ngpca__sinv_reverse : ngpca__sinv_forward, z, &e);
{memory}{pull_in}{step}    for (s = 0; s < NGPCA_POINT; ++s)
        next[s] = z[(r->reverse ? 0 : (NGPCA_WINDOW - 1) * NGPCA_POINT) + s] + r->offset[s];
    return winner;
}}

/* Feed back the measured position reached after the last prediction. */
static inline void ngpca_reproducer_observe(ngpca_reproducer *r, const ngpca_real x[NGPCA_POINT])
{{
    int i;
{shift}    for (i = 0; i < NGPCA_POINT; ++i) r->recent[NGPCA_WINDOW - 2][i] = x[i] - r->offset[i];
}}

#endif /* NGPCA_MODEL_H */
"""
