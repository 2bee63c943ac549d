"""Elasto-plastic clay: the dent model (sim/clay.py) and the dented ball in the simulator."""

import mujoco
import numpy as np
import pytest

from irl.domains.sorting.vocabulary import Action, BallType
from sim.clay import Dents
from sim.pincher_sim import BallParams, PincherSim, SimConfig, Trace, Variability
from sim.scene import BALL_RADIUS, BALL_SPECS

R, SY = 0.01, 5.0e4


def test_dent_depth_balances_yield_pressure():
    """The flat a force leaves carries that force at the yield stress (brute force: the flat's
    exact area pi (2 R d - d^2) at the predicted depth)."""
    dents = Dents(R, SY)
    for f in (0.1, 0.75, 1.6, 19.0):
        d = float(dents.depth_for(f))
        area = np.pi * (2 * R * d - d * d)
        assert abs(area * SY - f) / f < d / (2 * R) + 1e-12  # exact up to the d^2 term
    # the visible 0.5 mm dent takes 2 pi R sigma_y 0.5 mm = 1.57 N
    assert np.isclose(dents.depth_for(2 * np.pi * R * SY * 5e-4), 5e-4)


def test_dents_keep_the_largest_force_and_add_up_over_spots():
    dents = Dents(R, SY)
    up = np.array([0.0, 0.0, 1.0])
    assert dents.press(up, [1.0]) and dents.n == 1
    deep = dents.deepest
    assert not dents.press(up, [0.5])  # a smaller force on the flat: elastic, no change
    assert dents.deepest == deep
    assert dents.press(up, [2.0]) and np.isclose(dents.deepest, 2 * deep)  # deeper
    assert dents.n == 1
    side = np.array([1.0, 0.0, 0.0])
    assert dents.press(side, [0.3]) and dents.n == 2  # a new spot: a second dent
    assert np.isclose(dents.deepest, 2 * deep)
    dents.reset()
    assert dents.n == 0 and dents.deepest == 0.0


def test_pinch_flattens_the_ellipsoid_along_the_pinch():
    dents = Dents(R, SY)
    y = np.array([0.0, 1.0, 0.0])
    dents.press(np.stack([y, -y]), [3.0, 3.0])
    d = dents.deepest
    axes, rot = dents.ellipsoid()
    k = int(np.argmin(axes))
    assert np.isclose(axes[k], R - d) and np.allclose(np.delete(axes, k), R)
    assert np.isclose(abs(rot[:, k] @ y), 1.0) and np.isclose(np.linalg.det(rot), 1.0)
    assert np.isclose(dents.ellipsoid(min_axis=0.99)[0].min(), 0.99 * R)


def test_bad_clay_parameters():
    with pytest.raises(ValueError, match="yield_stress"):
        Dents(R, 0.0)
    with pytest.raises(ValueError):
        Dents(-1.0, SY)


@pytest.fixture(scope="module")
def nominal():
    return PincherSim(SimConfig(variability=Variability.none()))


def params(sim, t):
    return BallParams(t, BALL_SPECS[t].mass, 0.7, sim.pick_xy.copy(), np.zeros(4), 1.0)


def test_default_grasp_dents_clay_visibly_and_the_geom_shows_it(nominal):
    sim = nominal
    trace = Trace(every=5)
    sim.reset_ball(params(sim, BallType.SOFT_RED), trace=trace)
    g = sim.scene.ball_geom[0]
    assert sim.model.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE
    sim.execute(Action.GRAB_DEFAULT)
    assert sim.damaged and sim.dent_depth > sim.config.visible_dent
    assert sim.model.geom_type[g] == mujoco.mjtGeom.mjGEOM_ELLIPSOID
    size = sim.model.geom_size[g]
    assert size.min() < 0.9 * BALL_RADIUS and size.max() <= BALL_RADIUS + 1e-12
    shape = trace.arrays()["ball_shape"]
    assert shape[0, 0] == int(mujoco.mjtGeom.mjGEOM_SPHERE)
    assert shape[-1, 0] == int(mujoco.mjtGeom.mjGEOM_ELLIPSOID)  # the replay re-renders it
    assert any(text.startswith("damage") for _, text in trace.events)
    sim.reset_ball(params(sim, BallType.SOFT_RED))  # a fresh ball is round again
    assert sim.model.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE and sim.dent_depth == 0.0


def test_hard_balls_stay_elastic(nominal):
    sim = nominal
    sim.reset_ball(params(sim, BallType.HARD_BLACK))
    for a in (Action.GRAB_DEFAULT, Action.MOVE_CENTER, Action.MOVE_BIN1,
              Action.RELEASE_DEFAULT):
        sim.execute(a)
    assert sim.peak_force > 10 and sim.dent_depth == 0.0 and not sim.damaged


def test_gentle_squeeze_dents_below_visible(nominal):
    sim, cfg = nominal, nominal.config
    sim.reset_ball(params(sim, BallType.SOFT_GREEN))
    sim.execute(Action.GRAB_GENTLE)
    expect = cfg.force_gentle / (2 * np.pi * BALL_RADIUS * cfg.yield_stress)
    assert sim.holding() and 0.8 * expect < sim.dent_depth < cfg.visible_dent
