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

from irl.domains.sorting import BallType
from sim.ik import JOINT_NAMES

MODEL_DIR = Path(__file__).resolve().parent.parent / "models" / "pincher"
PINCHER_XML = MODEL_DIR / "pincher.xml"
ARENA_XML = MODEL_DIR / "arena.xml"
SCENE_XML = MODEL_DIR / "scene.xml"
ROBOT = "phantomx_pincher"
BALL_RADIUS = 0.010

#: nominal mass (kg), material and default class (arena.xml) of each ball type (20 mm: clay
#: ~1.8 g/cm^3 -> 7.5 g; solid plastic ball ~5 g)
BALL_SPECS: dict[BallType, tuple[float, str, str]] = {
    BallType.HARD_BLACK: (0.005, "black", "ball_hard"),
    BallType.SOFT_RED: (0.0075, "red", "ball_soft"),
    BallType.HARD_WHITE: (0.005, "white", "ball_hard"),
    BallType.SOFT_GREEN: (0.0075, "green", "ball_soft"),
}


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
        mass, material, dclass = BALL_SPECS[t]
        body = arena.worldbody.add("body", name=f"ball{k}", pos=parking[k])
        body.add("freejoint", name=f"ball{k}")
        body.add("geom", name=f"ball{k}", dclass=arena.find("default", dclass),
                 material=arena.find("material", material), mass=mass)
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
    #: contact impedance of each ball type, from its default class in arena.xml
    ball_solimp: dict[BallType, np.ndarray]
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
        ball_solimp={t: np.asarray(root.find("default", dclass).geom.solimp, dtype=float)
                     for t, (_, _, dclass) in BALL_SPECS.items()},
        arm_qpos=np.array([model.jnt_qposadr[mid(J, f"{ROBOT}/{j}")] for j in JOINT_NAMES],
                          dtype=int),
        finger_qpos=np.array([model.jnt_qposadr[mid(J, f"{ROBOT}/finger_{s}")]
                              for s in ("left", "right")], dtype=int),
        tool_site=mid(mujoco.mjtObj.mjOBJ_SITE, f"{ROBOT}/tool"),
        gripper_actuator=mid(mujoco.mjtObj.mjOBJ_ACTUATOR, f"{ROBOT}/gripper"),
    )
