"""A skill: one motion shown several times, from different starts, to one goal.

All demonstrations train one NGPCA together, so its units' ellipsoids span the tube the
demonstrations fill (where they agree and how far they spread). The patterns are the
paper's pairs ``(x_i, x_{i+1})`` (eq. 12) of every demonstration (smoothed where the hand
was noisy) resampled at one common spacing of arc length, in the goal's frame: every step is
as long, so the completion has no fixed point where the hand was slow (on a grid of time
the steps vanish at LASA's starts, and the reproduction stood still there), and each unit
keeps the demonstrated pace (seconds per metre) of the pairs it wins, which times a
reproduction's steps.

The reproduction is the paper's recall (eq. 9-11, 15, forward with eq. 16-17, reversed with
eq. 21); beside it, each measured by ``benchmarks/lasa.py`` (tuned on Angle, CShape, GShape,
JShape, Khamesh, Leaf_2, LShape and PShape; the other 22 motions are the check):

* a blended completion (``BLEND``): the units' completions (eq. 10) weighted by their
  likelihoods ``exp(-E_j / 2)`` (eq. 8), GMR's soft recall, so the flow does not jump where
  the winner changes;
* the support (as :class:`~ngpca.sequence.reproduce.Reproducer`'s, ``SKILL_SUPPORT``): a
  point beyond the winner's chi-square contour is completed from that contour, so a far
  start (eq. 20) comes in at once instead of extrapolating a unit's regression;
* a speed limit near the motion (``SPEED_LIMIT``): a start beside the tube flows into it
  instead of jumping onto the nearest demonstration;
* kept pace and momentum (``KEEP_PACE``, ``MOMENTUM``): no step shorter than the spacing and
  none turning back on the last, unless that would leave the demonstrations (``TUBE``): a
  unit that averages two parts of the motion has a sink where the run stood still;
* rest at the goal: within ``capture`` of the goal a step goes ``CAPTURE`` of the way
  there, the forward run's terminal attractor (a DMP has one by construction; eq. 15
  alone drifts past the goal at the last demonstrated speed);
* a planar motion in 3-D is learned in its plane (:func:`motion_frame`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter1d
from scipy.spatial import cKDTree

from ..model import NGPCA
from ..preprocess import extent, smooth, smoothing_weights
from .fitting import checked_demonstrations
from .quantiles import chi2_quantile
from .similarity import dtw_distance

#: A skill's demonstrations are resampled so that the median one has this many steps.
STEPS_PER_DEMONSTRATION = 100
#: Units of a skill, per step of the median resampled demonstration (25 for 100 steps).
UNITS_PER_STEP = 0.25
#: Online training steps per unit.
ITERATIONS_PER_UNIT = 600
#: Floor on every unit's minor standard deviation, as a multiple of the mean step length.
SIGMA_FLOOR = 0.05
#: No reproduction step near the motion is longer than this times the longest demonstrated.
SPEED_LIMIT = 1.5
#: Within the capture radius a forward step goes this fraction of the way to the goal.
CAPTURE = 0.3
#: The demonstrations' ends lie within this share of the motion's extent of their mean, or
#: they have no common goal.
GOAL_SPREAD = 0.08
#: Noisy demonstrations are smoothed by the Gaussian width of least estimated error
#: (:func:`denoised`), tried at this many widths from half a sample to a tenth of the
#: demonstration.
WIDTHS = 24
#: A hand whose noise (:func:`hand_noise`) is below this share of the spacing is clean: its
#: second differences are its bends, and it is left as it is (LASA's own demonstrations:
#: 0.0012 at most; lifted to 3-D with 2 mm of noise: 2.7 at least).
CLEAN = 0.05
#: A demonstration's end is fitted to its last 2 % of samples, 4 % for a noisy hand
#: (:func:`demonstration_end`): on LASA lifted to 3-D with 2 mm of noise, the goals of 6
#: draws x 30 motions x 7 held-out folds lay 0.39 mm (median; 0.83 at most) from the true
#: one, against 0.64 (1.11 at most, beyond the 1 mm a run must reach) with 2 % of the
#: samples; on clean LASA 4 % would lie up to 0.63 mm off, 2 % 0.36.
END_SHARE, NOISY_END_SHARE = 0.02, 0.04
#: Blend the units' completions (eq. 10, 15) by their potentials' likelihoods
#: ``exp(-E_j / 2)`` (eq. 8) instead of taking the winner's alone (GMR's soft recall).
BLEND = True
#: Near the motion and outside the capture radius a step is at least one spacing long (the
#: training pairs all are): where eq. 15 proposes a shorter one (a unit averaging steps of
#: two parts of the motion, a fixed point of its regression), the step keeps its direction
#: and the demonstrated length. On Khamesh, 2 of 7 held-out starts stood still 18-27 mm
#: from the goal without this.
KEEP_PACE = True
#: Near the motion, a step that turns back on the previous one (more than 90 degrees)
#: continues the previous one instead: the demonstrations never turn back on themselves
#: at one spacing, and a reproduction that does sits in a sink of the completion.
MOMENTUM = True
#: The support of a skill's step (as :class:`~ngpca.sequence.reproduce.Reproducer`'s).
SKILL_SUPPORT = 0.9
#: Points per pattern: 2 is the paper's pairs (eq. 12); 3 gives the state the step before
#: (measured once, worse: on Khamesh 2 of 7 held-out starts lost their way at 3, before the
#: blend and the guards below).
WINDOW = 2
#: Kept pace and momentum may not take a step farther from the demonstrations than the
#: point is, or than this many spacings (they once carried runs out of the tube in a
#: straight line, and the support brought them back in one long jump).
TUBE = 3.0
#: Principal components per unit (d = 2 D).
COMPONENTS = 2
#: A motion in 3-D whose demonstrations spread along a direction by no more than this many
#: times the hand's noise is learned in the plane of the others (:func:`motion_frame`).
PLANAR = 3.0
#: A forward run from a start among the demonstrations' starts is guided (:class:`Guide`):
#: it follows a plan made of the skill's own runs from those starts (:meth:`Skill.guide`),
#: its offset from the plan's start fading in proportion to the way left, as a DMP's start
#: offset fades with its phase. The units split the tube across (a unit per few
#: demonstrations), so the step alone follows the nearest of them: a copy. Leave one out
#: over all 30 LASA motions (idle 2-core Xeon): median DTW 1.15 mm with the step alone, 0.96
#: with the plain blend of the runs, 1.00 with the blend regressed on the start (``LINEAR``;
#: ProMP 1.05); at or below the best peer on 11, 18 and 20 of 30.
GUIDE = True
#: A start is among the demonstrations' starts within this many times their spread (the
#: farthest from the mean of its branch's, ``BRANCH``) of its branch's blended start, plus
#: ``CAPTURE_STEPS`` spacings, or within the widest branch's spread, regressed at the edge of
#: its own (:meth:`Skill.guide`). A branch shown once has no spread of its own:
#: Multi_Models_1 in 3-D, the one other demonstration of a branch left out, had no plan for
#: its start 4 mm away, and the step alone stood still 17 mm from the goal; Multi_Models_3,
#: whose two other demonstrations of a branch start 0.3 mm apart, had none 3 mm away, and
#: strayed 13.8 mm (with the regression extrapolated instead: a step 2.7 times the fastest
#: demonstrated). (All the starts' spread instead let ring starts between the branches of
#: Multi_Models_1-3 be guided: 12 runs with a step over twice the demonstrated speed.)
GUIDE_REACH = 2.0
#: A noisy hand's starts scatter by its noise, so the reach grows by this many times the
#: size the noise gives an offset (``sqrt(D') noise``). LASA in 3-D with 2 mm of noise:
#: Multi_Models_1's sixth start lies 5.9 mm (denoised) from the seventh's, the one other of
#: its branch, beyond the 2.8 mm its spread and spacing reached, and the step alone strayed
#: 21.8 mm from it; with this, all 30 skills verify (29 before).
NOISE_REACH = 2.0
#: A plan's runs are the skill's own runs from the demonstrations' starts moved this share of
#: the way towards the demonstration from the same start, at equal shares of their arc
#: length (their times the own run's): a first-order step draws neighbouring starts together
#: across the tube, the demonstrations keep its width. Leave one out over the 30 LASA
#: motions (2-D, training seed 0): the own runs alone (0) median DTW 0.97 mm, at or below
#: the best peer on 19 of 30; the demonstrations alone (1) 0.90 mm, 20 of 30, but on other
#: motions (they won heee, JShape, WShape, Multi_Models_2 and 4, lost BendedLine, Leaf_2,
#: Sine, Spoon); half of each 0.90 mm, 22 of 30.
DEMONSTRATED = 0.5
#: A plan uses only the skill's runs that go the way the run from the nearest demonstrated
#: start goes: within this share of the motion's extent of that run (DTW). The nearest
#: start decides the branch where one skill holds several motions to one goal (LASA's
#: Multi_Models); the runs, the shape. Leave one out on all 30 LASA motions, the runs of one
#: branch lie within 0.12 of the extent of each other, those of another 0.19 and more.
#: Without it, a plan blended branches: Multi_Models_4's median DTW 1.47 -> 4.35 mm. Letting
#: the step alone from the new start decide instead sent Multi_Models_4's first
#: demonstration, left out, down another motion's branch (22 mm off), and Multi_Models_3's
#: stop 31 mm short.
BRANCH = 0.15
#: The plan is the runs' kernel-weighted linear regression on their starts (as ProMP's
#: conditioning regresses a trajectory on its start), ridged by ``RIDGE`` times the starts'
#: weighted variance; False: their kernel-weighted mean. Leave one out on LASA, a ridge of
#: 0.1, 0.5, 1 and 3 gave median DTW 1.01, 1.00, 1.01, 1.00 mm and 17, 17, 19, 20 motions at
#: or below the best peer (the constants were chosen on LASA itself: the 3-D variant, with
#: its noise and tilt, and the planted skills of the tests are the cases held out).
LINEAR = True
RIDGE = 3.0
#: A forward run lasts at most this many times the longest demonstration.
RUN_TIME = 2.0
#: Within this many capture radii of the goal, on the last ``FINAL_SHARE`` of the way (by
#: the nearest demonstrated point), a forward step never takes the run farther from the
#: goal: one that would is turned onto the goal (its length kept). The demonstrations come
#: in to their goal; a run on LASA lifted to 3-D with hand noise (Leaf_2, heee) circled it
#: at 4-14 mm, just outside the capture radius, and left. By distance alone, it cut short
#: DoubleBendedLine, whose way passes near its goal before its last bend (3-D: median DTW
#: 15 mm).
APPROACH = 3.0
FINAL_SHARE = 0.8
#: The capture radius: the demonstrations' ends' spread plus this many spacings.
CAPTURE_STEPS = 2.0
#: A forward run within this many spacings of the goal has come to rest there.
REST = 1e-6
#: The noise's share of a guided start's offset (:func:`beyond_noise`) settles by
#: ``CAPTURE`` of it each step, but by no more than this many spacings (2 mm of noise on a
#: LASA motion resampled every 0.3 mm settled 0.95 mm in its first step: 2.9 times the
#: fastest demonstrated speed).
SETTLE = 0.5
#: A skill is trained again with the next seed, up to this many fits in all, while some of
#: its own runs from the demonstrations' starts (:meth:`Skill.astray`) do not come home: a
#: sink of the step the training fell into. The fit with the fewest is kept. Leave one out
#: on LASA at training seed 3, none of WShape's six own runs came home in one fold (a sink
#: in its last valley), and the held-out run stopped 21 mm from the goal; over seeds 0-3, 1,
#: 2, 4 and 7 of 1260 own runs did not come home, and with the refits all 4 x 210 held-out
#: runs reach the goal.
FITS = 3
#: A step is timed as if it were at least MIN_STEP and at most MAX_STEP spacings long (as
#: :class:`~ngpca.sequence.reproduce.Reproducer` does).
MIN_STEP, MAX_STEP = 0.25, 2.0


@dataclass
class Skill:
    """A trained skill.

    Attributes
    ----------
    model : NGPCA
        Trained on pairs of goal-relative points in the motion's frame (eq. 12),
        d = 2 D' (D' = D, or D - 1 for a planar motion in 3-D: see ``basis``).
    goal : ndarray, shape (D,)
    spacing : float
        Arc length between consecutive points of the resampled demonstrations, metres.
    paces : ndarray, shape (m,)
        Each unit's demonstrated seconds per metre (:func:`unit_paces`).
    capture : float
        Radius around the goal where a forward run comes to rest, metres.
    extent : float
        The motion's largest dimension (eq. 20), metres.
    starts : ndarray, shape (K, D)
        The demonstrations' starts.
    paths : list of ndarray, shape (N_k, D)
        The resampled demonstrations (absolute frame).
    duration : float
        The longest demonstration's duration, seconds.
    basis : ndarray, shape (D', D)
        Orthonormal rows spanning the motion's frame (the identity unless the
        demonstrations lie in a plane: :func:`motion_frame`); the model sees
        ``(x - goal) @ basis.T``.
    noise : float
        The hand's noise per coordinate, metres (:func:`hand_noise`; 0 for a clean hand,
        :func:`is_clean`): how much of a start's offset from the plan :meth:`guide` takes
        for noise.
    """

    model: NGPCA
    goal: np.ndarray
    spacing: float
    paces: np.ndarray
    capture: float
    extent: float
    starts: np.ndarray
    paths: list
    duration: float
    basis: np.ndarray
    noise: float = 0.0

    def __post_init__(self):
        self._tree = cKDTree(self.inside(np.vstack(self.paths)))
        self._way = np.concatenate([share_of_the_way(Y) for Y in self.paths])
        self._recalls = {}
        self._flows = None
        self._plan_runs = None
        self._branches = {}

    @property
    def run_steps(self) -> int:
        """Steps of a forward run by default: ``RUN_TIME`` times the longest demonstration's."""
        return int(np.ceil(RUN_TIME * max(len(Y) for Y in self.paths)))

    def inside(self, X: np.ndarray) -> np.ndarray:
        """Points (n, D) in the motion's frame, relative to the goal, shape (n, D')."""
        return (np.asarray(X, dtype=float) - self.goal) @ self.basis.T

    def _layout(self, reverse: bool, memory: bool) -> tuple[np.ndarray, np.ndarray, slice]:
        """Known and free coordinates of a pattern (eq. 9), and where the step's point lies.

        Pairs (eq. 12): forward the first point known (eq. 16-17), reversed the second
        (eq. 21). Windows of three with ``memory``: the current point and the one before it
        in the run known (forward the window's first two, reversed its last two); without
        memory (a run's first step) only the middle point is known.
        """
        d = self.model.n_features_in_
        D = d // WINDOW
        every = np.arange(d)
        if d == 2 * D:
            known = np.arange(D, d) if reverse else np.arange(0, D)
        elif memory:
            known = np.arange(D, d) if reverse else np.arange(0, d - D)
        else:
            known = np.arange(D, 2 * D)
        out = slice(0, D) if reverse else slice(d - D, d)
        return known, np.setdiff1d(every, known), out

    def _recall(self, reverse: bool, memory: bool):
        """The recall (eq. 10-11) and layout of a step, computed once per kind of step."""
        key = (reverse, memory)
        if key not in self._recalls:
            known, free, out = self._layout(reverse, memory)
            self._recalls[key] = (
                self.model.recall(np.eye(self.model.n_features_in_)[:, free]), known, out)
        return self._recalls[key]

    def step(self, x: np.ndarray, reverse: bool = False,
             support: float | None = SKILL_SUPPORT, limit_speed: bool = True,
             capture: bool = True, blend: bool = BLEND, previous: np.ndarray | None = None
             ) -> tuple[np.ndarray, float]:
        """The next (reversed: previous) point after ``x`` (D',), in the motion's frame
        (:meth:`inside`: the goal at the origin), and the seconds the step takes (its
        length, within ``MIN_STEP`` .. ``MAX_STEP`` spacings, times its winner's pace).
        ``previous`` is the run's point before ``x`` (None at a run's start)."""
        D = len(x)
        memory = previous is not None and self.model.n_features_in_ == 3 * D
        recall, known, out = self._recall(reverse, memory)
        p = np.zeros(self.model.n_features_in_)
        if memory:
            p[known] = np.r_[x, previous] if reverse else np.r_[previous, x]
        else:
            p[known] = x
        z, winner, energy = recall.complete_one_with_energy(p, "the current point")
        excess = energy - recall.log_terms[winner]
        limit = np.inf if support is None else chi2_quantile(len(known), support)
        if excess > limit:  # the completion of the point pulled in to the contour
            center = recall.centers[winner]
            z = center + np.sqrt(limit / excess) * (z - center)
        if blend and not excess > limit:
            pi = p - recall.centers
            energies = np.einsum("mi,mij,mj->m", pi, recall.G, pi) + recall.log_terms
            weights = np.exp(-0.5 * (energies - energies.min()))
            weights /= weights.sum()
            eta = np.einsum("msd,md->ms", recall.A, pi)  # eq. 10
            z = (weights @ eta) @ recall.M.T + p
        target = z[out]
        in_capture = capture and not reverse and np.linalg.norm(x) <= self.capture
        if in_capture:
            target = (1.0 - CAPTURE) * x
        move = target - x
        here, nearest = self._tree.query(x)
        if limit_speed and here <= self.extent:
            length = np.linalg.norm(move)
            cap = SPEED_LIMIT * self.spacing
            proposed = move.copy()
            if length > cap:
                move *= cap / length
            elif KEEP_PACE and length > 0 and not in_capture:
                move *= max(length, self.spacing) / length
            if MOMENTUM and previous is not None and not in_capture:
                last = x - previous
                if move @ last < 0.0:
                    move = last * (self.spacing / max(np.linalg.norm(last), 1e-300))
            if self._tree.query(x + move)[0] > max(here, TUBE * self.spacing):
                # kept pace or momentum would leave the demonstrations: eq. 15's step
                # (within the speed limit) instead
                length = np.linalg.norm(proposed)
                move = proposed * min(1.0, cap / length) if length > 0 else proposed
        distance = np.linalg.norm(x)
        if (capture and not reverse and not in_capture and distance <= APPROACH * self.capture
                and self._way[nearest] >= FINAL_SHARE
                and np.linalg.norm(x + move) > distance):  # it would turn away from the goal
            move = -x * (min(np.linalg.norm(move), distance) / distance)
        length = np.clip(np.linalg.norm(move), MIN_STEP * self.spacing, MAX_STEP * self.spacing)
        self.last_winner = int(winner)
        return x + move, float(length * self.paces[winner])

    def winner(self, y: np.ndarray) -> int:
        """The unit that wins the forward step's completion of ``y`` (D', eq. 8)."""
        recall, known, _ = self._recall(False, False)
        p = np.zeros(self.model.n_features_in_)
        p[known] = y
        return int(recall.complete_one_with_energy(p, "the current point")[1])

    def reproduce(self, x0, reverse: bool = False, n_steps: int | None = None,
                  guide: bool | None = None, **options) -> tuple[np.ndarray, np.ndarray]:
        """A reproduction from ``x0`` (D,): positions (n + 1, D) and their times (n + 1,).

        ``options`` go to :meth:`step`; ``n_steps`` by default covers ``RUN_TIME`` times the
        longest demonstration's length. A forward run from a start among the
        demonstrations' starts follows its :meth:`guide` (``guide`` None: as ``GUIDE`` says;
        ``guide=False`` or ``support=None``: the step alone).
        A start off a planar motion's plane comes into it by ``CAPTURE`` of the way each
        step.
        """
        x = np.asarray(x0, dtype=float).reshape(len(self.goal))
        if not np.isfinite(x).all():
            raise ValueError("the start point must be finite")
        if n_steps is None:
            n_steps = self.run_steps
        y = self.inside(x[None])[0]
        off = x - self.goal - y @ self.basis  # the part off the motion's plane
        plan = self.plan(y, reverse, options.get("support", SKILL_SUPPORT), guide)
        inner, seconds = self._run(y, reverse, n_steps, plan, options)
        fading = (1.0 - CAPTURE) ** np.arange(n_steps + 1)
        out = self.goal + inner @ self.basis + fading[:, None] * off
        seconds[1:] = self.paced(seconds[1:], np.linalg.norm(np.diff(out, axis=0), axis=1))
        return out, np.cumsum(seconds)

    def paced(self, seconds: np.ndarray | float, lengths: np.ndarray | float
              ) -> np.ndarray:
        """Steps' ``seconds``, each at least its length (metres) at the fastest unit's pace
        (``paces``): a part off a planar motion's plane that comes in moves beside the plan
        or the step it rides on (LASA 3-D, Multi_Models_1's seventh start, guided within
        the hand's noise: its first step was 2.9 times the fastest demonstrated speed)."""
        return np.maximum(seconds, np.asarray(lengths) * float(self.paces.min()))

    def _run(self, y: np.ndarray, reverse: bool, n_steps: int, plan: Guide | None,
             options: dict) -> tuple[np.ndarray, np.ndarray]:
        """Points (n_steps + 1, D') of a run from ``y`` in the motion's frame (by ``plan``'s
        steps if given, else :meth:`step`'s) and each step's seconds (n_steps + 1,)."""
        inner = np.empty((n_steps + 1, len(y)))
        seconds = np.zeros(n_steps + 1)
        inner[0] = y
        for i in range(n_steps):
            if plan is not None:
                inner[i + 1], seconds[i + 1] = plan.step(inner[i])
            else:
                inner[i + 1], seconds[i + 1] = self.step(inner[i], reverse,
                                                         previous=inner[i - 1] if i else None,
                                                         **options)
            if not reverse and np.linalg.norm(inner[i + 1]) <= REST * self.spacing:
                inner[i + 2 :] = inner[i + 1]  # at rest at the goal: nothing more happens
                seconds[i + 2 :] = MIN_STEP * self.spacing * self.paces.min()
                break
        return inner, seconds

    def _own_flows(self) -> list:
        """The skill's own forward runs (:meth:`step` alone) from each demonstration's
        start, in the motion's frame, up to where they rest: (points (n, D'), seconds
        since the start (n,)) each, None for a run that does not reach the capture radius
        (a plan leaves it out); computed once."""
        if self._flows is None:
            self._flows = []
            for start in self.inside(self.starts):
                inner, seconds = self._run(start, False, self.run_steps, None, {})
                if np.linalg.norm(inner[-1]) > self.capture:
                    self._flows.append(None)
                    continue
                lengths = np.linalg.norm(np.diff(inner, axis=0), axis=1)
                moving = np.r_[True, lengths > 0]
                self._flows.append((inner[moving], np.cumsum(seconds)[moving]))
        return self._flows

    def _planned(self) -> list:
        """The runs a plan blends (``DEMONSTRATED``): each of the own runs that comes home
        (``_own_flows``) moved towards the demonstration from its start, with its times; None
        where the own run is; computed once."""
        if self._plan_runs is None:
            self._plan_runs = []
            for flow, path in zip(self._own_flows(), self.paths, strict=True):
                if flow is None:
                    self._plan_runs.append(None)
                    continue
                X, t = flow
                shown = np.vstack([self.inside(path), np.zeros(len(self.basis))])  # to the goal
                at = _points_at(shown, share_of_the_way(X))
                self._plan_runs.append(((1.0 - DEMONSTRATED) * X + DEMONSTRATED * at, t))
        return self._plan_runs

    def astray(self) -> int:
        """How many of the skill's own runs from the demonstrations' starts do not come
        home (``_own_flows``): 0 for a step without sinks along the demonstrations."""
        return sum(flow is None for flow in self._own_flows())

    def _branch(self, k: int) -> np.ndarray:
        """Which of the own runs that come home (``_own_flows``) go the way the ``k``-th of
        them goes: within ``BRANCH`` of the extent of it (DTW); each computed once."""
        if k not in self._branches:
            runs = [f[0] for f in self._own_flows() if f is not None]
            self._branches[k] = np.array([dtw_distance(runs[k], X) <= BRANCH * self.extent
                                          for X in runs])
        return self._branches[k]

    def _widest_spread(self, starts: np.ndarray) -> float:
        """The widest spread (:func:`_spread`) of a branch's starts among the ``starts``
        (K, D') of the own runs that come home (all of them if no branch has two)."""
        spreads = [_spread(starts[self._branch(k)]) for k in range(len(starts))
                   if self._branch(k).sum() > 1]
        return max(spreads) if spreads else _spread(starts)

    def plan(self, y0: np.ndarray, reverse: bool = False, support: float | None = SKILL_SUPPORT,
             guide: bool | None = None) -> Guide | None:
        """The plan a run from ``y0`` (D', the motion's frame) follows: a forward run's
        :meth:`guide` where ``guide`` (None: ``GUIDE``) says so; none for a reversed run or
        the paper's recall (``support=None``)."""
        if reverse or support is None or not (GUIDE if guide is None else guide):
            return None
        return self.guide(y0)

    def guide(self, y0: np.ndarray) -> Guide | None:
        """The plan of a forward run from ``y0`` (D', the motion's frame) among the
        demonstrations' starts (``GUIDE``), None elsewhere (the step alone brings it in).

        A start is guided within ``GUIDE_REACH`` times its branch's spread (plus
        ``CAPTURE_STEPS`` spacings and ``NOISE_REACH`` times the hand's noise) of its
        branch's starts, and within that of the widest branch's spread: beyond its own
        branch's reach, the regression below is taken at the edge of that reach, not
        extrapolated from starts that lie close together (a branch shown once, or twice from
        nearly one start, as LASA's Multi_Models_3: one held-out run strayed 13.8 mm by the
        step alone).

        Each of the skill's own runs from a demonstration's start that comes home
        (``_own_flows``) and goes the way of the run from the start nearest ``y0``
        (``BRANCH``), moved ``DEMONSTRATED`` of the way towards its demonstration, is
        weighted by
        ``w_k = exp(-d_k^2 / 2 h^2)`` (``d_k`` its start's distance to ``y0``, ``h`` their
        median), and the runs are taken at equal fractions of their arc length. The plan at
        each fraction is their weighted regression on the start evaluated at ``y0``
        (``LINEAR``; else their weighted mean), plus what is left of ``y0``'s offset from the
        plan's start: its share beyond the hand's noise (:func:`beyond_noise`) fading
        linearly to none at the goal, the rest by ``CAPTURE`` of it each step (as a start
        off a planar motion's plane comes into it), by no more than ``SETTLE`` spacings;
        its timing is the runs' weighted mean.
        """
        home = np.array([f is not None for f in self._own_flows()])  # the runs that come home
        if not home.any():
            return None
        flows = [f for f in self._planned() if f is not None]
        starts = self.inside(self.starts)[home]
        nearest = int(np.argmin(np.linalg.norm(starts - y0, axis=1)))
        branch = self._branch(nearest)
        mine = starts[branch]
        own = _spread(mine) if len(mine) > 1 else 0.0
        flows = [f for f, kept in zip(flows, branch, strict=True) if kept]
        distances = np.linalg.norm(mine - y0, axis=1)
        h = max(float(np.median(distances)), self.spacing)
        weights = np.exp(-0.5 * (distances / h) ** 2)
        weights /= weights.sum()
        away = y0 - weights @ mine
        slack = CAPTURE_STEPS * self.spacing + NOISE_REACH * np.sqrt(len(y0)) * self.noise
        reach = GUIDE_REACH * own + slack
        if np.linalg.norm(away) > reach and np.linalg.norm(away) > (
                GUIDE_REACH * self._widest_spread(starts) + slack):
            return None
        # beyond its own reach (but within the widest branch's), the regression is taken
        # at the edge of its own: not extrapolated from starts close together
        at = y0 - away * max(0.0, 1.0 - reach / max(float(np.linalg.norm(away)), 1e-300))
        n = max(2, int(round(float(weights @ [len(X) for X, _ in flows]))))
        fractions = np.linspace(0.0, 1.0, n)
        resampled = [_at_fractions(X, t, fractions) for X, t in flows]
        points = np.stack([X for X, _ in resampled])  # (K, n, D')
        times = np.stack([t for _, t in resampled])  # (K, n)
        plan = regressed(points, mine, weights, at, RIDGE if LINEAR else None)
        offset = y0 - plan[0]
        kept = beyond_noise(offset, self.noise)
        noise = (1.0 - kept) * offset
        rate = min(CAPTURE, SETTLE * self.spacing / max(float(np.linalg.norm(noise)), 1e-300))
        fade = 1.0 - fractions
        plan += fade[:, None] * (kept * offset) + (1.0 - rate) ** np.arange(n)[:, None] * noise
        return Guide(plan, np.diff(weights @ times), fade)


