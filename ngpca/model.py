"""The NGPCA estimator: Neural Gas with local PCA (paper section 2) in scikit-learn style."""

from __future__ import annotations

import inspect
from collections import OrderedDict
from collections.abc import Callable
from typing import Any

import numpy as np

from ._kernels import reference
from ._validation import (
    as_patterns,
    as_points,
    check_magnitude,
    choice,
    decay_pair,
    non_negative_float,
    positive_float,
    positive_int,
)
from .batch import fit_batch
from .files import atomic_write_bytes
from .limits import (
    MAX_COORDINATE,
    MAX_DIMENSION,
    MAX_FLOOR_RATIO,
    MAX_ITERATIONS,
    MAX_UNITS,
    MAX_VARIANCE,
    MIN_FLOOR_RATIO,
    MIN_SPREAD,
    MIN_VARIANCE,
    MIN_VARIANCE_RATIO,
    ORTHONORMAL_TOL,
)
from .model_file import MODEL_ARRAYS, pack_model, read_file_bytes, unpack_model
from .potentials import potential as _potential
from .recall import ConstrainedRecall, mask_constraint

SOLVERS = ("online", "batch")
BACKENDS = ("numba", "numpy")
_RECALL_CACHE_SIZE = 8

Callback = Callable[[int, "NGPCA"], Any]


