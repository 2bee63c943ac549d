"""Analytic IK of the Pincher against MuJoCo's forward kinematics."""

import mujoco
import numpy as np
import pytest

from sim import ik
from sim.scene import PINCHER_XML


@pytest.fixture(scope="module")
def fk():
    m = mujoco.MjModel.from_xml_path(str(PINCHER_XML))
    d = mujoco.MjData(m)
    tool = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tool")

    def f(q):
        d.qpos[:4] = q
        mujoco.mj_kinematics(m, d)
        return d.site_xpos[tool].copy(), d.site_xmat[tool].reshape(3, 3).copy()

    return f


def test_forward_matches_mujoco(fk):
    rng = np.random.default_rng(0)
    for _ in range(100):
        q = rng.uniform(ik.LOWER, ik.UPPER)
        np.testing.assert_allclose(ik.forward(q), fk(q)[0], atol=1e-12)


def test_ik_round_trip_over_workspace(fk):
    rng = np.random.default_rng(1)
    n_ok = 0
    for _ in range(400):
        r, yaw, z = rng.uniform(0.08, 0.22), rng.uniform(-2.5, 2.5), rng.uniform(0.005, 0.12)
        target = np.array([r * np.cos(yaw), r * np.sin(yaw), z])
        try:
            q = ik.solve(target)
        except ValueError:
            continue
        n_ok += 1
        assert np.all(q >= ik.LOWER - 1e-9) and np.all(q <= ik.UPPER + 1e-9)
        pos, mat = fk(q)
        assert np.linalg.norm(pos - target) < 1e-3
        assert mat[:, 2] @ np.array([0, 0, -1.0]) > 1 - 1e-9  # tool axis points down
    assert n_ok > 300


def test_ik_rejects_unreachable():
    with pytest.raises(ValueError, match="reach"):
        ik.solve([0.5, 0.0, 0.0])
    with pytest.raises(ValueError, match="finite"):
        ik.solve([np.nan, 0.0, 0.0])


def test_ik_reads_the_model():
    """The IK's geometry is pincher.xml's; its solutions stay those of the hand-typed chain
    (shoulder 0.14 m, links 0.105 / 0.105 / 0.085 m) it replaced."""
    m = mujoco.MjModel.from_xml_path(str(PINCHER_XML))
    j = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in ik.JOINT_NAMES]
    np.testing.assert_array_equal(np.stack([ik.LOWER, ik.UPPER], 1), m.jnt_range[j])
    reference = {  # pick spot at grasp height, above bin 1 at carry height, bin 2 placement
        (0.138564, -0.08, 0.011): [-0.5235989774905888, 1.17948365725635, 1.319357939694922,
                                   0.6427510566385206],
        (0.058143, 0.159748, 0.08): [1.2217333340746501, 0.812314837134017, 1.224938623051342,
                                     1.1043391934044342],
        (-0.071845, 0.154072, 0.015): [2.0071288876571187, 1.2131263948299225,
                                       1.1775220838864877, 0.7509441748733829],
    }
    for target, q in reference.items():
        np.testing.assert_allclose(ik.solve(target), q, rtol=0, atol=1e-12)
