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
        t = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TENDON, f"{name}_drive")
        assert m.tendon_frictionloss[t] == pytest.approx(1.5)  # AX-12A stall: the drive's bound
    pad = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "pad_left")
    np.testing.assert_allclose(m.geom_solref[pad], [0.004, 1])
    assert m.geom_condim[pad] == 4
    # the moving arm: pan link, two arm links, wrist + gripper servo, two fingers (public model)
    pan = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "pan_link")
    assert m.body_subtreemass[pan] == pytest.approx(sum(v[0] for k, v in PUBLIC.items()
                                                        if k != "base"), rel=1e-6)


#: phantomx_pincher model.sdf (BSD-3-Clause): mass (kg), COM (m), inertia about the COM
#: (ixx, iyy, izz, ixy, ixz, iyz; kg m^2), rotated into pincher.xml's link frames
PUBLIC = {
    "base": (0.78140, (0.0298, 0, 0.0173), (7.1530e-3, 4.6873e-3, 1.08280e-2, 1.3359e-6,
                                            4.0468e-4, -3.940e-7)),
    "pan_link": (0.087772, (-5.6e-7, 3.920e-4, 0.020549),
                 (2.63349e-5, 2.26011e-5, 1.38645e-5, -6.82e-10, -2.07e-10, 3.0157e-7)),
    "shoulder_link": (0.123527, (-1.214e-4, 2.859e-4, 0.071335),
                      (1.11266e-4, 9.91724e-5, 2.71390e-5, -3.45e-9, 4.0295e-7, -1.4837e-7)),
    "elbow_link": (0.123527, (-1.214e-4, 2.859e-4, 0.071335),
                   (1.11266e-4, 9.91724e-5, 2.71390e-5, -3.45e-9, 4.0295e-7, -1.4837e-7)),
    "wrist_link": (0.114089, (-0.009296, -5.5e-7, 0.043026),
                   (4.39889e-5, 5.00464e-5, 3.80092e-5, -4.46e-10, 3.42278e-6, -5.42e-10)),
    "finger_left": (0.0098433, (0, 0.0079, -0.0096),
                    (1.59555e-6, 1.82291e-6, 1.02622e-6, 0, 0, 3.4990e-7)),
    "finger_right": (0.0098433, (0, -0.0079, -0.0096),
                     (1.59555e-6, 1.82291e-6, 1.02622e-6, 0, 0, -3.4990e-7)),
}


def _inertia(m, b):
    """Full inertia tensor of body ``b`` about its COM, in the body frame."""
    r = np.zeros(9)
    mujoco.mju_quat2Mat(r, m.body_iquat[b])
    r = r.reshape(3, 3)
    return r @ np.diag(m.body_inertia[b]) @ r.T


def _tensor(i6):
    xx, yy, zz, xy, xz, yz = i6
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


@pytest.fixture(scope="module")
def model():
    return mujoco.MjModel.from_xml_path(str(PINCHER_XML))


def _body(m, name):
    return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)


def test_masses_and_inertias_are_the_public_models(model):
    for name, (mass, com, i6) in PUBLIC.items():
        b = _body(model, name)
        assert model.body_mass[b] == pytest.approx(mass, rel=1e-9), name
        np.testing.assert_allclose(model.body_ipos[b], com, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(_inertia(model, b), _tensor(i6), rtol=1e-6, atol=1e-15,
                                   err_msg=name)


def test_urdf_inertials_match_mujoco(model):
    urdf = yourdfpy.URDF.load(str(MODEL_DIR / "pincher.urdf"), load_meshes=False)
    for name in PUBLIC:
        link = urdf.link_map["base_link" if name == "base" else name]
        b = _body(model, name)
        assert link.inertial.mass == pytest.approx(model.body_mass[b], rel=1e-9)
        np.testing.assert_allclose(link.inertial.origin[:3, 3], model.body_ipos[b], atol=1e-12)
        np.testing.assert_allclose(link.inertial.origin[:3, :3], np.eye(3), atol=1e-12)
        np.testing.assert_allclose(link.inertial.inertia, _inertia(model, b), rtol=1e-6,
                                   atol=1e-15)


def _robot_geoms(m, group):
    return [g for g in range(m.ngeom) if m.geom_group[g] == group and m.geom_bodyid[g] > 0]


def test_menagerie_layout(model):
    """Visual geoms in group 2 collide with nothing; collision geoms in group 3; one default
    class per joint holds its range, damping, armature and frictionloss."""
    m = model
    visual, collision = _robot_geoms(m, 2), _robot_geoms(m, 3)
    assert len(visual) >= 20 and len(collision) >= 15
    assert len(visual) + len(collision) == m.ngeom - int((m.geom_bodyid == 0).sum())
    for g in visual:
        assert m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0
    for g in collision:
        assert m.geom_contype[g] and m.geom_conaffinity[g]
    meshes = {int(m.geom_dataid[g]) for g in visual if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH}
    assert meshes == set(range(m.nmesh))  # every generated part is drawn
    spec = mujoco.MjSpec.from_file(str(PINCHER_XML))
    for j in ("pan", "shoulder", "elbow", "wrist", "finger_left", "finger_right"):
        d = spec.find_default(j if not j.startswith("finger") else "finger").joint
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)
        np.testing.assert_array_equal(m.jnt_range[jid], d.range)
        dof = m.jnt_dofadr[jid]
        np.testing.assert_array_equal(
            [m.dof_damping[dof], m.dof_armature[dof], m.dof_frictionloss[dof]],
            [np.ravel(d.damping)[0], d.armature, d.frictionloss])


