"""experiments.plots: the Table 1 and calibration figures, from either calibration layout."""

import numpy as np
import pytest
from matplotlib import image

from experiments import cli
from experiments.plots import calibrate_figure, calibration_rates, table1_figure
from experiments.table1 import summarise

TYPES = ("HARD_BLACK", "SOFT_RED", "HARD_WHITE", "SOFT_GREEN")


def legacy_result(n=40):
    """Today's ``calibrate`` layout: per-type rates in ``drop_by_type`` / ``damage``."""
    drop = {t: {"default": 4 / n, "gentle": 6 / n} for t in TYPES}
    damage = {t: {"default": (n - 1) / n if "SOFT" in t else 0.0,
                  "gentle": 2 / n if "SOFT" in t else 0.0} for t in TYPES}
    return {"drop_by_type": drop, "damage": damage, "trials": n, "drop": {}}


def by_type_result(n=40):
    """The per-type layout: ``by_type[type][grasp] = {drop, damage, trials}``."""
    old = legacy_result(n)
    return {"drop": {"default": 0.1, "gentle": 0.15}, "trials": n,
            "by_type": {t: {g: {"drop": old["drop_by_type"][t][g],
                                "damage": old["damage"][t][g], "trials": n}
                            for g in ("default", "gentle")} for t in TYPES}}


def test_both_calibration_layouts_give_the_same_rates():
    assert calibration_rates(legacy_result()) == calibration_rates(by_type_result())
    assert calibration_rates(legacy_result())["SOFT_RED"]["default"]["damage"] == (39 / 40, 40)


@pytest.mark.parametrize("make", [legacy_result, by_type_result])
def test_calibrate_figure_is_an_image(tmp_path, make):
    path = calibrate_figure(make(), tmp_path / "sub" / "cal.png")
    img = image.imread(path)
    assert img.ndim == 3 and img.shape[0] > 200 and img.shape[1] > 400
    assert img[..., :3].std() > 0.05  # something is drawn
    assert [p.name for p in path.parent.iterdir()] == ["cal.png"]  # no temporary left


def test_table1_figure_is_an_image(tmp_path):
    rng = np.random.default_rng(0)
    per_seed = [{m: {"sorted": int(rng.integers(18, 25)), "dropped": int(rng.integers(0, 3)),
                     "damaged": int(rng.integers(0, 12))}
                 for m in ("maxent", "irl_star", "em", "control")} for _ in range(3)]
    path = table1_figure(summarise(per_seed), 24, 3, tmp_path / "t1.svg")
    assert path.read_text().lstrip().startswith("<?xml")


@pytest.mark.parametrize("command", [["table1"], ["calibrate"]])
def test_plot_path_is_checked_before_any_work(command, tmp_path, capsys):
    assert cli.main([*command, "--plot", str(tmp_path / "fig.xyz")]) == 2
    assert "--plot" in capsys.readouterr().err
