"""The four learners of paper Sec. 4.3 on ball-sorting demonstrations (Tables 1-3).

``learn_rewards(demonstrations)`` runs, on the human MDP:

* ``maxent``   -- MaxEnt IRL with the hidden parts ignored, as the authors coded it: the
  gentle features are counted neither in the data nor in the model's expectation
  (:func:`irl.domains.sorting.grasp_visibility`), so phi_9..12 get no gradient and stay 0;
* ``irl_star`` -- IRL* (Bogert & Doshi 2014) with the same visibility;
* ``em``       -- Hidden Data EM (paper Sec. 3.3) on the trajectories with the grasp hidden;
* ``control``  -- the occlusion-free control: MaxEnt IRL on the same demonstrations with the
  grasp revealed (needs complete demonstrations).

A demonstration by a deterministic expert is separable (every soft ball is handled gently),
so the unregularised MaxEnt maximum-likelihood weights are infinite; all gradient learners
use the same small ridge ``l2`` (default 0.1) to keep them finite. The paper's solver (positive,
L1-normalised exponentiated gradient) bounds them another way.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from irl import hidden_data_em, irl_star, maxent_irl
from irl.domains.sorting import grasp_visibility, hide_grasp, human_mdp

METHODS = ("maxent", "irl_star", "em", "control")
LABELS = {
    "maxent": "MaxEnt IRL",
    "irl_star": "IRL*",
    "em": "Hidden Data EM",
    "control": "Occlusion-free control",
}
DEFAULT_L2 = 0.1


@dataclass
class Learned:
    """Weights of one method and what its solver reported."""

    method: str
    weights: np.ndarray
    info: dict = field(default_factory=dict)


def _complete(trajectories) -> bool:
    return all(t.fully_observed for t in trajectories)


def applicable_methods(demonstrations) -> tuple[str, ...]:
    """:data:`METHODS`, less the control when something in ``demonstrations`` is hidden."""
    if _complete(demonstrations):
        return METHODS
    return tuple(m for m in METHODS if m != "control")


def learn(
    demonstrations,
    seed: int = 0,
    *,
    mdp=None,
    methods=METHODS,
    l2: float = DEFAULT_L2,
    restarts: int = 10,
) -> dict[str, Learned]:
    """Run ``methods`` on ``demonstrations`` (complete, or with the grasp already hidden).

    Complete demonstrations are hidden with :func:`hide_grasp` for all but the control;
    the control needs complete ones (ValueError otherwise). ``seed`` seeds EM's restarts
    and IRL*'s starting points.
    """
    mdp = human_mdp() if mdp is None else mdp
    demonstrations = list(demonstrations)
    unknown = [m for m in methods if m not in METHODS]
    if unknown:
        raise ValueError(f"unknown methods {unknown}; expected a subset of {METHODS}")
    complete = _complete(demonstrations)
    if "control" in methods and not complete:
        raise ValueError("the occlusion-free control needs complete demonstrations (grasp shown)")
    hidden = hide_grasp(demonstrations)
    visible = grasp_visibility(mdp)
    out: dict[str, Learned] = {}
    for m in methods:
        if m == "em":
            r = hidden_data_em(mdp, hidden, restarts=restarts, seed=seed, l2=l2)
            info = {
                "iterations": r.iterations,
                "converged": r.converged,
                "log_likelihood": r.log_likelihood,
                "restart": r.restart,
            }
        else:
            if m == "maxent":
                r = maxent_irl(mdp, hidden, visible=visible, l2=l2)
            elif m == "irl_star":
                r = irl_star(mdp, hidden, visible=visible, seed=seed)
            else:  # control
                r = maxent_irl(mdp, demonstrations, l2=l2)
            info = {"success": r.success, "iterations": r.n_iterations}
        out[m] = Learned(m, r.weights, info)
    return out


def learn_rewards(demonstrations, seed: int = 0, **kwargs) -> dict[str, np.ndarray]:
    """``{method: weights [12]}`` for the four methods (see :func:`learn` for the options).

    With demonstrations whose grasp is already hidden (e.g. a user's file), the control is
    skipped unless ``methods`` names it.
    """
    demonstrations = list(demonstrations)
    kwargs.setdefault("methods", applicable_methods(demonstrations))
    return {m: r.weights for m, r in learn(demonstrations, seed, **kwargs).items()}
