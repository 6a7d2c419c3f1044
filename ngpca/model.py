"""The NGPCA estimator: Neural Gas with local PCA (paper section 2) in scikit-learn style."""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable
from typing import Any

import numpy as np

from . import online
from ._validation import as_patterns, as_points, choice, decay_pair, positive_int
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
    metadata_ : dict
        Free JSON-serialisable information saved with the model (e.g. how sequence
        patterns were built).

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
        self.min_variance = min_variance
        self.solver = solver
        self.backend = backend
        self.callback_every = callback_every
        self.seed = seed
        self.metadata_: dict = {}

    # -- parameters ---------------------------------------------------------------------
    def get_params(self) -> dict:
        """The constructor's parameters as a dict (JSON-serialisable)."""
        return {
            "n_units": self.n_units,
            "n_components": self.n_components,
            "n_iter": self.n_iter,
            "n_epochs": self.n_epochs,
            "eps": list(self.eps),
            "rho": list(self.rho),
            "ranking": self.ranking,
            "min_variance": self.min_variance,
            "solver": self.solver,
            "backend": self.backend,
            "callback_every": self.callback_every,
            "seed": self.seed,
        }

    def _check_params(self, d: int) -> None:
        positive_int(self.n_units, "n_units")
        positive_int(self.n_components, "n_components")
        positive_int(self.n_iter, "n_iter")
        positive_int(self.n_epochs, "n_epochs")
        positive_int(self.callback_every, "callback_every")
        if self.n_components >= d:
            raise ValueError(
                f"n_components must be smaller than the pattern dimension d={d}; "
                f"got {self.n_components}"
            )
        decay_pair(self.eps, "eps")
        decay_pair(self.rho, "rho")
        if not all(0 < e <= 1 for e in self.eps):
            raise ValueError(f"eps values must lie in (0, 1]; got {self.eps!r}")
        choice(self.ranking, "ranking", online.RANKINGS)
        choice(self.solver, "solver", SOLVERS)
        choice(self.backend, "backend", BACKENDS)
        if self.min_variance is not None and not (
            np.isfinite(self.min_variance) and self.min_variance > 0
        ):
            raise ValueError(f"min_variance must be a positive number or None; got "
                             f"{self.min_variance!r}")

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
        scale = float(P.var(axis=0).mean())
        if scale <= 0:
            raise ValueError("P has zero variance: all patterns are identical")
        floor = self.min_variance if self.min_variance is not None else 1e-9 * scale
        self.variance_floor_ = float(floor)
        self.n_features_in_ = d
        state = online.initial_units(P, self.n_units, self.n_components, rng)
        if self.solver == "batch":
            from .batch import fit_batch

            runner = fit_batch
        else:
            runner = _fit_online
        runner(self, P, state, rng, callback)
        return self

    def _publish(self, state, step: int, history: list) -> None:
        """Copy the training state and the ``(step, error)`` history into the attributes."""
        centers, W, lam, v_res = state
        d, q = W.shape[1], W.shape[2]
        self.centers_ = centers.copy()
        self.components_ = W.copy()
        self.eigenvalues_ = lam.copy()
        self.sigma2_ = np.maximum(v_res / (d - q), self.variance_floor_)
        self.n_iter_ = step
        self.history_ = np.array(history, dtype=float).reshape(-1, 2)
        self._recall_cache = OrderedDict()
        self._mask_cache = OrderedDict()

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
        M = np.asarray(M, dtype=float)
        key = (M.shape, M.tobytes())
        cache = self.__dict__.setdefault("_recall_cache", OrderedDict())
        solver = cache.get(key)
        if solver is None:
            solver = ConstrainedRecall(*self.recall_parameters(), M)
        _remember(cache, key, solver)
        return solver

    def _masked_recall(self, known, x: np.ndarray):
        """The recall for a boolean mask and the mask as 1.0 (known) / 0.0, cached by the
        mask's bytes."""
        known = np.asarray(known)
        key = (known.dtype.str, known.shape, known.tobytes())
        cache = self.__dict__.setdefault("_mask_cache", OrderedDict())
        entry = cache.get(key)
        if entry is None:
            M, _ = mask_constraint(known, x[:1])
            entry = (self.recall(M), known.astype(float))
        _remember(cache, key, entry)
        return entry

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
        single = np.asarray(p, dtype=np.float64)
        if single.shape == (self.n_features_in_,):  # one pattern: the compiled call checks it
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
        single = np.asarray(x, dtype=np.float64)
        if single.shape == (self.n_features_in_,):  # non-finite x stays so times 0 or 1
            solver, keep = self._masked_recall(known, single[None])
            return solver.complete_one(single * keep, "x")  # eq. 16, 21: unknown entries 0
        x, _ = as_points(x, self.n_features_in_, "x")
        solver, keep = self._masked_recall(known, x)
        return solver.complete(x * keep)

    # -- files --------------------------------------------------------------------------
    def save(self, path) -> None:
        """Write the model to an ``.npz`` file atomically (see :func:`ngpca.io.save_model`)."""
        from .io import save_model

        save_model(self, path)

    @classmethod
    def load(cls, path) -> NGPCA:
        """Read a model written by :meth:`save` (see :func:`ngpca.io.load_model`)."""
        from .io import load_model

        return load_model(path)


def _remember(cache: OrderedDict, key, value) -> None:
    """Put ``value`` at ``key`` as the most recently used; keep ``_RECALL_CACHE_SIZE``."""
    cache[key] = value
    cache.move_to_end(key)
    if len(cache) > _RECALL_CACHE_SIZE:
        cache.popitem(last=False)


def _fit_online(model: NGPCA, P, state, rng, callback):
    """The online training loop in chunks of ``callback_every`` steps."""
    centers, W, lam, v_res = state
    n_iter = model.n_iter
    order = rng.integers(0, len(P), size=n_iter)
    t = np.arange(n_iter)
    eps_t = online.Schedule(*model.eps, n_iter)(t)
    rho_t = online.Schedule(*model.rho, n_iter)(t)
    if model.backend == "numba":
        from ._online_kernel import online_steps
    else:
        online_steps = online.online_steps
    history = []
    step = 0
    while step < n_iter:
        stop = min(step + model.callback_every, n_iter)
        error = online_steps(P, order[step:stop], eps_t[step:stop], rho_t[step:stop], centers, W,
                             lam, v_res, model.variance_floor_, model.ranking)
        step = stop
        history.append((step, error))
        model._publish(state, step, history)
        if callback is not None and callback(step, model) is True:
            break
    return history
