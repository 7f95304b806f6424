"""The HTML export in a real browser: headless Chromium draws the robot, and it moves.

`make test` installs Debian's `chromium` where it is missing; without it these tests skip and
say why. WebGL runs on the CPU (SwiftShader). Each page is shot three times: at t = 0, at the
via time, and at t = 0 with the robot hidden (`#hide=robot`); the robot's pixels are those that
differ between the first and the last shot.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
from _viewing import chromium, owned_pids, screenshot, tokened_env

import alts_pin
from alts_pin import viz
from alts_pin.planner import plan

PIL = pytest.importorskip("PIL.Image")

pytestmark = pytest.mark.skipif(
    chromium() is None,
    reason="no chromium on this machine (make test installs Debian's chromium package; "
    "apt-get install chromium)",
)

THRESHOLD = 40  # per-channel difference (0-255) that counts as a changed pixel


def _pixels(path) -> np.ndarray:
    return np.asarray(PIL.open(path).convert("RGB"), dtype=int)


def _changed(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs(a - b).max(axis=2) > THRESHOLD


@pytest.mark.parametrize("name", ["ur5", "scara", "planar10"])
def test_robot_is_drawn_and_moves(name, tmp_path, monkeypatch):
    task = alts_pin.paper_task(alts_pin.load_robot(name))
    result = plan(task, "alts", seed=0, updates=30)
    page = viz.write_html(result, tmp_path / f"{name}.html")
    t_via = result.vias[0].t
    shots = {
        "start": "#t=0",
        "via": f"#t={t_via}",
        "hidden": "#t=0&hide=robot",
    }
    with tokened_env(monkeypatch) as token:
        try:
            with ThreadPoolExecutor(len(shots)) as pool:
                futures = {
                    k: pool.submit(screenshot, page.as_uri() + frag, tmp_path / f"{name}_{k}.png")
                    for k, frag in shots.items()
                }
                img = {k: _pixels(f.result()) for k, f in futures.items()}
        finally:
            left = owned_pids(token, "chromium")
            assert not left, f"chromium processes left: {left}"

    h, w, _ = img["start"].shape
    robot = _changed(img["start"], img["hidden"])
    # The robot is drawn (the thin planar10 links cover ~900 px of 540 000) and spans a good
    # part of the view (the camera frames it).
    assert robot.sum() > 400, f"the robot covers {robot.sum()} pixels only"
    rows, cols = np.nonzero(robot)
    assert max((cols.max() - cols.min()) / w, (rows.max() - rows.min()) / h) > 0.15
    # Two moments of the animation differ.
    moved = _changed(img["start"], img["via"])
    assert moved.sum() > 400, f"t = 0 and t = {t_via} s differ on {moved.sum()} pixels only"
    # Without the robot, the landmark still shows: a red sphere (the background has no red).
    r, g, b = np.moveaxis(img["hidden"], 2, 0)
    assert ((r > 150) & (g < 90) & (b < 90)).sum() > 20


def test_inline_notebook_view_is_drawn(tmp_path, monkeypatch):
    """The inline view (page in an iframe's srcdoc, as a saved notebook holds it) renders."""
    result = plan(alts_pin.paper_task(alts_pin.load_robot("scara")), "alts", seed=0, updates=30)
    scene = viz.animate(result)
    pages = {}
    for key, hide in (("shown", ()), ("hidden", ("robot",))):
        cell = scene.cell_html(height=500, time=0.0, hide=hide)
        pages[key] = tmp_path / f"cell_{key}.html"
        pages[key].write_text(f"<html><body><p>Out[1]:</p>{cell}</body></html>")
    with tokened_env(monkeypatch) as token, ThreadPoolExecutor(2) as pool:
        shots = {
            k: pool.submit(screenshot, p.as_uri(), tmp_path / f"{k}.png") for k, p in pages.items()
        }
        img = {k: _pixels(f.result()) for k, f in shots.items()}
        assert not owned_pids(token, "chromium")
    robot = _changed(img["shown"], img["hidden"])
    assert robot.sum() > 400, f"the inline robot covers {robot.sum()} pixels only"


@pytest.mark.parametrize("name", ["panda"])  # 15.1 MB full, 3.3 MB light
def test_light_page_looks_like_the_full_one(name, tmp_path, monkeypatch):
    """The simplified meshes draw the same picture: the pixels that differ are few, against
    the thousands the robot covers."""
    from _robots import erd_urdf_path

    robot = alts_pin.load_robot(erd_urdf_path(name))
    idx = robot.joint_indices(robot.default_joints)
    mid = robot.middle()[idx]
    result = plan(alts_pin.make_task(robot, mid - 0.1, mid + 0.1), "ilwr-exact")
    pages = {
        mode: viz.write_html(result, tmp_path / f"{mode}.html", robot, meshes=mode)
        for mode in ("full", "light")
    }
    shots = {"full": pages["full"], "light": pages["light"], "hidden": pages["light"]}
    frag = {"full": "#t=0", "light": "#t=0", "hidden": "#t=0&hide=robot"}
    with tokened_env(monkeypatch) as token, ThreadPoolExecutor(2) as pool:
        futures = {
            k: pool.submit(screenshot, p.as_uri() + frag[k], tmp_path / f"{k}.png")
            for k, p in shots.items()
        }
        img = {k: _pixels(f.result()) for k, f in futures.items()}
        assert not owned_pids(token, "chromium")
    robot_px = _changed(img["light"], img["hidden"]).sum()
    differ = _changed(img["full"], img["light"]).sum()
    assert robot_px > 2000, f"the light robot covers {robot_px} pixels only"
    assert differ < 0.02 * robot_px, f"{differ} of {robot_px} robot pixels differ"