def regressed(points: np.ndarray, starts: np.ndarray, weights: np.ndarray, y0: np.ndarray,
              ridge: float | None) -> np.ndarray:
    """Runs' points (K, n, D') regressed on their starts (K, D') and evaluated at ``y0``.

    At each of the n points, the weighted least-squares fit ``a + B (s - s_w)`` (``s_w`` the
    starts' weighted mean, weights (K,) summing to 1) with ``ridge`` times the starts'
    weighted variance per coordinate added to their scatter; ``ridge=None``: the weighted
    mean ``a`` alone. Returns shape (n, D').
    """
    mean = np.einsum("k,knd->nd", weights, points)
    if ridge is None:
        return mean
    offsets = starts - weights @ starts
    scatter = (weights[:, None] * offsets).T @ offsets
    damping = ridge * np.trace(scatter) / len(y0) + 1e-12
    slopes = np.einsum("k,knd,ke->nde", weights, points - mean, offsets) @ \
        np.linalg.inv(scatter + damping * np.eye(len(y0)))
    return mean + slopes @ (y0 - weights @ starts)


def beyond_noise(offset: np.ndarray, noise: float) -> float:
    """The share of a start's ``offset`` (D',) from a plan that is more than the hand's
    ``noise`` (per coordinate, metres) would make: ``max(0, 1 - D' noise^2 / |offset|^2)``,
    the positive-part James-Stein shrinkage (James and Stein 1961) of the offset towards
    none; 1 for a clean hand.

    On LASA lifted to 3-D with 2 mm of noise, settling the noise's share within a few steps
    instead of fading it out along the whole way brought the median DTW of the held-out
    reproductions down on each of 5 noise draws (1.50 to 1.39 mm on the first, 1.63 to 1.53
    on the fourth, 0.01 mm on the others).
    """
    squared = float(offset @ offset)
    if noise <= 0.0 or squared == 0.0:
        return 1.0
    return max(0.0, 1.0 - len(offset) * noise**2 / squared)


