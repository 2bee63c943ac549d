"""The Pincher MJCF/URDF: structure, URDF <-> MJCF kinematics, Menagerie-style stability."""

import mujoco
import numpy as np
import pytest
import yourdfpy

from irl.domains.sorting.vocabulary import BallType
from sim.scene import MODEL_DIR, PINCHER_XML, SCENE_XML, build_scene

LINKS = ["pan_link", "shoulder_link", "elbow_link", "wrist_link", "finger_left", "finger_right"]


def test_pincher_model_settings():
    m = mujoco.MjModel.from_xml_path(str(PINCHER_XML))
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert m.opt.impratio == pytest.approx(10)
    assert m.opt.enableflags & mujoco.mjtEnableBit.mjENBL_SLEEP
    assert m.nkey == 1 and mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "home") == 0
    for name in ("pan", "shoulder", "elbow", "wrist"):
        a = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
        np.testing.assert_allclose(m.actuator_forcerange[a], [-1.5, 1.5])  # AX-12A stall
    pad = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "pad_left")
    np.testing.assert_allclose(m.geom_solref[pad], [0.004, 1])
    assert m.geom_condim[pad] == 4
    # arm of ~0.36 kg + base (turtlebot_arm URDF)
    assert 0.3 < m.body_subtreemass[1] < 0.55


def test_urdf_fk_matches_mujoco():
    urdf = yourdfpy.URDF.load(str(MODEL_DIR / "pincher.urdf"))
    m = mujoco.MjModel.from_xml_path(str(PINCHER_XML))
    d = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    jid = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in
           ("pan", "shoulder", "elbow", "wrist", "finger_left", "finger_right")]
    lo, hi = m.jnt_range[jid[:5], 0], m.jnt_range[jid[:5], 1]
    tool = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tool")
    for _ in range(50):
        q = rng.uniform(lo, hi)
        urdf.update_cfg(q)
        d.qpos[[m.jnt_qposadr[j] for j in jid]] = [*q, q[4]]
        mujoco.mj_kinematics(m, d)
        for link in LINKS:
            T = urdf.get_transform(link, "base_link")
            b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, link)
            np.testing.assert_allclose(d.xpos[b], T[:3, 3], atol=1e-9)
            np.testing.assert_allclose(d.xmat[b].reshape(3, 3), T[:3, :3], atol=1e-9)
        T = urdf.get_transform("tool", "base_link")
        np.testing.assert_allclose(d.site_xpos[tool], T[:3, 3], atol=1e-9)


@pytest.mark.parametrize("source", ["scene_xml", "built_24"])
def test_scene_stable_under_random_controls(source):
    if source == "scene_xml":
        m = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    else:
        m = build_scene([t for t in BallType for _ in range(6)]).model
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    rng = np.random.default_rng(1)
    lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
    for _ in range(20):
        d.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(m, d, nstep=100)
    assert np.all(d.warning.number == 0), d.warning.number
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))


def test_resting_balls_sleep():
    m = build_scene([BallType.HARD_BLACK] * 8).model
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_step(m, d, nstep=1500)
    assert d.ntree_awake <= 1  # only the actuated arm stays awake


def test_ball_and_bin_facts_come_from_arena():
    """sim/scene.py reads the balls from arena.xml; SimConfig's bin footprint matches it."""
    from sim.pincher_sim import SimConfig
    from sim.scene import BALL_SPECS, BIN_FLOOR_TOP

    m = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    for t, spec in BALL_SPECS.items():
        b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"ball_{t.name.lower()}")
        g = m.body_geomadr[b]
        assert m.body_mass[b] == spec.mass and m.geom_size[g, 0] == spec.radius
        assert mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_MATERIAL, m.geom_matid[g]) == spec.material
        np.testing.assert_array_equal(m.geom_solimp[g], spec.solimp)
        assert spec.mass > (0.006 if t.soft else 0.004) and spec.radius == 0.01
    cfg = SimConfig()
    for k in ("bin1", "bin2"):
        floor = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"{k}_floor")
        assert m.geom_pos[floor, 2] + m.geom_size[floor, 2] == BIN_FLOOR_TOP
        body = m.geom_bodyid[floor]
        walls = [g for g in range(m.ngeom) if m.geom_bodyid[g] == body and g != floor]
        inner = min(abs(m.geom_pos[g, 0]) - m.geom_size[g, 0] for g in walls
                    if m.geom_pos[g, 0] != 0)
        assert abs(inner - cfg.bin_half_inner) < 1e-12
