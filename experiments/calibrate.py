"""``emirl calibrate``: measure drop and damage rates of the simulated Pincher.

For every ball type and grasp (default = grab default + release default, gentle = grab gentle +
release gentle) run N seeded grasp-and-carry trials (grab, centre, bin, release), read drops
and damage from the physics, and print them with Wilson 95 % intervals beside the paper's
robot-MDP values (:func:`experiments.calibration.paper`). ``--json PATH`` also writes them in
the layout :mod:`experiments.calibration` reads: ``{"drop": {"default": p, "gentle": p},
"damage": {"<BallType name>": {"default": p, "gentle": p}}, "trials": N, "durations": ...}``.
"""

from __future__ import annotations

import argparse
from functools import partial
from pathlib import Path

import numpy as np

from experiments import calibration
from experiments.io import write_json
from irl.domains.sorting import GRASPS


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval for k successes in n trials."""
    if n <= 0:
        return (0.0, 1.0)
    p = k / n
    den = 1 + z * z / n
    c = (p + z * z / (2 * n)) / den
    h = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (float(max(0.0, c - h)), float(min(1.0, c + h)))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--trials", type=int, default=400,
                        help="trials per ball type and grasp (default 400)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", type=Path, default=None,
                        help="also write the rates to this JSON (the shipped one: "
                        f"{calibration.DEFAULT_PATH})")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def calibrate(trials: int, seed: int = 0, progress: bool = True) -> dict:
    """Run the trials; return the JSON-ready dictionary."""
    from tqdm import tqdm

    from irl.domains.sorting import BallType, correct_action
    from sim.pincher_sim import PincherSim, SimConfig
    from sim.runner import run_ball

    if trials <= 0:
        raise ValueError(f"--trials must be positive, got {trials}")
    cfg = SimConfig()
    sim = PincherSim(cfg)
    counts: dict[str, dict[str, dict[str, int]]] = {}
    durations: dict[str, list[float]] = {}
    jobs = [(t, g) for t in BallType for g in GRASPS]
    bar = tqdm(total=len(jobs) * trials, disable=not progress, desc="calibrate", leave=False)
    for j, (t, grasp) in enumerate(jobs):
        policy = partial(correct_action, gentle=grasp == "gentle")
        rng = np.random.default_rng([seed, j])
        c = {"drop": 0, "damage": 0, "sorted": 0}
        for _ in range(trials):
            out = run_ball(sim, t, policy, rng)
            c["drop"] += out.dropped
            c["damage"] += out.damaged
            c["sorted"] += out.sorted_bin is not None and not out.dropped
            for a, dt in zip(out.actions, out.durations, strict=True):
                durations.setdefault(a.name, []).append(dt)
            bar.update()
        counts.setdefault(t.name, {})[grasp] = c
    bar.close()
    n_all = trials * len(BallType)
    drop = {g: sum(counts[t.name][g]["drop"] for t in BallType) for g in GRASPS}

    def per_type(value) -> dict:
        """``{type name: {grasp: value(counts of that type and grasp)}}``."""
        return {t.name: {g: value(counts[t.name][g]) for g in GRASPS} for t in BallType}

    return {
        "drop": {g: drop[g] / n_all for g in drop},
        "damage": per_type(lambda c: c["damage"] / trials),
        "trials": trials,
        "durations": {a: round(float(np.mean(v)), 4) for a, v in sorted(durations.items())},
        "drop_ci95": {g: wilson(drop[g], n_all) for g in drop},
        "drop_by_type": per_type(lambda c: c["drop"] / trials),
        "damage_ci95": per_type(lambda c: wilson(c["damage"], trials)),
        "sorted": per_type(lambda c: c["sorted"] / trials),
        "seed": seed,
        "paper_drop": calibration.paper().drop,
        "note": "grasp-and-carry trials in MuJoCo (sim/pincher_sim.py); 'default'/'gentle' = "
                "the grasp and release; drop = ball left the gripper before the release; "
                "damage = soft ball peak handling contact force > threshold; "
                "durations = mean primitive time per action (s)",
        "damage_threshold_N": cfg.damage_threshold,
        "force_N": {"default": cfg.force_default, "gentle": cfg.force_gentle},
    }


def format_report(res: dict) -> str:
    paper = calibration.paper().drop
    lines = [f"trials per ball type and grasp: {res['trials']}",
             f"{'rate':<24}{'grasp':<9}{'measured':>9}  {'95% CI':<17}{'paper':>6}"]
    for g in GRASPS:
        lo, hi = res["drop_ci95"][g]
        lines.append(f"{'drop (all types)':<24}{g:<9}{res['drop'][g]:>9.3f}  "
                     f"[{lo:.3f}, {hi:.3f}]   {paper[g]:>6.2f}")
    for t, per in res["damage"].items():
        for g in GRASPS:
            lo, hi = res["damage_ci95"][t][g]
            lines.append(f"{'damage ' + t:<24}{g:<9}{per[g]:>9.3f}  "
                         f"[{lo:.3f}, {hi:.3f}]")
    for t, per in res["drop_by_type"].items():
        lines.append(f"{'drop ' + t:<24}default {per['default']:.3f}   gentle {per['gentle']:.3f}")
    lines.append("mean primitive durations (s): " + ", ".join(
        f"{a.lower()} {v:.2f}" for a, v in res["durations"].items()))
    return "\n".join(lines)


def run(args) -> int:
    res = calibrate(args.trials, args.seed, progress=not args.no_progress)
    print(format_report(res))
    if args.json is not None:
        print(f"wrote {write_json(args.json, res)}")
    return 0
