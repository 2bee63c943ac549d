"""``emirl bench sim``: throughput of a full 24-ball sort against raw ``mj_step`` on the same scene.

The reference is the sort itself without its primitive layer: one recorded sort
(:func:`_record_sort`) keeps, per ball, the model and full physics state
(``mjSTATE_INTEGRATION``) before its first step, every step's ``data.ctrl`` and every edit the
sort made between two steps (the clay ball's dented geom, the gripper's torque limit, the
firmware's reset of the jaw target); :func:`_replay` runs the same controls through a bare
``d.ctrl[:] = u[k]; mj_step`` loop from the same states, so it steps the same states through
the same contacts. Measured single-thread, paired (each sort followed by its replay, both at
the same machine load), best of ``--repeats``: the sort through the primitive layer
(:func:`experiments.pipeline.sort_balls`, the loop of ``emirl table1``, scripted correct policy
:func:`irl.domains.sorting.correct_action`) against its replay, and how far the replay's
trajectory strays from the sort's. Secondary rows: raw ``mj_step`` with the idle arm at home
(no held ball, so cheaper steps), the share of the sort's wall time inside ``mj_step``, and raw
``mj_step`` on a 24-ball scene with sleep (the alternative design of keeping every ball in the
scene).
"""

from __future__ import annotations

import argparse
import copy
import time
from dataclasses import dataclass, field

import numpy as np

from experiments import options

#: model fields the sort may change between two steps of a ball (clay shape, friction, mass,
#: torque limit); :func:`_record_sort` checks that no other field changes within a ball
WATCHED = ("actuator_forcerange", "geom_type", "geom_size", "geom_quat", "geom_sameframe",
           "geom_friction", "geom_solimp", "body_mass", "body_inertia")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seed", type=options.seed, default=0, help="seed (default 0)")
    parser.add_argument("--repeats", type=options.positive_int, default=5,
                        help="best of N paired sort + replay (default 5)")


@dataclass
class BallRecord:
    """One ball of a recorded sort: enough to step the same physics without the sim."""

    model: object  # mujoco.MjModel as it was at the ball's first step
    state: np.ndarray  # mjSTATE_INTEGRATION before the first step
    ctrl: list = field(default_factory=list)  # data.ctrl of every step
    qpos: list = field(default_factory=list)  # data.qpos after every step (the sort's path)
    #: (step, what, value) set between two steps: a WATCHED model field or "state"
    #: (mjSTATE_FULLPHYSICS, e.g. the firmware resetting the jaw target before it opens)
    edits: list = field(default_factory=list)


def _sort_once(sim, policy, seed: int, on_ball=None, n_per_type: int = 6):
    """One sort of ``4 * n_per_type`` balls (24 by default); returns (wall seconds, physics
    steps, outcomes). ``on_ball(i)`` is called after each ball."""
    from experiments.pipeline import sort_balls

    dt = sim.model.opt.timestep
    steps = 0

    def count(i, _outcome, _trace) -> None:
        nonlocal steps
        steps += int(round(sim.data.time / dt))  # each ball starts at time 0
        if on_ball is not None:
            on_ball(i)

    t0 = time.perf_counter()
    outs = sort_balls(policy, n_per_type, seed, sim=sim, on_ball=count)
    return time.perf_counter() - t0, steps, outs


def _model_arrays(m) -> dict[str, np.ndarray]:
    """Every array field of an ``MjModel``."""
    return {k: getattr(m, k) for k in dir(m)
            if not k.startswith("_") and isinstance(getattr(m, k, None), np.ndarray)}


