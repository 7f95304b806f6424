"""`alts-pin robots`: list the built-in robots, or write their generated URDFs."""

from __future__ import annotations

import argparse

from ..urdf import KNOWN_ROBOTS, load_robot
from ..urdfgen import write_robots


def add_parser(sub: argparse._SubParsersAction) -> None:
    r = sub.add_parser("robots", help="list the known robots, or generate their URDFs")
    r.add_argument("--generate", action="store_true", help="write the generated URDFs")
    r.add_argument("--out", default="robots", help="folder for --generate (default: robots)")
    r.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.generate:
        for path in write_robots(args.out):
            print(f"wrote {path}")
        return 0
    for name in KNOWN_ROBOTS:
        r = load_robot(name)
        print(f"{name:<10} {r.nq:>2} DOF  frame {r.frame:<6} joints {', '.join(r.joint_names)}")
    return 0
