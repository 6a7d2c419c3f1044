"""Reproducing a learned sequence forward or reversed from the same model (paper section 5).

A window longer than a pair gives the state some memory, which tells the branches of a
self-crossing path apart (section 3's longer-term prediction).

The reproduction can be led to another place, the paper's reference ``P_d`` of eq. 13
(``x_i = f(theta_i, P_d)``): with an ``offset`` (a translation of the operating space) the
model recalls in its own frame, and the plant moves in the shifted one. Points going in
(the start, the measured positions) have the offset taken off; points coming out (the
targets) have it added.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .._validation import as_points, finite_float, non_negative_float, positive_int
from ..limits import MAX_STEPS
from ..model import NGPCA
from .metadata import SequenceMetadata
from .patterns import SAMPLE_PERIOD, point_dim, step_constraint
from .quantiles import chi2_quantile
from .sequence_model import SequenceModel, as_sequence_model
from .skill import CAPTURE, REST, SKILL_SUPPORT
from .skill import MIN_STEP as SKILL_MIN_STEP

Plant = Callable[[np.ndarray, float, np.random.Generator], np.ndarray]

#: A paced step (:meth:`Reproducer.duration`) is timed as if it were at least ``MIN_STEP``
#: and at most ``MAX_STEP`` spacings long. A reproduction at rest (at an open path's end)
#: still takes time per step; a step far longer than any demonstrated one (from a distant
#: start, where no speed was shown) takes at most two demonstrated steps' time, so the
#: approach keeps about the pace of steps it had with one duration per unit.
MIN_STEP, MAX_STEP = 0.25, 2.0
#: The default ``support`` of :class:`Reproducer`: a step from a point beyond the winner's
#: 99.9 % contour completes the point pulled in to that contour.
SUPPORT = 0.999
#: ``motion=ANY_MOTION``: recall over all the model's units, whichever motion they belong to
#: (the paper's Fig. 6 as published).
ANY_MOTION = "any"


def identity_plant(target: np.ndarray, noise: float = 0.0, rng=None) -> np.ndarray:
    """A plant that goes exactly where it is told; feedback noise as eq. 18 on the position.

    ``x = x_hat (1 + e (rand - 0.5))`` per coordinate, with ``rand ~ U[0, 1)``.
    """
    if noise == 0.0:
        return np.array(target, dtype=float)
    rng = rng if rng is not None else np.random.default_rng()
    return target * (1.0 + noise * (rng.random(target.shape) - 0.5))


class Reproducer:
    """Step-by-step reproduction with a sequence model: predict, then observe (or
    :meth:`run` many steps with the identity plant in one compiled loop).

    With windows longer than a pair, the state holds the last ``k - 1`` points. That
    memory tells the branches of a self-crossing path apart, but far from the path (a start
    at a large DDR) the remembered points describe a motion the model never saw. Each step
    therefore tests the memory: the potential with the memory known (eq. 8 at the winner)
    minus the potential from the current point alone is, for a memory that belongs to the
    learned motion, about chi-square distributed with ``(k - 2) D`` degrees of freedom. The
    memory is used when that excess is below ``memory_threshold``; otherwise the step
    completes the whole window from the current point alone (the same model, another
    ``M``, eq. 9).

    A unit's completion (eq. 10) is a linear regression learned inside the unit; far outside
    it (a start at a large DDR) the regression extrapolates, and the winner is the unit
    whose principal axis the far point lies nearest, which carries most of the distance
    into the next step: the paper's steps grow with the distance (Table 2), and on 4 mm
    circles 10 cm across from DDR 1000 a seed took anywhere from 13 to 63 steps. With
    ``support``, a point whose squared Mahalanobis distance to the winner (over the known
    coordinates, eq. 8 less the unit's log term) exceeds the chi-square quantile
    ``support`` is completed as if it lay on that contour, pulled straight towards the
    unit's centre (:func:`ngpca._kernels.recall.pull_in`): the model predicts no farther than
    its data reach, and a far start comes to the path in a step or two. Inside the
    contour, where every on-path step lies, the completion is eq. 15's.

    Parameters
    ----------
    model : SequenceModel or NGPCA
        Trained on windows of consecutive points (:func:`~ngpca.sequence.fit_sequence`); a
        plain estimator is one of the paper's pairs (:func:`~ngpca.sequence.pairs`).
    x0 : array-like, shape (D,)
        Start point; the memory starts filled with it.
    reverse : bool
        Reproduce the sequence backwards (eq. 21).
    memory_threshold : float or None
        Largest accepted potential excess of the memory; ``None`` picks the 99.9 % quantile of
        chi-square with ``(k - 2) D`` degrees of freedom; ``inf`` always trusts the memory.
    offset : array-like, shape (D,), optional
        ``P_d`` of eq. 13: where the plant's frame lies in the model's (zero by default).
        ``x0``, :meth:`observe` and :meth:`predict` are in the plant's frame.
    support : float or None
        Probability in (0, 1) of the chi-square contour beyond which a point is pulled in
        (with as many degrees of freedom as known coordinates); ``None`` for the paper's
        completion everywhere. A skill's step uses the skill's own support
        (:data:`~ngpca.sequence.skill.SKILL_SUPPORT`) unless this is ``None``.
    motion : int, str or None
        Which units the recall considers. Every unit of a model trained by
        :func:`~ngpca.sequence.fit_motions` (or :func:`~ngpca.sequence.fit_demonstrations`)
        belongs to one motion (:attr:`SequenceModel.motions`); a reproduction plays one:

        * ``None`` (default): the motion whose units best explain the start (the lowest
          potential, eq. 8, of the start as the current point: :meth:`start_potentials`),
          chosen at every :meth:`reset` and kept for the run (``motion``);
        * a motion's place (0 for the first) or name: that motion;
        * ``"any"`` (:data:`ANY_MOTION`): the paper's recall over all units (Fig. 6 as
          published), where a start near two motions may change between them.

        A skill is played with its own step (:meth:`~ngpca.sequence.skill.Skill.step`: from
        any start inside or near its tube it flows to the goal; far starts come back). A
        model that does not record which units each motion owns (files written before) is
        played over all units whatever ``motion`` says.

    Attributes
    ----------
    motion : int or None
        The place of the motion being played (None: all units).
    skill : Skill or None
        The skill being played, if the motion is one.
    """

    def __init__(self, model: SequenceModel | NGPCA, x0, reverse: bool = False,
                 memory_threshold: float | None = None, offset=None,
                 support: float | None = SUPPORT, motion: int | str | None = None):
        self.model = as_sequence_model(model)
        self.point = self.model.point_dim
        self.offset = as_offset(offset, self.point)
        meta = self.model.metadata
        self.window = meta.window
        self.reverse = bool(reverse)
        self.support = None if support is None else _probability(support, "support")
        self._memory_threshold = memory_threshold
        estimator = self.model.estimator
        self._all_timing = _timing(meta, len(estimator.centers_), self.reverse)
        self._spacing = meta.spacing or 0.0
        self._choice = motion_choice(self.model, motion)
        self._lanes: dict = {}
        from .._kernels import recall, rollout  # compiled on first use: ngpca imports light

        self._complete_gated = rollout.complete_gated
        self._rollout_steps = rollout.rollout_steps
        self._pull_in = recall.pull_in
        self.reset(x0)

    # -- which units a reproduction recalls over ---------------------------------------------
    def _lane(self, choice: int | str) -> dict:
        """The recall of one motion's units (``choice`` its place) or of all units ("any"),
        built once per reproducer."""
        if choice in self._lanes:
            return self._lanes[choice]
        if choice != ANY_MOTION and self.model.motions[choice].skill is not None:
            record = self.model.motions[choice]
            skill = record.skill
            lane = {"skill": skill, "first": -1 if record.units is None else record.units[0],
                    "paces": skill.paces, "min_step": MIN_STEP * skill.spacing,
                    "max_step": MAX_STEP * skill.spacing}
            self._lanes[choice] = lane
            return lane
        if choice == ANY_MOTION:
            estimator, rows, first = self.model.estimator, slice(None), 0
        else:
            units = self.model.motions[choice].units
            estimator, rows, first = self.model.motion_estimator(choice), slice(*units), units[0]
        d, D = estimator.n_features_in_, self.point
        _, M = step_constraint(d, D, self.reverse)
        lane = {"skill": None, "first": first, "recall": estimator.recall(M),
                "recall_current": None, "memory_threshold": self._memory_threshold,
                "limit": np.inf, "limit_current": np.inf,
                "durations": None if self._all_timing[0] is None else self._all_timing[0][rows],
                "paces": None if self._all_timing[1] is None else self._all_timing[1][rows],
                "min_step": MIN_STEP * self._spacing, "max_step": MAX_STEP * self._spacing}
        if self.window > 2:
            current = slice(D, 2 * D) if self.reverse else slice(d - 2 * D, d - D)
            lane["recall_current"] = estimator.recall(np.eye(d)[:, np.r_[0:current.start,
                                                                         current.stop:d]])
            if lane["memory_threshold"] is None:
                lane["memory_threshold"] = chi2_quantile((self.window - 2) * D)
        if self.support is not None:
            lane["limit"] = chi2_quantile(d - M.shape[1], self.support)
            lane["limit_current"] = chi2_quantile(D, self.support)
        self._lanes[choice] = lane
        return lane

    def _use(self, choice: int | str) -> None:
        """Recall over the units of ``choice`` from now on (``motion``)."""
        lane = self._lane(choice)
        self.motion = None if choice == ANY_MOTION else int(choice)
        self.skill = lane["skill"]
        self._first_unit = lane["first"]
        self._paces = lane["paces"]
        self.min_step, self.max_step = lane["min_step"], lane["max_step"]
        if self.skill is not None:
            return
        self._recall = lane["recall"]
        self._recall_current = lane["recall_current"]
        self.memory_threshold = lane["memory_threshold"]
        self.limit, self.limit_current = lane["limit"], lane["limit_current"]
        self._durations = lane["durations"]
        d, D = self.model.estimator.n_features_in_, self.point
        self._p = np.zeros(d)
        self._known_slice = slice(D, d) if self.reverse else slice(0, d - D)
        self._free_slice = slice(0, D) if self.reverse else slice(d - D, d)
        if self.window > 2:
            self._current_slice = slice(D, 2 * D) if self.reverse else slice(d - 2 * D, d - D)

    def start_potentials(self, x0) -> np.ndarray:
        """How well each motion's units explain a start ``x0`` (D, the plant's frame): the
        lowest potential (eq. 8) over its units of the start as the current point alone,
        one per motion (the same known coordinates for a path and a skill)."""
        x = as_points(x0, self.point, "start point")[0][0] - self.offset
        return np.array([self._start_potential(k, x) for k in range(len(self.model.motions))])

    def _start_potential(self, k: int, x: np.ndarray) -> float:
        lane = self._lane(k)
        skill = lane["skill"]
        if skill is not None:  # in its frame, the part off a planar motion's plane aside
            recall, known, _ = skill._recall(self.reverse, False)
            p = np.zeros(skill.model.n_features_in_)
            p[known] = skill.inside(x[None])[0]
            off = x - skill.goal - p[known] @ skill.basis
            return float(recall.complete_one_with_energy(p)[2] + off @ off / skill.spacing ** 2)
        d, D = self.model.estimator.n_features_in_, self.point
        p = np.zeros(d)
        if self.window > 2:
            current = slice(D, 2 * D) if self.reverse else slice(d - 2 * D, d - D)
            recall = lane["recall_current"]
        else:
            current = slice(D, d) if self.reverse else slice(0, D)
            recall = lane["recall"]
        p[current] = x
        return float(recall.complete_one_with_energy(p)[2])

    def reset(self, x0) -> None:
        """Start again from ``x0`` (D,), forgetting the memory; with ``motion=None`` the
        motion whose units best explain ``x0`` (:meth:`start_potentials`) is chosen again
        and kept for the run."""
        x0 = as_points(x0, self.point, "start point")[0][0] - self.offset
        choice = self._choice
        if choice is None:
            choice = (int(np.argmin([self._start_potential(k, x0)
                                     for k in range(len(self.model.motions))]))
                      if self.model.owns_units else ANY_MOTION)
        self._use(choice)
        self.recent = deque([x0.copy()] * (self.window - 1), maxlen=self.window - 1)
        self._previous = None
        self._last_seconds = None
        self._guide = None if self.skill is None else \
            self.skill.plan(self.skill.inside(x0[None])[0], self.reverse, self.support)
        if self.skill is None:
            self._p[:] = 0.0
            self._p[self._known_slice] = np.tile(x0, self.window - 1)
        self._last_step = None  # (current point, prediction) of the last step, model frame

    def _skill_step(self) -> tuple[np.ndarray, int]:
        """A skill's step (:meth:`~ngpca.sequence.skill.Skill.step`, in its motion's frame)
        from the current point, the point before it its memory, as
        :meth:`~ngpca.sequence.skill.Skill.reproduce` takes it: a forward run from among the
        skill's starts by its plan (:meth:`~ngpca.sequence.skill.Skill.guide`), a part off a
        planar motion's plane comes in by ``CAPTURE`` a step, and a forward run at the goal
        rests there. With ``support=None`` the paper's completion (no plan)."""
        skill, current = self.skill, self.recent[-1]
        inner = skill.inside(current[None])[0]
        off = current - skill.goal - inner @ skill.basis
        if not self.reverse and np.linalg.norm(inner) <= REST * skill.spacing:
            following, self._last_seconds = inner, SKILL_MIN_STEP * skill.spacing * \
                float(skill.paces.min())
            winner = -1
        elif self._guide is not None:
            following, self._last_seconds = self._guide.step(inner)
            winner = skill.winner(inner)
        else:
            before = None if self._previous is None else skill.inside(self._previous[None])[0]
            following, self._last_seconds = skill.step(
                inner, self.reverse, support=None if self.support is None else SKILL_SUPPORT,
                previous=before)
            winner = getattr(skill, "last_winner", -1)
        target = skill.goal + following @ skill.basis + (1.0 - CAPTURE) * off
        self._last_seconds = float(skill.paced(self._last_seconds,
                                               np.linalg.norm(target - current)))
        self._last_step = (current, target)
        first = self._first_unit
        return target + self.offset, (winner + first if first >= 0 and winner >= 0 else -1)

    def predict(self) -> tuple[np.ndarray, int]:
        """The next point (D,) of the sequence, in the plant's frame, and the winning unit
        (eq. 15).

        One compiled pass over the units computes both completions of the memory test
        (:func:`ngpca._kernels.rollout.complete_gated`); the result is :meth:`predict_reference`'s.
        """
        if self.skill is not None:
            return self._skill_step()
        if self.window > 2:
            z, winner = self._complete_gated(
                self._p, self._recall.packed, self.point, self._recall_current.packed,
                self._p.shape[0] - self.point, self._current_slice.start,
                self._current_slice.stop, self.memory_threshold, self.limit,
                self.limit_current)
            if winner < 0:
                raise ValueError("the observed positions must be finite")
        else:
            z, winner, energy = self._recall.complete_one_with_energy(self._p)
            self._pull_in(z, self._recall.packed, len(z), self.point, winner, energy,
                          self.limit)
        self._last_step = (self.recent[-1], z[self._free_slice])
        return z[self._free_slice] + self.offset, winner + self._first_unit

    def run(self, n_steps: int, factors: np.ndarray | None = None):
        """``n_steps`` of :meth:`predict`, the identity plant and :meth:`observe`, in one
        compiled loop (:func:`ngpca._kernels.rollout.rollout_steps`); the result is theirs.

        Parameters
        ----------
        n_steps : int
        factors : ndarray, shape (n_steps, D), optional
            The plant's eq. 18 noise per step: the measured position is the target times
            this (:func:`identity_plant`'s ``1 + e (rand - 0.5)``); exactly the target
            without.

        Returns
        -------
        targets : ndarray, shape (n_steps, D)
        positions : ndarray, shape (n_steps, D)
            The measured positions, each observed in turn.
        winners : ndarray of int, shape (n_steps,)
        """
        n_steps = positive_int(n_steps, "n_steps", minimum=0, maximum=MAX_STEPS)
        D = self.point
        factors = np.empty((0, D)) if factors is None else np.ascontiguousarray(factors,
                                                                                dtype=float)
        if factors.shape not in ((0, D), (n_steps, D)):
            raise ValueError(f"factors must have shape ({n_steps}, {D}); got {factors.shape}")
        targets = np.empty((n_steps, D))
        positions = np.empty((n_steps, D))
        winners = np.empty(n_steps, dtype=int)
        if self.skill is not None:
            return self._run_skill(targets, positions, winners, factors)
        if self.window > 2:
            current = (self._recall_current.packed, self._p.shape[0] - D,
                       self._current_slice.start, self._current_slice.stop,
                       float(self.memory_threshold), self.limit, self.limit_current)
        else:
            current = (np.empty(0), 0, 0, 0, 0.0, self.limit, np.inf)
        before = self.recent[-1]
        done = self._rollout_steps(
            self._p, self._recall.packed, D, *current, self._known_slice.start,
            self._known_slice.stop, self._free_slice.start, self.reverse, self.offset, factors,
            positions, targets, winners)
        for x in positions[max(0, done - (self.window - 1)) : done]:
            self.recent.append(x - self.offset)
        if done:  # what duration() times: the last step, from the point before it
            self._last_step = (positions[done - 2] - self.offset if done > 1 else before,
                               targets[done - 1] - self.offset)
        if done < n_steps:
            raise ValueError("the observed positions must be finite" if self.window > 2
                             else "p must be finite; it holds NaN or inf")
        winners += self._first_unit
        return targets, positions, winners

    def _run_skill(self, targets, positions, winners, factors):
        """:meth:`run` for a skill: its steps one after the other, each step's seconds kept
        (:attr:`run_seconds`)."""
        self.run_seconds = np.empty(len(targets))
        for i in range(len(targets)):
            targets[i], winners[i] = self._skill_step()
            self.run_seconds[i] = self._last_seconds
            positions[i] = targets[i] * factors[i] if len(factors) else targets[i]
            if not np.isfinite(positions[i]).all():
                raise ValueError("the observed positions must be finite")
            self.observe(positions[i])
        return targets, positions, winners

    def predict_reference(self) -> tuple[np.ndarray, int]:
        """:meth:`predict` with two separate recalls, the memory test and the pull to the
        support in Python (the reference the compiled step is tested against)."""
        if self.skill is not None:
            return self._skill_step()
        memory = list(self.recent)
        if self.reverse:
            memory.reverse()  # newest first: they come later in the demonstrated order
        p = np.zeros_like(self._p)
        p[self._known_slice] = np.concatenate(memory)
        recall, limit = self._recall, self.limit
        z, winner, energy = recall.complete_one_with_energy(p)
        if self.window > 2:
            p_current = np.zeros_like(p)
            p_current[self._current_slice] = p[self._current_slice]
            z_current, winner_current, energy_current = (
                self._recall_current.complete_one_with_energy(p_current))
            if not energy - energy_current <= self.memory_threshold:
                z, winner, energy = z_current, winner_current, energy_current
                recall, limit = self._recall_current, self.limit_current
        excess = energy - recall.log_terms[winner]
        if excess > limit:
            center = recall.centers[winner]
            z = center + np.sqrt(limit / excess) * (z - center)
        self._last_step = (self.recent[-1], z[self._free_slice])
        return z[self._free_slice] + self.offset, winner + self._first_unit

    @property
    def paces(self) -> np.ndarray | None:
        """Each unit's demonstrated seconds per metre in this direction (``step_paces`` or
        ``reverse_step_paces``), None for a model saved without paces."""
        return None if self._paces is None else self._paces.copy()

    def duration(self, winner: int) -> float:
        """Seconds the step last predicted (by :meth:`predict`, with unit ``winner``) takes,
        as demonstrated there: its length (from the current point to the prediction, within
        ``MIN_STEP`` .. ``MAX_STEP`` spacings) times the unit's pace (seconds per metre,
        :func:`~ngpca.sequence.fitting.step_timing`). A model without paces times every step
        by its winner alone (``step_durations``), one without timing at ``SAMPLE_PERIOD``.
        A skill's step is timed by the skill (:meth:`~ngpca.sequence.skill.Skill.step`).
        """
        if self.skill is not None:
            if self._last_seconds is None:
                raise ValueError("duration() times the step predict() made: predict first")
            return float(self._last_seconds)
        if self._paces is None:
            return float(self.seconds(np.array([winner]), np.zeros(1))[0])
        if self._last_step is None:
            raise ValueError("duration() times the step predict() made: predict first")
        current, target = self._last_step
        return float(self.seconds(np.array([winner]),
                                  np.sqrt(((target - current) ** 2).sum(keepdims=True)))[0])

    def seconds(self, winners: np.ndarray, lengths: np.ndarray) -> np.ndarray:
        """Seconds of steps with these winners and lengths (metres): :meth:`duration` for
        many steps (the lengths are ignored by a model without paces). ``winners`` are units
        of the whole model (a skill's own units where it keeps them)."""
        winners = np.asarray(winners) - max(self._first_unit, 0)
        if self._paces is not None:
            return self._paces[winners] * np.minimum(np.maximum(lengths, self.min_step),
                                                     self.max_step)
        if self._durations is not None:
            return self._durations[winners]
        return np.full(len(winners), SAMPLE_PERIOD)

    def observe(self, x) -> None:
        """Feed back the measured position (D,), in the plant's frame, reached after the last
        prediction."""
        x = np.asarray(x, dtype=float).reshape(self.point) - self.offset
        self._previous = self.recent[-1]
        self.recent.append(x)
        if self.skill is not None:
            return
        D, known = self.point, self._known_slice
        if self.reverse:  # newest first: shift the memory towards the end
            self._p[known.start + D : known.stop] = self._p[known.start : known.stop - D]
            self._p[known.start : known.start + D] = x
        else:
            self._p[known.start : known.stop - D] = self._p[known.start + D : known.stop]
            self._p[known.stop - D : known.stop] = x


