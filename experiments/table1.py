"""Table 1 end to end: learned rewards run on the simulated Pincher (paper Sec. 4.3).

Per seed: the synthetic human sorts 24 balls (grasp hidden from the learner) ->
each of the four methods learns a reward -> the reward is transferred to the
robot MDP (drop rates measured by ``emirl calibrate``) and solved -> the policy
runs on the MuJoCo Pincher ball by ball, choosing each action from the state
read from the simulator -> sorted / dropped / damaged are counted from the physics.
"""

from __future__ import annotations

import json
import time
from concurrent.futures import ProcessPoolExecutor
from importlib import resources
from pathlib import Path

import numpy as np
from tqdm import tqdm

from experiments.methods import LABELS, METHODS, learn_rewards
from irl.domains.sorting import (
    BallPosition,
    BallType,
    human_demonstrations,
    load_calibration,
    policy_callback,
    robot_mdp,
    robot_mdp_from_calibration,
)

#: The paper's Table 1 (one run of 24 balls on the real arm): sorted, dropped, damaged.
PAPER_TABLE1 = {
    "maxent": (23, 1, 11),
    "irl_star": (21, 3, 5),
    "em": (23, 1, 0),
    "control": (23, 1, 0),
}
#: The human's sort: hard black and soft red to bin 1, hard white and soft green to bin 2.
CORRECT_BIN = {
    BallType.HARD_BLACK: BallPosition.BIN1,
    BallType.SOFT_RED: BallPosition.BIN1,
    BallType.HARD_WHITE: BallPosition.BIN2,
    BallType.SOFT_GREEN: BallPosition.BIN2,
}
COUNTS = ("sorted", "dropped", "damaged")


def shipped_calibration() -> Path:
    """The calibration JSON shipped with the package (regenerate with ``emirl calibrate``)."""
    return Path(str(resources.files("experiments") / "data" / "calibration.json"))


PAPER_DROP = {"hard": 0.11, "soft": 0.17}


def calibration_path(calibration: str | Path | None, paper: bool) -> Path | None:
    """The calibration JSON to build the robot MDP from, or None for the paper's rates."""
    return None if paper else Path(calibration or shipped_calibration())


def make_robot(calibration: Path | None):
    """The robot MDP: measured drop rates and durations, or the paper's 0.11 / 0.17."""
    if calibration is None:
        return robot_mdp(drop_hard=PAPER_DROP["hard"], drop_soft=PAPER_DROP["soft"])
    return robot_mdp_from_calibration(calibration)


def drop_rates(calibration: Path | None) -> dict[str, float]:
    """The drop probabilities the robot MDP is built with."""
    if calibration is None:
        return dict(PAPER_DROP)
    cal = load_calibration(calibration)
    return {"hard": float(cal["drop"]["hard"]), "soft": float(cal["drop"]["soft"])}


def sim_policy(robot, weights):
    """Wrap the robot MDP's optimal policy for ``weights`` as a simulator policy."""
    act = policy_callback(robot, weights)

    def policy(state):
        return act(state.ball_position, state.ball_type, state.holding_ball, state.time_bin)

    return policy


def score(outcomes) -> dict:
    """Counts of one 24-ball run, read from the physics outcomes."""
    return {
        "sorted": sum(o.sorted_bin == CORRECT_BIN[o.ball_type] for o in outcomes),
        "dropped": sum(bool(o.dropped) for o in outcomes),
        "damaged": sum(bool(o.damaged) for o in outcomes),
        "balls": [
            {
                "type": int(o.ball_type),
                "bin": None if o.sorted_bin is None else int(o.sorted_bin) - 1,
                "dropped": bool(o.dropped),
                "damaged": bool(o.damaged),
                "peak_force": round(float(o.peak_force), 4),
                "actions": [a.name.lower() for a in o.actions],
            }
            for o in outcomes
        ],
    }