def _spread(starts: np.ndarray) -> float:
    """How far the farthest of these starts (K, D') lies from their mean."""
    return float(np.linalg.norm(starts - starts.mean(axis=0), axis=1).max())


def share_of_the_way(Y: np.ndarray) -> np.ndarray:
    """The share of its arc length (0 to 1) at each point of the polyline ``Y`` (n, D)."""
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(Y, axis=0), axis=1))]
    return s / s[-1] if s[-1] > 0 else np.zeros(len(Y))


def _at_fractions(X: np.ndarray, t: np.ndarray, fractions: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
    """A run's points (n, D') and times (n,) at these fractions of its arc length."""
    return _points_at(X, fractions), np.interp(fractions, share_of_the_way(X), t)


def _points_at(X: np.ndarray, fractions: np.ndarray) -> np.ndarray:
    """A polyline's points (n, D') at these fractions of its arc length."""
    u = share_of_the_way(X)
    return np.column_stack([np.interp(fractions, u, X[:, k]) for k in range(X.shape[1])])


class Guide:
    """A forward run's plan (:meth:`Skill.guide`), stepped from wherever the run is.

    Parameters
    ----------
    points : ndarray, shape (n, D')
        The plan in the motion's frame, ending at the goal.
    seconds : ndarray, shape (n - 1,)
        Each of its steps' seconds.
    fade : ndarray, shape (n,)
        The share of the start's offset left at each point (1 to 0).
    """

    def __init__(self, points: np.ndarray, seconds: np.ndarray, fade: np.ndarray):
        self.points, self.seconds, self.fade = points, seconds, fade
        self.index = 0

    def step(self, x: np.ndarray) -> tuple[np.ndarray, float]:
        """The next point after ``x`` (D') and the step's seconds: the plan's next point
        plus ``x``'s deviation from the plan's current one, fading as the start's offset
        does (none with the plan's last point)."""
        i = min(self.index, len(self.points) - 2)
        self.index += 1
        kept = self.fade[i + 1] / self.fade[i] if self.fade[i] > 0 else 0.0
        return self.points[i + 1] + kept * (x - self.points[i]), float(self.seconds[i])


def motion_frame(demos: Sequence[np.ndarray], noise: float) -> np.ndarray:
    """Orthonormal rows (D', D) spanning the demonstrations: all D directions, but in 3-D
    or more the last principal directions dropped while the points spread along them by
    no more than ``PLANAR`` times the hand's ``noise`` (metres) plus ``1e-3`` of the
    extent (a drawing in a plane, such as LASA lifted into a tilted one)."""
    points = np.vstack(demos)
    D = points.shape[1]
    if D < 3:
        return np.eye(D)
    centred = points - points.mean(axis=0)
    _, singular, Vt = np.linalg.svd(centred, full_matrices=False)
    spreads = singular / np.sqrt(len(points))
    # the extent lies between the range along the first principal direction and the
    # diagonal of the ranges along all: where these bounds already decide every spread,
    # the extent's convex hull (most of a noisy 3-D fit's preprocessing) is not needed
    ranges = np.ptp(centred @ Vt.T, axis=0)
    lowest, highest = PLANAR * noise + 1e-3 * np.array([ranges[0], np.hypot.reduce(ranges)])
    decided = np.array_equal(spreads > lowest, spreads > highest)
    flat = lowest if decided else PLANAR * noise + 1e-3 * extent(points)
    keep = max(2, int((spreads > flat).sum()))
    return Vt[:keep] if keep < D else np.eye(D)


def _checked(demos: Sequence, times: Sequence) -> tuple[list, list]:
    demos, times = checked_demonstrations(demos, times, at_least=2,
                                          what="the demonstrations of a skill")
    times = [np.asarray(t, dtype=float).reshape(-1) for t in times]
    for k, (X, t) in enumerate(zip(demos, times, strict=True)):
        if len(t) != len(X) or len(X) < 3:
            raise ValueError(f"demonstration {k + 1}: needs at least 3 samples and one time "
                             f"per sample; got {len(X)} samples, {len(t)} times")
        if not (np.isfinite(t).all() and np.all(np.diff(t) > 0)):
            raise ValueError(f"demonstration {k + 1}: sample times must be finite and "
                             f"increasing")
    return demos, times


def demonstration_end(X: np.ndarray, noisy: bool = False) -> np.ndarray:
    """Where a demonstration ends: its last ``END_SHARE`` of samples' straight-line fit at
    the last sample (averages the hand's noise; exact on a clean end), ``NOISY_END_SHARE``
    of them for a ``noisy`` hand."""
    k = min(len(X), max(3, int(len(X) * (NOISY_END_SHARE if noisy else END_SHARE) + 1e-9)))
    tail = X[-k:]
    s = np.arange(k) - (k - 1)
    slope = ((s - s.mean())[:, None] * (tail - tail.mean(axis=0))).sum(axis=0) / (
        ((s - s.mean()) ** 2).sum())
    return tail.mean(axis=0) - s.mean() * slope


def common_goal(demos: Sequence[np.ndarray]) -> np.ndarray:
    """The demonstrations' shared goal (the mean of their ends); ``ValueError`` if their ends
    lie farther apart than ``GOAL_SPREAD`` of the motion's extent."""
    ends = np.array([demonstration_end(X) for X in demos])
    goal = ends.mean(axis=0)
    size = max(extent(np.vstack(demos)), 1e-12)
    spread = np.linalg.norm(ends - goal, axis=1)
    if spread.max() > GOAL_SPREAD * size:
        far = int(spread.argmax())
        raise ValueError(f"the demonstrations have no common goal: demonstration {far + 1} "
                         f"ends {spread[far] * 1e3:.1f} mm from the others' mean end (at most "
                         f"{GOAL_SPREAD:.0%} of the motion's {size * 1e3:.0f} mm); train them "
                         f"as separate motions")
    return goal


def hand_noise(X: np.ndarray) -> float:
    """The hand's per-sample noise, metres: the robust spread of the second differences
    (``6 sigma^2`` for independent noise; a smooth densely sampled curve adds next to
    nothing), averaged over the coordinates."""
    if len(X) < 5:
        return 0.0
    second = X[2:] - 2.0 * X[1:-1] + X[:-2]
    return float(np.mean(np.median(np.abs(second), axis=0)) / 0.6745 / np.sqrt(6.0))


def is_clean(sigma: float, spacing: float) -> bool:
    """Whether a hand's noise ``sigma`` (:func:`hand_noise`, metres) is below ``CLEAN`` of
    the ``spacing``: its second differences are then its bends, not noise."""
    return sigma < CLEAN * spacing


def denoised(X: np.ndarray, spacing: float) -> np.ndarray:
    """``X`` (n, D) smoothed along time (:func:`~ngpca.preprocess.smooth`) by the Gaussian
    width of least estimated error; unchanged where no width lowers it, or where the hand
    is clean (its noise below ``CLEAN`` of the ``spacing`` the skill resamples at).

    The error of a linear smoother ``S`` on independent noise of ``sigma`` per coordinate
    (:func:`hand_noise`) is estimated without the clean path by Stein's unbiased risk
    estimate, ``|S X - X|^2 - n D sigma^2 + 2 D sigma^2 tr S`` (Stein 1981; ``tr S``
    taken as ``n`` times the weight of a sample's own value), at ``WIDTHS`` widths from half a
    sample to ``n / 10``. Smoothing down to a fixed share of noise instead (0.1 of the
    spacing) took the widest width allowed on LASA lifted to 3-D with 2 mm of noise and
    rounded its corners: the smoothed demonstrations lay 0.76 mm (median DTW) from the
    clean ones, against 0.39 mm at the least estimated error (the best width in
    hindsight: 0.375).
    """
    sigma = hand_noise(X)
    n, D = X.shape
    if is_clean(sigma, spacing) or n < 10:
        return X
    best, least = 0.0, n * D * sigma**2  # the risk of no smoothing
    for width in np.geomspace(0.5, n / 10, WIDTHS):
        # the risk of the Gaussian filter alone (smooth's ends differ in a few samples)
        Y = gaussian_filter1d(X, width, axis=0, mode="nearest")
        risk = (np.sum((Y - X) ** 2) - n * D * sigma**2
                + 2.0 * D * sigma**2 * n * _own_weight(width))
        if risk < least:
            best, least = width, risk
    return smooth(X, best) if best > 0 else X


def _own_weight(width: float) -> float:
    """The weight the Gaussian smoothing of ``width`` samples gives the sample itself."""
    weights = smoothing_weights(width)
    return float(weights[len(weights) // 2])


def resampled_by_length(X: np.ndarray, t: np.ndarray, spacing: float
                        ) -> tuple[np.ndarray, np.ndarray]:
    """``X`` at every ``spacing`` of arc length from its first sample, the last point at its
    end (linear), and the time it passed each (interpolated)."""
    sample = float(np.median(np.linalg.norm(np.diff(X, axis=0), axis=1)))
    every = max(1, int(0.5 * spacing / sample)) if sample > 0 else 1
    if every > 1:  # lengths between samples half a spacing apart: what noise is left in
        chosen = np.r_[np.arange(0, len(X) - 1, every), len(X) - 1]  # them adds no length
        X, t = X[chosen], t[chosen]
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(X, axis=0), axis=1))]
    keep = np.r_[True, np.diff(s) > 0]
    s, X, t = s[keep], X[keep], t[keep]
    n = max(2, int(round(s[-1] / spacing)) + 1)
    grid = np.linspace(0.0, s[-1], n)
    Y = np.column_stack([np.interp(grid, s, X[:, k]) for k in range(X.shape[1])])
    return Y, np.interp(grid, s, t)