def motion_choice(model: SequenceModel, motion: int | str | None) -> int | str | None:
    """What a reproduction recalls over: None (the motion that best explains each start),
    :data:`ANY_MOTION` (all units), or a motion's place in ``model.motions``. A motion
    given by place or name of a model whose units do not all belong to its motions (a file
    written before motions owned units, units replaced) is played over all units.

    Raises
    ------
    ValueError
        If ``motion`` names no motion of the model.
    """
    if motion is None or motion == ANY_MOTION:
        return motion
    index = model.motion_index(motion)
    return index if model.owns_units else ANY_MOTION


def _probability(value, name: str) -> float:
    """``value`` as a float strictly between 0 and 1; ``ValueError`` naming ``name`` if not."""
    expected = "a probability strictly between 0 and 1, or None"
    if not 0.0 < finite_float(value, name, expected) < 1.0:
        raise ValueError(f"{name} must be {expected}; got {value!r}")
    return float(value)


def _timing(meta: SequenceMetadata, m: int, reverse: bool
            ) -> tuple[np.ndarray | None, np.ndarray | None]:
    """A reproduction's per-unit seconds per step and seconds per metre in one direction
    (None where the model records none); ``ValueError`` unless each has one positive number
    per unit."""
    chosen = []
    for kind in ("durations", "paces"):
        name = f"reverse_step_{kind}" if reverse and getattr(meta, f"reverse_step_{kind}") \
            else f"step_{kind}"
        values = np.asarray(getattr(meta, name), dtype=float)
        if len(values) and (values.shape != (m,)
                            or not np.all(np.isfinite(values) & (values > 0))):
            raise ValueError(f"the model's {name} must be one positive number per unit ({m}); "
                             f"got {len(values)} values")
        chosen.append(values if len(values) else None)
    if chosen[1] is not None and not meta.spacing:
        raise ValueError("the model's step_paces need its spacing, which it does not record")
    return chosen[0], chosen[1]