def _record_sort(sim, policy, seed: int, n_per_type: int = 6) -> list[BallRecord]:
    """One sort with ``mujoco.mj_step`` wrapped: per ball (a ball starts at time 0) the model
    and state before its first step, then every step's ctrl and resulting qpos, and whatever
    the sort changed between two steps. ValueError if a model field outside :data:`WATCHED`
    changed within a ball (the replay would not step the same model)."""
    import mujoco

    full, phys = mujoco.mjtState.mjSTATE_INTEGRATION, mujoco.mjtState.mjSTATE_FULLPHYSICS
    n_full, n_phys = (mujoco.mj_stateSize(sim.model, s) for s in (full, phys))
    balls: list[BallRecord] = []
    seen: dict[str, np.ndarray] = {}
    after = np.empty(n_phys)  # the state the last step left
    step = mujoco.mj_step

    def recorded(m, d, *args, **kwargs):
        if args or kwargs:
            raise ValueError("the recorder records one step at a time")
        if d.time == 0.0:  # a new ball
            s0 = np.empty(n_full)
            mujoco.mj_getState(m, d, s0, full)
            balls.append(BallRecord(copy.deepcopy(m), s0))
            seen.update({f: getattr(m, f).copy() for f in WATCHED})
        else:
            b, now = balls[-1], np.empty(n_phys)
            mujoco.mj_getState(m, d, now, phys)
            if not np.array_equal(now, after):
                b.edits.append((len(b.ctrl), "state", now))
            for f in WATCHED:
                if not np.array_equal(getattr(m, f), seen[f]):
                    seen[f] = getattr(m, f).copy()
                    b.edits.append((len(b.ctrl), f, seen[f]))
        balls[-1].ctrl.append(d.ctrl.copy())
        step(m, d)
        balls[-1].qpos.append(d.qpos.copy())
        mujoco.mj_getState(m, d, after, phys)

    def check(i: int) -> None:  # the model at the ball's end against its start
        if len(balls) != i + 1:
            raise ValueError(f"ball {i} took no physics step")
        start, end = _model_arrays(balls[i].model), _model_arrays(sim.model)
        other = [k for k in start if k not in WATCHED and not np.array_equal(start[k], end[k])]
        if other:
            raise ValueError(f"ball {i}: the sort changed model fields {other} within the "
                             f"ball; add them to WATCHED")

    mujoco.mj_step = recorded
    try:
        _sort_once(sim, policy, seed, on_ball=check, n_per_type=n_per_type)
    finally:
        mujoco.mj_step = step
    return balls


def _replay(balls: list[BallRecord], edits: bool = True,
            path: bool = False) -> tuple[float, int, list[np.ndarray]]:
    """Step every ball's controls through a bare ``d.ctrl[:] = u[k]; mj_step`` loop from its
    recorded state and model, applying the recorded between-step edits (``edits``) at their
    steps. Returns (seconds in the loops, steps, per ball the qpos after every step if
    ``path`` else nothing)."""
    import mujoco

    full, phys = mujoco.mjtState.mjSTATE_INTEGRATION, mujoco.mjtState.mjSTATE_FULLPHYSICS
    step = mujoco.mj_step
    spent, steps, paths = 0.0, 0, []
    for b in balls:
        m = copy.deepcopy(b.model)
        d = mujoco.MjData(m)
        mujoco.mj_setState(m, d, b.state, full)
        u = np.asarray(b.ctrl)
        todo = b.edits if edits else []
        cuts = sorted({k for k, _, _ in todo} | {0, len(u)})
        out = np.empty((len(u), m.nq)) if path else None
        ctrl = d.ctrl
        t0 = time.perf_counter()
        for a, z in zip(cuts[:-1], cuts[1:], strict=True):
            for k, what, value in todo:
                if k == a:
                    if what == "state":
                        mujoco.mj_setState(m, d, value, phys)
                    else:
                        getattr(m, what)[:] = value
            if path:
                for k in range(a, z):
                    ctrl[:] = u[k]
                    step(m, d)
                    out[k] = d.qpos
            else:
                for row in u[a:z]:
                    ctrl[:] = row
                    step(m, d)
        spent += time.perf_counter() - t0
        steps += len(u)
        if path:
            paths.append(out)
    return spent, steps, paths


def _divergence(balls: list[BallRecord], paths: list[np.ndarray], arm,
                ball: int) -> tuple[float, float]:
    """Largest gap between a replay's path and the sort's: arm joints (rad), ball centre (m)."""
    gaps = [np.abs(p - np.asarray(b.qpos)) for b, p in zip(balls, paths, strict=True)]
    return (max(float(g[:, arm].max()) for g in gaps),
            max(float(g[:, ball:ball + 3].max()) for g in gaps))


def _raw_steps(m, d, key: int, steps: int, chunk: int = 1000) -> float:
    """Seconds for ``steps`` raw ``mj_step`` calls from keyframe ``key`` (the arm at home, the
    ball parked at rest), back to the keyframe every ``chunk`` steps (2 s), before the idle
    arm has sagged onto anything."""
    import mujoco

    t0 = time.perf_counter()
    for k in range(0, steps, chunk):
        mujoco.mj_resetDataKeyframe(m, d, key)
        mujoco.mj_step(m, d, nstep=min(chunk, steps - k))
    return time.perf_counter() - t0


