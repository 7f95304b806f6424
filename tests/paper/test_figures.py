"""The paper's figures are written, are PNG, and are not blank; the sweep writes its figures."""

import numpy as np
import pytest

from alts_pin import load_robot, paper_task
from alts_pin.paper import figures, motion
from alts_pin.paper.grid import make_grid
from alts_pin.paper.reproduce import reproduce
from alts_pin.planner import METHODS, plan


@pytest.fixture(scope="module")
def scara_runs():
    task = paper_task(load_robot("scara"), two_via=True)
    return task, {m: plan(task, m, seed=0, updates=60) for m in ("lwr-pi2", "alts")}


def test_one_run_figures(scara_runs, tmp_path, not_blank):
    task, res = scara_runs
    for path in (
        motion.joint_trajectories(res, task, tmp_path / "traj.png"),
        motion.arm_snapshots(res, task, tmp_path / "arm.png"),
    ):
        not_blank(path)


def test_planar10_arm_and_ur5_track(tmp_path, not_blank):
    p10 = paper_task(load_robot("planar10"), via=(1.0,))
    res = {m: plan(p10, m, seed=0, updates=20) for m in ("lwr-pi2", "alts")}
    not_blank(motion.arm_snapshots(res, p10, tmp_path / "arm10.png"))
    ur5 = paper_task(load_robot("ur5"), via=(1.5,))
    res = {m: plan(ur5, m, seed=0, updates=20) for m in ("lwr-pi2", "alts")}
    not_blank(motion.track_3d(res, ur5, tmp_path / "track.png"))


def test_sweep_figures_from_records(tmp_path, not_blank):
    rng = np.random.default_rng(0)
    series = {
        m: [(t, 1e7 * (k + 1) * (1 + t), 1e6) for t in (1.25, 1.5, 1.75)]
        for k, m in enumerate(METHODS)
    }
    not_blank(figures.cost_vs_via(series, tmp_path / "via.png"))
    per = {
        m: [(g, 1e7 / g * (1 + rng.random(5)), 1e-2 / g * rng.random(5)) for g in (4, 6, 10)]
        for m in METHODS
    }
    not_blank(figures.cost_vs_basis(per, tmp_path / "gamma.png"))
    curve = {
        "rollouts": list(range(10, 510, 5))[:100],
        "cost": list(np.geomspace(1e9, 1e6, 100)),
        "events": [[40, "kept"], [70, "reverted"]],
    }
    not_blank(figures.learning_curves({m: [curve, curve] for m in METHODS}, tmp_path / "lc.png"))


def test_reproduce_writes_every_figure(tmp_path, not_blank):
    grid = make_grid("scara", via_times=(1.3, 1.6), seeds=2, options={"updates": 60})
    _, _, figs = reproduce(grid, tmp_path, jobs=1, quiet=True, log=lambda *a: None)
    names = {p.name for p in figs}
    assert names == {
        "cost_vs_via.png", "learning_curves.png", "trajectories.png", "bases.png", "arm.png",
        "optimizer_gap.png",
    }  # fmt: skip
    for p in figs:
        not_blank(p)
    # the trajectory figures drew the stored full results of the first seed
    assert len(list((tmp_path / "results").glob("*.json"))) == len(METHODS)