class NGPCA:
    """Neural Gas with local PCA: ``m`` hyper-ellipsoid units that approximate a distribution.

    Each unit ``j`` has a centre ``c_j``, ``q`` orthonormal principal directions ``W_j`` with
    eigenvalues ``Lambda_j`` and a residual variance ``sigma_j^2`` for the ``d - q`` minor
    directions. After training, any part of a pattern can be completed from the rest
    (:meth:`complete`, :meth:`complete_masked`): the paper's recall, eq. 9-11 and 15.

    Parameters
    ----------
    n_units : int, default=20
        Number of units ``m``.
    n_components : int, default=2
        Principal components per unit ``q``; must be smaller than the pattern dimension.
    n_iter : int, default=30_000
        Training steps ``t_max`` of the online solver.
    n_epochs : int, default=30
        Passes over the data of the batch solver.
    eps : (float, float), default=(0.5, 0.001)
        Learning rate of eq. 1, decayed exponentially from start to end.
    rho : (float, float), default=(2.0, 0.01)
        Neighbourhood range of eq. 1, decayed exponentially from start to end.
    ranking : {"volume", "potential"}, default="volume"
        Rank units by the volume-normalised distance (eq. 6) or by the potential (eq. 2).
    rank_floor : float, default=0.0
        Online solver: leave the units of rank ``r >= 1`` whose neighbourhood weight
        ``exp(-r / rho)`` of eq. 1 is at most this as they are, a truncated neighbourhood.
        0 is eq. 1 itself (the compiled loop still skips the units whose update cannot
        change a double, bit for bit). ``1e-6`` leaves out steps of less than a millionth
        of the winner's: the learned kinematics (160 units, d = 10, q = 7) then trains in
        0.6 of the time to the same accuracy (:mod:`app.arm.learned_kinematics`).
    min_variance : float or None, default=None
        Floor on every eigenvalue and on ``sigma^2``, in squared data units. ``None`` uses
        ``1e-9`` times the data's mean variance, which only keeps the model finite; a larger
        floor makes units fatter and recall more attracting (see :mod:`ngpca.sequence`).
    solver : {"online", "batch"}, default="online"
        The paper's online algorithm, or batch Neural Gas with a rank-weighted local PCA.
    backend : {"numba", "numpy"}, default="numba"
        The compiled online kernel, or the plain numpy reference it is tested against.
    callback_every : int, default=1000
        Steps between calls of the ``fit`` callback.
    seed : int or None, default=0
        Seeds initialisation and the order of training patterns.

    Attributes
    ----------
    centers_ : ndarray, shape (m, d)
    components_ : ndarray, shape (m, d, q)
        Orthonormal columns ``W_j``.
    eigenvalues_ : ndarray, shape (m, q)
        ``Lambda_j``, decreasing along each row.
    sigma2_ : ndarray, shape (m,)
        ``sigma_j^2 = v_res / (d - q)`` (eq. 3).
    n_iter_ : int
        Training steps actually run (fewer if the callback stopped training).
    variance_floor_ : float
        The floor applied to eigenvalues and ``sigma^2``.
    history_ : ndarray, shape (k, 2)
        ``(step, mean winner reconstruction error)`` at every callback point.

    A sequence model (:class:`ngpca.sequence.SequenceModel`) holds an estimator with what it
    learned beside it: its metadata, paths and training snapshots.

    Examples
    --------
    >>> import numpy as np
    >>> from ngpca import NGPCA
    >>> t = np.linspace(0, 2 * np.pi, 400)
    >>> P = np.c_[np.cos(t), np.sin(t), np.cos(t) + np.sin(t)]
    >>> model = NGPCA(n_units=8, n_components=1, n_iter=5000, backend="numpy").fit(P)
    >>> z, unit = model.complete_masked([1.0, 0.0, 0.0], known=np.array([True, True, False]))
    >>> bool(abs(z[2] - 1.0) < 0.1)
    True
    """

    def __init__(
        self,
        n_units: int = 20,
        n_components: int = 2,
        n_iter: int = 30_000,
        n_epochs: int = 30,
        eps: tuple[float, float] = (0.5, 0.001),
        rho: tuple[float, float] = (2.0, 0.01),
        ranking: str = "volume",
        rank_floor: float = 0.0,
        min_variance: float | None = None,
        solver: str = "online",
        backend: str = "numba",
        callback_every: int = 1000,
        seed: int | None = 0,
    ):
        self.n_units = n_units
        self.n_components = n_components
        self.n_iter = n_iter
        self.n_epochs = n_epochs
        self.eps = eps
        self.rho = rho
        self.ranking = ranking
        self.rank_floor = rank_floor
        self.min_variance = min_variance
        self.solver = solver
        self.backend = backend
        self.callback_every = callback_every
        self.seed = seed

    # -- parameters ---------------------------------------------------------------------
    def get_params(self) -> dict:
        """The constructor's parameters as a dict (JSON-serialisable), read from its signature."""
        return {name: _jsonable(getattr(self, name)) for name in _param_names(type(self))}

    def set_params(self, **params) -> NGPCA:
        """Set constructor parameters (checked when fitting); the fitted state is kept.

        Raises
        ------
        ValueError
            If a name is not a constructor parameter.
        """
        unknown = sorted(set(params) - set(_param_names(type(self))))
        if unknown:
            raise ValueError(f"unknown NGPCA parameter(s) {', '.join(unknown)}; expected some "
                             f"of {', '.join(_param_names(type(self)))}")
        for name, value in params.items():
            setattr(self, name, value)
        return self

    def _check_params(self, d: int) -> None:
        positive_int(self.n_units, "n_units", maximum=MAX_UNITS)
        positive_int(self.n_components, "n_components")
        positive_int(self.n_iter, "n_iter", maximum=MAX_ITERATIONS)
        positive_int(self.n_epochs, "n_epochs", maximum=MAX_ITERATIONS)
        positive_int(self.callback_every, "callback_every")
        if self.n_components >= d:
            raise ValueError(
                f"n_components must be smaller than the pattern dimension d={d}; "
                f"got {self.n_components}"
            )
        if d > MAX_DIMENSION:
            raise ValueError(f"the pattern dimension d={d} exceeds the limit of {MAX_DIMENSION} "
                             "(recall needs O(m d^2) memory and time per unit)")
        eps = decay_pair(self.eps, "eps")
        decay_pair(self.rho, "rho")
        if not all(0 < e <= 1 for e in eps):
            raise ValueError(f"eps values must lie in (0, 1]; got {self.eps!r}")
        choice(self.ranking, "ranking", reference.RANKINGS)
        if not non_negative_float(self.rank_floor, "rank_floor") < 1.0:
            raise ValueError(f"rank_floor must lie in [0, 1); got {self.rank_floor!r}")
        choice(self.solver, "solver", SOLVERS)
        choice(self.backend, "backend", BACKENDS)
        if self.min_variance is not None:
            positive_float(self.min_variance, "min_variance", "or None")
        if self.seed is not None:
            positive_int(self.seed, "seed", minimum=0)

    # -- training -----------------------------------------------------------------------
    def fit(self, P, callback: Callback | None = None) -> NGPCA:
        """Learn the distribution of the patterns ``P``.

        Parameters
        ----------
        P : array-like, shape (N, d)
            Training patterns, e.g. pairs ``(x_i, x_{i+1})`` (eq. 12).
        callback : callable, optional
            ``callback(step, model)`` every ``callback_every`` steps and at the end, with
            the model's attributes set to the current state (it can be drawn or used for
            recall). Returning ``True`` stops training; the model is then usable.

        Returns
        -------
        self
        """
        P = as_patterns(P, "P")
        d = P.shape[1]
        self._check_params(d)
        if len(P) < self.n_units:
            raise ValueError(
                f"need at least as many patterns as units: got {len(P)} patterns for "
                f"n_units={self.n_units}"
            )
        rng = np.random.default_rng(self.seed)
        P, unit = normalised(P)
        scale = float(P.var(axis=0).mean())
        if scale <= 0:
            raise ValueError("P has zero variance: all patterns are identical")
        spread = np.sqrt(scale) * unit
        if spread < MIN_SPREAD:
            raise ValueError(f"P spreads only {spread:.3g} units; training needs a spread of at "
                             f"least {MIN_SPREAD:g} (variances must be representable)")
        floor = 1e-9 * scale if self.min_variance is None else self.min_variance / unit**2
        if not MIN_FLOOR_RATIO <= floor / scale <= MAX_FLOOR_RATIO:
            raise ValueError(f"min_variance={self.min_variance!r} is {floor / scale:.3g} times the "
                             f"data's mean variance {scale * unit**2:.3g}; it must lie within "
                             f"{MIN_FLOOR_RATIO:g} .. {MAX_FLOOR_RATIO:g} times it (a smaller "
                             "floor lets units collapse, a larger one covers all data with "
                             "one sphere)")
        self.variance_floor_ = float(floor * unit**2)
        self.n_features_in_ = d
        state = reference.initial_units(P, self.n_units, self.n_components, rng)

        def publish(state, n_iter: int, history, validate: bool = False) -> None:
            """The training state, in the normalised units, as the fitted state scaled back
            exactly (by a power of two) to the data's units. The trainers publish after
            every chunk for the callback; those snapshots of a state they produced skip
            :func:`check_units`, which the final state always passes."""
            centers, W, lam, sigma2 = reference.fitted_arrays(state, floor)
            errors = np.asarray(history, dtype=float).reshape(-1, 2) * [1.0, unit**2]
            self.set_fitted(centers * unit, W, lam * unit**2, sigma2 * unit**2,
                            variance_floor=self.variance_floor_, n_iter=n_iter, history=errors,
                            validate=validate)

        def unobserved(state, n_iter: int, history) -> None:
            """Without a callback nobody sees the state between chunks: nothing to publish."""

        runner = fit_batch if self.solver == "batch" else _fit_online
        history = runner(self, P, state, rng, callback, floor,
                         unobserved if callback is None else publish)
        publish(state, history[-1][0] if history else 0, history, validate=True)
        return self

    def set_fitted(self, centers, components, eigenvalues, sigma2, *, variance_floor: float,
                   n_iter: int = 0, history=None, validate: bool = True) -> NGPCA:
        """Set the fitted state: the one way the trainers, the file loader and tests do it.

        Parameters
        ----------
        centers : array-like, shape (m, d)
            Unit centres ``c_j``.
        components : array-like, shape (m, d, q)
            Orthonormal principal directions ``W_j`` (eq. 5).
        eigenvalues : array-like, shape (m, q)
            Principal variances ``Lambda_j``, positive.
        sigma2 : array-like, shape (m,)
            Residual variances ``sigma^2_j = v_res / (d - q)`` (eq. 3), positive.
        variance_floor : float
            The smallest variance a unit was allowed during training.
        n_iter : int
            Training steps (or epochs) run.
        history : array-like, shape (k, 2), optional
            ``(step, error)`` rows.
        validate : bool, default=True
            Refuse degenerate units (:func:`check_units`). Only the trainers pass False,
            for their snapshots during training; shapes and finiteness are always checked.

        Returns
        -------
        self

        Raises
        ------
        ValueError
            If the shapes disagree with each other or with ``n_components``, or a value is not
            finite, or a variance is not positive.
        """
        arrays = {name: _float_array(value, name) for name, value in
                  (("centers_", centers), ("components_", components),
                   ("eigenvalues_", eigenvalues), ("sigma2_", sigma2))}
        centers = arrays["centers_"]
        if centers.ndim != 2 or centers.shape[0] < 1:
            raise ValueError(f"centers_ must have shape (m, d) with m >= 1 units; got "
                             f"{centers.shape}")
        m, d = centers.shape
        q = positive_int(self.n_components, "n_components")
        expected = {"centers_": (m, d), "components_": (m, d, q), "eigenvalues_": (m, q),
                    "sigma2_": (m,)}
        for name, shape in expected.items():
            if arrays[name].shape != shape:
                raise ValueError(f"{name} must have shape {shape}; got {arrays[name].shape}")
            if not np.isfinite(arrays[name]).all():
                raise ValueError(f"{name} holds NaN or inf")
        if validate:
            check_units(**arrays)
        history = _float_array([] if history is None else history, "history_")
        if history.size and (history.ndim != 2 or history.shape[1] != 2):
            raise ValueError(f"history_ must have shape (k, 2); got {history.shape}")
        for name, value in arrays.items():
            setattr(self, name, value)
        self.variance_floor_ = positive_float(variance_floor, "variance_floor")
        self.n_features_in_ = d
        self.n_iter_ = positive_int(n_iter, "n_iter", minimum=0)
        self.history_ = history.reshape(-1, 2)
        self._recall_cache = _LastUsed()
        self._mask_cache = _LastUsed()
        return self

    # -- recall -------------------------------------------------------------------------
    def _check_fitted(self) -> None:
        if not hasattr(self, "centers_"):
            raise ValueError("this NGPCA model is not fitted yet: call fit(P) first")

    def recall_parameters(self):
        """Unit parameters as used by recall: eigenvalues floored at ``sigma^2``.

        An eigenvalue below ``sigma^2`` breaks the probabilistic reading of eq. 8 (the
        "principal" direction would be thinner than the minor ones) and can give a
        negative contraction in sequence recall, so recall uses ``max(lambda, sigma^2)``.

        Returns
        -------
        centers (m, d), W (m, d, q), lam (m, q), sigma2 (m,)
        """
        self._check_fitted()
        lam = np.maximum(self.eigenvalues_, self.sigma2_[:, None])
        return self.centers_, self.components_, lam, self.sigma2_

    def potential(self, X) -> np.ndarray:
        """The potential ``E_j(x)`` of eq. 8 (eq. 2) of every point for every unit.

        Parameters
        ----------
        X : array-like, shape (n, d)

        Returns
        -------
        ndarray, shape (n, m)
        """
        self._check_fitted()
        X, _ = as_points(X, self.n_features_in_, "X")
        return _potential(X, *self.recall_parameters())

    def recall(self, M) -> ConstrainedRecall:
        """The precomputed recall of eq. 10-11 for constraint matrix ``M``.

        The last ``_RECALL_CACHE_SIZE`` (8) recalls are kept, keyed by the bytes of ``M``
        (least recently used dropped first), so calling with the same ``M`` at every step
        precomputes once.
        """
        self._check_fitted()
        M = M if type(M) is np.ndarray and M.dtype == np.float64 else _float_array(M, "M")
        return self._recall_cache.get(
            (M.shape, M.tobytes()), lambda: ConstrainedRecall(*self.recall_parameters(), M))

    def _masked_recall(self, known, x: np.ndarray):
        """The recall for a boolean mask and the mask as 1.0 (known) / 0.0, cached by the
        mask's bytes."""
        known = known if type(known) is np.ndarray else np.asarray(known)

        def build():
            M, _ = mask_constraint(known, x[:1])
            return self.recall(M), known.astype(float)

        return self._mask_cache.get((known.dtype.num, known.shape, known.tobytes()), build)

    def complete(self, p, M):
        """Complete patterns in the constrained space ``z = M eta + p`` (eq. 9-11, 15).

        Parameters
        ----------
        p : array-like, shape (d,) or (n, d)
            Offsets; the known part of the pattern (free dimensions are usually 0).
        M : array-like, shape (d, s)
            Columns spanning the free (unknown) directions, full column rank.

        Returns
        -------
        z : ndarray, shape (d,) or (n, d)
            The completed pattern(s) ``z* = M eta_j* + p``.
        winner : int or ndarray of int, shape (n,)
            The unit(s) ``j*`` with the smallest potential.
        """
        self._check_fitted()
        single = _one_pattern(p, self.n_features_in_)
        if single is not None:  # one pattern: the compiled call checks it
            return self.recall(M).complete_one(single, "p")
        p, _ = as_points(p, self.n_features_in_, "p")
        return self.recall(M).complete(p)

    def complete_masked(self, x, known):
        """Complete the unknown dimensions of ``x`` given a boolean mask of known ones.

        Parameters
        ----------
        x : array-like, shape (d,) or (n, d)
            Patterns; entries where ``known`` is False are ignored.
        known : array-like of bool, shape (d,)

        Returns
        -------
        z, winner
            As :meth:`complete`; the known entries of ``z`` equal those of ``x``.
        """
        self._check_fitted()
        single = _one_pattern(x, self.n_features_in_)
        if single is not None:  # non-finite x stays so times 0 or 1
            solver, keep = self._masked_recall(known, single[None])
            return solver.complete_one(single * keep, "x")  # eq. 16, 21: unknown entries 0
        x, _ = as_points(x, self.n_features_in_, "x")
        solver, keep = self._masked_recall(known, x)
        return solver.complete(x * keep)

    # -- files --------------------------------------------------------------------------
    def to_container(self) -> tuple[dict, dict[str, np.ndarray]]:
        """The fitted estimator as the model container's parts
        (:func:`ngpca.model_file.pack_model`): its JSON fields (parameters, steps run,
        variance floor) and its unit arrays. A sequence model adds its metadata and optional
        arrays to them."""
        self._check_fitted()
        meta = {"params": self.get_params(), "n_iter_": int(self.n_iter_),
                "variance_floor_": float(self.variance_floor_)}
        return meta, {name: np.asarray(getattr(self, name)) for name in MODEL_ARRAYS}

    @classmethod
    def from_container(cls, meta: dict, arrays: dict[str, np.ndarray],
                       source: str = "model file") -> NGPCA:
        """The estimator of an opened container (:func:`ngpca.model_file.unpack_model`).

        Raises
        ------
        ValueError
            If its parameters or arrays are inconsistent or not finite; the message starts
            with ``source``.
        """
        try:
            model = cls(**meta["params"])
        except TypeError as exc:
            raise ValueError(f"{source} has unknown training parameters: {exc}") from None
        try:
            model._check_params(arrays["centers_"].shape[1])
            model.set_fitted(arrays["centers_"], arrays["components_"], arrays["eigenvalues_"],
                             arrays["sigma2_"],
                             variance_floor=meta.get("variance_floor_", 1e-300),
                             n_iter=meta.get("n_iter_", 0), history=arrays["history_"])
        except ValueError as exc:
            raise ValueError(f"{source}: {exc}") from None
        return model

    def to_bytes(self) -> bytes:
        """The fitted model as ``.npz`` bytes (no pickles; JSON metadata,
        :mod:`ngpca.model_file`)."""
        meta, arrays = self.to_container()
        return pack_model({**meta, "metadata": {}}, arrays)

    @classmethod
    def from_bytes(cls, data: bytes, source: str = "model file") -> NGPCA:
        """Read the estimator from model bytes (:meth:`to_bytes`, or a sequence model's
        file: :meth:`ngpca.sequence.SequenceModel.to_bytes`, whose metadata and optional
        arrays are checked and left out).

        Raises
        ------
        ValueError
            If the bytes are not a model of this format version, or its parameters or
            arrays are inconsistent or not finite; the message starts with ``source``.
        """
        meta, arrays, _ = unpack_model(data, source)
        return cls.from_container(meta, arrays, source)

    def save(self, path) -> None:
        """Write the model to an ``.npz`` file atomically (temporary file, then rename)."""
        atomic_write_bytes(path, self.to_bytes())

    @classmethod
    def load(cls, path) -> NGPCA:
        """Read a model written by :meth:`save`.

        Raises
        ------
        ValueError
            If the file is missing or unreadable, or as :meth:`from_bytes`.
        """
        return cls.from_bytes(read_file_bytes(path, "model file"), source=str(path))