def test_visuals_lie_inside_the_collision_geometry(model):
    """Every vertex of every visual geom is inside one of its body's collision boxes (1 mm):
    what is drawn is what collides (no link passes visibly into a bin wall)."""
    m = model
    for g in _robot_geoms(m, 2):
        b = m.geom_bodyid[g]
        r = np.zeros(9)
        mujoco.mju_quat2Mat(r, m.geom_quat[g])
        if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
            k = m.geom_dataid[g]
            v = m.mesh_vert[m.mesh_vertadr[k]:m.mesh_vertadr[k] + m.mesh_vertnum[k]]
        else:
            assert m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
            v = np.array(np.meshgrid(*[[-s, s] for s in m.geom_size[g]])).reshape(3, -1).T
        v = v @ r.reshape(3, 3).T + m.geom_pos[g]
        inside = np.zeros(len(v), dtype=bool)
        for c in _robot_geoms(m, 3):
            if m.geom_bodyid[c] != b:
                continue
            assert m.geom_type[c] == mujoco.mjtGeom.mjGEOM_BOX
            rc = np.zeros(9)
            mujoco.mju_quat2Mat(rc, m.geom_quat[c])
            local = (v - m.geom_pos[c]) @ rc.reshape(3, 3)
            inside |= np.all(np.abs(local) <= m.geom_size[c] + 1e-3, axis=1)
        assert inside.all(), (mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b), g)


def test_pads_are_the_full_finger_face_and_visible(model):
    """Each pad is a 23 mm wide collision box with a visual twin (same box, same place, a
    default-visible group): a held ball touches what a render shows."""
    m = model
    for side in ("left", "right"):
        pad = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"pad_{side}")
        assert m.geom_group[pad] == 3 and 2 * m.geom_size[pad, 0] == pytest.approx(0.023)
        twins = [g for g in _robot_geoms(m, 2) if m.geom_bodyid[g] == m.geom_bodyid[pad]
                 and m.geom_type[g] == m.geom_type[pad]
                 and np.array_equal(m.geom_size[g], m.geom_size[pad])
                 and np.array_equal(m.geom_pos[g], m.geom_pos[pad])
                 and np.array_equal(m.geom_quat[g], m.geom_quat[pad])]
        assert len(twins) == 1 and m.geom_group[twins[0]] <= 2
        assert m.geom_matid[twins[0]] == m.geom_matid[pad]


def test_self_collision_excludes_only_parent_child(model):
    m = model
    pairs = {(int(s) >> 16, int(s) & 0xFFFF) for s in m.exclude_signature}
    assert len(pairs) == 6
    for b1, b2 in pairs:
        assert m.body_parentid[b2] == b1 or m.body_parentid[b1] == b2
    d = mujoco.MjData(m)
    for q in (None, np.zeros(m.nq)):
        if q is None:
            mujoco.mj_resetDataKeyframe(m, d, 0)
        else:
            d.qpos[:] = q
            d.qpos[4:] = 0.0155  # gripper open
        mujoco.mj_forward(m, d)
        assert d.ncon == 0  # no link touches another at home or straight up
    # a folded pose where the forearm comes down onto the base: a self-contact is found
    d.qpos[:4] = (0, 0, 2.38, 1.68)
    mujoco.mj_forward(m, d)
    assert d.ncon > 0


def test_arm_collides_with_balls_and_bins():
    s = build_scene([BallType.SOFT_RED])
    m = s.model
    wall = [g for g in range(m.ngeom) if m.geom_bodyid[g] == mujoco.mj_name2id(
        m, mujoco.mjtObj.mjOBJ_BODY, "bin1")]
    others = {"ball": [int(s.ball_geom[0])], "bin": wall,
              "table": [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "table")]}
    arm = [g for g in range(m.ngeom) if m.geom_group[g] == 3
           and mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[g]).startswith(
               "phantomx_pincher/")]
    assert len(arm) >= 15
    for what, geoms in others.items():
        for a in arm:
            for g in geoms:
                assert (m.geom_contype[a] & m.geom_conaffinity[g]) or (
                    m.geom_contype[g] & m.geom_conaffinity[a]), (what, a, g)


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


def test_pads_show_in_a_default_render():
    """With MuJoCo's default geom groups (0-2 drawn), both pads appear in a close-up."""
    m = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_forward(m, d)
    pads = [g for g in range(m.ngeom) if m.geom_group[g] <= 2
            and m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
            and mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_MATERIAL, m.geom_matid[g]) == "pad"]
    assert len(pads) == 2
    cam = mujoco.MjvCamera()
    cam.lookat[:] = d.site_xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tool")]
    cam.distance, cam.elevation = 0.12, -10.0
    cam.azimuth = np.degrees(d.qpos[0]) + 15.0  # across the jaws
    with mujoco.Renderer(m, 240, 320) as r:
        r.enable_segmentation_rendering()
        r.update_scene(d, cam)
        seg = r.render()
    seen = set(seg[..., 0][seg[..., 1] == mujoco.mjtObj.mjOBJ_GEOM].ravel().tolist())
    assert set(pads) <= seen