def prepared_demonstrations(demos: Sequence, times: Sequence = ()
                            ) -> tuple[list, list, np.ndarray, float]:
    """The checked demonstrations of a skill, each smoothed where the hand was noisy
    (:func:`denoised`), their sample times, where each ends (:func:`demonstration_end`
    of the samples as given: smoothing pulls a decelerating end back) and the largest hand
    noise among them (:func:`hand_noise`): what :func:`fit_prepared` trains on.

    Raises
    ------
    ValueError
        Fewer than two demonstrations, different dimensions, bad times, or no common goal.
    """
    demos, times = _checked(demos, times)
    common_goal(demos)
    rough = extent(np.vstack(demos)) / STEPS_PER_DEMONSTRATION
    noises = [hand_noise(X) for X in demos]
    ends = np.array([demonstration_end(X, noisy=not is_clean(sigma, rough))
                     for X, sigma in zip(demos, noises, strict=True)])
    return [denoised(X, rough) for X in demos], times, ends, max(noises)


def fit_skill(demos: Sequence, times: Sequence = (), n_units: int | None = None,
              seed: int = 0, solver: str = "online") -> Skill:
    """Train one NGPCA on all demonstrations of a motion (eq. 1-7 on their pairs, eq. 12).

    Parameters
    ----------
    demos : sequence of array-like, shape (N_k, D)
        At least two demonstrations of one motion, ending at a common goal.
    times : sequence of array-like, shape (N_k,), optional
        Sample times, seconds; empty: every ``SAMPLE_PERIOD``.
    n_units : int, optional
        Units of the model; by default ``UNITS_PER_STEP`` per step of the median
        demonstration.
    seed : int
        The training's; a fit whose own runs do not all come home is trained again with
        the next seeds (``FITS``).
    solver : {"online", "batch"}

    Returns
    -------
    Skill
    """
    return fit_prepared(*prepared_demonstrations(demos, times), n_units=n_units, seed=seed,
                        solver=solver)


