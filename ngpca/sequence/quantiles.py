"""Chi-square quantiles: the limits of a reproduction's memory test and support."""

from __future__ import annotations

from functools import lru_cache


@lru_cache(maxsize=64)
def chi2_quantile(dof: int, probability: float = 0.999) -> float:
    """The ``probability`` quantile of chi-square with ``dof`` degrees of freedom: the
    default ``memory_threshold`` of :class:`~ngpca.sequence.Reproducer` (99.9 %) and the
    supports' limits (kept: scipy's quantile costs 0.1 ms)."""
    from scipy.stats import chi2

    return float(chi2.ppf(probability, dof))
