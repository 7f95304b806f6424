"""Light pages: each mesh stored once, meshes simplified to a page's budget, large pages said."""

from __future__ import annotations

import base64
import json
import re
from pathlib import Path

import numpy as np
import pytest
import trimesh
from _robots import erd_urdf_path
from _viewing import page_commands

import alts_pin
from alts_pin import viz
from alts_pin.cli import main
from alts_pin.viz import meshes
from alts_pin.viz.geometry import visual_model


def _short_plan(robot: alts_pin.Robot) -> alts_pin.Result:
    idx = robot.joint_indices(robot.default_joints)
    mid = robot.middle()[idx]
    return alts_pin.plan(alts_pin.make_task(robot, mid - 0.1, mid + 0.1), "ilwr-exact")


def _blobs(html: str) -> list[bytes]:
    found = re.search(r"var blobs = (\[.*?\]);", html, re.S)
    assert found
    return [base64.b64decode(b) for b in json.loads(found.group(1))]


def test_a_mesh_file_used_many_times_is_stored_once():
    # solo12: 17 visual meshes from 10 STL files (each leg part four times)
    robot = alts_pin.load_robot(erd_urdf_path("solo12"))
    geom = visual_model(robot)
    files = {g.meshPath for g in geom.geometryObjects}
    assert len(geom.geometryObjects) == 17 and len(files) == 10
    html = viz.animate(_short_plan(robot), robot, meshes="full").static_html()
    shared = _blobs(html)
    assert len(shared) == len(set(shared))  # no blob twice
    # the full page holds each STL file's bytes once (and its msgpack header)
    stl = sum(Path(f).stat().st_size for f in files)
    mesh_bytes = sum(len(b) for b in shared if len(b) > 10_000)
    assert stl <= mesh_bytes <= stl + 6 * len(files)  # msgpack: 6 header bytes a file
    objects = {c["path"] for c in page_commands(html) if c["type"] == "set_object"}
    assert {f"/meshcat/robot/visuals/{g.name}" for g in geom.geometryObjects} <= objects


@pytest.fixture(scope="module")
def panda() -> tuple[alts_pin.Robot, alts_pin.Result]:
    robot = alts_pin.load_robot(erd_urdf_path("panda"))
    return robot, _short_plan(robot)


def test_light_meshes_fit_the_budget_and_keep_every_part(panda):
    robot, result = panda
    light = viz.animate(result, robot)  # meshes="light" is the default
    small, big = light.static_html(), viz.static_html(result, robot, meshes="full")
    assert len(big) > 15e6 and len(small) < 4e6  # 15.1 MB -> 3.3 MB here
    drawn = light.visualizer.light
    objs = {id(o): o for g in light.visualizer.visual_model.geometryObjects
            if (o := drawn.object(g.meshPath, tuple(float(c) for c in g.meshColor)))}  # fmt: skip
    assert len(objs) == 10  # one per distinct file (the two fingers share one)
    faces = sum(o.n_faces for o in objs.values())
    assert 0.8 * meshes.FACE_BUDGET <= faces <= 1.02 * meshes.FACE_BUDGET
    paths = lambda html: {c["path"] for c in page_commands(html) if c["type"] == "set_object"}  # noqa: E731
    assert paths(small) == paths(big)


def test_a_large_page_is_said_in_one_line(panda, tmp_path, capsys):
    robot, result = panda
    saved = result.to_json(tmp_path / "panda.json")
    argv = ["show", str(saved), "--package-dir", str(Path(robot.urdf_path).parents[3])]
    small = tmp_path / "small.html"
    small.write_bytes(b" " * viz.LARGE_PAGE)
    assert viz.large_page_note(small, "light") is None  # 10 MB is still fine
    assert main([*argv, "--html", str(tmp_path / "full.html"), "--full-meshes"]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and re.match(r"alts-pin: warning: .*full\.html is 15\.\d MB", err[0])
    assert "without --full-meshes (meshes='full' in Python) the meshes are simplified" in err[0]


def test_simplify_keeps_the_shape():
    sphere = trimesh.creation.icosphere(subdivisions=5, radius=0.1)  # 20,480 faces
    part = meshes.Part(np.asarray(sphere.vertices), np.asarray(sphere.faces), (1, 1, 1, 1))
    small = meshes.simplify(part, 2000)
    assert 1800 <= len(small.faces) <= 2000
    r = np.linalg.norm(small.vertices, axis=1)
    assert np.abs(r - 0.1).max() < 1e-3  # within 1 % of the radius


def test_creases_stay_sharp_and_smooth_surfaces_welded():
    box = trimesh.creation.box((1, 2, 3))  # 8 corners, 12 triangles
    split = meshes.split_creases(meshes.Part(box.vertices, box.faces, (1, 1, 1, 1)))
    assert len(split.vertices) == 24  # 4 corners per side: every 90° edge stays sharp
    np.testing.assert_allclose(split.vertices[split.faces], box.vertices[box.faces])
    sphere = trimesh.creation.icosphere(subdivisions=3)
    same = meshes.split_creases(meshes.Part(sphere.vertices, sphere.faces, (1, 1, 1, 1)))
    assert len(same.vertices) == len(sphere.vertices)


def test_a_mesh_trimesh_cannot_read_is_drawn_as_before(tmp_path):
    bad = tmp_path / "broken.dae"
    bad.write_text("<COLLADA>not a mesh</COLLADA>")
    assert meshes.read_parts(str(bad), own_colors=True) is None
    assert (
        meshes.LightMeshes([(str(bad), (1.0, 1.0, 1.0, 1.0))]).object(str(bad), (1, 1, 1, 1))
        is None
    )


def test_unknown_mesh_mode_is_refused(panda):
    with pytest.raises(alts_pin.AltsPinError, match="meshes must be one of light, full"):
        viz.animate(panda[1], panda[0], meshes="medium")