def _one_pattern(p, d: int) -> np.ndarray | None:
    """``p`` as one float64 pattern of dimension ``d`` if it is one (the fast path of a
    single recall), else None (the general path validates it and says what is wrong)."""
    try:
        single = np.asarray(p, dtype=np.float64)
    except (TypeError, ValueError):
        return None
    return single if single.shape == (d,) else None


class _LastUsed:
    """The last ``_RECALL_CACHE_SIZE`` values by key, the least recently used dropped first.

    The last one used is compared first, so a caller that repeats its key (one ``M`` or
    mask at every step) pays one comparison.
    """

    def __init__(self):
        self._entries: OrderedDict = OrderedDict()
        self._last: tuple | None = None

    def get(self, key, build: Callable[[], object]):
        """The value at ``key``, made by ``build()`` when it is not kept."""
        if self._last is not None and self._last[0] == key:
            return self._last[1]
        value = self._entries.get(key)
        if value is None:
            value = build()
        self._entries[key] = value
        self._entries.move_to_end(key)
        if len(self._entries) > _RECALL_CACHE_SIZE:
            self._entries.popitem(last=False)
        self._last = (key, value)
        return value

    def values(self):
        """The kept values, least recently used first."""
        return self._entries.values()

    def __len__(self) -> int:
        return len(self._entries)


