"""``emirl uav``: Figure 3 of the paper, regenerated (Sec. 4.3).

ILE (Sec. 4.2) against the number of observed trajectories on the UAV grid
(:mod:`irl.domains.uav`) for Hidden Data EM, MaxEnt IRL (occluded steps ignored) and
IRL*, under (a) no occlusion, (b) the fixed forest (goal column), (c) a random 3x3
window per trajectory. MaxEnt IRL and IRL* need the same observable set in every
trajectory, so they are left out of (c), as in the paper.

One *run* draws 50 complete 5-step paths (the same paths in all three panels, only the
occlusion differs) and evaluates every method on the first ``n`` of them for each ``n``
in ``--counts`` (nested data). Runs are independent and seeded from ``--seed`` and
their index, so the figure is the same bit for bit for any ``--workers``.
A paired Student's t-test of EM against MaxEnt at every count of panel (b) is printed
and stored in the JSON.

Methods, as called here: ``hidden_data_em(restarts=10, select="likelihood")``,
``maxent_irl(visible=<not forest>)`` (init 0, so the goal and penalty weights,
whose features fire only in the forest, stay 0), ``irl_star`` (the core's defaults).
ILE is ``irl.ile`` (finite horizon, L1 over the 11 states at t = 0).

What the figure shows and why (the numbers: README.md): EM and MaxEnt coincide in (a) (the
core returns MaxEnt's solve when nothing is hidden); in (b) MaxEnt's ILE is the same in every
run: the goal and penalty weights keep their initial 0 and the movement weight it learns is a
constant reward, so every action ties and it plays N everywhere. EM tracks (a) because the
forest is small and the dynamics pin its hidden states (entering it from (3,3) by E can only
land in (4,3), which is absorbing); in (c) EM's ILE falls with the number of trajectories.
EM's and MaxEnt's ILE does not reach exactly 0 at 50 trajectories: in some runs the
demonstrations hold more penalty steps than slips alone explain (one early slip into (4,2)
counts 4 steps), MaxEnt's soft model explains them with a positive penalty weight, and the
learned policy walks into (4,2) from (4,1) or (3,2) when the goal is out of reach before the
horizon. IRL*, which scores the observed actions by their regret under the learned reward
besides matching the counts, ends above 0 in fewer runs.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from experiments.io import write_json

PANELS = ("none", "fixed", "random")
METHODS = ("em", "maxent", "irl_star")
LABELS = {"em": "Hidden Data EM", "maxent": "MaxEnt IRL", "irl_star": "IRL*"}
TITLES = {
    "none": "(a) no occlusion",
    "fixed": "(b) fixed occlusion (forest: goal column)",
    "random": "(c) random occlusion (3x3 window)",
}
APPLICABLE = {"none": METHODS, "fixed": METHODS, "random": ("em",)}
DEFAULT_COUNTS = (1, 2, 5, 10, 20, 30, 40, 50)
DEFAULT_RUNS = 30
#: Ridge of the MaxEnt dual (MaxEnt IRL and every EM M-step); default none, as the core.
#: Hard-optimal demonstrations put the empirical feature counts on (or, by sampling noise,
#: beyond) the boundary of what a soft policy can reach, where the dual has no finite
#: minimiser; the core's box |w| <= 100 (``irl.maxent.MAX_WEIGHT``) keeps it finite. A
#: ridge gives a higher ILE with few trajectories (try ``--l2 0.01``): it pulls the weakly
#: identified penalty weight towards 0, i.e. above the negative movement weight, so the
#: penalty looks harmless.
DEFAULT_L2 = 0.0
MAX_TRAJECTORIES = 50


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--runs",
        type=int,
        default=DEFAULT_RUNS,
        help=f"independent runs per point (paper: 100; default {DEFAULT_RUNS})",
    )
    parser.add_argument(
        "--counts",
        type=str,
        default=",".join(map(str, DEFAULT_COUNTS)),
        help="comma-separated numbers of trajectories (nested, <= 50)",
    )
    parser.add_argument(
        "--points", action="store_true", help="evaluate every count 1..50 (overrides --counts)"
    )
    parser.add_argument("--restarts", type=int, default=10, help="EM restarts (paper: 10)")
    parser.add_argument(
        "--l2",
        type=float,
        default=DEFAULT_L2,
        help="ridge on the MaxEnt and EM M-step duals (default 0, the core's)",
    )
    parser.add_argument(
        "--select",
        choices=("likelihood", "entropy"),
        default="likelihood",
        help="which EM restart to keep (paper: entropy)",
    )
    parser.add_argument(
        "--expert",
        choices=("hard", "soft"),
        default="hard",
        help="fugitive's policy: hard-optimal (default, as the authors) or soft",
    )
    parser.add_argument(
        "--panels",
        type=str,
        default=",".join(PANELS),
        help="comma-separated subset of none,fixed,random",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the whole figure")
    parser.add_argument(
        "--workers",
        type=int,
        default=min(2, os.cpu_count() or 1),
        help="parallel worker processes over runs",
    )
    parser.add_argument("--out", type=Path, default=Path("out/figure3.png"),
                        help="PNG path (default out/figure3.png)")
    parser.add_argument("--json", type=Path, default=None, help="write every number here")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


# --------------------------------------------------------------------------- one run
def run_one(
    index: int,
    seed: int,
    counts: tuple[int, ...],
    panels: tuple[str, ...],
    restarts: int = 10,
    expert: str = "hard",
    l2: float = DEFAULT_L2,
    select: str = "likelihood",
) -> dict[str, dict[str, np.ndarray]]:
    """ILE of every applicable method at every count, for run ``index``; ``{panel: {m: [C]}}``."""
    from irl import hidden_data_em, ile, irl_star, maxent_irl
    from irl.domains import uav

    mdp = uav.make_mdp()
    paths_ss, occl_ss, algo_ss = np.random.SeedSequence([seed, index]).spawn(3)
    pi = uav.expert_policy(mdp, expert)
    n_max = max(counts)
    states, actions = uav.sample_paths(mdp, pi, n_max, np.random.default_rng(paths_ss))
    occl_rng = np.random.default_rng(occl_ss)
    algo_seeds = algo_ss.generate_state(len(PANELS) * len(counts))
    out: dict[str, dict[str, np.ndarray]] = {}
    for p, panel in enumerate(PANELS):
        hidden = uav.hidden_sets(panel, n_max, occl_rng)  # drawn for every panel: stable streams
        if panel not in panels:
            continue
        trajs = [uav.observe(s, a, h) for s, a, h in zip(states, actions, hidden, strict=True)]
        visible = np.ones((uav.N_STATES, uav.N_ACTIONS), dtype=bool)
        if panel == "fixed":
            visible[list(uav.FOREST)] = False
        res = {m: np.empty(len(counts)) for m in APPLICABLE[panel]}
        for c, n in enumerate(counts):
            sub = trajs[:n]
            s = int(algo_seeds[p * len(counts) + c])
            w = hidden_data_em(mdp, sub, restarts=restarts, seed=s, l2=l2, select=select).weights
            res["em"][c] = ile(mdp, uav.TRUE_WEIGHTS, w)
            if "maxent" in res:
                w = maxent_irl(mdp, sub, visible=visible, l2=l2).weights
                res["maxent"][c] = ile(mdp, uav.TRUE_WEIGHTS, w)
            if "irl_star" in res:
                w = irl_star(mdp, sub, seed=s).weights
                res["irl_star"][c] = ile(mdp, uav.TRUE_WEIGHTS, w)
        out[panel] = res
    return out


def _run_star(job):
    return job[0], run_one(*job)


def collect(
    runs: int,
    seed: int,
    counts,
    panels,
    restarts: int = 10,
    expert: str = "hard",
    l2: float = DEFAULT_L2,
    select: str = "likelihood",
    workers: int = 1,
    progress: bool = True,
) -> dict[str, dict[str, np.ndarray]]:
    """ILE arrays ``{panel: {method: [runs, C]}}`` over all runs (ordered by run index)."""
    from tqdm import tqdm

    jobs = [
        (i, seed, tuple(counts), tuple(panels), restarts, expert, l2, select) for i in range(runs)
    ]
    results: list = [None] * runs
    bar = tqdm(total=runs, desc="uav runs", unit="run", disable=not progress, file=sys.stderr)
    if workers <= 1:
        for job in jobs:
            results[job[0]] = run_one(*job)
            bar.update()
    else:
        ctx = get_context("fork")  # workers inherit the imports; no __main__ guard needed
        with ProcessPoolExecutor(workers, mp_context=ctx) as pool:
            for i, res in pool.map(_run_star, jobs, chunksize=1):
                results[i] = res
                bar.update()
    bar.close()
    return {
        panel: {m: np.stack([r[panel][m] for r in results]) for m in results[0][panel]}
        for panel in results[0]
    }


# --------------------------------------------------------------------------- summary
def summarise(ile: dict, counts, runs: int, seed: int, **extra) -> dict:
    """The figure's numbers: panels -> methods -> n, mean, std, per run; p-values of (b)."""
    from scipy import stats

    doc: dict = {
        "panels": {},
        "p_values": {},
        "runs": runs,
        "seed": seed,
        "counts": list(counts),
        **extra,
    }
    for panel, methods in ile.items():
        doc["panels"][panel] = {
            m: {
                "n_trajectories": list(counts),
                "mean": a.mean(axis=0).tolist(),
                "std": a.std(axis=0).tolist(),
                "ile_per_run": a.tolist(),
            }
            for m, a in methods.items()
        }
    if "fixed" in ile and runs > 1:
        em, me = ile["fixed"]["em"], ile["fixed"]["maxent"]
        pv = []
        for c in range(len(counts)):
            d = em[:, c] - me[:, c]
            pv.append(
                float(stats.ttest_rel(em[:, c], me[:, c]).pvalue)
                if d.std() > 0
                else (1.0 if d.mean() == 0 else 0.0)
            )
        doc["p_values"]["fixed"] = pv
    return doc


