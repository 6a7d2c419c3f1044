"""The paper's experiments (app.experiments.sweeps) and the reach-aware closed loop
(app.arm.plant)."""

from __future__ import annotations

import csv

import numpy as np
import pytest
from matplotlib.image import imread

from app.arm.kinematics import Arm
from app.arm.plant import ArmPlant, ReachAwarePlant, perturb_feedback
from app.experiments.registry import run_experiment
from app.experiments.sweeps import (
    arm_trajectory,
    coverage,
    ddr_sweep,
    noise_sweep,
)
from app.resources import sample_path
from ngpca.io import load_demo
from ngpca.preprocess import extent, prepare
from ngpca.sequence import (
    E_TH,
    SUPPORT,
    SequenceSettings,
    distance_to_path,
    rollout,
)

ARM = Arm.load()
SQUARE = sample_path("square")
SHOULDER = np.array([0.0, 0.0, 0.15])  # joint 2; the tip reaches about 0.45 m from it


@pytest.fixture(scope="module")
def square(trained_square):
    """The shipped square learned with fit_sequence's defaults, and its learned path."""
    _, X = load_demo(SQUARE)
    return trained_square, prepare(X, SequenceSettings().preprocessing)[0]


# -- ReachAwarePlant ---------------------------------------------------------------------
def test_out_of_reach_the_target_itself_is_fed_back():
    plant = ReachAwarePlant(ARM)
    assert plant.outside_reach is False  # before the first call
    target = SHOULDER + np.array([2.0, 0.5, 1.0])
    np.testing.assert_array_equal(plant(target, 0.0, None), target)
    assert plant.outside_reach
    noisy = plant(target, 0.1, np.random.default_rng(0))
    ratio = noisy / target - 1.0  # eq. 18 on the position, as identity_plant does
    assert np.all(np.abs(ratio) <= 0.05) and np.any(ratio != 0)
    # the arm stretches toward it: its commanded pose is the closest one, at full reach
    reach = np.linalg.norm(ARM.fk(plant.arm_plant.q) - SHOULDER)
    assert 0.44 < reach < 0.451


def test_within_reach_the_loop_closes_through_the_arm_plant():
    target = np.array([0.27, 0.03, 0.18])
    plant, reference = ReachAwarePlant(ARM), ArmPlant(ARM)
    measured = plant(target, 0.1, np.random.default_rng(5))
    assert not plant.outside_reach
    np.testing.assert_array_equal(measured, reference(target, 0.1, np.random.default_rng(5)))
    np.testing.assert_allclose(ARM.fk(plant.arm_plant.q), target, atol=1e-4)


def test_loop_switches_at_the_reach_boundary():
    """Targets walking in along a ray from the shoulder: open loop beyond about 0.45 m (IK
    error 5 mm at 0.455 m, 0.4 mm at 0.45 m), closed loop inside, one switch."""
    plant = ReachAwarePlant(ARM, reach_tol=1e-3)
    radii = np.arange(0.60, 0.349, -0.01)
    outside = []
    for r in radii:
        measured = plant(SHOULDER + r * np.array([1.0, 0.0, 0.0]), 0.0, None)
        outside.append(plant.outside_reach)
        if not plant.outside_reach:
            assert np.linalg.norm(measured - ARM.fk(plant.arm_plant.q)) == 0.0
    outside = np.array(outside)
    assert outside[radii >= 0.455].all() and not outside[radii <= 0.445].any()
    assert np.count_nonzero(np.diff(outside.astype(int))) == 1


def test_reach_tolerance_must_be_a_positive_distance():
    for bad in (0.0, -1e-3, np.nan):
        with pytest.raises(ValueError, match="reach_tol"):
            ReachAwarePlant(ARM, reach_tol=bad)


def test_far_start_comes_in_open_loop_then_follows_on_the_arm(square):
    model, path = square
    plant = ReachAwarePlant(ARM)
    outside = []

    def step(target, noise, rng):
        measured = plant(target, noise, rng)
        outside.append(plant.outside_reach)
        return measured

    x0 = path.mean(axis=0) + np.array([0.0, 10.0, 10.0])  # DDR about 95
    for support, last_outside in ((None, range(2, 40)), (SUPPORT, [0])):
        # the paper's completion everywhere comes back over tens of steps out of the arm's
        # reach; pulled in to the support (the default) the first step is in reach
        outside.clear()
        result = rollout(model, x0, 80, plant=step, noise=0.1, rng=np.random.default_rng(1),
                         support=support)
        k = int(np.argmin(outside))  # the first step inside the reach
        assert k in last_outside and not any(outside[k:]), support
        assert distance_to_path(arm_trajectory(x0, result)[-20:], path).max() < E_TH


