"""`alts-pin show`: replay a saved result (summary, verdict and warnings, --strict, --html,
--view)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import AltsPinError
from ..files import file_sha256
from ..result import Result
from .base import PROG
from .common import add_package_dir, add_view_options, print_result, say_verdict, view


def add_parser(sub: argparse._SubParsersAction) -> None:
    sh = sub.add_parser(
        "show",
        help="replay a saved result (from plan --json): summary, --html, --view",
        description="Replay a result written by `alts-pin plan --json`.",
    )
    sh.add_argument("result", metavar="RESULT.json", help="a result written by plan --json")
    sh.add_argument(
        "--strict",
        action="store_true",
        help="exit 3 unless the plan passed its checks: every limit held, every moving joint's "
        "velocity limit known, every via passed (as plan --strict)",
    )
    add_package_dir(sh)
    add_view_options(sh)
    sh.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    result = Result.from_json(args.result)
    print_result(result)
    _say_if_the_urdf_changed(result)
    code = say_verdict(result, args.strict)  # before a live viewer, which runs until Ctrl-C
    if not (args.html or args.view):
        print("(add --html PATH to write an animation, or --view for a live viewer)")
        return code
    from .. import viz  # the viewer is an optional face: import it only when asked for

    view(result, args, viz.robot_of(result, package_dirs=args.package_dir))
    return code


def _say_if_the_urdf_changed(result: Result) -> None:
    """The plan was made on a URDF that has been edited (or removed) since: say so."""
    if result.urdf is None or result.urdf_sha256 is None:
        return
    path = Path(result.urdf)
    try:  # bounded, and a regular file only: the result's field names any file
        now = file_sha256(path, "URDF file")
    except AltsPinError as exc:
        now, why = None, str(exc)
    if now != result.urdf_sha256:
        what = "has changed" if now else f"cannot be read ({why})"
        print(
            f"{PROG}: warning: the robot's URDF {path} {what} since this plan was made: the "
            "replay shows the plan on the robot as it is now",
            file=sys.stderr,
        )
