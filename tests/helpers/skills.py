"""Planted skills for the tests: one motion shown several times from different starts to
one goal, at LASA's pace (zero speed at both ends)."""

import numpy as np

GOAL = np.array([0.30, 0.05])


def planted_curve(s: np.ndarray) -> np.ndarray:
    """The planted motion, s in [0, 1]: an arc 12 cm long from (-0.1, 0) to the goal."""
    return GOAL + np.c_[-0.10 * (1 - s), 0.04 * np.sin(np.pi * s) * (1 - 0.3 * s)]


def planted_wave(s: np.ndarray) -> np.ndarray:
    """A motion that bends one way and then the other (one affine map cannot follow it), s
    in [0, 1]: a sine wave 10 cm long and 3 cm high from (-0.1, 0) to the goal."""
    return GOAL + np.c_[-0.10 * (1 - s), 0.03 * np.sin(2 * np.pi * s)]


def demonstrations(k: int = 7, seed: int = 0, noise: float = 0.0, spread: float = 0.01,
                   goal_offsets=None, samples: int = 400, duration: float = 2.0,
                   curve=planted_curve, fade=None):
    """``k`` demonstrations: the planted ``curve``, each with its start moved by up to
    ``spread`` (metres) and the move fading out along the motion (by ``fade(s)``, default
    ``(1 - s)^2``), timed by a minimum-jerk law (at rest at both ends), plus Gaussian hand
    noise.

    Returns
    -------
    demos : list of ndarray, shape (samples, 2)
    times : list of ndarray, shape (samples,)
    """
    rng = np.random.default_rng(seed)
    tau = np.linspace(0.0, 1.0, samples)
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    demos, times = [], []
    for j in range(k):
        offset = rng.uniform(-spread, spread, 2)
        X = curve(s) + offset * ((1 - s) ** 2 if fade is None else fade(s))[:, None]
        if goal_offsets is not None:
            X = X + np.asarray(goal_offsets[j]) * s[:, None]
        demos.append(X + rng.normal(0.0, noise, X.shape))
        times.append(tau * duration * rng.uniform(0.9, 1.1))
    return demos, times


def share_of_way(Y: np.ndarray, first: float, last: float) -> np.ndarray:
    """The points of ``Y`` (n, D) between these shares of its arc length."""
    s = _arc_positions(Y)
    return Y[(s >= first) & (s <= last)]


def _arc_positions(Y: np.ndarray) -> np.ndarray:
    """Share of the way along the polyline ``Y`` (n, D) at each of its points."""
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(Y, axis=0), axis=1))]
    return s / s[-1]


def wrong_way_round(Y, T, goal):
    """Around the other side: mirrored across the line from the start to the goal."""
    chord = (goal - Y[0]) / np.linalg.norm(goal - Y[0])
    rel = Y - Y[0]
    along = rel @ chord
    return Y[0] + 2.0 * along[:, None] * chord - rel, T


def stops_halfway(Y, T, goal):
    """Stands still from half the way on."""
    half = int(np.searchsorted(_arc_positions(Y), 0.5))
    Y = Y.copy()
    Y[half:] = Y[half]
    return Y, T


def jump_between(start: float, end: float):
    """A fault that jumps from ``start`` to ``end`` (shares of the way) in one ordinary step:
    a teleport onto a point of the motion further on."""

    def jump(Y, T, goal):
        s = _arc_positions(Y)
        a, b = int(np.searchsorted(s, start)), int(np.searchsorted(s, end))
        kept = np.r_[np.arange(a + 1), np.arange(b, len(Y))]
        return Y[kept], T[: len(kept)]

    return jump


def faster(factor: float):
    """A fault that runs the same path ``factor`` times as fast."""
    return lambda Y, T, goal: (Y, T / factor)


jumps = jump_between(0.4, 0.6)
three_times_as_fast = faster(3.0)


def another_motion(Y, T, goal):
    """Straight from the start to the goal at the reproduction's pace (the planted motion
    bows 4 cm to one side)."""
    s = _arc_positions(Y)[:, None]
    return Y[0] + s * (goal - Y[0]), T


def backwards(Y, T, goal):
    """The reproduction played in reverse: from where it ended back to its start."""
    return Y[::-1], T


WRONG = {"wrong_way_round": wrong_way_round, "stops_halfway": stops_halfway, "jumps": jumps,
         "three_times_as_fast": three_times_as_fast, "another_motion": another_motion,
         "backwards": backwards}


class PlantedSkill:
    """A trained skill whose reproductions ``wrong`` (Y, T, goal) -> (Y, T) spoils."""

    def __init__(self, skill, wrong):
        self.skill, self.wrong = skill, wrong

    def reproduce(self, x0, **options):
        Y, T = self.skill.reproduce(x0, **options)
        return self.wrong(Y, T, self.skill.goal)


def planted_fit(wrong, trained: dict):
    """A ``fit`` for :func:`~ngpca.sequence.skill_verify.verify_skill`: the skill trained on
    the demonstrations given (kept in ``trained`` by their ids, so several planted faults
    share the training), its reproductions spoilt by ``wrong`` (None: as they are)."""
    from ngpca.sequence.skill import fit_prepared

    def fit(demos, times, ends, noise, **options):
        key = tuple(id(X) for X in demos)
        if key not in trained:
            trained[key] = fit_prepared(demos, times, ends, noise, **options)
        return trained[key] if wrong is None else PlantedSkill(trained[key], wrong)

    return fit
