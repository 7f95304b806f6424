"""Figures are written, are PNG, and are not blank; the sweep writes its figures."""

import sys

import numpy as np
import pytest
from matplotlib.image import imread

from alts_pin import experiments as ex
from alts_pin import load_robot, paper_task, plots
from alts_pin.cli import main
from alts_pin.planner import plan


def _not_blank(path) -> None:
    img = imread(path)[..., :3]
    assert img.shape[0] > 200 and img.shape[1] > 200
    assert img.var() > 1e-3, f"{path} looks blank"
    ink = (img.min(axis=-1) < 0.9).mean()  # share of pixels that are not (nearly) white
    assert ink > 0.02, f"{path}: only {ink:.1%} drawn"


@pytest.fixture(scope="module")
def scara_runs():
    task = paper_task(load_robot("scara"), two_via=True)
    # enough updates for ALTS to try a few bases
    return task, {m: plan(task, m, seed=0, updates=120, stall=0.02) for m in ("lwr-pi2", "alts")}


def test_one_run_figures(scara_runs, tmp_path):
    task, res = scara_runs
    assert res["alts"].bases, "the figure needs a basis change to show"
    for path in (
        plots.joint_trajectories(res, task, tmp_path / "traj.png"),
        plots.bases(res["alts"], task, tmp_path / "bases.png"),
        plots.arm_snapshots(res, task, tmp_path / "arm.png"),
        plots.run_figure(res["alts"], task, tmp_path / "run.png"),
        plots.run_figure(res["lwr-pi2"], task, tmp_path / "run_lwr.png"),
    ):
        _not_blank(path)


def test_planar10_arm_and_ur5_track(tmp_path):
    p10 = paper_task(load_robot("planar10"), via=(1.0,))
    res = {m: plan(p10, m, seed=0, updates=20) for m in ("lwr-pi2", "alts")}
    _not_blank(plots.arm_snapshots(res, p10, tmp_path / "arm10.png"))
    ur5 = paper_task(load_robot("ur5"), via=(1.5,))
    res = {m: plan(ur5, m, seed=0, updates=20) for m in ("lwr-pi2", "alts")}
    _not_blank(plots.track_3d(res, ur5, tmp_path / "track.png"))
    _not_blank(plots.run_figure(res["alts"], ur5, tmp_path / "run_ur5.png"))


def test_sweep_figures_from_records(tmp_path):
    rng = np.random.default_rng(0)
    series = {
        m: [(t, 1e7 * (k + 1) * (1 + t), 1e6) for t in (1.25, 1.5, 1.75)]
        for k, m in enumerate(plots.COLORS)
    }
    _not_blank(plots.cost_vs_via(series, tmp_path / "via.png"))
    per = {
        m: [(g, 1e7 / g * (1 + rng.random(5)), 1e-2 / g * rng.random(5)) for g in (4, 6, 10)]
        for m in plots.COLORS
    }
    _not_blank(plots.cost_vs_basis(per, tmp_path / "gamma.png"))
    curve = {
        "rollouts": list(range(10, 510, 5))[:100],
        "cost": list(np.geomspace(1e9, 1e6, 100)),
        "events": [[40, "kept"], [70, "reverted"]],
    }
    _not_blank(
        plots.learning_curves({m: [curve, curve] for m in plots.COLORS}, tmp_path / "lc.png")
    )


def test_reproduce_writes_every_figure(tmp_path):
    grid = ex.make_grid("scara", via_times=(1.3, 1.6), seeds=2, options={"updates": 60})
    _, _, figs = ex.reproduce(grid, tmp_path, jobs=1, quiet=True, log=lambda *a: None)
    names = {p.name for p in figs}
    assert names == {
        "cost_vs_via.png", "learning_curves.png", "trajectories.png", "bases.png", "arm.png"
    }  # fmt: skip
    for p in figs:
        _not_blank(p)
    # the trajectory figures drew the stored full results of the first seed
    assert len(list((tmp_path / "results").glob("*.json"))) == 4


def test_plot_option_of_plan(tmp_path, capsys):
    out = tmp_path / "run.png"
    argv = [
        "plan",
        "--urdf",
        "scara",
        "--method",
        "ilwr-pi2",
        "--updates",
        "20",
        "--plot",
        str(out),
    ]
    assert main(argv) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    _not_blank(out)


def test_core_and_planner_never_import_matplotlib():
    import subprocess

    code = "import sys, alts_pin.planner, alts_pin.cli; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