def run_seed(seed: int, calibration: Path | None, n_per_type: int = 6, restarts: int = 10,
             methods=METHODS) -> dict:
    """One seed of the pipeline: demonstrations -> rewards -> robot policy -> MuJoCo."""
    from sim.runner import run_sort  # MuJoCo is imported in the worker only

    demos = human_demonstrations(n_balls=4 * n_per_type, seed=seed)
    rewards = learn_rewards(demos, seed=seed, restarts=restarts)
    robot = make_robot(calibration)
    out = {}
    for method in methods:
        w = np.asarray(rewards[method], dtype=float)
        outcomes = run_sort(sim_policy(robot, w), n_per_type=n_per_type, seed=seed)
        out[method] = {"seed": seed, "weights": [round(float(x), 6) for x in w], **score(outcomes)}
    return out


def summarise(per_seed: list[dict], methods=METHODS) -> dict:
    """Mean and standard deviation of the counts over seeds, per method."""
    out = {}
    for m in methods:
        rows = [r[m] for r in per_seed]
        entry = {
            c: {
                "mean": float(np.mean([r[c] for r in rows])),
                "std": float(np.std([r[c] for r in rows])),
            }
            for c in COUNTS
        }
        entry["per_seed"] = rows
        out[m] = entry
    return out


def format_table(summary: dict, balls: int) -> str:
    """Table 1 with the paper's numbers beside ours."""
    head = f"{'Method':<24}" + "".join(f"{c + ' (ours)':>17}{'paper':>7}" for c in COUNTS)
    lines = [f"Table 1: {balls} balls, ours = mean ± std over seeds", head, "-" * len(head)]
    for m, entry in summary.items():
        cells = "".join(
            f"{entry[c]['mean']:>10.1f} ± {entry[c]['std']:<4.1f}{PAPER_TABLE1[m][i]:>7d}"
            for i, c in enumerate(COUNTS)
        )
        lines.append(f"{LABELS[m]:<24}{cells}")
    return "\n".join(lines)


def add_arguments(parser) -> None:
    parser.add_argument("--seeds", type=int, default=10, help="number of seeds (default 10)")
    parser.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    parser.add_argument("--workers", type=int, default=2, help="parallel processes (default 2)")
    parser.add_argument("--balls-per-type", type=int, default=6, help="balls of each type (6)")
    parser.add_argument("--restarts", type=int, default=10, help="EM restarts (default 10)")
    parser.add_argument("--calibration", type=Path, default=None,
                        help="calibration JSON from `emirl calibrate` (default: the shipped one)")
    parser.add_argument("--paper-drop", action="store_true",
                        help="use the paper's drop rates 0.11 / 0.17 instead of measured ones")
    parser.add_argument("--json", type=Path, default=None, help="write every number here")


def run(args) -> int:
    if args.seeds < 1 or args.balls_per_type < 1 or args.workers < 1:
        raise ValueError("--seeds, --balls-per-type and --workers must be >= 1")
    calibration = calibration_path(args.calibration, args.paper_drop)
    drops = drop_rates(calibration)
    seeds = list(range(args.seed, args.seed + args.seeds))
    source = "paper" if args.paper_drop else "measured"
    print(f"robot MDP drop rates ({source}): default grasp {drops['hard']:.3f}, "
          f"gentle grasp {drops['soft']:.3f}")
    start = time.perf_counter()
    kwargs = dict(calibration=calibration, n_per_type=args.balls_per_type, restarts=args.restarts)
    if args.workers == 1 or len(seeds) == 1:
        per_seed = [run_seed(s, **kwargs) for s in tqdm(seeds, desc="seeds", unit="seed")]
    else:
        with ProcessPoolExecutor(max_workers=min(args.workers, len(seeds))) as pool:
            futures = [pool.submit(run_seed, s, **kwargs) for s in seeds]
            per_seed = [f.result() for f in tqdm(futures, desc="seeds", unit="seed")]
    summary = summarise(per_seed)
    balls = 4 * args.balls_per_type
    print(format_table(summary, balls))
    print(f"({len(seeds)} seeds, {time.perf_counter() - start:.0f} s)")
    if args.json:
        payload = {
            "methods": summary,
            "seeds": len(seeds),
            "seed": args.seed,
            "balls": balls,
            "drop_rates": drops,
            "drop_source": source,
            "paper": {m: dict(zip(COUNTS, v, strict=True)) for m, v in PAPER_TABLE1.items()},
        }
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(payload, indent=1))
        print(f"wrote {args.json}")
    return 0
