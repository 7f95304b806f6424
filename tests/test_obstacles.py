"""Obstacles as data: the text form, the dict form, their round trips, their coal shapes, and the
one-line errors of bad input."""

import json
import math

import numpy as np
import pinocchio as pin
import pytest

from alts_pin.errors import TaskError
from alts_pin.obstacles import (
    Box,
    Capsule,
    Sphere,
    obstacle_from_dict,
    obstacle_label,
    obstacles_from_dicts,
    parse_obstacle,
)

TEXTS = [
    "sphere:0.4,0,0.3,0.05",
    "box:0.5,0,-0.01,1,1,0.02",
    "table=box:0.5,0,-0.01,1,1,0.02,0,0,0.3",
    "capsule:0.1,-0.2,0.3,0.02,0.5",
    "bar=capsule:0.1,-0.2,0.3,0.02,0.5,1.5707963267948966,0,0.25",
]


@pytest.mark.parametrize("text", TEXTS)
def test_text_and_dict_forms_round_trip(text):
    o = parse_obstacle(text)
    assert parse_obstacle(o.spec()) == o
    d = json.loads(json.dumps(o.to_dict()))  # what a JSON result or a task file holds
    assert obstacle_from_dict(d) == o
    assert obstacles_from_dicts([d, d]) == (o, o)


def test_fields_units_and_orientation():
    b = parse_obstacle("table=box:0.5,0,-0.01,1,2,0.02,0.1,0.2,0.3")
    assert isinstance(b, Box) and b.name == "table"
    assert b.position == (0.5, 0.0, -0.01) and b.size == (1.0, 2.0, 0.02)
    # roll, pitch, yaw as Pinocchio reads them: R = Rz(yaw) Ry(pitch) Rx(roll)
    Rx, Ry, Rz = (pin.utils.rotate(a, x) for a, x in (("x", 0.1), ("y", 0.2), ("z", 0.3)))
    np.testing.assert_allclose(b.rotation, Rz @ Ry @ Rx, atol=1e-15)
    np.testing.assert_allclose(b.placement.translation, [0.5, 0, -0.01])
    assert b.geometry().halfSide.tolist() == [0.5, 1.0, 0.01]
    assert b.bounding_radius == pytest.approx(0.5 * math.sqrt(1 + 4 + 0.02**2))
    c = parse_obstacle("capsule:0,0,1,0.05,0.4,1.5707963267948966,0,0")
    assert isinstance(c, Capsule) and (c.radius, c.length) == (0.05, 0.4)
    a, e = c.ends  # the axis is the frame's z: roll 90° turns it onto −y
    np.testing.assert_allclose(a, [0, 0.2, 1], atol=1e-15)
    np.testing.assert_allclose(e, [0, -0.2, 1], atol=1e-15)
    assert (c.geometry().radius, c.geometry().halfLength) == (0.05, 0.2)
    s = Sphere((1, 2, 3), 0.1)
    assert s.geometry().radius == 0.1 and s.to_dict() == {
        "kind": "sphere",
        "position": [1.0, 2.0, 3.0],
        "radius": 0.1,
    }
    assert obstacle_label(s, 1) == "obstacle 2"
    assert obstacle_label(b, 0) == "obstacle 1 (table)"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("cube:1,2,3,4", "expected KIND:NUMBERS with KIND sphere, box or capsule"),
        ("sphere 1,2,3,4", "expected KIND:NUMBERS"),
        ("sphere:1,2,3", r"expected sphere:x,y,z,radius \(4 numbers\), got 3"),
        ("sphere:1,2,3,0.1,0,0,0", r"expected sphere:x,y,z,radius \(4 numbers\), got 7"),
        ("box:0,0,0,1,1", r"\(6 or 9 numbers\), got 5"),
        ("capsule:0,0,0,1,1,0", r"\(5 or 8 numbers\), got 6"),
        ("sphere:1,a,3,4", "'a' is not a number"),
        ("sphere:1,2,3,nan", "'nan' is not a finite number"),
        ("sphere:0,0,0,0", "sphere radius: must be positive"),
        ("box:0,0,0,1,-1,1", "box size along y: must be positive"),
        ("capsule:0,0,0,0.1,-0.5", "capsule length: must be zero or positive"),
    ],
)
def test_bad_text_says_what_is_expected(text, message):
    with pytest.raises(TaskError, match=message) as err:
        parse_obstacle(text)
    assert "\n" not in str(err.value)
    assert text.split(":")[0] in str(err.value)  # names what was given


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"kind": "cone", "position": [0, 0, 0]}, "kind must be sphere, box or capsule"),
        ({"kind": "sphere", "position": [0, 0, 0]}, "a sphere needs radius"),
        ({"kind": "sphere", "position": [0, 0, 0], "radius": 1, "rpy": [0, 0, 1]}, "unknown key"),
        ({"kind": "box", "position": [0, 0], "size": [1, 1, 1]}, "box position: expected 3"),
        ({"kind": "box", "position": [0, 0, 0], "size": [1, 1, 1], "colour": 1}, "'colour'"),
        ({"kind": "capsule", "position": [0, 0, 0], "radius": "x", "length": 1}, "radius"),
        ("sphere:0,0,0,1", "expected a table with a kind"),
    ],
)
def test_bad_dict_names_the_key(data, message):
    with pytest.raises(TaskError, match=message):
        obstacles_from_dicts([{"kind": "sphere", "position": [0, 0, 0], "radius": 1}, data])
    with pytest.raises(TaskError, match="obstacle 2"):
        obstacles_from_dicts([{"kind": "sphere", "position": [0, 0, 0], "radius": 1}, data])


def test_obstacles_are_frozen_and_hashable():
    o = parse_obstacle("sphere:0,0,0,1")
    with pytest.raises(AttributeError):
        o.radius = 2  # type: ignore[misc]
    assert len({o, parse_obstacle("sphere:0,0,0,1.0")}) == 1
    with pytest.raises(TaskError, match="expected a list"):
        obstacles_from_dicts({"kind": "sphere"})
