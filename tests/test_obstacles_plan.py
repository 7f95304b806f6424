"""Obstacles in a task (the command line, task files, the recorded task) and the exact collision
check in every plan's verdict: links, obstacle and time named, --strict, `show`, JSON."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

import alts_pin as ap
from alts_pin.cli import main
from alts_pin.collision import check_collisions
from alts_pin.errors import TaskError
from alts_pin.obstacles import Box, Sphere
from alts_pin.result import Result
from alts_pin.result.verdict import summary
from alts_pin.taskfile import read_task_file
from alts_pin.urdfgen import planar_urdf


@pytest.fixture(scope="module")
def scara():
    """The SCARA one-via task and its ilwr-exact plan without obstacles."""
    task = ap.paper_task("scara", via=1.5)
    return task, ap.plan(task, "ilwr-exact")


def _track_sphere(res, step: int) -> str:
    """A 1.5 cm sphere on the plan's end-effector track at `step`, as --obstacle reads it."""
    x, y, z = res.ee_path[step]
    return f"sphere:{float(x)!r},{float(y)!r},{float(z)!r},0.015"


def _run(capsys, *argv) -> tuple[int, str, str]:
    code = main([*map(str, argv)])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_a_plan_clear_of_everything_says_so(scara):
    _, res = scara
    report = res.collisions
    assert report.verified and report.ok and res.ok
    assert report.steps == len(res.t) and report.pairs  # self pairs, at every step
    assert report.min_clearance == pytest.approx(0.049, abs=1e-3)  # base with link2
    assert "no collision (closest 49.0 mm: link base_link with link link2" in summary(res)
    assert "collision_s" in res.timing


def test_a_collision_is_named_and_strict_exits_3_in_plan_and_show(scara, tmp_path, capsys):
    _, res = scara
    out = tmp_path / "r.json"
    argv = ["plan", "--urdf", "scara", "--method", "ilwr-exact", "--json", out]
    obstacle = _track_sphere(res, 250)
    code, text, err = _run(
        capsys, *argv, "--obstacle", obstacle, "--set", "weight.clearance=0", "--strict"
    )
    assert code == 3, err
    assert f"obstacle 1: {obstacle}" in text  # the task printed with its obstacle
    warnings = [x for x in err.splitlines() if "warning: collision:" in x]
    assert warnings and all("with obstacle 1 at t = " in x for x in warnings), err
    assert any("link link3 with obstacle 1 at t = 2.50 s, 25 mm deep" in x for x in warnings)
    assert "NOT OK: " in text and "collision" in text.split("verdict:")[1]
    rec = json.loads(out.read_text())
    assert rec["ok"] is False and rec["collisions"]["collisions"]
    assert rec["task"]["obstacles"] == [Sphere(tuple(res.ee_path[250]), 0.015).to_dict()]
    back = Result.from_json(out)
    assert back.collisions == Result.from_dict(rec).collisions and not back.collisions.ok
    assert back.obstacles == (Sphere(tuple(res.ee_path[250]), 0.015),)
    code, shown, err = _run(capsys, "show", out, "--strict")
    assert code == 3 and summary(back) in shown
    assert warnings[0].split("warning: ")[1] in err
    # the recorded task plans again with its obstacle, bitwise
    again = tmp_path / "again.json"
    code, _, _ = _run(capsys, "plan", "--task-file", out, "--json", again)
    rerun = json.loads(again.read_text())
    assert rerun["q"] == rec["q"] and rerun["task"]["obstacles"] == rec["task"]["obstacles"]


def test_a_via_inside_an_obstacle_is_refused_before_planning(scara, tmp_path, capsys):
    _, res = scara
    out = tmp_path / "r.json"
    code, _, err = _run(
        capsys, "plan", "--urdf", "scara", "--obstacle", _track_sphere(res, 150), "--json", out
    )
    lines = err.strip().splitlines()
    assert code == 1 and len(lines) == 1, err
    assert "the via at 1.5 s puts link " in lines[0] and "inside obstacle 1 (sphere:" in lines[0]
    assert not out.exists()
    code, _, err = _run(capsys, "plan", "--urdf", "scara", "--obstacle", "sphere:1,2,3")
    assert code == 1 and "expected sphere:x,y,z,radius (4 numbers), got 3" in err