def _fit_online(model: NGPCA, P, state, rng, callback, floor: float, publish):
    """The online training loop in chunks of ``callback_every`` steps; see
    :func:`~ngpca.batch.fit_batch` for the arguments."""
    centers, W, lam, v_res = state
    n_iter = model.n_iter
    order = rng.integers(0, len(P), size=n_iter)
    t = np.arange(n_iter)
    eps_t = reference.Schedule(*model.eps, n_iter)(t)
    rho_t = reference.Schedule(*model.rho, n_iter)(t)
    if model.backend == "numba":
        from ._kernels.fused.driver import online_steps
    else:
        online_steps = reference.online_steps
    history = []
    step = 0
    while step < n_iter:
        stop = min(step + model.callback_every, n_iter)
        error = online_steps(P, order[step:stop], eps_t[step:stop], rho_t[step:stop], centers, W,
                             lam, v_res, floor, model.ranking, rank_floor=model.rank_floor)
        step = stop
        history.append((step, error))
        publish(state, step, history)
        if callback is not None and callback(step, model) is True:
            break
    return history


def normalised(P: np.ndarray) -> tuple[np.ndarray, float]:
    """``P`` divided by the power of two ``unit`` at or above its largest magnitude.

    Training runs on data of magnitude below 1 whatever the unit of length, and the fitted
    state is scaled back by ``unit`` (``unit^2`` for variances); both are exact in binary
    floating point, so a model of ``2^k P`` is exactly ``2^k`` times the model of ``P``.

    Raises
    ------
    ValueError
        If a coordinate exceeds :data:`~ngpca.limits.MAX_COORDINATE` (its square, a
        variance, would not be representable).
    """
    largest = check_magnitude(P, "P")
    unit = float(np.ldexp(1.0, np.frexp(largest)[1])) if largest > 0 else 1.0
    return P / unit, unit


