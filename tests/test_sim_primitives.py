"""Motion primitives, measured drops and damage, the runner and the dm_env wrapper."""

from functools import partial

import dm_env
import numpy as np
import pytest

from irl.domains.sorting.vocabulary import (
    N_TIME_BINS,
    Action,
    BallPosition,
    BallType,
    applicable_actions,
    correct_action,
)
from sim.env import SortingEnv
from sim.outcome import Outcome, classify
from sim.pincher_sim import (
    BallParams,
    PincherSim,
    SimConfig,
    Trace,
    Variability,
)
from sim.runner import run_ball
from sim.scene import BALL_SPECS

SEQ = {False: (Action.GRAB_DEFAULT, Action.MOVE_CENTER, Action.MOVE_BIN1, Action.RELEASE_DEFAULT),
       True: (Action.GRAB_GENTLE, Action.MOVE_CENTER, Action.MOVE_BIN1, Action.RELEASE_GENTLE)}


@pytest.fixture(scope="module")
def nominal():
    return PincherSim(SimConfig(variability=Variability.none()))  # no camera noise either


@pytest.fixture(scope="module")
def noisy():
    return PincherSim(SimConfig())


#: pad friction of the slippery-ball tests: 2 x 0.05 x 0.75 N = 0.075 N, about the clay
#: ball's weight (7.5 g), so the gentle squeeze cannot lift it; at the pads' own 0.1 the
#: servos carry it smoothly enough to hold (README "Servos")
ICY_PADS = 0.05


@pytest.fixture(scope="module")
def icy():
    """A nominal sim whose pads are slipperier than the model's (a ball of friction 0.01 then
    meets ICY_PADS: MuJoCo takes the larger of the two)."""
    import mujoco

    sim = PincherSim(SimConfig(variability=Variability.none()))
    pads = [mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_GEOM, f"phantomx_pincher/pad_{s}")
            for s in ("left", "right")]
    sim.model.geom_friction[pads, 0] = ICY_PADS
    return sim


def params(sim, t, friction=0.7):
    return BallParams(t, BALL_SPECS[t].mass, friction, sim.pick_xy.copy(), np.zeros(4), 1.0)


def carry(sim, p, gentle, bin_action=Action.MOVE_BIN1):
    sim.reset_ball(p)
    seq = list(SEQ[gentle])
    seq[2] = bin_action
    results = []
    for a in seq:
        if a not in applicable_actions(sim.state().ball_position, sim.state().holding_ball):
            break
        results.append(sim.execute(a))
    return results


def test_primitives_reach_waypoints(nominal):
    sim, cfg = nominal, nominal.config
    sim.reset_ball(params(sim, BallType.HARD_BLACK))
    targets = {Action.GRAB_DEFAULT: sim.pick_xy, Action.MOVE_CENTER: sim.center_xy,
               Action.MOVE_BIN2: sim.bin_xy[BallPosition.BIN2]}
    expect = {Action.GRAB_DEFAULT: BallPosition.TABLE, Action.MOVE_CENTER: BallPosition.CENTER,
              Action.MOVE_BIN2: BallPosition.BIN2}
    for a, xy in targets.items():
        r = sim.execute(a)
        tool = sim.tool_pos
        assert np.linalg.norm(tool - [*xy, cfg.z_carry]) < 0.003, (a, tool)
        assert r.state.ball_position == expect[a] and r.state.holding_ball
        assert 0.3 <= r.duration <= 1.5 and 0 <= r.state.time_bin < N_TIME_BINS
    r = sim.execute(Action.RELEASE_DEFAULT)
    assert not r.state.holding_ball and r.state.ball_position == BallPosition.BIN2
    assert sim.in_bin() == BallPosition.BIN2
    # bin 1 and the gentle placement's low waypoint
    sim.reset_ball(params(sim, BallType.SOFT_RED))
    for a in (Action.GRAB_GENTLE, Action.MOVE_CENTER, Action.MOVE_BIN1):
        sim.execute(a)
    xy = sim.bin_xy[BallPosition.BIN1]
    assert np.linalg.norm(sim.tool_pos - [*xy, cfg.z_carry]) < 0.003
    trace = Trace(every=1)
    sim.trace = trace
    # closed loop: the gentle release lowers the *ball* centre to z_place, so the tool aims
    # at z_place plus the ball's measured offset below the tool point in the grip
    planned = cfg.z_place + (sim.tool_pos[2] - sim.ball_pos[2])
    sim.execute(Action.RELEASE_GENTLE)
    tool_body = sim.model.site_bodyid[sim.scene.tool_site]
    lowest = trace.arrays()["xpos"][:, tool_body, 2].min()
    # the wrist body sits 0.085 m above the tool point when pointing down
    assert abs(lowest - 0.085 - planned) < 0.003
    assert sim.in_bin() == BallPosition.BIN1 and not sim.damaged


