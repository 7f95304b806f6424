"""The exact collision check against Pinocchio's own computeDistances at every step: the closest
approach, where and when, every step range in collision; its report, lines and JSON form."""

import json

import numpy as np
import pinocchio as pin
import pytest

import alts_pin as ap
from alts_pin.collision import check_collisions
from alts_pin.collision_report import CollisionReport
from alts_pin.collision_scene import pair_indices, scene_geometry
from alts_pin.errors import ResultError, TaskError
from alts_pin.obstacles import parse_obstacle
from alts_pin.urdfgen import planar_urdf


def _brute_force(robot, task, q, obstacles, report):
    """computeDistances on the collision model with the report's pairs: (steps, pairs) in m."""
    gm = scene_geometry(
        robot.collision_model, obstacles, pair_indices(robot.collision_model, report.pairs)
    )
    gd, data = pin.GeometryData(gm), robot.model.createData()
    out = np.empty((len(q), len(report.pairs)))
    for s, qm in enumerate(robot.model_q(robot.full_configurations(task.joints, q, task.q_fixed))):
        pin.computeDistances(robot.model, data, gm, gd, qm)
        out[s] = [r.min_distance for r in gd.distanceResults]
    return out


def _agree(report, D, t):
    """The report says what the brute force says: least distance, where, when, collisions."""
    s, k = np.unravel_index(np.argmin(D), D.shape)
    c = report.closest
    assert c.distance == pytest.approx(D[s, k], abs=1e-6)
    assert D[c.step, report.pairs.index(c.pair)] == pytest.approx(D[s, k], abs=1e-6)
    assert c.t == t[c.step]
    hit = {(s, k) for s, k in zip(*np.nonzero(D <= 0), strict=True)}
    spans = {
        (s, report.pairs.index(x.pair))
        for x in report.collisions
        for s in range(x.first_step, x.last_step + 1)
    }
    borderline = {(s, k) for s, k in zip(*np.nonzero(np.abs(D) < 1e-7), strict=True)}
    assert hit - borderline <= spans and spans - borderline <= hit
    for x in report.collisions:  # each span: its deepest step (depths to coal's EPA tolerance)
        k = report.pairs.index(x.pair)
        run = D[x.first_step : x.last_step + 1, k]
        assert x.deepest.distance == pytest.approx(min(run.min(), 0.0), abs=1e-6)
        assert x.start == t[x.first_step] and x.end == t[x.last_step]


@pytest.fixture(scope="module")
def ur5_plan():
    robot = ap.load_robot("ur5")
    task = ap.paper_task(robot, via=1.5)
    return robot, task, ap.plan(task, "ilwr-exact", seed=0)