def check_units(centers_, components_, eigenvalues_, sigma2_) -> None:
    """Refuse a degenerate set of units (eq. 3, 5, 8 need them well formed).

    Raises
    ------
    ValueError
        If ``W_j`` is not orthonormal within :data:`~ngpca.limits.ORTHONORMAL_TOL`, a
        variance is not positive, a variance or centre lies outside the representable
        range, or a ``sigma^2`` is below :data:`~ngpca.limits.MIN_VARIANCE_RATIO` times the
        largest variance (recall would divide by almost nothing).
    """
    if np.any(eigenvalues_ <= 0) or np.any(sigma2_ <= 0):
        raise ValueError("eigenvalues_ and sigma2_ must be positive")
    if np.max(np.abs(centers_)) > MAX_COORDINATE:
        raise ValueError(f"centers_ exceed the magnitude limit {MAX_COORDINATE:g}")
    largest = max(float(eigenvalues_.max()), float(sigma2_.max()))
    if largest > MAX_VARIANCE or float(sigma2_.min()) < MIN_VARIANCE:
        raise ValueError(f"the unit variances span {float(sigma2_.min()):.3g} .. {largest:.3g}; "
                         f"they must lie within {MIN_VARIANCE:g} .. {MAX_VARIANCE:g}")
    ratio = float(sigma2_.min()) / largest
    if ratio < MIN_VARIANCE_RATIO:
        raise ValueError(f"a unit's sigma2_ is {ratio:.3g} of the largest variance; at least "
                         f"{MIN_VARIANCE_RATIO:g} is needed for a finite recall (eq. 8)")
    q = components_.shape[2]
    if float(np.max(np.abs(components_))) > 1.0 + ORTHONORMAL_TOL:  # before W^T W overflows
        raise ValueError("components_ are not orthonormal (an entry exceeds 1 in magnitude; "
                         "eq. 5 needs orthonormal principal directions)")
    gram = np.einsum("mdi,mdj->mij", components_, components_)
    deviation = float(np.max(np.abs(gram - np.eye(q))))
    if not deviation <= ORTHONORMAL_TOL:
        raise ValueError(f"components_ are not orthonormal (W^T W deviates from I by "
                         f"{deviation:.3g}; eq. 5 needs orthonormal principal directions)")


def _float_array(value, name: str) -> np.ndarray:
    """``value`` as a float64 array; a ``ValueError`` naming ``name`` if it is not numeric."""
    try:
        return np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a numeric array: {exc}") from None


def _param_names(cls) -> list[str]:
    """The constructor's parameter names, from its signature."""
    return [p for p in inspect.signature(cls.__init__).parameters if p != "self"]


def _jsonable(value):
    """A parameter value as JSON keeps it (tuples become lists)."""
    return list(value) if isinstance(value, tuple) else value