def test_durations_follow_the_paper(nominal):
    sim = nominal
    hard = [r.duration for r in carry(sim, params(sim, BallType.HARD_WHITE), False)]
    soft = [r.duration for r in carry(sim, params(sim, BallType.HARD_WHITE), True)]
    assert hard[:3] == soft[:3]  # the arm takes the same time whatever the grasp
    assert soft[3] > hard[3]  # placing gently is slower than releasing
    t2 = [r.duration for r in carry(sim, params(sim, BallType.HARD_WHITE), False,
                                    Action.MOVE_BIN2)]
    assert t2[2] > hard[2]  # bin 2 is further from the centre


def test_inapplicable_action_raises(nominal):
    sim = nominal
    sim.reset_ball(params(sim, BallType.HARD_BLACK))
    for a in (Action.MOVE_CENTER, Action.MOVE_BIN1, Action.RELEASE_DEFAULT, Action.RELEASE_GENTLE):
        with pytest.raises(ValueError, match="not applicable"):
            sim.execute(a)
    sim.execute(Action.GRAB_DEFAULT)
    with pytest.raises(ValueError):
        sim.execute(Action.GRAB_GENTLE)


@pytest.mark.parametrize("t", [BallType.SOFT_RED, BallType.SOFT_GREEN])
def test_gentle_carries_soft_ball_default_damages_it(nominal, t):
    sim, cfg = nominal, nominal.config
    res = carry(sim, params(sim, t), gentle=True)
    assert len(res) == 4 and not sim.dropped and not sim.damaged
    assert 0 < sim.dent_depth < cfg.visible_dent  # pinched: a dent, but not a visible one
    assert sim.in_bin() == BallPosition.BIN1
    carry(sim, params(sim, t), gentle=False)
    # the deepest dent is F / (2 pi R sigma_y) of the largest contact force (sim/clay.py)
    expect = sim.peak_force / (2 * np.pi * BALL_SPECS[t].radius * cfg.yield_stress)
    assert sim.damaged and abs(sim.dent_depth - expect) < 0.02 * expect
    assert sim.peak_force <= cfg.force_default * 1.05


def test_squeeze_is_the_torque_limit(nominal):
    sim, cfg = nominal, nominal.config
    for action, force in ((Action.GRAB_DEFAULT, cfg.force_default),
                          (Action.GRAB_GENTLE, cfg.force_gentle)):
        sim.reset_ball(params(sim, BallType.HARD_BLACK))
        sim.execute(action)
        assert sim.holding()
        # the jaws stall on the ball: the servo pushes at its torque limit
        assert abs(-sim.data.actuator_force[sim.scene.gripper_actuator] - force) < 1e-6 * force


def test_hard_balls_never_damaged_and_mostly_held(noisy):
    sim = noisy
    rng = np.random.default_rng(0)
    held = 0
    for k in range(20):
        t = (BallType.HARD_BLACK, BallType.HARD_WHITE)[k % 2]
        out = run_ball(sim, t, partial(correct_action, gentle=False), rng)
        assert not out.damaged
        held += not out.dropped
    assert held >= 15


