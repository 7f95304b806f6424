"""One plan's figures are written, are PNG, and are not blank; plotting stays out of the core."""

import sys

import pytest

from alts_pin import load_robot, paper_task, plots
from alts_pin.cli import main
from alts_pin.planner import plan


@pytest.fixture(scope="module")
def scara_runs():
    task = paper_task(load_robot("scara"), two_via=True)
    # enough updates for ALTS to try a few bases
    opts = {"updates": 120, "stall": 0.02, "profile": "paper"}  # the paper's trigger: fires early
    return task, {m: plan(task, m, seed=0, **opts) for m in ("lwr-pi2", "alts")}


def test_one_run_figures(scara_runs, tmp_path, not_blank):
    task, res = scara_runs
    assert res["alts"].bases, "the figure needs a basis change to show"
    for path in (
        plots.bases(res["alts"], task, tmp_path / "bases.png"),
        plots.run_figure(res["alts"], task, tmp_path / "run.png"),
        plots.run_figure(res["lwr-pi2"], task, tmp_path / "run_lwr.png"),
    ):
        not_blank(path)


def test_run_figure_of_a_3d_robot(tmp_path, not_blank):
    ur5 = paper_task(load_robot("ur5"), via=(1.5,))
    not_blank(plots.run_figure(plan(ur5, "alts", seed=0, updates=20), ur5, tmp_path / "ur5.png"))


def test_plot_option_of_plan(tmp_path, capsys, not_blank):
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
    not_blank(out)


def test_core_and_planner_never_import_matplotlib():
    import subprocess

    # nor a sweep's workers, which import the paper wing's sweep module only
    code = (
        "import sys, alts_pin.planner, alts_pin.cli, alts_pin.paper.sweep; "
        "print('matplotlib' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