def _physics_share(sim, policy, seed: int) -> float:
    """One more sort with every ``mj_step`` timed: the share of its wall time spent in the
    physics (the rest is the Python of the servo firmware, drop watch and clay)."""
    import mujoco

    step, spent = mujoco.mj_step, 0.0

    def timed(m, d, *args, **kwargs):
        nonlocal spent
        t0 = time.perf_counter()
        step(m, d, *args, **kwargs)
        spent += time.perf_counter() - t0

    mujoco.mj_step = timed
    try:
        wall = _sort_once(sim, policy, seed)[0]
    finally:
        mujoco.mj_step = step
    return spent / wall


def run(args) -> int:
    import mujoco

    from irl.domains.sorting import BallType, correct_action
    from sim.pincher_sim import PincherSim
    from sim.scene import build_scene

    if args.repeats < 1:
        raise ValueError(f"--repeats must be >= 1, got {args.repeats}")
    sim = PincherSim()
    m, d = sim.model, sim.data
    balls = _record_sort(sim, correct_action, args.seed)
    n_rec = sum(len(b.ctrl) for b in balls)
    arm, ball_q = np.asarray(sim.scene.arm_qpos), int(sim.scene.ball_qpos[0])
    gap = _divergence(balls, _replay(balls, path=True)[2], arm, ball_q)
    gap_bare = _divergence(balls, _replay(balls, edits=False, path=True)[2], arm, ball_q)
    runs, replays, pairs, idle = [], [], [], float("inf")
    for _ in range(args.repeats):  # paired: each sort, then its replay, at the same load
        runs.append(_sort_once(sim, correct_action, args.seed))
        if runs[-1][1] != n_rec:
            raise RuntimeError(f"the sort took {runs[-1][1]} steps, its recording {n_rec}")
        replays.append(_replay(balls)[0])
        pairs.append(replays[-1] / runs[-1][0])
        idle = min(idle, _raw_steps(m, d, sim.home_keyframe, n_rec))
    wall, steps, outs = min(runs, key=lambda r: r[0])
    replay = min(replays)
    share = _physics_share(sim, correct_action, args.seed)
    s24 = build_scene([t for t in BallType for _ in range(6)])
    d24 = mujoco.MjData(s24.model)
    mujoco.mj_resetDataKeyframe(s24.model, d24, 0)
    mujoco.mj_step(s24.model, d24, nstep=500)  # let the parked balls fall asleep
    t0 = time.perf_counter()
    mujoco.mj_step(s24.model, d24, nstep=5000)
    raw24 = 5000 / (time.perf_counter() - t0)
    sps, sps_replay, sps_idle = steps / wall, steps / replay, steps / idle
    ratio = sps / sps_replay
    n_edits = sum(len(b.edits) for b in balls)
    print(f"24-ball sort (scripted policy, 1 active ball): {wall:.3f} s wall, "
          f"{wall / 24 * 1e3:.1f} ms per ball, {steps} physics steps "
          f"({steps * m.opt.timestep:.1f} s simulated)")
    print(f"primitive layer: {sps:,.0f} steps/s; the same sort replayed by a bare "
          f"'d.ctrl[:] = u[k]; mj_step' loop (same states, model, contacts): "
          f"{sps_replay:,.0f} steps/s")
    print(f"ratio {ratio:.2f} (target >= 0.5: {'met' if ratio >= 0.5 else 'NOT met'}); "
          f"best of {args.repeats} paired sort + replay; per pair {min(pairs):.2f}-"
          f"{max(pairs):.2f}, median {float(np.median(pairs)):.2f}")
    print(f"replay vs sort: max divergence {gap[0]:.3g} rad (arm), {gap[1] * 1e3:.3g} mm (ball) "
          f"with the sort's {n_edits} between-step edits (clay shape, jaw target) replayed; "
          f"{gap_bare[0]:.3g} rad, {gap_bare[1] * 1e3:.3g} mm without them")
    print(f"secondary: raw mj_step with the idle arm at home: {sps_idle:,.0f} steps/s (ratio "
          f"{sps / sps_idle:.2f}); mj_step's share of the sort's wall time (every step timed in "
          f"one more sort): {share:.0%}")
    print(f"raw mj_step with 24 balls in the scene (sleep on): {raw24:,.0f} steps/s")
    print(f"outcomes: in a bin {sum(o.sorted_bin is not None for o in outs)}, dropped "
          f"{sum(o.dropped for o in outs)}, damaged {sum(o.damaged for o in outs)}")
    return 0
