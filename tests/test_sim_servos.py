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


def _random_speed_peak(timestep: float, limits: bool, seed: int = 0,
                       seconds: float = 12.0) -> float:
    """Peak arm joint speed under seeded random speed commands (up to 3x the range, a new one
    every 80 ms) with contacts off (an impact is not the servo's doing); zero warnings."""
    m = mujoco.MjModel.from_xml_path(str(PINCHER_XML))
    m.opt.timestep = timestep
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    if not limits:  # a joint-limit stop is an impact too
        m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_LIMIT
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    dof, _, _ = _arm(m)
    rng = np.random.default_rng(seed)
    lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
    every = int(round(0.08 / timestep))
    vmax = 0.0
    for i in range(int(round(seconds / timestep))):
        if i % every == 0:
            d.ctrl[:] = rng.uniform(3 * lo, 3 * hi)
        mujoco.mj_step(m, d)
        vmax = max(vmax, float(np.abs(d.qvel[dof]).max()))
    assert np.all(d.warning.number == 0), d.warning.number
    return vmax


def test_back_emf_is_the_motor_line():
    """Joint damping = stall torque / no-load speed (the DC motor line), so full drive settles
    at the no-load speed."""
    m = mujoco.MjModel.from_xml_path(str(PINCHER_XML))
    dof, _, _ = _arm(m)
    assert np.allclose(m.dof_damping[dof], 1.5 / NO_LOAD, atol=1e-4)
    assert np.allclose(m.actuator_forcerange[:4, 1] / m.dof_damping[dof], NO_LOAD, rtol=1e-4)


def test_unloaded_joint_settles_on_the_motor_line():
    """The pan joint (vertical axis, no gravity) under a full-speed command settles where the
    loop's drive equals the damping: kv (6.18 - w) = D w (README "Servos")."""
    m = mujoco.MjModel.from_xml_path(str(PINCHER_XML))
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT | mujoco.mjtDisableBit.mjDSBL_LIMIT
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    dof, qadr, _ = _arm(m)
    hold = d.qpos[qadr[1:]].copy()
    d.ctrl[0] = 10 * NO_LOAD  # clamped to the range
    for _ in range(1000):
        d.ctrl[1:4] = 50.0 * (hold - d.qpos[qadr[1:]])  # the other joints hold their pose
        mujoco.mj_step(m, d)
    kv, damping = m.actuator_gainprm[0, 0], m.dof_damping[dof[0]]
    assert np.isclose(d.qvel[dof[0]], kv * NO_LOAD / (kv + damping), rtol=1e-3)


def test_random_controls_never_beat_the_no_load_speed():
    """The servo model caps speed: at 6.18 rad/s the joint damping (back-EMF) already brakes
    with the stall torque, so only a larger external torque (the other links' inertia) pushes
    a joint past it. With the speed loop resolved (0.5 ms step, about I/kv of the lightest
    joint) and joint limits off (a limit stop is an impact) random commands stay within 1 %
    of 6.18 rad/s (README "Servos")."""
    vmax = _random_speed_peak(0.0005, limits=False)
    print(f"max |qvel| {vmax:.4f} rad/s under random controls (0.5 ms step, seed 0)")
    assert NO_LOAD * 0.95 < vmax <= NO_LOAD * 1.01


@pytest.mark.slow
def test_random_controls_over_seeds():
    """Seeds 0-11: within 1 % at 0.5 ms; at the model's 2 ms step, with joint limits on, a
    torque-saturated step is explicit in ``implicitfast`` and the peak goes a few % over."""
    fine = max(_random_speed_peak(0.0005, limits=False, seed=k) for k in range(12))
    coarse = max(_random_speed_peak(0.002, limits=True, seed=k) for k in range(12))
    print(f"max |qvel| over seeds 0-11: {fine:.4f} rad/s (0.5 ms, limits off), "
          f"{coarse:.4f} rad/s (2 ms, limits on)")
    assert fine <= NO_LOAD * 1.01
    assert coarse <= NO_LOAD * 1.07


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
