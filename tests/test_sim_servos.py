"""The AX-12A servo model: the physics caps joint speed and torque; goals are quantised; the
squeeze is the torque-limit register."""

import mujoco
import numpy as np
import pytest

from irl.domains.sorting.vocabulary import BallType
from sim.ik import PINCHER_XML
from sim.pincher_sim import POSITION_STEP, PincherSim, quantise, squeeze
from sim.scene import build_scene

NO_LOAD = 6.18  # rad/s, AX-12A at 12 V (ROBOTIS e-manual)


def _arm(m):
    joints = m.actuator_trnid[:4, 0]
    return m.jnt_dofadr[joints], m.jnt_qposadr[joints], m.jnt_range[joints]


def test_actuators_are_speed_and_torque_limited_servos():
    m = mujoco.MjModel.from_xml_path(str(PINCHER_XML))
    assert np.allclose(m.actuator_ctrlrange[:4], [-NO_LOAD, NO_LOAD])
    assert np.allclose(m.actuator_forcerange[:4], [-1.5, 1.5])  # stall torque, N m
    # gripper: opening speed = 2 jaws x 6.18 rad/s x 7.8 mm crank; squeeze = 20 % of stall
    assert np.allclose(m.actuator_ctrlrange[4], [-0.0964, 0.0964], atol=1e-4)
    assert np.isclose(m.actuator_forcerange[4, 1], squeeze(204), rtol=2e-3)


def test_random_controls_never_beat_the_no_load_speed():
    """Random speed commands, also far beyond the range, with contacts off (an impact is not
    the servo's doing): the physics keeps every arm joint near 6.18 rad/s."""
    m = mujoco.MjModel.from_xml_path(str(PINCHER_XML))
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    dof, _, _ = _arm(m)
    rng = np.random.default_rng(0)
    lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
    vmax = 0.0
    for i in range(6000):
        if i % 40 == 0:
            d.ctrl[:] = rng.uniform(3 * lo, 3 * hi)
        mujoco.mj_step(m, d)
        vmax = max(vmax, float(np.abs(d.qvel[dof]).max()))
    assert np.all(d.warning.number == 0)
    # torque-saturated joints drive each other through the arm's inertia coupling: a few %
    print(f"max |qvel| {vmax:.3f} rad/s under random controls")
    assert NO_LOAD * 0.9 < vmax < NO_LOAD * 1.15


def test_full_scene_random_controls_are_stable():
    """Seeded random controls on the full scene (arm hitting table, bins and balls): no
    MuJoCo warning, finite state."""
    s = build_scene(list(BallType))
    m, d = s.model, mujoco.MjData(s.model)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    rng = np.random.default_rng(1)
    lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
    for i in range(4000):
        if i % 25 == 0:
            d.ctrl[:] = rng.uniform(2 * lo, 2 * hi)
        mujoco.mj_step(m, d)
    assert np.all(d.warning.number == 0), d.warning.number
    assert np.all(np.isfinite(d.qpos))


def test_primitives_stay_within_the_speed_limit():
    from functools import partial

    from irl.domains.sorting.vocabulary import correct_action
    from sim.pincher_sim import Trace
    from sim.runner import run_ball

    sim = PincherSim()
    dof, _, _ = _arm(sim.model)
    rng = np.random.default_rng(0)
    trace = Trace(every=1)
    run_ball(sim, BallType.HARD_WHITE, partial(correct_action, gentle=False), rng, trace=trace)
    qvel = np.diff(trace.arrays()["qpos"][:, sim.scene.arm_qpos], axis=0) / sim.model.opt.timestep
    assert np.abs(qvel).max() <= NO_LOAD * 1.01
    assert np.all(sim.data.warning.number == 0)


def test_goals_are_quantised_to_the_register():
    q = np.array([0.1, -1.234567, 2.0])
    g = quantise(q)
    assert np.allclose(g / POSITION_STEP, np.round(g / POSITION_STEP))
    assert np.all(np.abs(g - q) <= POSITION_STEP / 2 + 1e-12)
    assert np.isclose(np.rad2deg(POSITION_STEP), 0.29, atol=0.005)


def test_squeeze_of_the_torque_register():
    # 1023 = full stall torque 1.5 N m through two 7.8 mm cranks
    assert np.isclose(squeeze(1023), 1.5 / (2 * 0.0078))
    assert squeeze(0) == 0.0 and squeeze(8) < squeeze(204)
    with pytest.raises(ValueError, match="0..1023"):
        squeeze(1024)
    with pytest.raises(TypeError):
        squeeze(10.5)
