"""Write the Pincher's visual meshes (binary STL, metres) from published part dimensions,
and ``pincher.urdf`` from ``pincher.xml``.

``python -m models.pincher.generate_assets [--out DIR] [--urdf PATH]`` (defaults:
``models/pincher/assets`` and ``models/pincher/pincher.urdf``).
Every part is a union of trimesh boxes and cylinders sized from the numbers in
``models/pincher/README.md`` (ROBOTIS AX-12A e-manual; the turtlebot_arm and
phantomx_pincher descriptions). Vertices are rounded to 1 um so the files are the same byte
for byte on every machine; ``tests/test_pincher_assets.py`` regenerates both and compares.

Part frames (what ``pincher.xml`` places):

- ``ax12a``: origin on the horn axis, midway between the two horns; axis along +y; the
  body hangs along -z (the horn sits 11.5 mm from the body's end).
- ``f2`` / ``f4``: U brackets; origin on the axis of the servo they hug, arms along -z/+z
  around it, the cross plate at the top (+z).
- ``f3`` / ``f10``: plates; origin at the centre of the bottom face, +z up.
- ``gripper_base``: the plate the fingers slide under; origin at its centre.
- ``finger``: the left finger (slides along +y to open); origin on the contact face at the
  tool point's height; the jaw lies at y >= 0, +z points to the finger tip.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import trimesh

ASSET_DIR = Path(__file__).resolve().parent / "assets"

# ---- published dimensions (m), see README.md "Where the numbers come from"
AX12_W, AX12_D_BODY, AX12_H = 0.032, 0.038, 0.050  # width, body depth (horn axis), height
AX12_D = 0.040  # depth over both horns (ROBOTIS: 32 x 50 x 40 mm)
AX12_AXIS_FROM_END = 0.0115  # horn axis to the near end: 50 - 38.5 mm (turtlebot_arm AX12_HEIGHT)
HORN_RADIUS = 0.0095  # horn disc (visual only)
BRACKET_T = 0.002  # bracket sheet thickness (visual only)
F2 = (0.025, 0.0375, 0.011)  # width, height, reach below the axis (phantomx_pincher box)
F4 = (0.028, 0.0635, 0.011)  # width, height (0.0525 above the axis + 0.011 below)
F3 = (0.025, 0.038, 0.009)  # width, depth, height
F10 = (0.025, 0.038, 0.004)
GRIPPER_PLATE = (0.040, 0.075, 0.002)
FINGER_W = 0.023  # contact face width (phantomx_pincher finger mesh, about 23 mm)
FINGER_LEN = 0.0255  # jaw below the gripper plate
FINGER_JAW_T = 0.003  # jaw plate thickness behind the pad
FINGER_SLIDER = (0.010, 0.006)  # slider block under the plate: depth from the face, height
PAD_T = 0.002  # rubber pad on the contact face
FINGER_TIP = 0.007  # finger tip below the tool point (4 mm above the table at the pinch)
SECTIONS = 32  # cylinder facets


def _box(size, centre) -> trimesh.Trimesh:
    return trimesh.creation.box(extents=size, transform=trimesh.transformations.translation_matrix(
        centre))


def _cyl_y(radius: float, length: float, centre) -> trimesh.Trimesh:
    """A cylinder whose axis is +y."""
    t = trimesh.transformations.translation_matrix(centre) @ \
        trimesh.transformations.rotation_matrix(-np.pi / 2, [1, 0, 0])
    return trimesh.creation.cylinder(radius=radius, height=length, sections=SECTIONS, transform=t)


def ax12a() -> trimesh.Trimesh:
    """AX-12A body (32 x 38 x 50 mm) with the output horn and the idler horn (40 mm over both)."""
    body = _box((AX12_W, AX12_D_BODY, AX12_H), (0, 0, AX12_AXIS_FROM_END - AX12_H / 2))
    horn_t = (AX12_D - AX12_D_BODY) / 2
    y = AX12_D_BODY / 2 + horn_t / 2
    return _union([body, _cyl_y(HORN_RADIUS, horn_t, (0, y, 0)),
                   _cyl_y(HORN_RADIUS, horn_t, (0, -y, 0))])


def _u_bracket(width: float, height: float, below: float) -> trimesh.Trimesh:
    """Two arms either side of a servo (inner faces on its horns) and a cross plate on top."""
    y = AX12_D / 2 + BRACKET_T / 2
    zc = (height - 2 * below) / 2  # arms run from -below to height - below
    arms = [_box((width, BRACKET_T, height), (0, s * y, zc)) for s in (1, -1)]
    top = _box((width, AX12_D + 2 * BRACKET_T, BRACKET_T),
               (0, 0, height - below - BRACKET_T / 2))
    bosses = [_cyl_y(HORN_RADIUS, BRACKET_T, (0, s * y, 0)) for s in (1, -1)]
    return _union([*arms, top, *bosses])


def f2() -> trimesh.Trimesh:
    """Bioloid F2 U bracket (wrist), 25 mm wide, 37.5 mm from 11 mm below the axis."""
    return _u_bracket(*F2)


def f4() -> trimesh.Trimesh:
    """Bioloid F4 long U bracket (upper arm, forearm), 28 mm wide, top 52.5 mm above the axis."""
    return _u_bracket(*F4)


def f3() -> trimesh.Trimesh:
    """Bioloid F3 plate bracket (25 x 38 mm, 9 mm over its two flanges)."""
    w, d, h = F3
    plate = _box((w, d, BRACKET_T), (0, 0, BRACKET_T / 2))
    flanges = [_box((w, BRACKET_T, h), (0, s * (d / 2 - BRACKET_T / 2), h / 2)) for s in (1, -1)]
    return _union([plate, *flanges])


def f10() -> trimesh.Trimesh:
    """Bioloid F10 spacer plate (25 x 38 x 4 mm)."""
    w, d, h = F10
    return _box((w, d, h), (0, 0, h / 2))


def gripper_base() -> trimesh.Trimesh:
    """Gripper base plate (40 x 75 x 2 mm)."""
    return _box(GRIPPER_PLATE, (0, 0, 0))


def finger() -> trimesh.Trimesh:
    """Left finger: a 23 mm wide jaw behind the contact face and its slider block; the pad
    itself is a separate geom (the same box as its collision geom) so the ball touches what
    is drawn."""
    top = FINGER_TIP - FINGER_LEN
    jaw = _box((FINGER_W, FINGER_JAW_T, FINGER_LEN),
               (0, PAD_T + FINGER_JAW_T / 2, top + FINGER_LEN / 2))
    sy, sh = FINGER_SLIDER
    slider = _box((FINGER_W, sy - PAD_T, sh), (0, PAD_T + (sy - PAD_T) / 2, top + sh / 2))
    return _union([jaw, slider])


def _union(parts: list[trimesh.Trimesh]) -> trimesh.Trimesh:
    """Concatenate closed parts (overlaps are hidden inside; no boolean needed for drawing)."""
    return trimesh.util.concatenate(parts)


#: every asset: file stem -> builder
PARTS = {"ax12a": ax12a, "f2": f2, "f3": f3, "f4": f4, "f10": f10,
         "gripper_base": gripper_base, "finger": finger}


def stl_bytes(mesh: trimesh.Trimesh) -> bytes:
    """Binary STL of ``mesh`` with vertices rounded to 1 um (reproducible bytes)."""
    m = trimesh.Trimesh(np.round(mesh.vertices, 6), mesh.faces, process=False)
    return trimesh.exchange.stl.export_stl(m)


def write_assets(out: Path | str = ASSET_DIR) -> list[Path]:
    """Write every part to ``out/<name>.stl``; returns the paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, build in PARTS.items():
        p = out / f"{name}.stl"
        p.write_bytes(stl_bytes(build()))
        paths.append(p)
    return paths


