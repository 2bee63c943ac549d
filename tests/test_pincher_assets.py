"""The Pincher's visual meshes: the committed files are what the generator writes, sized as
published (ROBOTIS AX-12A e-manual, phantomx_pincher / turtlebot_arm part sizes)."""

import numpy as np
import pytest
import trimesh

from models.pincher import generate_assets as ga


def test_committed_assets_are_the_generated_ones(tmp_path):
    paths = ga.write_assets(tmp_path)
    assert {p.name for p in ga.ASSET_DIR.glob("*.stl")} == {p.name for p in paths}
    for p in paths:
        assert p.read_bytes() == (ga.ASSET_DIR / p.name).read_bytes(), p.name
    assert sum(p.stat().st_size for p in paths) < 200_000


def test_committed_urdf_is_written_from_the_mjcf():
    assert ga.urdf_text() == ga.PINCHER_URDF.read_text()


def test_generation_is_deterministic():
    for build in ga.PARTS.values():
        assert ga.stl_bytes(build()) == ga.stl_bytes(build())


@pytest.mark.parametrize(("name", "extents"), [
    ("ax12a", (0.032, 0.040, 0.050)),  # ROBOTIS AX-12A: 32 x 50 x 40 mm over the horns
    ("f10", (0.025, 0.038, 0.004)),
    ("f3", (0.025, 0.038, 0.009)),
    ("gripper_base", (0.040, 0.075, 0.002)),
])
def test_part_sizes(name, extents):
    mesh = trimesh.load(ga.ASSET_DIR / f"{name}.stl")
    np.testing.assert_allclose(mesh.extents, extents, atol=1e-6)
    assert mesh.volume > 0  # closed parts, normals outward


def test_ax12a_horn_axis_and_brackets():
    servo = trimesh.load(ga.ASSET_DIR / "ax12a.stl")
    lo, hi = servo.bounds
    # horn axis at the origin, 11.5 mm from the body's end (50 - 38.5 mm)
    assert hi[2] == pytest.approx(0.0115, abs=1e-6) and lo[2] == pytest.approx(-0.0385, abs=1e-6)
    for name, top in (("f2", 0.0265), ("f4", 0.0525)):
        b = trimesh.load(ga.ASSET_DIR / f"{name}.stl").bounds
        assert b[1, 2] == pytest.approx(top, abs=1e-6)
        assert b[0, 2] == pytest.approx(-0.011, abs=1e-6)
        # the arms clear the servo's horns (40 mm over both)
        assert b[1, 1] - b[0, 1] > 0.040


def test_finger_face():
    finger = trimesh.load(ga.ASSET_DIR / "finger.stl")
    lo, hi = finger.bounds
    assert hi[0] - lo[0] == pytest.approx(0.023, abs=1e-6)  # contact face width
    assert lo[1] == pytest.approx(ga.PAD_T, abs=1e-6)  # the pad lies in front, y in [0, PAD_T]
    # open (15.5 mm from the centre) the finger reaches 25.5 mm: the gripper fits a 70 mm bin
    assert hi[1] == pytest.approx(0.010, abs=1e-6)
    assert hi[2] == pytest.approx(ga.FINGER_TIP, abs=1e-6)
