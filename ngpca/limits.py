"""The explicit limits on what the library reads and computes, each with its reason.

Everything a file or a caller brings in is checked against these numbers before memory or
time is spent on it; an input beyond one is refused with a ``ValueError`` that names the
input, the limit and the reason. The README's section "Limits" lists the same numbers.
"""

from __future__ import annotations

#: Largest model file, bytes. A model of 1000 units in d = 1000 with q = 10 takes ~90 MB;
#: the limit leaves room for that and stops a small crafted file from claiming gigabytes.
MAX_MODEL_BYTES = 256 * 2**20

#: Largest number of elements of one array in a model file (8 bytes each: 256 MiB), checked
#: from the member's header before it is read.
MAX_ARRAY_ELEMENTS = 2**25

#: Largest model metadata (the JSON entry), characters; real metadata is under 10 kB.
MAX_METADATA_CHARS = 2**20

#: Deepest nesting of the metadata JSON; real metadata nests 3 deep. Deeper input would make
#: the parser recurse until Python's recursion limit.
MAX_JSON_DEPTH = 32

#: Largest pattern dimension d. Recall costs O(m d^2) memory per unit and the first recall
#: at d = 1000 already takes seconds; a motion of 3-D points needs d = 3 * window.
MAX_DIMENSION = 1000

#: Largest demonstration file, bytes (about a million rows of t,x,y,z), read only after the
#: file's size is known.
MAX_DEMO_BYTES = 64 * 2**20

#: Most points of one demonstration: 1e6 samples are 22 hours at the paper's 0.08 s period.
MAX_DEMO_POINTS = 1_000_000

#: Most steps of one reproduction: 1e6 steps are 22 hours of motion and 24 MB of positions.
MAX_STEPS = 1_000_000

#: Most units of a model: recall and training cost O(m d^2) per pattern; the measured
#: defaults use 30.
MAX_UNITS = 10_000

#: Most training steps of the online solver (and epochs of the batch solver): the schedules
#: take 24 bytes a step, 240 MB at the limit, and 1e7 steps already take minutes.
MAX_ITERATIONS = 10_000_000

#: Widest Gaussian smoothing, samples: the kernel spans 8 sigma, and 1000 samples (80 s at the
#: paper's period) already flattens any demonstrated motion.
MAX_SMOOTHING = 1000.0

#: Least nonzero smoothing, samples: a Gaussian of 0.01 samples gives the neighbours a weight
#: of exp(-5000), none at all, and below ~1e-154 its variance underflows to 0 (a division by
#: zero in scipy's kernel).
MIN_SMOOTHING = 0.01

#: Bounds on a nonzero ``sigma_floor``, in resampled spacings: at 1.4 the reproduction
#: already loses its way at corners; below 0.001 the floor is under the numerical one, and
#: ``(sigma_floor * spacing) ** 2`` overflows near 1e150.
MIN_SIGMA_FLOOR, MAX_SIGMA_FLOOR = 0.001, 100.0

#: Most training patterns after preprocessing: a path resampled finer than this would take
#: hours to train and gigabytes to hold (``--spacing`` far below the path's length).
MAX_PATTERNS = 1_000_000

#: Largest magnitude of a coordinate, and smallest spread (standard deviation) of a data
#: set, in its own unit. Variances (squares of lengths) and their floors (1e-9 of the data's
#: variance and less) must be representable in float64 (~1e-308 .. 1e308), so lengths are kept
#: within 1e-140 .. 1e150. Inside this range training normalises the data internally, so
#: the result does not depend on the unit of length.
MAX_COORDINATE = 1e150
MIN_SPREAD = 1e-140

#: Range of every variance of a loaded or trained unit: representable in float64 with room
#: for the potential's sums (eq. 8).
MIN_VARIANCE = 1e-300
MAX_VARIANCE = 1e307

#: Largest ratio between the start and end of a decay schedule (eps, rho), and between the
#: largest value and 1: beyond it the schedule underflows or overflows within one run.
MAX_SCHEDULE_RANGE = 1e12

#: Smallest ratio of a unit's sigma^2 to the model's largest variance. Below it the
#: potential (eq. 8) divides by a number so small that recall returns values around 1e22 or
#: NaN; a trained model's floor is 1e-9 of the data's mean variance.
MIN_VARIANCE_RATIO = 1e-15

#: Largest deviation of ``W_j^T W_j`` from the identity for a loaded model (eq. 5 needs
#: orthonormal columns).
ORTHONORMAL_TOL = 1e-6

#: Range of ``min_variance`` relative to the data's mean variance. Below 1e-10 units can
#: collapse until recall divides by almost nothing (see MIN_VARIANCE_RATIO); above 1e6 every
#: unit is a sphere far larger than the data and the model learns nothing of its shape.
MIN_FLOOR_RATIO = 1e-10
MAX_FLOOR_RATIO = 1e6
