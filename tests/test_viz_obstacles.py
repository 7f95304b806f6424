"""The obstacles in the viewer and the standalone page: where they are, what they are, hideable."""

import numpy as np
import pytest
from _viewing import page_commands

import alts_pin
from alts_pin import viz
from alts_pin.obstacles import parse_obstacle
from alts_pin.planner import plan

OBSTACLES = (
    parse_obstacle("sphere:0.1,0.2,0.3,0.05"),
    parse_obstacle("table=box:0,0.2,-0.01,0.4,0.4,0.02,0,0,0.5"),
    parse_obstacle("capsule:0.1,0.1,0.1,0.02,0.3,1.5707963267948966,0,0"),
)


@pytest.fixture(scope="module")
def result():
    return plan(alts_pin.paper_task(alts_pin.load_robot("scara")), "ilwr-exact", seed=0)


def _at(cmds, path):
    tf = next(c for c in cmds if c["type"] == "set_transform" and c["path"] == path)
    return np.asarray(tf["matrix"], float).reshape(4, 4, order="F")


def test_obstacles_are_drawn_in_their_place(result):
    scene = viz.animate(result, obstacles=[o.to_dict() for o in OBSTACLES])  # dicts or objects
    cmds = page_commands(scene.static_html())
    objects = {c["path"]: c["object"] for c in cmds if c["type"] == "set_object"}
    root = "/meshcat/obstacles"
    kinds = {p: o["geometries"][0]["type"] for p, o in objects.items() if p.startswith(root)}
    assert kinds == {
        f"{root}/obstacle_1": "SphereGeometry",
        f"{root}/obstacle_2": "BoxGeometry",
        f"{root}/obstacle_3/body": "CylinderGeometry",
        f"{root}/obstacle_3/end_a": "SphereGeometry",
        f"{root}/obstacle_3/end_b": "SphereGeometry",
    }
    for k, o in enumerate(OBSTACLES, 1):
        np.testing.assert_allclose(_at(cmds, f"{root}/obstacle_{k}"), o.placement.homogeneous)
    box = objects[f"{root}/obstacle_2"]["geometries"][0]
    assert (box["width"], box["height"], box["depth"]) == (0.4, 0.4, 0.02)
    # the capsule's cylinder turned from three.js's y axis onto the capsule's z axis
    body = _at(cmds, f"{root}/obstacle_3/body")
    np.testing.assert_allclose(body[:3, :3] @ [0, 1, 0], [0, 0, 1], atol=1e-15)
    assert _at(cmds, f"{root}/obstacle_3/end_b")[2, 3] == pytest.approx(0.15)
    assert scene.parts["obstacles"] == ["meshcat", "obstacles"]
    assert 'hide: ["obstacles"]' in scene.static_html(hide=("obstacles",))


def test_no_obstacles_no_node(result):
    cmds = page_commands(viz.animate(result).static_html())
    assert not any(c["path"].startswith("/meshcat/obstacles/") for c in cmds)