def table(doc: dict) -> str:
    """Short text table: mean +- std per panel, method and count; p-values of (b)."""
    counts = doc["counts"]
    lines = []
    head = f"{'panel':<7}{'method':<16}" + "".join(f"{n:>13d}" for n in counts)
    lines.append(head)
    lines.append("-" * len(head))
    for panel, methods in doc["panels"].items():
        for m, d in methods.items():
            cells = "".join(
                f"{mu:7.2f}±{sd:<5.2f}" for mu, sd in zip(d["mean"], d["std"], strict=True)
            )
            lines.append(f"{panel:<7}{LABELS[m]:<16}{cells}")
    if "fixed" in doc["p_values"]:
        cells = "".join(f"{p:13.1e}" for p in doc["p_values"]["fixed"])
        lines.append(f"{'fixed':<7}{'p (EM vs ME)':<16}{cells}")
    return "\n".join(lines)


def plot(doc: dict, path: Path) -> None:
    """Three panels, mean ILE with standard-deviation error bars (as the paper's Fig. 3)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    styles = {
        "em": dict(color="tab:blue", marker="o", linestyle="-"),
        "maxent": dict(color="tab:red", marker="s", linestyle="--"),
        "irl_star": dict(color="tab:green", marker="^", linestyle=":"),
    }
    offsets = {"em": 0.0, "maxent": -0.4, "irl_star": 0.4}  # keep error bars apart
    panels = list(doc["panels"])
    fig, axes = plt.subplots(
        1, len(panels), figsize=(4.4 * len(panels), 4.2), sharey=True, squeeze=False
    )
    top = max(max(np.add(d["mean"], d["std"])) for p in panels for d in doc["panels"][p].values())
    handles = {}
    for ax, panel in zip(axes[0], panels, strict=True):
        for m in METHODS:
            d = doc["panels"][panel].get(m)
            if d is None:
                continue
            x = np.asarray(d["n_trajectories"], dtype=float) + offsets[m]
            h = ax.errorbar(
                x,
                d["mean"],
                yerr=d["std"],
                capsize=2.5,
                linewidth=1.3,
                elinewidth=0.9,
                markersize=4,
                label=LABELS[m],
                **styles[m],
            )
            handles.setdefault(m, h)
        em, me = doc["panels"][panel].get("em"), doc["panels"][panel].get("maxent")
        if em is not None and me is not None and np.allclose(em["mean"], me["mean"]):
            ax.text(
                0.97,
                0.96,
                "Hidden Data EM and MaxEnt IRL\ncoincide (nothing hidden)",
                ha="right",
                va="top",
                transform=ax.transAxes,
                fontsize=8.5,
                color="0.35",
            )
        missing = [LABELS[m] for m in METHODS if m not in doc["panels"][panel]]
        if missing:
            ax.text(
                0.97,
                0.96,
                " and ".join(missing) + "\nnot applicable",
                ha="right",
                va="top",
                transform=ax.transAxes,
                fontsize=8.5,
                color="0.35",
            )
        ax.set_title(TITLES[panel], fontsize=10)
        ax.set_xlabel("number of observed trajectories")
        ax.set_xlim(-1.5, max(doc["counts"]) + 2)
        ax.set_ylim(bottom=-0.04 * top, top=1.06 * top)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("ILE (lower is better)")
    fig.legend(
        [handles[m] for m in METHODS if m in handles],
        [LABELS[m] for m in METHODS if m in handles],
        loc="lower center",
        ncol=len(handles),
        fontsize=9,
        frameon=False,
    )
    fig.suptitle(
        f"UAV reconnaissance (Fig. 3): mean ILE, bars = 1 std over {doc['runs']} runs", fontsize=11
    )
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)


# --------------------------------------------------------------------------- CLI
def _parse_counts(args) -> tuple[int, ...]:
    if args.points:
        return tuple(range(1, MAX_TRAJECTORIES + 1))
    try:
        counts = tuple(sorted({int(c) for c in args.counts.split(",") if c.strip()}))
    except ValueError:
        msg = f"--counts must be comma-separated integers, got {args.counts!r}"
        raise ValueError(msg) from None
    if not counts or counts[0] < 1 or counts[-1] > MAX_TRAJECTORIES:
        raise ValueError(f"--counts must lie in 1..{MAX_TRAJECTORIES}, got {args.counts!r}")
    return counts


def run(args) -> int:
    counts = _parse_counts(args)
    panels = tuple(p.strip() for p in args.panels.split(",") if p.strip())
    bad = [p for p in panels if p not in PANELS]
    if bad or not panels:
        raise ValueError(f"--panels must name some of {PANELS}, got {args.panels!r}")
    if args.runs < 1 or args.restarts < 1 or args.workers < 1:
        raise ValueError("--runs, --restarts and --workers must be >= 1")
    t0 = time.perf_counter()
    ile = collect(
        args.runs,
        args.seed,
        counts,
        panels,
        args.restarts,
        args.expert,
        args.l2,
        args.select,
        workers=args.workers,
        progress=not args.no_progress,
    )
    elapsed = time.perf_counter() - t0
    doc = summarise(
        ile,
        counts,
        args.runs,
        args.seed,
        restarts=args.restarts,
        expert=args.expert,
        l2=args.l2,
        select=args.select,
    )
    print(table(doc))
    print(
        f"{args.runs} runs x {len(counts)} counts x {len(panels)} panels in {elapsed:.1f} s "
        f"with {args.workers} worker(s)"
    )
    plot(doc, args.out)
    print(f"figure: {args.out}")
    if args.json is not None:
        print(f"numbers: {write_json(args.json, doc)}")
    return 0
