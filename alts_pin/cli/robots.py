"""`alts-pin robots`: list the built-in robots, or write their generated URDFs."""

from __future__ import annotations

import argparse

from ..description import describe, format_description
from ..urdf import KNOWN_ROBOTS, load_robot
from ..urdfgen import write_robots
from .common import UsageError, add_package_dir


def add_parser(sub: argparse._SubParsersAction) -> None:
    r = sub.add_parser(
        "robots",
        help="list the known robots, describe a URDF (--urdf), or generate the built-in URDFs",
    )
    r.add_argument(
        "--urdf",
        metavar="NAME|PATH",
        help="describe this robot: its joints, chains, frames and the defaults a plan would use",
    )
    r.add_argument("--frame", help="with --urdf: the end-effector frame to describe the plan for")
    add_package_dir(r)
    r.add_argument("--generate", action="store_true", help="write the generated URDFs")
    r.add_argument("--out", default="robots", help="folder for --generate (default: robots)")
    r.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.urdf:
        if args.generate:
            raise UsageError("--urdf describes a robot; --generate writes the built-in URDFs")
        robot = load_robot(args.urdf, frame=args.frame, package_dirs=args.package_dir)
        print(format_description(describe(robot)))
        return 0
    if args.frame:
        raise UsageError("--frame goes with --urdf")
    if args.generate:
        for path in write_robots(args.out):
            print(f"wrote {path}")
        return 0
    for name in KNOWN_ROBOTS:
        r = load_robot(name)
        print(f"{name:<10} {r.nq:>2} DOF  frame {r.frame:<6} joints {', '.join(r.joint_names)}")
    return 0
