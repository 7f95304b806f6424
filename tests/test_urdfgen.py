"""The generated URDFs: committed files match the generator, load in Pinocchio, are bounded."""

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import pinocchio as pin
import pytest

from alts_pin.urdfgen import GENERATORS, planar_urdf, scara_urdf, write_robots

ROBOTS = Path(__file__).resolve().parents[1] / "robots"


@pytest.mark.parametrize("name", sorted(GENERATORS))
def test_committed_urdf_equals_generator(name):
    assert (ROBOTS / f"{name}.urdf").read_text(encoding="utf-8") == GENERATORS[name]()


def test_generator_is_deterministic():
    assert scara_urdf() == scara_urdf()
    assert planar_urdf(10) == GENERATORS["planar10"]()


def test_write_robots(tmp_path):
    paths = write_robots(tmp_path / "out")
    assert sorted(p.name for p in paths) == ["planar10.urdf", "scara.urdf"]
    for p in paths:
        assert p.read_text(encoding="utf-8") == GENERATORS[p.stem]()


@pytest.mark.parametrize(
    ("name", "kinds"),
    [("scara", ["JointModelRZ"] * 3 + ["JointModelPZ"]), ("planar10", ["JointModelRZ"] * 10)],
)
def test_loads_in_pinocchio(name, kinds):
    model = pin.buildModelFromXML(GENERATORS[name]())
    assert model.nq == model.nv == len(kinds)
    assert [j.shortname() for j in list(model.joints)[1:]] == kinds
    assert model.existFrame("ee")
    # Geometry is primitive shapes only: it loads without any mesh folder.
    geom = pin.buildGeomFromUrdfString(model, GENERATORS[name](), pin.GeometryType.VISUAL)
    assert geom.ngeoms > 0
    # The collision geometry is the visual shapes, one for one (what the collision check reads).
    coll = pin.buildGeomFromUrdfString(model, GENERATORS[name](), pin.GeometryType.COLLISION)
    assert coll.ngeoms == geom.ngeoms
    for v, c in zip(geom.geometryObjects, coll.geometryObjects, strict=True):
        assert (v.name, v.parentJoint, type(v.geometry)) == (
            c.name,
            c.parentJoint,
            type(c.geometry),
        )
        assert v.placement.isApprox(c.placement)


@pytest.mark.parametrize("name", sorted(GENERATORS))
def test_joints_bounded_with_limits(name):
    root = ET.fromstring(GENERATORS[name]())
    for joint in root.iter("joint"):
        kind = joint.get("type")
        assert kind in {"revolute", "prismatic", "fixed"}, kind  # never continuous
        if kind != "fixed":
            lim = joint.find("limit")
            assert lim is not None
            lo, hi = float(lim.get("lower")), float(lim.get("upper"))
            assert lo < hi and float(lim.get("velocity")) > 0
            if kind == "revolute":
                assert (lo, hi) == (-math.pi, math.pi)
    for link in root.iter("link"):
        if link.get("name") != "ee":
            assert link.find("inertial") is not None
            assert link.find("visual") is not None


def test_planar_generic_and_invalid():
    model = pin.buildModelFromXML(planar_urdf(3, 0.2))
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    assert data.oMf[model.getFrameId("ee")].translation == pytest.approx([0.6, 0, 0], abs=1e-12)
    with pytest.raises(ValueError, match="at least one joint"):
        planar_urdf(0)