def test_a_robot_without_collision_geometry(tmp_path):
    path = tmp_path / "bare.urdf"
    path.write_text(
        planar_urdf(3, 0.2).replace("<collision>", "<!--").replace("</collision>", "-->")
    )
    start, goal = [0.0, 0.2, 0.1], [0.5, 0.4, -0.2]
    task = ap.make_task(ap.load_robot(path), start, goal, duration=2.0)
    res = ap.plan(task, "ilwr-exact")
    # unverified, and ok: no obstacle to meet, and the robot has no shape to meet itself with
    assert res.ok and not res.collisions.verified and res.warnings == []
    assert "collisions not checked (planar3 has no collision geometry in its URDF)" in summary(res)
    blocked = ap.make_task(
        ap.load_robot(path), start, goal, duration=2.0, obstacles=[Box((1, 1, 1), (0.1, 0.1, 0.1))]
    )
    with pytest.raises(TaskError, match=r"planar3 has no collision geometry .* cannot be checked"):
        ap.plan(blocked, "ilwr-exact")


TOML = """
robot = "scara"
start = [0.0, 0.0, 0.0]
goal = [0.7068, 1.17964, 0.0]
joints = ["q1", "q2", "q3"]
cartesian = false
obstacles = ["post=sphere:0.3,0.3,0.1,0.02"]
[[via]]
t = 1.5
q = [0.0, 0.6435, 0.0]
[planner]
method = "ilwr-exact"
"""


def test_task_file_obstacles_tables_and_texts(tmp_path):
    path = tmp_path / "t.toml"
    path.write_text(
        TOML.replace('obstacles = ["post=sphere:0.3,0.3,0.1,0.02"]\n', "")
        + '[[obstacles]]\nkind = "box"\nposition = [0.4, -0.3, 0.1]\nsize = [0.1, 0.1, 0.1]\n'
        + '[[obstacles]]\nkind = "sphere"\nposition = [0.3, 0.3, 0.1]\nradius = 0.02\n'
    )
    task = read_task_file(path).task()
    assert task.obstacles == (Box((0.4, -0.3, 0.1), (0.1, 0.1, 0.1)), Sphere((0.3, 0.3, 0.1), 0.02))
    path.write_text(TOML)
    (post,) = read_task_file(path).task().obstacles
    assert post == Sphere((0.3, 0.3, 0.1), 0.02, name="post")


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ('["post=sphere:0.3,0.3,0.1,0.02"]', '[{ kind = "sphere", position = [0, 0, 0], r = 1 }]'),
        ('["post=sphere:0.3,0.3,0.1,0.02"]', "3"),
        ('["post=sphere:0.3,0.3,0.1,0.02"]', "[3]"),
        ('["post=sphere:0.3,0.3,0.1,0.02"]', '["sphere:0,0,0,-1"]'),
    ],
    ids=["unknown key", "not a list", "not a table", "negative radius"],
)
def test_bad_task_file_obstacles_name_the_key(tmp_path, change, message):
    path = tmp_path / "t.toml"
    path.write_text(TOML.replace(change, message))
    expected = {
        '[{ kind = "sphere", position = [0, 0, 0], r = 1 }]': r"obstacles\[0\]: unknown key 'r'",
        "3": "obstacles: expected a list, got 3",
        "[3]": r"obstacles\[0\]: expected a table",
        '["sphere:0,0,0,-1"]': r"obstacles\[0\]: .*radius: must be positive",
    }[message]
    with pytest.raises(TaskError, match=f"{path}: {expected}"):
        read_task_file(path)