def fit_prepared(demos: list, times: list, ends: np.ndarray, noise: float = 0.0,
                 n_units: int | None = None, seed: int = 0, solver: str = "online") -> Skill:
    """:func:`fit_skill` on what :func:`prepared_demonstrations` returned; the goal is the
    mean of the ``ends`` (K, D) given, moved into the plane of a planar motion (its ends'
    noise off the plane averages over far fewer samples than the plane's), the frame
    :func:`motion_frame`'s at ``noise``."""
    ends = np.asarray(ends, dtype=float)
    basis = motion_frame(demos, noise)
    goal = ends.mean(axis=0)
    if len(basis) < len(goal):
        centre = np.vstack(demos).mean(axis=0)
        goal = centre + (goal - centre) @ basis.T @ basis
    lengths = np.array([np.linalg.norm(np.diff(X, axis=0), axis=1).sum() for X in demos])
    spacing = float(np.median(lengths)) / STEPS_PER_DEMONSTRATION
    timed = [resampled_by_length(X, t, spacing) for X, t in zip(demos, times, strict=True)]
    paths = [Y for Y, _ in timed]
    inner = [(Y - goal) @ basis.T for Y in paths]
    patterns = np.vstack([np.hstack([Y[k : len(Y) - WINDOW + 1 + k] for k in range(WINDOW)])
                          for Y in inner])
    units = n_units or max(4, int(round(UNITS_PER_STEP * STEPS_PER_DEMONSTRATION)))
    durations = np.array([t[-1] - t[0] for t in times])
    capture = float(np.linalg.norm(ends - goal, axis=1).max() + CAPTURE_STEPS * spacing)

    def trained(fit_seed: int) -> Skill:
        model = NGPCA(n_units=units, n_components=COMPONENTS,
                      n_iter=ITERATIONS_PER_UNIT * units,
                      min_variance=(SIGMA_FLOOR * spacing) ** 2, solver=solver, seed=fit_seed)
        model.fit(patterns)
        return Skill(model=model, goal=goal, spacing=spacing,
                     paces=unit_paces(model, patterns, inner, [t for _, t in timed]),
                     capture=capture, extent=float(extent(np.vstack(paths))),
                     starts=np.array([X[0] for X in demos]), paths=paths,
                     duration=float(durations.max()), basis=basis,
                     noise=0.0 if is_clean(noise, spacing) else noise)

    best = trained(seed)
    for attempt in range(1, FITS):
        if best.astray() == 0:
            break
        again = trained(seed + attempt)
        if again.astray() < best.astray():
            best = again
    return best


def unit_paces(model: NGPCA, patterns: np.ndarray, paths: Sequence[np.ndarray],
               path_times: Sequence[np.ndarray]) -> np.ndarray:
    """Each unit's demonstrated seconds per metre: over the pairs it wins (eq. 8), their
    seconds over their length (the demonstrations' mean pace for a unit that wins none)."""
    skip = len(patterns[0]) // len(paths[0][0]) - 2  # the step predicted is a window's last
    seconds = np.concatenate([np.diff(t)[skip:] for t in path_times])
    lengths = np.concatenate([np.linalg.norm(np.diff(Y, axis=0), axis=1)[skip:] for Y in paths])
    winners = np.argmin(model.potential(patterns), axis=1)
    m = len(model.centers_)
    spent = np.bincount(winners, seconds, minlength=m)
    covered = np.bincount(winners, lengths, minlength=m)
    paces = np.full(m, seconds.sum() / lengths.sum())
    won = covered > 0
    paces[won] = spent[won] / covered[won]
    return paces