def as_offset(offset, point: int) -> np.ndarray:
    """``P_d`` (eq. 13) as ``point`` finite numbers (None: no offset); ``ValueError`` if not."""
    if offset is None:
        return np.zeros(point)
    value = np.asarray(offset, dtype=float).reshape(-1)
    if value.shape != (point,) or not np.isfinite(value).all():
        raise ValueError(f"offset P_d must be {point} finite numbers; got {offset!r}")
    return value


def next_point(model: SequenceModel | NGPCA, x, reverse: bool = False) -> np.ndarray:
    """The point following (or, reversed, preceding) ``x`` in the learned sequence.

    Parameters
    ----------
    model : SequenceModel or NGPCA
    x : array-like, shape (D,) or (k - 1, D)
        The current point, or the last ``k - 1`` points (oldest first) for a model trained on
        windows of ``k``.

    Returns
    -------
    ndarray, shape (D,)
    """
    x = np.asarray(x, dtype=float)
    history = x.reshape(-1, point_dim(model))
    reproducer = Reproducer(model, history[0], reverse)
    for point in history[1:]:
        reproducer.observe(point)
    return reproducer.predict()[0]


@dataclass
class Rollout:
    """A reproduced sequence.

    Attributes
    ----------
    positions : ndarray, shape (n_steps + 1, D)
        Measured positions, starting with ``x0``.
    targets : ndarray, shape (n_steps, D)
        What the model asked for at each step.
    winners : ndarray of int, shape (n_steps,)
        The winning unit of each step.
    times : ndarray, shape (n_steps + 1,)
        When each position is reached, seconds from the start: the sum of the steps'
        demonstrated durations (:meth:`Reproducer.duration`: each step's length, from the
        position before it to its target, times its winner's pace).
    """

    positions: np.ndarray
    targets: np.ndarray
    winners: np.ndarray
    times: np.ndarray


