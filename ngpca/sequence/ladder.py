"""The training policy: fit, verify, and on failure retry with other settings.

:func:`fit_verified` is the training the CLI and the studio run: it fits
(:func:`~ngpca.sequence.fitting.fit_prepared`), verifies
(:func:`~ngpca.sequence.verify.verify_prepared`), and on failure climbs :data:`LADDER`
before it gives up and marks the model unverified.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace

from .fitting import SequenceSettings, capacity, fit_prepared, timed_paths
from .overlap import shared_stretches
from .sequence_model import SequenceModel
from .verify import VerificationReport, verify_prepared


def _more_units(settings: SequenceSettings, params: dict, auto: dict):
    units = min(2 * int(params.get("n_units", auto["n_units"])), auto["most_units"])
    steps = 2 * int(params.get("n_iter", auto["n_iter"]))
    return settings, {**params, "n_units": units, "n_iter": steps}


def _floor(sigma_floor: float) -> Callable:
    """A rung that sets the sigma floor (spacings), replacing any explicit ``min_variance``."""
    def rung(settings: SequenceSettings, params: dict, auto: dict):
        return (replace(settings, sigma_floor=max(settings.sigma_floor, sigma_floor)),
                {k: v for k, v in params.items() if k != "min_variance"})
    return rung


#: What :func:`fit_verified` tries, in order, until the model verifies, each rung on top of the
#: one before: the settings as given, sigma floors of 0.675, 0.75 and 0.825 spacings (a wider
#: floor makes each unit's completion pull harder towards its path), twice the units and
#: steps (a long or complicated path), windows two points longer (a longer memory for
#: crossings), a floor of 0.9 spacings (a trefoil at 4 mm of noise took another branch at
#: 0.9). A floor never goes down from the settings as given, and a rung that changes nothing
#: is skipped (from the default floor of 0.75 the first retry is 0.825). The floors come
#: before more units or longer windows, which change what the model learns of the path
#: itself: at 4 mm of noise twice the units merged an out-and-back's two legs 6 mm apart.
LADDER: tuple[tuple[str, Callable], ...] = (
    ("the settings as given", lambda settings, params, auto: (settings, params)),
    ("a sigma floor of 0.675 spacings", _floor(0.675)),
    ("a sigma floor of 0.75 spacings", _floor(0.75)),
    ("a sigma floor of 0.825 spacings", _floor(0.825)),
    ("twice the units", _more_units),
    ("windows two points longer",
     lambda settings, params, auto: (replace(settings, window=settings.window + 2), params)),
    ("a sigma floor of 0.9 spacings", _floor(0.9)),
)


def fit_verified(demos: Sequence, settings: SequenceSettings | None = None,
                 callback=None, names: Sequence[str] = (), times: Sequence = (),
                 labels: Sequence[str] = (), on_retry=None,
                 **params) -> tuple[SequenceModel, VerificationReport]:
    """Train, verify, and climb :data:`LADDER` until the model verifies.

    Parameters are those of :func:`~ngpca.sequence.fitting.fit_demonstrations` (``settings``
    None: :class:`SequenceSettings`'s defaults), and ``labels``: how the report names the
    demonstrations (default ``names``). Demonstrations that run together the same way
    (:func:`~ngpca.sequence.overlap.shared_stretches`) are named in the report. A training
    stopped by ``callback`` is verified as it is, without retries. ``on_retry(rung, why)``,
    if given, is called before each rung after the first with the rung's name and the last
    model's first problem, both plain text (what a progress display shows). When no rung
    verifies, the first rung's model (the settings the user chose) is returned, marked
    unverified.

    Returns
    -------
    model : SequenceModel
        Its metadata records ``verified`` and the report's summary as ``verification``;
        :attr:`SequenceModel.report` is ``report``.
    report : VerificationReport
    """
    settings = settings if settings is not None else SequenceSettings()
    paths, path_times, spacing = timed_paths(demos, settings.preprocessing, times)
    auto = {**capacity(paths, spacing, settings.window),
            "most_units": max(1, sum(len(Y) - settings.window + 1 for Y in paths) // 2)}
    shared = tuple(stretch.describe(labels or names) for stretch in
                   shared_stretches(paths, spacing, settings.window))
    first = None
    rung_settings, rung_params = settings, dict(params)
    climbed: list[str] = []
    why = ""
    for name, rung in LADDER:
        climbed_to = rung(rung_settings, rung_params, auto)
        if climbed and climbed_to == (rung_settings, rung_params):
            continue  # the settings already hold this rung (a floor as high or higher)
        stopped = []

        def watch(step, model, _stopped=stopped):
            stop = bool(callback(step, model)) if callback is not None else False
            if stop:
                _stopped.append(step)
            return stop

        if climbed and on_retry is not None:
            on_retry(name, why)
        rung_settings, rung_params = climbed_to
        model = fit_prepared(paths, path_times, spacing, rung_settings, watch, names,
                             **rung_params)
        report = verify_prepared(model, paths, path_times, spacing)
        climbed.append(name)
        report = replace(report, attempt=", ".join(climbed[1:]), shared=shared)
        if first is None:
            first = (model, report)
        if stopped or report.passed:
            break
        why = f"the model did not verify: {report.problems[0]}"
    else:
        model, report = first
    return model.with_verification(report), report