# -- the closed loop under feedback noise (Fig. 7) ----------------------------------------
@pytest.mark.parametrize("reverse", [False, True])
def test_closed_loop_at_e_01_stays_on_the_square_and_keeps_going_round(square, reverse):
    """e = 0.1 through ArmPlant (IK, eq. 18 on the joints, FK), 400 steps from the path.

    Measured (3 model seeds x 4 noise seeds, both directions): the arm (where it was
    commanded; eq. 18 perturbs only the feedback) is 0.27-0.31 mm from the learned path on
    average, as without noise (0.28 mm, the recall cutting corners), at most 7 mm; the second
    half of the run passes within 5 % of the square's size of 97-100 % of it. Bounds: mean
    below E_th = 1 mm (on the path by eq. 19's measure), max below a tenth of the square's
    size, coverage above 0.9 (it goes round more than once in the second half). The
    measured positions cannot be closer than the noise allows; they must not be farther
    from the path than the feedback noise alone moves the tip (about 9 mm; measured
    6.6-7.1 mm): the loop does not amplify the noise."""
    model, path = square
    x0 = path[0]
    result = rollout(model, x0, 400, reverse=reverse, plant=ArmPlant(ARM), noise=0.1,
                     rng=np.random.default_rng(3))
    arm = arm_trajectory(x0, result)
    dist = distance_to_path(arm, path)
    assert dist.mean() < E_TH
    assert dist.max() < 0.1 * extent(path)
    assert coverage(arm[200:], path, 0.05 * extent(path)) > 0.9
    assert distance_to_path(result.positions, path).mean() < feedback_noise_floor(path, 0.1)


def feedback_noise_floor(path, e: float, draws: int = 20) -> float:
    """Mean tip displacement (m) that eq. 18 alone causes at configurations on ``path``."""
    q = np.repeat([ARM.ik(p).q for p in path[::10]], draws, axis=0)
    moved = ARM.fk(perturb_feedback(q, e, np.random.default_rng(0))) - ARM.fk(q)
    return float(np.linalg.norm(moved, axis=1).mean())


# -- sweeps ------------------------------------------------------------------------------
def test_coverage_counts_the_path_points_passed():
    path = np.c_[np.linspace(0, 1, 11), np.zeros(11)]
    assert coverage(path[:6], path, 0.01) == pytest.approx(6 / 11)
    assert coverage(path, path, 0.01) == 1.0


def test_ddr_sweep_reaches_in_more_steps_from_farther_and_is_reproducible(square):
    """The paper's completion everywhere (``support=None``): Table 2's trend."""
    model, path = square
    calls = []
    kwargs = dict(ratios=(2, 10, 100), n_directions=3, n_steps=80, seed=4, support=None)
    rows = ddr_sweep(model, path, progress=lambda done, total: calls.append((done, total)),
                     **kwargs)
    assert [(r["ddr"], r["noise"]) for r in rows] == [(d, e) for d in (2.0, 10.0, 100.0)
                                                      for e in (0.0, 0.1)]
    assert all(r["reached"] == 1.0 and r["n_starts"] == 3 for r in rows)
    assert all(r["outside_reach_mean"] == 0 for r in rows)  # no arm: the identity plant
    steps = [r["steps_mean"] for r in rows if r["noise"] == 0]
    assert steps[0] < steps[1] < steps[2]  # about log(distance) steps
    assert calls[-1] == (18, 18) and len(calls) == 18
    assert ddr_sweep(model, path, **kwargs) == rows


def test_ddr_sweep_with_the_support_comes_straight_back_from_any_distance(square):
    model, path = square
    rows = ddr_sweep(model, path, ratios=(2, 100, 1000), n_directions=3, n_steps=80, seed=4)
    assert all(r["reached"] == 1.0 and r["steps_max"] <= 3 for r in rows if r["noise"] == 0)


def test_noise_sweep_rows(square):
    model, path = square
    rows = noise_sweep(model, path, levels=(0.0, 0.1), n_steps=60, seed=1)
    assert [(r["noise"], r["direction"]) for r in rows] == [
        (0.0, "forward"), (0.0, "reverse"), (0.1, "forward"), (0.1, "reverse")]
    assert rows[0]["mean_dist_m"] == pytest.approx(rows[0]["mean_measured_m"])
    assert rows[2]["mean_measured_m"] > 3 * rows[2]["mean_dist_m"]  # only the feedback is off


# -- run_experiment ----------------------------------------------------------------------
COLUMNS = {
    "ddr": ["ddr", "noise", "steps_mean", "steps_min", "steps_max", "reached", "n_starts",
            "outside_reach_mean"],
    "noise": ["noise", "direction", "mean_dist_m", "max_dist_m", "mean_measured_m",
              "max_measured_m", "coverage"],
    "kinematics": ["n_units", "fk_mean_m", "fk_p95_m", "ik_mean_m", "ik_p95_m"],
}


@pytest.mark.parametrize("name", sorted(COLUMNS))
def test_run_experiment_quick_writes_a_table_and_a_figure(name, tmp_path, capsys):
    paths = run_experiment(name, SQUARE, 0, tmp_path / "out", quick=True)
    assert paths == [tmp_path / "out" / f"{name}.csv", tmp_path / "out" / f"{name}.png"]
    with paths[0].open() as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == COLUMNS[name] and len(rows) >= 2
    assert all(np.isfinite(float(v)) for r in rows for k, v in r.items() if k != "direction")
    assert paths[1].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    image = imread(paths[1])
    assert image.ndim == 3 and image.shape[0] > 100 and image.shape[1] > 100
    assert image[..., :3].std() > 0.05  # something is drawn
    out = capsys.readouterr()
    assert out.out.startswith("|") and "|---" in out.out.replace(":", "-")


def test_run_experiment_rejects_an_unknown_name(tmp_path):
    with pytest.raises(ValueError, match="ddr, noise, kinematics"):
        run_experiment("speed", SQUARE, 0, tmp_path)