def rollout(model: SequenceModel | NGPCA, x0, n_steps: int, reverse: bool = False,
            plant: Plant | None = None, noise: float = 0.0, rng=None, offset=None,
            support: float | None = SUPPORT, motion: int | str | None = None) -> Rollout:
    """Reproduce the learned sequence in a closed loop (Fig. 2).

    At every step the model predicts the next point (eq. 15), the ``plant`` moves there and
    reports a measured position, which becomes the next input. With the identity plant the
    whole loop is compiled (:meth:`Reproducer.run`, its eq. 18 noise drawn up front: the
    same draws), with the same result as the step-by-step loop any other plant runs.

    Parameters
    ----------
    model : SequenceModel or NGPCA
    x0 : array-like, shape (D,)
    n_steps : int
    reverse : bool
    plant : callable, optional
        ``plant(target, noise, rng) -> measured position``; the identity by default
        (:func:`identity_plant`), the arm's closed loop in the app.
    noise : float
        Feedback noise amplitude ``e`` of eq. 18, in [0, 1].
    rng : numpy Generator or int, optional
    offset : array-like, shape (D,), optional
        ``P_d`` of eq. 13: reproduce the motion moved by this translation; ``x0``, the plant
        and the returned points are in the moved frame.
    support : float or None
        :class:`Reproducer`'s: a point beyond the winner's chi-square ``support`` contour is
        completed from that contour; ``None`` for the paper's completion everywhere.
    motion : int, str or None
        :class:`Reproducer`'s: the motion played (its place or name), None for the one whose
        units best explain ``x0`` (kept for the run), ``"any"`` for the paper's recall over
        all units.

    Returns
    -------
    Rollout
    """
    n_steps = positive_int(n_steps, "n_steps", minimum=0, maximum=MAX_STEPS)
    if non_negative_float(noise, "noise e") > 1.0:
        raise ValueError(f"noise e must lie in [0, 1] (eq. 18); got {noise!r}")
    if rng is not None and not isinstance(rng, np.random.Generator):
        positive_int(rng, "rng (a seed)", minimum=0)
    rng = np.random.default_rng(rng)
    reproducer = Reproducer(model, x0, reverse, offset=offset, support=support, motion=motion)
    D = reproducer.point
    positions = np.empty((n_steps + 1, D))
    positions[0] = reproducer.recent[-1] + reproducer.offset
    if plant is None or plant is identity_plant:  # one compiled loop, the same draws
        factors = (1.0 + noise * (rng.random((n_steps, D)) - 0.5)) if noise != 0.0 else None
        targets, positions[1:], winners = reproducer.run(n_steps, factors)
        durations = reproducer.run_seconds if reproducer.skill is not None else None
    else:
        targets = np.empty((n_steps, D))
        winners = np.empty(n_steps, dtype=int)
        durations = np.empty(n_steps) if reproducer.skill is not None else None
        for i in range(n_steps):
            targets[i], winners[i] = reproducer.predict()
            if durations is not None:
                durations[i] = reproducer.duration(winners[i])
            positions[i + 1] = plant(targets[i], noise, rng)
            reproducer.observe(positions[i + 1])
    if durations is None:
        lengths = np.sqrt(((targets - positions[:-1]) ** 2).sum(axis=1))
        durations = reproducer.seconds(winners, lengths)  # Reproducer.duration of each step
    return Rollout(positions, targets, winners, np.r_[0.0, np.cumsum(durations)])
