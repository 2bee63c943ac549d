"""The sorting task in MuJoCo: one active ball, motion primitives, physical measurement.

:class:`PincherSim` holds one compiled scene (robot + ``n`` balls; ball 0 is the active one,
the others stay parked and asleep) and executes the seven MDP actions as motion primitives:
min-jerk joint trajectories from the analytic IK (:mod:`sim.ik`), within the servo speed
limit, plus a gripper command.

==============  ===============================================================  ===========
action          primitive                                                        applicable
==============  ===============================================================  ===========
GRAB_DEFAULT    descend, close with the default force limit, lift                TABLE, free
GRAB_GENTLE     the same with the gentle force limit (same duration, paper 4.1)  TABLE, free
MOVE_CENTER     carry to above the centre pad                                    TABLE, held
MOVE_BIN1/2     carry to above bin 1 / bin 2                                     CENTER, held
RELEASE_DEFAULT open quickly above the bin (the ball falls ~6 cm)                BIN1/2, held
RELEASE_GENTLE  lower into the bin, open slowly, rise                            BIN1/2, held
==============  ===============================================================  ===========

An action that is not applicable in the current state raises ``ValueError`` (see
:func:`irl.domains.sorting.vocabulary.applicable_actions`). The MDP state is read from the physics,
never from the MDP:
``holding_ball`` = both finger pads touch the ball, ``ball_position`` from where the ball
is (pick spot, centre pad, inside a bin's footprint, or else ``DROPPED``).

Measurement: the largest contact normal force on the ball at every step (a ``maxforce``
contact sensor). ``peak_force`` is the peak while the robot handles the ball (approach,
pinch, carry, release and the landing in the bin after a release); ``damage`` = a soft ball
whose ``peak_force`` crosses :attr:`SimConfig.damage_threshold` (hard balls never damage).
``drop`` = a ball that stops touching both pads for :attr:`SimConfig.drop_steps` physics
steps while held, before a release (or
that a grasp knocks off the pick spot). After a drop the ball's fall and landing go to
``drop_impact_force`` instead: the paper counts drops and damage separately.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from irl.domains.sorting.vocabulary import (
    GRAB_ACTIONS,
    Action,
    BallPosition,
    BallType,
    SortingState,
    applicable_actions,
    time_bin,
)
from sim import ik
from sim.scene import BALL_RADIUS, BALL_SPECS, BIN_FLOOR_TOP, ROBOT, Scene, build_scene

#: min-jerk profile: peak velocity = 15/8 * distance / duration
_MIN_JERK_PEAK = 1.875


@dataclass(frozen=True)
class Variability:
    """Seeded per-ball variation (what differs from one real grasp to the next).

    - ``mass_rel_sd``: ball mass, relative s.d. (hand-made clay balls, mixed hard balls);
    - ``friction``: uniform range of the ball's sliding friction coefficient (surface, dust,
      clay moisture); MuJoCo uses the larger of ball and pad, the pad's is low;
    - ``place_sd``: s.d. (m) of where the ball is put down around the pick spot (by hand);
    - ``servo_sd``: s.d. (rad) of a per-ball offset on each arm servo (AX-12A resolution
      0.29 deg, gear backlash, horn calibration);
    - ``force_rel_sd``: relative s.d. of the gripper's torque-limited squeeze;
    - ``mass_min_rel`` / ``force_min_rel``: floors on the drawn mass / squeeze, relative to
      nominal (keep the normal draws physical).
    """

    mass_rel_sd: float = 0.1
    friction: tuple[float, float] = (0.2, 0.9)
    place_sd: float = 0.0025
    servo_sd: float = 0.005
    force_rel_sd: float = 0.1
    mass_min_rel: float = 0.5
    force_min_rel: float = 0.3

    @staticmethod
    def none() -> Variability:
        """No variation (deterministic nominal trials)."""
        return Variability(0.0, (0.7, 0.7), 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class SimConfig:
    """Task geometry, forces and limits (see models/pincher/README.md)."""

    force_default: float = 1.0  # per-finger squeeze (N), default grasp
    force_gentle: float = 0.15  # per-finger squeeze (N), gentle grasp
    damage_threshold: float = 0.6  # soft ball: peak contact normal force (N) that deforms it
    speed_limit: float = 3.09  # rad/s, half the AX-12A no-load speed (6.18 rad/s)
    z_carry: float = 0.08  # tool height while carrying (m above the table); also home
    z_grasp: float = BALL_RADIUS + 0.001  # tool height of the pinch: 1 mm above the ball centre
    z_place: float = BIN_FLOOR_TOP + BALL_RADIUS + 0.002  # gentle placement: 2 mm above the floor
    t_descend: float = 0.3  # s, grasp: carry height -> pinch height
    t_close: float = 0.35  # s, grasp: linear close of the jaws
    t_lift: float = 0.3  # s, grasp / gentle release: back up to the carry height
    t_open_fast: float = 0.1  # s, default release: open the jaws
    t_after_open: float = 0.25  # s, default release: hold still while the ball falls
    t_place: float = 0.4  # s, gentle release: lower the ball into the bin
    t_open_slow: float = 0.35  # s, gentle release: linear opening of the jaws
    t_min_move: float = 0.3  # s, shortest carry (the speed limit sets longer ones)
    drop_steps: int = 5  # physics steps (10 ms at 2 ms) without a two-pad pinch = a drop
    settle_max: float = 2.0  # s, the longest wait for a released / dropped ball to rest
    settle_every: int = 5  # physics steps between checks of the ball's speed while settling
    settle_checks: int = 5  # consecutive quiet checks that end the settling
    settle_speed2: float = 1e-6  # (m/s)^2: a ball slower than 1 mm/s is at rest
    fallen_z: float = -0.5  # m: a ball below this fell off the table (floor at -0.7 m)
    # where the ball is, read from its centre (m; arena.xml: pick site, centre pad, bins)
    bin_half_inner: float = 0.035  # half the bins' inner 70 mm footprint
    bin_z_range: tuple[float, float] = (-0.01, 0.11)  # heights that count as "in a bin"
    bin_rest_z: float = 0.035  # below this a ball in a bin's footprint is in it (walls 30 mm)
    near_xy: float = 0.03  # radius around the pick spot / centre pad that counts as there
    table_rest_z: float = 0.02  # below this a free ball at the pick spot lies on the table
    table_min_z: float = -0.005  # below this the ball fell past the table top
    variability: Variability = field(default_factory=Variability)


@dataclass
class BallParams:
    """The physical parameters drawn for one ball."""

    ball_type: BallType
    mass: float
    friction: float
    place: np.ndarray  # xy on the table
    servo_offset: np.ndarray  # [4] rad
    force_scale: float


@dataclass
class PrimitiveResult:
    """What one primitive did: its duration (s, the MDP's time_for_prev_action), whether it
    dropped the ball, the peak force seen during it, and the state it ended in."""

    action: Action
    duration: float
    dropped: bool
    peak_force: float
    state: SortingState


@dataclass
class Trace:
    """Decimated recording (every ``every``-th physics step) for the rerun recorder and the
    PNG frames of ``emirl replay``."""

    every: int = 10
    times: list = field(default_factory=list)
    xpos: list = field(default_factory=list)
    xquat: list = field(default_factory=list)
    qpos: list = field(default_factory=list)  # [nq] per sample, to re-render with mj_forward
    gripper_force: list = field(default_factory=list)
    ball_force: list = field(default_factory=list)
    events: list = field(default_factory=list)  # (time, text)
    body_names: list = field(default_factory=list)

    def arrays(self) -> dict[str, np.ndarray]:
        """``times [N]``, ``xpos [N, nbody, 3]``, ``xquat [N, nbody, 4]``,
        ``qpos [N, nq]``, ``gripper_force [N]``, ``ball_force [N, nballs]``."""
        nb = len(self.xpos[0]) if self.xpos else len(self.body_names)
        nq = len(self.qpos[0]) if self.qpos else 0
        return {
            "times": np.asarray(self.times, dtype=float),
            "xpos": np.asarray(self.xpos, dtype=float).reshape(-1, nb, 3),
            "xquat": np.asarray(self.xquat, dtype=float).reshape(-1, nb, 4),
            "qpos": np.asarray(self.qpos, dtype=float).reshape(len(self.qpos), nq),
            "gripper_force": np.asarray(self.gripper_force, dtype=float),
            "ball_force": np.asarray(self.ball_force, dtype=float),
        }


def _min_jerk(n: int) -> np.ndarray:
    tau = np.arange(1, n + 1) / n
    return tau**3 * (10 - 15 * tau + 6 * tau**2)


class PincherSim:
    """The simulated Pincher and one active ball (ball 0 of the scene)."""

    def __init__(self, config: SimConfig | None = None, scene: Scene | None = None):
        self.config = config or SimConfig()
        self.scene = scene or build_scene([BallType.HARD_BLACK])
        self.model = self.scene.model
        self.data = mujoco.MjData(self.model)
        m, s = self.model, self.scene
        self._dt = float(m.opt.timestep)
        #: id of the robot's ``home`` keyframe (pincher.xml): arm up, gripper open
        self.home_keyframe = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, f"{ROBOT}/home")
        self.pick_xy = m.site_pos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "pick"), :2].copy()
        self.center_xy = m.body_pos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "center"),
                                    :2].copy()
        self.bin_xy, self.bin_yaw = {}, {}
        for k in (BallPosition.BIN1, BallPosition.BIN2):
            b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, k.name.lower())
            self.bin_xy[k] = m.body_pos[b, :2].copy()
            q = m.body_quat[b]
            self.bin_yaw[k] = 2 * np.arctan2(q[3], q[0])
        self._arm_act = np.arange(4)
        self._grip = s.gripper_actuator
        self._ball_q = int(s.ball_qpos[0])
        self._ball_v = int(s.ball_dof[0])
        self._ball_body = int(s.ball_body[0])
        self._ball_geom = int(s.ball_geom[0])
        self._peak_adr = int(s.ball_sensor[0]) + 1  # the normal force after "found"
        self._left_adr, self._right_adr = (int(a) for a in s.pad_sensor[0])  # "found"
        self.q_home = self._above(self.pick_xy, self.config.z_carry)
        self._open = float(m.actuator_ctrlrange[self._grip, 1])
        self._closed = float(m.actuator_ctrlrange[self._grip, 0])
        self._new_ball(None, None)

    def _new_ball(self, params: BallParams | None, trace: Trace | None) -> None:
        """Per-ball bookkeeping: commands at home, no force seen, nothing dropped or released."""
        self.params = params
        self.trace = trace
        self._tick = -1
        self._q_cmd = self.q_home.copy()
        self._g_cmd = self._open
        self._last_duration = 0.0
        self._held_expected = False
        self.peak_force = 0.0
        self.drop_impact_force = 0.0
        self.dropped = False
        self.released = False

    # ------------------------------------------------------------------ setup
    def sample_params(self, ball_type: BallType, rng: np.random.Generator) -> BallParams:
        """Draw one ball's physical parameters from :attr:`SimConfig.variability`."""
        v = self.config.variability
        nominal = BALL_SPECS[BallType(ball_type)].mass
        mass = nominal * max(v.mass_min_rel, 1 + v.mass_rel_sd * rng.standard_normal())
        return BallParams(
            ball_type=BallType(ball_type),
            mass=float(mass),
            friction=float(rng.uniform(*v.friction)),
            place=self.pick_xy + v.place_sd * rng.standard_normal(2),
            servo_offset=v.servo_sd * rng.standard_normal(4),
            force_scale=float(max(v.force_min_rel, 1 + v.force_rel_sd * rng.standard_normal())),
        )

    def reset_ball(self, ball_type: BallType | BallParams, rng: np.random.Generator | None = None,
                   trace: Trace | None = None) -> SortingState:
        """Home the arm (gripper open) and put a fresh ball of ``ball_type`` on the pick spot."""
        params = ball_type if isinstance(ball_type, BallParams) else self.sample_params(
            ball_type, rng if rng is not None else np.random.default_rng())
        m, d = self.model, self.data
        mujoco.mj_resetDataKeyframe(m, d, self.home_keyframe)
        g, b = self._ball_geom, self._ball_body
        spec = BALL_SPECS[params.ball_type]
        m.geom_matid[g] = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_MATERIAL, spec.material)
        m.geom_solimp[g] = spec.solimp
        m.geom_friction[g, 0] = params.friction
        m.body_mass[b] = params.mass
        m.body_inertia[b] = 0.4 * params.mass * BALL_RADIUS**2  # solid sphere
        mujoco.mj_setConst(m, d)
        mujoco.mj_resetDataKeyframe(m, d, self.home_keyframe)
        d.qpos[self._ball_q:self._ball_q + 3] = (*params.place, BALL_RADIUS)
        d.qpos[self._ball_q + 3:self._ball_q + 7] = (1, 0, 0, 0)
        d.qpos[self.scene.arm_qpos] = self.q_home + params.servo_offset
        d.ctrl[self._arm_act] = self.q_home + params.servo_offset
        d.ctrl[self._grip] = self._open
        m.actuator_forcerange[self._grip] = (-self.config.force_default, self.config.force_default)
        mujoco.mj_forward(m, d)
        self._new_ball(params, trace)
        if trace is not None and not trace.body_names:
            trace.body_names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, i) or "world"
                                for i in range(m.nbody)]
        self._event(f"reset {params.ball_type.name} mass={params.mass * 1e3:.1f}g "
                    f"mu={params.friction:.2f}")
        return self.state()

    # ------------------------------------------------------------------ state
    @property
    def ball_pos(self) -> np.ndarray:
        return self.data.xpos[self._ball_body].copy()

    @property
    def ball_quat(self) -> np.ndarray:
        """The active ball's orientation (w, x, y, z)."""
        return self.data.xquat[self._ball_body].copy()

    @property
    def tool_pos(self) -> np.ndarray:
        return self.data.site_xpos[self.scene.tool_site].copy()

    def holding(self) -> bool:
        """Both finger pads touch the active ball."""
        sd = self.data.sensordata
        return bool(sd[self._left_adr] > 0 and sd[self._right_adr] > 0)

    def in_bin(self, xyz: np.ndarray | None = None) -> BallPosition | None:
        """The bin whose inner footprint contains ``xyz`` (default: the ball), within
        :attr:`SimConfig.bin_z_range` (up to above the carry height, so a held ball counts)."""
        p = self.ball_pos if xyz is None else np.asarray(xyz)
        cfg = self.config
        half, (z_lo, z_hi) = cfg.bin_half_inner, cfg.bin_z_range
        for k, c in self.bin_xy.items():
            a = -self.bin_yaw[k]
            dx, dy = p[0] - c[0], p[1] - c[1]
            lx = np.cos(a) * dx - np.sin(a) * dy
            ly = np.sin(a) * dx + np.cos(a) * dy
            if abs(lx) < half and abs(ly) < half and z_lo < p[2] < z_hi:
                return k
        return None

    def ball_position(self) -> BallPosition:
        """Where the ball is (read from the physics)."""
        p, cfg = self.ball_pos, self.config
        held = self.holding()
        b = self.in_bin(p)
        if b is not None and (held or p[2] < cfg.bin_rest_z):
            return b
        if held and np.linalg.norm(p[:2] - self.center_xy) < cfg.near_xy:
            return BallPosition.CENTER
        if np.linalg.norm(p[:2] - self.pick_xy) < cfg.near_xy and p[2] > cfg.table_min_z:
            if held or p[2] < cfg.table_rest_z:
                return BallPosition.TABLE
        return BallPosition.DROPPED

    def state(self) -> SortingState:
        """The MDP state factors, read from the simulator."""
        return SortingState(self.ball_position(), self.params.ball_type, self.holding(),
                            int(time_bin(self._last_duration)))

    @property
    def damaged(self) -> bool:
        """A soft ball whose peak contact force crossed the damage threshold."""
        return bool(self.params.ball_type.soft and self.peak_force > self.config.damage_threshold)

    # ------------------------------------------------------------------ stepping
    def _event(self, text: str) -> None:
        if self.trace is not None:
            self.trace.events.append((float(self.data.time), text))

    def _sample(self) -> None:
        """Count one physics step; record every ``trace.every``-th (tracing on only)."""
        self._tick += 1
        if self._tick % self.trace.every:
            return
        t, d, s = self.trace, self.data, self.scene
        t.times.append(float(d.time))
        t.xpos.append(d.xpos.copy())
        t.xquat.append(d.xquat.copy())
        t.qpos.append(d.qpos.copy())
        t.gripper_force.append(float(d.actuator_force[self._grip]))
        t.ball_force.append(d.sensordata[s.ball_sensor + 1].copy())

    def _run(self, q_to: np.ndarray, g_to: float, duration: float,
             gripper_profile: str = "min_jerk") -> float:
        """Move the arm command to ``q_to`` and the gripper command to ``g_to`` in
        ``duration`` s (min-jerk; ``gripper_profile="linear"`` ramps the gripper linearly),
        stepping the physics; returns the elapsed time."""
        n = max(1, int(round(duration / self._dt)))
        s = _min_jerk(n)[:, None]
        q_from = self._q_cmd
        arm = q_from + s * (q_to - q_from) + self.params.servo_offset
        gs = s[:, 0] if gripper_profile == "min_jerk" else np.arange(1, n + 1) / n
        grip = self._g_cmd + gs * (g_to - self._g_cmd)
        ctrl = np.concatenate([arm, grip[:, None]], axis=1)
        m, d = self.model, self.data
        dctrl = d.ctrl
        sd = d.sensordata
        pa, la, ra = self._peak_adr, self._left_adr, self._right_adr
        peak = self.peak_force
        impact = self.drop_impact_force
        tracing = self.trace is not None
        watch = self._held_expected
        falling = self.dropped
        lost, drop_steps = 0, self.config.drop_steps
        for i in range(n):
            dctrl[:] = ctrl[i]
            mujoco.mj_step(m, d)
            f = sd[pa]
            if falling:
                if f > impact:
                    impact = f
            elif f > peak:
                peak = f
            if watch and not (sd[la] > 0 and sd[ra] > 0):
                lost += 1
                if lost >= drop_steps:  # the ball left the gripper
                    watch = False
                    falling = True
                    self.dropped = True
                    self._held_expected = False
                    self._event("drop")
            else:
                lost = 0
            if tracing:
                self._sample()
        self.peak_force = float(peak)
        self.drop_impact_force = float(impact)
        self._q_cmd = np.asarray(q_to, dtype=float).copy()
        self._g_cmd = float(g_to)
        return n * self._dt

    def settle(self) -> None:
        """Step with the arm still until the ball rests (or falls off the table, or
        ``settle_max`` passes)."""
        m, d, cfg = self.model, self.data, self.config
        vadr, pa = self._ball_v, self._peak_adr
        sd = d.sensordata
        quiet = 0
        peak = self.drop_impact_force if self.dropped else self.peak_force
        tracing = self.trace is not None
        every, checks, speed2, fallen = (cfg.settle_every, cfg.settle_checks, cfg.settle_speed2,
                                         cfg.fallen_z)
        for i in range(int(cfg.settle_max / self._dt)):
            mujoco.mj_step(m, d)
            f = sd[pa]
            if f > peak:
                peak = f
            if tracing:
                self._sample()
            if i % every == 0:
                v = d.qvel[vadr:vadr + 3]
                if v @ v < speed2 or d.xpos[self._ball_body, 2] < fallen:
                    quiet += 1
                    if quiet >= checks:
                        break
                else:
                    quiet = 0
        if self.dropped:
            self.drop_impact_force = float(peak)
        else:
            self.peak_force = float(peak)

    # ------------------------------------------------------------------ primitives
    def _move_time(self, q_to: np.ndarray) -> float:
        dq = np.max(np.abs(np.asarray(q_to) - self._q_cmd))
        # min-jerk peak velocity <= speed_limit
        return max(self.config.t_min_move, _MIN_JERK_PEAK * dq / self.config.speed_limit)

    def _above(self, xy: np.ndarray, z: float) -> np.ndarray:
        return ik.solve([xy[0], xy[1], z])

    def execute(self, action: Action) -> PrimitiveResult:
        """Run the primitive of ``action``; ValueError if it is not applicable now."""
        action = Action(action)
        before = self.state()
        if action not in applicable_actions(before.ball_position, before.holding_ball):
            raise ValueError(f"action {action.name} is not applicable in state {before}")
        cfg = self.config
        peak0 = self.peak_force
        dropped0 = self.dropped
        self._event(f"state {before.ball_position.name} held={before.holding_ball} "
                    f"bin={before.time_bin} -> {action.name}")
        t = 0.0
        if action in GRAB_ACTIONS:
            force = cfg.force_gentle if action == Action.GRAB_GENTLE else cfg.force_default
            force *= self.params.force_scale
            self.model.actuator_forcerange[self._grip] = (-force, force)
            grasp_xy = self.pick_xy  # open loop: the robot grasps at the nominal spot
            q_low = self._above(grasp_xy, cfg.z_grasp)
            t += self._run(q_low, self._open, cfg.t_descend)
            t += self._run(q_low, self._closed, cfg.t_close, gripper_profile="linear")
            self._held_expected = self.holding()
            t += self._run(self._above(grasp_xy, cfg.z_carry), self._closed, cfg.t_lift)
        elif action in (Action.MOVE_CENTER, Action.MOVE_BIN1, Action.MOVE_BIN2):
            target = {Action.MOVE_CENTER: self.center_xy, Action.MOVE_BIN1:
                      self.bin_xy[BallPosition.BIN1], Action.MOVE_BIN2:
                      self.bin_xy[BallPosition.BIN2]}[action]
            q = self._above(target, cfg.z_carry)
            t += self._run(q, self._closed, self._move_time(q))
        elif action == Action.RELEASE_DEFAULT:
            self._held_expected = False
            self.released = True
            t += self._run(self._q_cmd, self._open, cfg.t_open_fast)
            t += self._run(self._q_cmd, self._open, cfg.t_after_open)
        else:  # RELEASE_GENTLE
            q_hi = self._q_cmd.copy()
            tool = self.tool_pos
            q_lo = self._above(self.ball_pos[:2] if self.in_bin(tool) else tool[:2], cfg.z_place)
            t += self._run(q_lo, self._closed, cfg.t_place)
            self._held_expected = False
            self.released = True
            t += self._run(q_lo, self._open, cfg.t_open_slow, gripper_profile="linear")
            t += self._run(q_hi, self._open, cfg.t_lift)
        if self.dropped or self.released:
            self.settle()
        self._last_duration = t
        after = self.state()
        if not self.released and after.ball_position == BallPosition.DROPPED:
            if not self.dropped:
                self._event("drop")
            self.dropped = True  # e.g. a failed grasp that knocked the ball off the spot
        if self.dropped and not dropped0:
            after = after._replace(ball_position=BallPosition.DROPPED)
        if self.damaged and peak0 <= cfg.damage_threshold:
            self._event(f"damage peak={self.peak_force:.2f}N")
        return PrimitiveResult(action, t, self.dropped and not dropped0,
                               self.peak_force, after)
