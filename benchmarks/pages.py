"""Page size of every example-robot-data robot that plans, light meshes (and full with --full).

    .venv/bin/python benchmarks/pages.py [--full] [NAME ...]

Each robot gets a short joint-space task on its default joints (±10 % of each joint's range
around the middle, through the middle at 1.5 s), planned with ilwr-exact; the page is
`viz.animate(result).static_html()`. A robot whose URDF does not load or plan is listed with
its reason. Prints one row per robot and the largest page.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import warnings

import numpy as np


def urdf_of(name: str) -> str:
    from example_robot_data.robots_loader import ROBOTS
    from example_robot_data.utils import getModelPath

    loader = ROBOTS[name]
    sub = os.path.join(loader.path, loader.urdf_subpath, loader.urdf_filename)
    return os.path.normpath(os.path.join(getModelPath(sub), sub))


def short_plan(name: str) -> tuple[object, object]:
    """The robot and its short ilwr-exact plan."""
    import alts_pin

    robot = alts_pin.load_robot(urdf_of(name))
    idx = robot.joint_indices(robot.default_joints)
    mid, lo, hi = robot.middle()[idx], robot.lower[idx], robot.upper[idx]
    span = np.where(np.isfinite(hi - lo), hi - lo, 2.0)
    task = alts_pin.make_task(robot, mid - 0.1 * span, mid + 0.1 * span, [(1.5, mid)])
    return robot, alts_pin.plan(task, "ilwr-exact", seed=0)


def page_bytes(robot: object, result: object, meshes: str) -> tuple[int, float]:
    """(bytes of the page, seconds to build it) of one robot's short plan."""
    from alts_pin import viz

    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Pinocchio's notes on geometry it cannot draw
        html = viz.animate(result, robot, meshes=meshes).static_html()
    return len(html.encode()), time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("names", nargs="*", help="robots (default: every example-robot-data robot)")
    ap.add_argument("--full", action="store_true", help="also the full-mesh page")
    args = ap.parse_args(argv)
    from example_robot_data.robots_loader import ROBOTS

    from alts_pin.errors import AltsPinError

    modes = ("light", "full") if args.full else ("light",)
    largest = (0, "")
    print(f"{'robot':<28}" + "".join(f"{m + ' MB':>10}{'s':>7}" for m in modes))
    for name in args.names or sorted(ROBOTS):
        row = f"{name:<28}"
        try:
            robot, result = short_plan(name)
        except AltsPinError as exc:
            print(f"{row}  does not plan: {str(exc)[:90]}", flush=True)
            continue
        try:
            for mode in modes:
                size, seconds = page_bytes(robot, result, mode)
                row += f"{size / 1e6:10.2f}{seconds:7.1f}"
                if mode == "light":
                    largest = max(largest, (size, name))
        except AltsPinError as exc:
            row += f"  plans, no page: {str(exc)[:90]}"
        print(row, flush=True)
    print(f"largest light page: {largest[1]} {largest[0] / 1e6:.2f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
