"""``emirl bench sim``: throughput of a full 24-ball sort against raw ``mj_step``.

Measures (single thread, best of ``--repeats``, each sort followed by its raw steps so that
both see the same machine load) the physics steps per second of a 24-ball sort through the
primitive layer (:func:`experiments.pipeline.sort_balls`, the loop of ``emirl table1``, with
the scripted correct policy :func:`irl.domains.sorting.correct_action`), the same number of
raw ``mj_step`` calls on the same scene (the idle arm at home: no held ball, so cheaper steps),
the share of the sort's wall time spent inside ``mj_step`` on its own states (the ratio the
Python alone leaves), the wall time per ball, and raw ``mj_step`` on a 24-ball scene with
sleep (the alternative design of keeping every ball in the scene).
"""

from __future__ import annotations

import argparse
import time

from experiments import options


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seed", type=options.seed, default=0, help="seed (default 0)")
    parser.add_argument("--repeats", type=options.positive_int, default=3,
                        help="best of N (default 3)")


def _sort_once(sim, policy, seed: int):
    """One 24-ball sort; returns (wall seconds, physics steps, outcomes)."""
    from experiments.pipeline import sort_balls

    dt = sim.model.opt.timestep
    steps = 0

    def count(_i, _outcome, _trace) -> None:
        nonlocal steps
        steps += int(round(sim.data.time / dt))  # each ball starts at time 0

    t0 = time.perf_counter()
    outs = sort_balls(policy, 6, seed, sim=sim, on_ball=count)
    return time.perf_counter() - t0, steps, outs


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
    physics, i.e. raw ``mj_step`` throughput on the sort's own states over the primitive
    layer's (the rest is the Python of the servo firmware, drop watch and clay)."""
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
    runs, raw = [], float("inf")
    for _ in range(args.repeats):  # interleaved, so that both see the same machine load
        runs.append(_sort_once(sim, correct_action, args.seed))
        raw = min(raw, _raw_steps(m, d, sim.home_keyframe, runs[-1][1]))
    wall, steps, outs = min(runs, key=lambda r: r[0])
    share = _physics_share(sim, correct_action, args.seed)
    s24 = build_scene([t for t in BallType for _ in range(6)])
    d24 = mujoco.MjData(s24.model)
    mujoco.mj_resetDataKeyframe(s24.model, d24, 0)
    mujoco.mj_step(s24.model, d24, nstep=500)  # let the parked balls fall asleep
    t0 = time.perf_counter()
    mujoco.mj_step(s24.model, d24, nstep=5000)
    raw24 = 5000 / (time.perf_counter() - t0)
    sps, sps_raw = steps / wall, steps / raw
    print(f"24-ball sort (scripted policy, 1 active ball): {wall:.3f} s wall, "
          f"{wall / 24 * 1e3:.1f} ms per ball, {steps} physics steps "
          f"({steps * m.opt.timestep:.1f} s simulated)")
    print(f"primitive layer: {sps:,.0f} steps/s; raw mj_step on the same scene: {sps_raw:,.0f} "
          f"steps/s; ratio {sps / sps_raw:.2f} (target >= 0.5)")
    print(f"mj_step on the sort's own states (every step timed in one more sort): "
          f"{share:.0%} of its wall time, the ratio the Python alone leaves")
    print(f"raw mj_step with 24 balls in the scene (sleep on): {raw24:,.0f} steps/s")
    print(f"outcomes: in a bin {sum(o.sorted_bin is not None for o in outs)}, dropped "
          f"{sum(o.dropped for o in outs)}, damaged {sum(o.damaged for o in outs)}")
    return 0