# ---- the URDF, written from the compiled MJCF so the two cannot disagree

PINCHER_XML = Path(__file__).resolve().parent / "pincher.xml"
PINCHER_URDF = PINCHER_XML.with_suffix(".urdf")
_URDF_HEADER = """<?xml version="1.0"?>
<!-- PhantomX Pincher for ROS users, written by generate_assets.py from pincher.xml: the same
     kinematics, masses, inertia tensors, visual meshes and collision boxes. Frames: base_link
     on the table top, +x forward, +z up; q = 0 points the arm straight up. Mesh paths are
     relative to this file. Limits: effort = AX-12A stall torque (N m) / gripper squeeze (N),
     velocity = AX-12A no-load speed (rad/s). -->
<robot name="phantomx_pincher">"""


def _num(values, decimals: int = 9) -> str:
    """Numbers rounded to ``decimals`` places (1 nm, 1 nrad by default: reproducible text)."""
    return " ".join(f"{v:.9g}" for v in np.round(np.asarray(values, dtype=float), decimals) + 0.0)


def _mat(quat) -> np.ndarray:
    import mujoco

    r = np.zeros(9)
    mujoco.mju_quat2Mat(r, np.asarray(quat, dtype=float))
    return r.reshape(3, 3)


def _origin(pos, rot) -> str:
    """URDF origin of a pose (rpy: R = Rz(yaw) Ry(pitch) Rx(roll))."""
    rpy = (np.arctan2(rot[2, 1], rot[2, 2]), np.arcsin(-np.clip(rot[2, 0], -1, 1)),
           np.arctan2(rot[1, 0], rot[0, 0]))
    return f'<origin xyz="{_num(pos)}" rpy="{_num(rpy)}"/>'


