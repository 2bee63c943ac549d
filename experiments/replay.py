"""``emirl replay``: a rerun recording (.rrd) of one 24-ball run of a learned policy.

Learns the rewards of one seed exactly as ``emirl table1`` does, runs the chosen
method's robot policy on the Pincher ball by ball with tracing on, and writes
every body pose on a ``sim_time`` timeline, the MDP state and chosen action as
text, gripper force and per-ball peak contact force as plots, and drop / damage
events. Open it with ``rerun run.rrd``.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from experiments.methods import METHODS, learn_rewards
from experiments.table1 import CORRECT_BIN, calibration_path, make_robot, score, sim_policy
from irl.domains.sorting import human_demonstrations


def record_run(method: str, seed: int, out: Path, calibration: Path | None, n_per_type: int = 6,
               restarts: int = 10, every: int = 10) -> dict:
    """Run one seed's policy for ``method`` with tracing and write the recording."""
    from sim.pincher_sim import PincherSim, Trace
    from sim.recording import write_recording
    from sim.runner import ball_sequence, run_ball

    demos = human_demonstrations(n_balls=4 * n_per_type, seed=seed)
    weights = learn_rewards(demos, seed=seed, restarts=restarts)[method]
    policy = sim_policy(make_robot(calibration), weights)

    rng = np.random.default_rng(seed)  # the same order, placement and physics as table1
    sim = PincherSim()
    times, xpos, xquat, grip, peak = [], [], [], [], []
    texts, events, outcomes = [], [], []
    offset = 0.0
    for i, ball_type in enumerate(ball_sequence(n_per_type, rng)):
        trace = Trace(every=every)
        o = run_ball(sim, ball_type, policy, rng, trace=trace)
        outcomes.append(o)
        arr = trace.arrays()
        if arr["times"].size == 0:
            continue
        t0 = arr["times"][0]
        t = arr["times"] - t0 + offset
        times.append(t)
        xpos.append(arr["xpos"])
        xquat.append(arr["xquat"])
        grip.append(arr["gripper_force"])
        force = arr["ball_force"].reshape(len(t), -1).max(axis=1)
        peak.append(np.maximum.accumulate(force))
        clock = offset
        for state, action, duration in zip(o.states, o.actions, o.durations, strict=False):
            texts.append((clock, "mdp", f"ball {i} ({ball_type.name.lower()}): "
                          f"{_state_text(state)} -> {action.name.lower()}"))
            clock += duration
        for te, label in trace.events:
            events.append((te - t0 + offset, f"ball {i}: {label}"))
        right = "sorted" if o.sorted_bin == CORRECT_BIN[o.ball_type] else "not sorted"
        texts.append((t[-1], "mdp", f"ball {i} done: {right}, dropped={o.dropped}, "
                      f"damaged={o.damaged}, peak force {o.peak_force:.2f} N"))
        offset = t[-1] + 0.1

    times = np.concatenate(times)
    path = write_recording(
        out,
        sim.model,
        times,
        np.concatenate(xpos),
        np.concatenate(xquat),
        scalars={"gripper/force": np.concatenate(grip), "ball/peak_force": np.concatenate(peak)},
        texts=sorted(texts),
        events=sorted(events),
        app_id=f"emirl_{method}_seed{seed}",
    )
    result = score(outcomes)
    result["frames"] = int(times.size)
    result["path"] = str(path)
    return result


def _state_text(state) -> str:
    return (f"position={state.ball_position.name.lower()} holding={bool(state.holding_ball)} "
            f"time_bin={int(state.time_bin)}")


def add_arguments(parser) -> None:
    parser.add_argument("--method", choices=METHODS, default="em", help="learner (default em)")
    parser.add_argument("--seed", type=int, default=0, help="seed, as in table1 (default 0)")
    parser.add_argument("--out", type=Path, default=Path("run.rrd"), help="recording path")
    parser.add_argument("--balls-per-type", type=int, default=6, help="balls of each type (6)")
    parser.add_argument("--every", type=int, default=10, help="record every N physics steps")
    parser.add_argument("--restarts", type=int, default=10, help="EM restarts (default 10)")
    parser.add_argument("--calibration", type=Path, default=None, help="calibration JSON")
    parser.add_argument("--paper-drop", action="store_true", help="drop rates 0.11 / 0.17")


def run(args) -> int:
    start = time.perf_counter()
    calibration = calibration_path(args.calibration, args.paper_drop)
    res = record_run(args.method, args.seed, args.out, calibration, n_per_type=args.balls_per_type,
                     restarts=args.restarts, every=args.every)
    balls = 4 * args.balls_per_type
    print(f"{args.method}, seed {args.seed}: sorted {res['sorted']}/{balls}, dropped "
          f"{res['dropped']}, damaged {res['damaged']}; {res['frames']} frames")
    print(f"wrote {res['path']} in {time.perf_counter() - start:.1f} s; open it with "
          f"`rerun {res['path']}`")
    return 0