def test_ur5_against_obstacles_is_pinocchios_computedistances(ur5_plan):
    robot, task, res = ur5_plan
    ee = np.asarray(res.ee_path)
    on_path = ee[len(ee) // 3]
    obstacles = (
        parse_obstacle("sphere:{},{},{},0.05".format(*on_path)),
        parse_obstacle("box:0.0,0.45,0.25,0.2,0.1,0.3,0.2,0.1,0.3"),
    )
    t, q = res.t[::5], res.q[::5]  # 101 steps: the brute force takes 16 mesh pairs at each
    report = check_collisions(
        robot, task.joints, t, q, task.q_fixed, obstacles, self_collision=False
    )
    assert report.verified and report.steps == len(t) and len(report.pairs) == 14
    D = _brute_force(robot, task, q, obstacles, report)
    _agree(report, D, t)
    assert not report.ok and len(report.collisions) >= 4
    assert report.exact_queries < D.size / 2  # the broad phase spared most of the work
    deep = min(report.collisions, key=lambda x: x.deepest.distance)
    line = report.warnings()[0]
    assert line == deep.warning
    assert line.startswith(f"collision: link {deep.pair.link} with obstacle ")
    assert f"at t = {deep.deepest.t:.2f} s, {deep.deepest.depth_mm:.0f} mm deep" in line


def test_ur5_self_collision_without_obstacles(ur5_plan):
    robot, task, res = ur5_plan
    t, q = res.t[::25], res.q[::25]
    report = check_collisions(robot, task.joints, t, q, task.q_fixed)
    reasons = {(p.link, p.other): why for p, why in ((s.pair, s.reason) for s in report.skipped)}
    assert reasons[("base_link", "shoulder_link")] == "adjacent"
    assert reasons[("wrist_3_link", "ee_link")] == "no relative motion"
    D = _brute_force(robot, task, q, (), report)
    _agree(report, D, t)
    assert report.ok and report.min_clearance > 0.01  # the paper's plan keeps clear of itself


def test_scara_sphere_on_the_track_and_its_json(tmp_path):
    robot = ap.load_robot("scara")
    task = ap.paper_task(robot, via=1.5)
    res = ap.plan(task, "ilwr-exact", seed=0)
    ee = np.asarray(res.ee_path)
    ball = parse_obstacle("ball=sphere:{},{},{},0.015".format(*ee[150]))  # on the track at 1.5 s
    report = check_collisions(robot, task.joints, res.t, res.q, task.q_fixed, (ball,))
    D = _brute_force(robot, task, res.q, (ball,), report)
    _agree(report, D, res.t)
    assert not report.ok and report.closest.pair.other == "obstacle 1 (ball)"
    assert report.closest.depth_mm > 15  # the tool passes through the ball's centre
    first = min(report.collisions, key=lambda x: x.start)
    assert first.start <= 1.5 <= first.end
    # JSON: what a result file carries, read back the same
    path = tmp_path / "check.json"
    path.write_text(json.dumps(report.to_dict()))
    again = CollisionReport.from_dict(json.loads(path.read_text()))
    assert again == report and again.warnings() == report.warnings()
    bad = report.to_dict()
    bad["collisions"][0]["deepest"]["t"] = "soon"
    with pytest.raises(ResultError, match=r"collisions\.collisions\[0\]\.deepest\.t"):
        CollisionReport.from_dict(bad)
    bad = report.to_dict()
    del bad["closest"]
    with pytest.raises(ResultError, match="missing field 'closest'"):
        CollisionReport.from_dict(bad)


def test_unverified_without_collision_geometry(tmp_path):
    path = tmp_path / "bare.urdf"
    path.write_text(
        planar_urdf(3, 0.2).replace("<collision>", "<!--").replace("</collision>", "-->")
    )
    robot = ap.load_robot(path)
    q = np.zeros((11, 3))
    report = check_collisions(robot, robot.default_joints, np.linspace(0, 1, 11), q)
    assert not report.verified and report.ok and report.closest is None
    assert report.warnings() == [
        "collisions not checked: planar3 has no collision geometry in its URDF"
    ]
    assert CollisionReport.from_dict(report.to_dict()) == report
    with pytest.raises(TaskError, match=r"expected t \(N\+1,\) and q \(N\+1, 3\)"):
        check_collisions(robot, robot.default_joints, np.linspace(0, 1, 10), q)


def test_planar_self_collision_when_curled():
    robot = ap.load_robot("planar10")
    t = np.linspace(0, 1, 41)
    q = np.outer(t, np.full(10, 0.9))  # from straight to curled: the arm folds into itself
    report = check_collisions(robot, robot.default_joints, t, q)
    assert not report.ok and all(s.pair.is_self for s in report.collisions)
    D = _brute_force(robot, ap.make_task(robot, start=q[0], goal=q[-1]), q, (), report)
    _agree(report, D, t)
    before = [np.array(M.homogeneous) for M in robot.data.oMi]
    check_collisions(robot, robot.default_joints, t, q)
    assert all(
        np.array_equal(a, np.array(M.homogeneous))
        for a, M in zip(before, robot.data.oMi, strict=True)
    )


def test_an_obstacle_wholly_inside_a_link_mesh_is_a_collision(ur5_plan):
    robot, task, _ = ur5_plan
    q = np.repeat(task.start[None], 3, axis=0)
    data = robot.model.createData()
    pin.forwardKinematics(
        robot.model, data, robot.model_q(robot.full_configurations(task.joints, q[0], task.q_fixed))
    )
    g = robot.collision_model.geometryObjects[2]  # the upper arm's mesh
    inside = (data.oMi[g.parentJoint] * g.placement).act(
        np.asarray(g.geometry.vertices()).mean(axis=0)
    )
    ball = parse_obstacle("sphere:{},{},{},0.01".format(*inside))
    report = check_collisions(
        robot, task.joints, [0, 1, 2], q, task.q_fixed, (ball,), self_collision=False
    )
    D = _brute_force(robot, task, q, (ball,), report)
    arm = [k for k, p in enumerate(report.pairs) if p.link == "upper_arm_link"]
    assert (D[:, arm] > 0.02).all()  # coal's meshes are surfaces: 2 cm "apart"
    (span,) = report.collisions
    assert span.pair.link == "upper_arm_link" and (span.first_step, span.last_step) == (0, 2)
    # at least as deep as its gap to the surface and its diameter
    assert span.deepest.distance == pytest.approx(-(D[0, arm[0]] + 0.02), abs=1e-9)