def urdf_text(xml: Path | str = PINCHER_XML) -> str:
    """The URDF of the MJCF robot at ``xml`` (links, joints, inertials, group-2 visuals and
    group-3 collision boxes, the ``tool`` site as a fixed link)."""
    import mujoco

    m = mujoco.MjModel.from_xml_path(str(xml))
    obj = mujoco.mjtObj

    def name(kind, i):
        return mujoco.mj_id2name(m, kind, i)

    def link(b):
        return "base_link" if name(obj.mjOBJ_BODY, b) == "base" else name(obj.mjOBJ_BODY, b)

    out = [_URDF_HEADER]
    for i in range(m.nmat):
        out.append(f'  <material name="{name(obj.mjOBJ_MATERIAL, i)}">'
                   f'<color rgba="{" ".join(f"{v:.4g}" for v in m.mat_rgba[i])}"/></material>')
    for b in range(1, m.nbody):
        if name(obj.mjOBJ_BODY, b).endswith("_setpoint"):
            continue  # the servos' speed setpoints are DOFs of the drive, not links
        r = _mat(m.body_iquat[b])
        inertia = r @ np.diag(m.body_inertia[b]) @ r.T
        i6 = [inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2],
              inertia[1, 2]]
        attrs = " ".join(f'{k}="{_num([v], 15)}"' for k, v in
                         zip(("ixx", "iyy", "izz", "ixy", "ixz", "iyz"), i6, strict=True))
        out += [f'  <link name="{link(b)}">',
                f'    <inertial><origin xyz="{_num(m.body_ipos[b])}"/>'
                f'<mass value="{_num([m.body_mass[b]], 12)}"/>',
                f"      <inertia {attrs}/></inertial>"]
        for g in np.flatnonzero(m.geom_bodyid == b):
            pos, rot = m.geom_pos[g].copy(), _mat(m.geom_quat[g])
            if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
                k = m.geom_dataid[g]  # MuJoCo moved the mesh to its inertial frame: undo it
                rot = rot @ _mat(m.mesh_quat[k]).T
                pos = pos - rot @ m.mesh_pos[k]
                geo = f'<mesh filename="assets/{name(obj.mjOBJ_MESH, k)}.stl"/>'
            else:
                geo = f'<box size="{_num(2 * m.geom_size[g])}"/>'
            if m.geom_group[g] == 2:
                mat = name(obj.mjOBJ_MATERIAL, m.geom_matid[g])
                out.append(f"    <visual>{_origin(pos, rot)}<geometry>{geo}</geometry>"
                           f'<material name="{mat}"/></visual>')
            elif m.geom_group[g] == 3:
                out.append(f"    <collision>{_origin(pos, rot)}<geometry>{geo}</geometry>"
                           "</collision>")
        out.append("  </link>")
        for j in np.flatnonzero(m.jnt_bodyid == b):
            hinge = m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
            jn, dof = name(obj.mjOBJ_JOINT, j), m.jnt_dofadr[j]
            effort, velocity = ("1.5", "6.18") if hinge else ("1.0", "0.05")
            out += [f'  <joint name="{jn}" type="{"revolute" if hinge else "prismatic"}">',
                    f'    <parent link="{link(m.body_parentid[b])}"/><child link="{link(b)}"/>'
                    + _origin(m.body_pos[b], _mat(m.body_quat[b])),
                    f'    <axis xyz="{_num(m.jnt_axis[j])}"/>'
                    f'<limit lower="{_num(m.jnt_range[j, :1])}" upper="{_num(m.jnt_range[j, 1:])}"'
                    f' effort="{effort}" velocity="{velocity}"/>',
                    f'    <dynamics damping="{_num([m.dof_damping[dof]])}" '
                    f'friction="{_num([m.dof_frictionloss[dof]])}"/>']
            if jn == "finger_right":
                out.append('    <mimic joint="finger_left"/>')
            out.append("  </joint>")
        for s in np.flatnonzero(m.site_bodyid == b):
            out += [f'  <link name="{name(obj.mjOBJ_SITE, s)}"/>',
                    f'  <joint name="{name(obj.mjOBJ_SITE, s)}_fixed" type="fixed">',
                    f'    <parent link="{link(b)}"/><child link="{name(obj.mjOBJ_SITE, s)}"/>'
                    + _origin(m.site_pos[s], _mat(m.site_quat[s])),
                    "  </joint>"]
    out.append("</robot>")
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default=str(ASSET_DIR), help="output folder (default: %(default)s)")
    p.add_argument("--urdf", default=str(PINCHER_URDF),
                   help="also write the URDF of pincher.xml here (default: %(default)s)")
    args = p.parse_args(argv)
    for path in write_assets(args.out):
        print(path)
    Path(args.urdf).write_text(urdf_text())
    print(args.urdf)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
