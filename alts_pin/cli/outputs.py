"""The files a plan writes (--json, --csv, --trajectory, --plot, --html): checked before planning,
so a bad path never throws a plan away, and written whole or not at all afterwards."""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from ..errors import AltsPinError
from ..result import Result
from ..tasks import Task
from .common import UsageError, require

# option → what it writes; --html is the viewer's (common.view), checked here with the others
OUTPUTS = {
    "json": "the result as JSON",
    "csv": "t, q, q̇, q̈ per joint, joint names in the header (reads back with --demo)",
    "trajectory": "ROS trajectory_msgs/JointTrajectory: YAML for .yaml/.yml, else JSON",
    "plot": "a figure of the run (PNG)",
}


def add_output_options(group: argparse._ArgumentGroup) -> None:
    for name, what in OUTPUTS.items():
        group.add_argument(f"--{name}", metavar="PATH", help=f"write {what}")


def check_outputs(args: argparse.Namespace) -> None:
    """Every output path given is usable: not empty, not a folder, its folder exists or can be
    made and is writable, and no two outputs share a path."""
    given = {name: getattr(args, name, None) for name in [*OUTPUTS, "html"]}
    for option, extra in (("plot", "paper"), ("html", "viz"), ("view", "viz")):
        if getattr(args, option, None):  # the extra that writes it, before any work
            require(extra, f"--{option}")
    seen: dict[Path, str] = {}
    for name, value in given.items():
        if value is None:
            continue
        if not value.strip():
            raise UsageError(f"--{name}: give a file name, not an empty string")
        path = Path(value)
        if path.is_dir():
            raise AltsPinError(f"--{name} {value}: is a folder; give a file name inside it")
        key = path.resolve()
        if key in seen:
            raise UsageError(f"--{seen[key]} and --{name} name the same file {value}: give two")
        seen[key] = name
        try:  # the folder is made now, and a probe file tried in it: a real test, even as root
            key.parent.mkdir(parents=True, exist_ok=True)
            with tempfile.TemporaryFile(dir=key.parent):
                pass
        except OSError as exc:
            raise AltsPinError(
                f"--{name} {value}: cannot write in {key.parent} ({exc.strerror or exc})"
            ) from None


def write_outputs(result: Result, task: Task, args: argparse.Namespace) -> None:
    """Write each requested file (the viewer's --html is written by `common.view`)."""
    if args.json:
        print(f"wrote {result.to_json(args.json)}")
    if args.csv:
        from ..export import write_csv

        print(f"wrote {write_csv(result, args.csv)}")
    if args.trajectory:
        from ..export import write_trajectory

        print(f"wrote {write_trajectory(result, args.trajectory)}")
    if args.plot:
        from .. import plots  # matplotlib only when a figure is asked for

        print(f"wrote {plots.run_figure(result, task, args.plot)}")