def test_the_viewer_draws_a_results_obstacles(scara):
    from _viewing import page_commands

    from alts_pin import viz

    task, _ = scara
    obstacle = Sphere((0.3, -0.3, 0.1), 0.02)
    res = ap.plan(replace(task, obstacles=(obstacle,)), "ilwr-exact")
    cmds = page_commands(viz.animate(res).static_html())
    assert any(c["path"] == "/meshcat/obstacles/obstacle_1" for c in cmds)


def _obstacle_clearance(task, res) -> float:
    """The least distance (m) of the robot's collision geometry to the task's obstacles over
    every step, by Pinocchio's own computeDistances."""
    import pinocchio as pin

    robot, geometry = task.robot, pin.GeometryModel()
    for g in robot.collision_model.geometryObjects:
        geometry.addGeometryObject(
            pin.GeometryObject(g.name, g.parentJoint, g.placement, g.geometry)
        )
    n = geometry.ngeoms
    for k, o in enumerate(task.obstacles):
        geometry.addGeometryObject(pin.GeometryObject(f"o{k}", 0, o.placement, o.geometry()))
        for i in range(n):
            geometry.addCollisionPair(pin.CollisionPair(i, n + k))
    data, gdata = robot.model.createData(), pin.GeometryData(geometry)
    least = np.inf
    for q in robot.model_q(task.full_q(res.q)):
        pin.computeDistances(robot.model, data, geometry, gdata, q)
        least = min(least, min(r.min_distance for r in gdata.distanceResults))
    return least


@pytest.mark.parametrize(
    "method", ["ilwr-exact", "lwr-pi2", "ilwr-pi2", "ilwr-pi2-restart", "alts"]
)
def test_scara_plans_keep_the_margin_around_a_sphere_on_the_track(scara, method):
    task, res = scara
    blocked = replace(task, obstacles=(Sphere(tuple(res.ee_path[250]), 0.015),))
    assert _obstacle_clearance(blocked, res) < -0.02  # the plan of before runs 25 mm into it
    options = {} if method == "ilwr-exact" else {"updates": 40}
    out = ap.plan(blocked, method, **options)
    assert _obstacle_clearance(blocked, out) >= 0.03  # the default margin, on the geometry
    assert out.ok and out.errors.vias[0].cartesian_mm < 1e-3
    assert "clearance" in out.cost.terms and out.optimality.kind == "local"


def test_ur5_plans_keep_the_margin_around_a_box_before_the_via():
    task = ap.paper_task("ur5", via=1.5)
    # a 10 cm cube on the tool's path at 0.9 s (the ilwr-exact plan's), 7 cm from the via's arm
    box = Box((0.07728062770319838, 0.42679448858548785, 0.5026105690289486), (0.1, 0.1, 0.1))
    blocked = replace(task, obstacles=(box,))
    ref = ap.plan(blocked, "ilwr-exact")
    assert _obstacle_clearance(blocked, ref) >= 0.028
    for seed in range(5):
        out = ap.plan(blocked, "ilwr-pi2", seed=seed, updates=20)
        # computeDistances on the meshes takes ~5 s a plan: seed 0 by it, the others by the
        # exact check (equal to it at every step: tests/test_collision.py)
        if seed == 0:
            least = _obstacle_clearance(blocked, out)
        else:
            least = check_collisions(
                task.robot, task.joints, out.t, out.q, task.q_fixed, (box,), self_collision=False
            ).min_clearance
        assert least >= 0.028, seed
        assert out.ok and out.cost.total <= 1.15 * ref.cost.total, seed


def test_alts_exact_refuses_a_cost_that_is_not_quadratic(scara):
    from alts_pin.errors import ConfigError

    task, res = scara
    blocked = replace(task, obstacles=(Sphere(tuple(res.ee_path[250]), 0.015),))
    with pytest.raises(ConfigError, match=r"alts-exact searches bases .* plan it with ilwr-exact"):
        ap.plan(blocked, "alts-exact")