def test_gentle_grasp_slips_where_default_holds(icy):
    # at ICY_PADS the gentle squeeze holds about the ball's weight and lets go in the lift;
    # the default 19 N holds it through the carry
    sim = icy
    slippery = params(sim, BallType.SOFT_RED, friction=0.01)
    carry(sim, slippery, gentle=False)
    assert not sim.dropped and sim.in_bin() == BallPosition.BIN1
    res = carry(sim, slippery, gentle=True)
    assert sim.dropped and any(r.dropped for r in res)
    # one outcome, from where it rests: it fell back from the lift
    c = classify(sim.handling())
    assert c.outcome == Outcome.DROPPED and sim.in_bin() is None
    assert "dropped during GRAB_GENTLE" in c.reason


def test_gentle_grasp_holds_at_the_pads_own_friction(nominal):
    # a ball of friction 0.01 meets the pads' 0.1: 2 x 0.1 x 0.75 N = 0.15 N, twice the clay
    # ball's weight, holds it through the servos' carry
    sim = nominal
    carry(sim, params(sim, BallType.SOFT_RED, friction=0.01), gentle=True)
    assert not sim.dropped and sim.in_bin() == BallPosition.BIN1


def test_drop_is_detected_and_ends_the_ball(icy):
    sim = icy
    icy = params(sim, BallType.SOFT_RED, friction=0.01)  # ICY_PADS then rules
    trace = Trace()
    sim.reset_ball(icy, trace=trace)
    out = None
    for a in SEQ[True]:
        if a not in applicable_actions(sim.state().ball_position, sim.state().holding_ball):
            break
        out = sim.execute(a)
        if out.dropped:
            break
    assert sim.dropped and out.state.ball_position == BallPosition.DROPPED
    assert any(text == "drop" for _, text in trace.events)


def test_trace_arrays(nominal):
    sim = nominal
    trace = Trace(every=10)
    out = run_ball(sim, BallType.SOFT_RED, correct_action, np.random.default_rng(0), trace=trace)
    a = trace.arrays()
    n, nb = len(a["times"]), sim.model.nbody
    assert n > 50 and a["xpos"].shape == (n, nb, 3) and a["xquat"].shape == (n, nb, 4)
    assert a["gripper_force"].shape == (n,) and a["ball_force"].shape == (n, 1)
    assert np.allclose(np.diff(a["times"]), 10 * sim.model.opt.timestep)
    assert len(out.actions) == 4 and len(out.durations) == 4
    assert any("GRAB_GENTLE" in text for _, text in trace.events)


def sort(sim, seed, n_per_type=2):
    """A small seeded sort, ball after ball on one simulator."""
    rng = np.random.default_rng(seed)
    types = [t for t in BallType for _ in range(n_per_type)]
    return [run_ball(sim, types[i], correct_action, rng) for i in rng.permutation(len(types))]


def test_sort_reproducible():
    sim = PincherSim()
    a = sort(sim, seed=3)
    assert np.all(sim.data.warning.number == 0) and np.all(np.isfinite(sim.data.qpos))
    b = sort(PincherSim(), seed=3)
    assert len(a) == 8
    assert sorted(o.ball_type for o in a) == sorted([t for t in BallType for _ in range(2)])
    assert [(o.sorted_bin, o.dropped, o.damaged, o.peak_force) for o in a] == \
        [(o.sorted_bin, o.dropped, o.damaged, o.peak_force) for o in b]
    for o in a:
        assert o.dropped or o.sorted_bin in (BallPosition.BIN1, BallPosition.BIN2)
        assert o.damaged == (o.ball_type.soft and o.dent_depth > sim.config.visible_dent)


def test_dm_env_episode():
    env = SortingEnv(seed=0, ball_types=(BallType.HARD_WHITE,),
                     config=SimConfig(variability=Variability.none()))
    ts = env.reset()
    assert ts.first() and ts.observation["ball_position"] == BallPosition.TABLE
    spec = env.observation_spec()
    for k, v in ts.observation.items():
        spec[k].validate(v)
    ts = env.step(Action.RELEASE_DEFAULT)  # not applicable: no-op
    assert ts.mid() and ts.observation["ball_position"] == BallPosition.TABLE
    for a in SEQ[False]:
        ts = env.step(int(a))
    assert ts.step_type == dm_env.StepType.LAST
    assert ts.observation["ball_position"] == BallPosition.BIN1
    assert env.action_spec().num_values == 7
