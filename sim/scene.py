"""Scene builder: the Pincher attached to the sorting arena, plus any number of balls.

Built with ``dm_control.mjcf`` (robot attached at the table origin, then balls with free
joints, per-ball contact sensors) and compiled to a raw ``mujoco.MjModel`` for speed. The
model enables MuJoCo's sleep, so balls at rest cost nothing.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from dm_control import mjcf

from irl.domains.sorting.vocabulary import BallType
from sim.ik import JOINT_NAMES, PINCHER_XML

MODEL_DIR = PINCHER_XML.parent
ARENA_XML = MODEL_DIR / "arena.xml"
SCENE_XML = MODEL_DIR / "scene.xml"
ROBOT = "phantomx_pincher"


@dataclass(frozen=True)
class BallSpec:
    """One ball type as arena.xml defines it (its default class ``ball_<type>``)."""

    dclass: str  # default class in arena.xml
    mass: float  # kg, nominal
    radius: float  # m
    material: str  # material name (the colour)
    solimp: np.ndarray  # contact impedance (hard: stiff; soft clay: more penetration)


def _ball_specs(path: Path) -> dict[BallType, BallSpec]:
    spec = mujoco.MjSpec.from_file(str(path))
    out = {}
    for t in BallType:
        name = f"ball_{t.name.lower()}"
        d = spec.find_default(name)
        if d is None:
            raise ValueError(f"{path.name} has no default class {name!r}")
        g = d.geom
        out[t] = BallSpec(name, float(g.mass), float(g.size[0]), str(g.material),
                          np.array(g.solimp, dtype=float))
    return out


#: radius, mass, colour and contact of each ball type, read from arena.xml
BALL_SPECS: dict[BallType, BallSpec] = _ball_specs(ARENA_XML)
if len({b.radius for b in BALL_SPECS.values()}) != 1:
    raise ValueError("the simulator assumes one ball radius for every type")
BALL_RADIUS = BALL_SPECS[BallType.HARD_BLACK].radius


def _bin_floor_top(path: Path) -> float:
    spec = mujoco.MjSpec.from_file(str(path))
    tops = set()
    for name in ("bin1_floor", "bin2_floor"):
        g = spec.geom(name)
        tops.add(float(g.pos[2] + g.size[2]))
    if len(tops) != 1:
        raise ValueError("the simulator assumes both bin floors at one height")
    return tops.pop()


#: height of the bins' floor top above the table (m), from arena.xml
BIN_FLOOR_TOP = _bin_floor_top(ARENA_XML)


def build_mjcf(ball_types: list[BallType] | tuple[BallType, ...] = (BallType.HARD_BLACK,),
               parking: np.ndarray | None = None) -> mjcf.RootElement:
    """The scene as an MJCF tree: arena + robot + one free ball per entry of ``ball_types``.

    Balls are named ``ball<k>``; each has a contact sensor ``ball<k>_peak`` (largest contact
    force on the ball: found, normal, two tangential) and one per finger pad
    (``ball<k>_left``/``ball<k>_right``). ``parking`` ([n, 3]) sets the initial ball positions
    (default: a row behind the pick spot, resting on the table).
    """
    types = [BallType(t) for t in ball_types]
    arena = mjcf.from_path(str(ARENA_XML))
    robot = mjcf.from_path(str(PINCHER_XML))
    arena.attach(robot)
    pads = [robot.find("geom", "pad_left"), robot.find("geom", "pad_right")]
    if parking is None:
        k = np.arange(len(types))
        parking = np.stack([np.full(len(types), 0.24), -0.25 + 0.03 * (k % 17),
                            BALL_RADIUS + 0.03 * (k // 17)], 1)
    parking = np.asarray(parking, dtype=float).reshape(len(types), 3)
    for k, t in enumerate(types):
        body = arena.worldbody.add("body", name=f"ball{k}", pos=parking[k])
        body.add("freejoint", name=f"ball{k}")
        body.add("geom", name=f"ball{k}", dclass=arena.find("default", BALL_SPECS[t].dclass))
        arena.sensor.add("contact", name=f"ball{k}_peak", body1=body, reduce="maxforce",
                         num=1, data="found force")
        for side, pad in zip(("left", "right"), pads, strict=True):
            arena.sensor.add("contact", name=f"ball{k}_{side}", geom1=pad, body2=body,
                             reduce="netforce", num=1, data="found force")
    arena.sensor.add("actuatorfrc", name="gripper_force",
                     actuator=robot.find("actuator", "gripper"))
    return arena


@dataclass
class Scene:
    """A compiled scene and the indices the simulator needs."""

    model: mujoco.MjModel
    ball_types: list[BallType]
    ball_body: np.ndarray  # [n] body ids
    ball_geom: np.ndarray  # [n] geom ids
    ball_qpos: np.ndarray  # [n] qpos address of each free joint
    ball_dof: np.ndarray  # [n] dof address
    ball_sensor: np.ndarray  # [n] sensordata address of the peak-force sensor (found)
    pad_sensor: np.ndarray  # [n, 2] sensordata address of the left / right pad sensor (found)
    arm_qpos: np.ndarray  # [4] qpos of pan, shoulder, elbow, wrist
    finger_qpos: np.ndarray  # [2]
    tool_site: int
    gripper_actuator: int


def build_scene(ball_types: list[BallType] | tuple[BallType, ...] = (BallType.HARD_BLACK,),
                parking: np.ndarray | None = None) -> Scene:
    """Compile :func:`build_mjcf` and look up every index the simulator uses."""
    root = build_mjcf(ball_types, parking)
    model = mujoco.MjModel.from_xml_string(root.to_xml_string(), root.get_assets())
    types = [BallType(t) for t in ball_types]

    def mid(kind, name):
        i = mujoco.mj_name2id(model, kind, name)
        if i < 0:
            raise ValueError(f"model has no {kind.name} named {name!r}")
        return i

    J, B, G, S = (mujoco.mjtObj.mjOBJ_JOINT, mujoco.mjtObj.mjOBJ_BODY, mujoco.mjtObj.mjOBJ_GEOM,
                  mujoco.mjtObj.mjOBJ_SENSOR)
    n = len(types)
    joints = [mid(J, f"ball{k}") for k in range(n)]

    def sensor(name):
        return int(model.sensor_adr[mid(S, name)])

    return Scene(
        model=model,
        ball_types=types,
        ball_body=np.array([mid(B, f"ball{k}") for k in range(n)], dtype=int),
        ball_geom=np.array([mid(G, f"ball{k}") for k in range(n)], dtype=int),
        ball_qpos=np.array([model.jnt_qposadr[j] for j in joints], dtype=int),
        ball_dof=np.array([model.jnt_dofadr[j] for j in joints], dtype=int),
        ball_sensor=np.array([sensor(f"ball{k}_peak") for k in range(n)], dtype=int),
        pad_sensor=np.array([[sensor(f"ball{k}_{side}") for side in ("left", "right")]
                             for k in range(n)], dtype=int).reshape(n, 2),
        arm_qpos=np.array([model.jnt_qposadr[mid(J, f"{ROBOT}/{j}")] for j in JOINT_NAMES],
                          dtype=int),
        finger_qpos=np.array([model.jnt_qposadr[mid(J, f"{ROBOT}/finger_{s}")]
                              for s in ("left", "right")], dtype=int),
        tool_site=mid(mujoco.mjtObj.mjOBJ_SITE, f"{ROBOT}/tool"),
        gripper_actuator=mid(mujoco.mjtObj.mjOBJ_ACTUATOR, f"{ROBOT}/gripper"),
    )
