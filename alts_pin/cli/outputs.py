"""The files a plan writes (--json, --csv, --trajectory, --plot, --html): checked before planning,
so a bad path never throws a plan away, and written whole or not at all afterwards; `-` sends
--json, --csv or --trajectory to stdout (the summary then goes to stderr), after the files."""

from __future__ import annotations

import argparse
import contextlib
import math
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

from ..errors import AltsPinError
from ..result import Result
from ..tasks import Task
from .common import UsageError, require

#: The path that means stdout.
STDOUT = "-"
# option → what it writes; --html is the viewer's (common.view), checked here with the others
OUTPUTS = {
    "json": "the result as JSON",
    "csv": "t, q, q̇, q̈ per joint, joint names in the header (reads back with --demo)",
    "trajectory": "ROS trajectory_msgs/JointTrajectory: YAML for .yaml/.yml and -, else JSON",
    "plot": "a figure of the run (PNG)",
}
_PIPED = ("json", "csv", "trajectory")  # the outputs that may go to stdout
_TRAJECTORY_OPTIONS = ("rate", "points", "frame_id", "stamp")


def add_output_options(group: argparse._ArgumentGroup) -> None:
    for name, what in OUTPUTS.items():
        dash = " (- for stdout)" if name in _PIPED else ""
        group.add_argument(f"--{name}", metavar="PATH", help=f"write {what}{dash}")
    group.add_argument(
        "--rate",
        type=float,
        metavar="HZ",
        help="--trajectory: every k-th grid point, k = round(1 / (HZ · dt)); the ends and the "
        "vias always, each point as planned",
    )
    group.add_argument(
        "--points",
        type=int,
        metavar="N",
        help="--trajectory: N points spread evenly, the ends and the vias among them",
    )
    group.add_argument("--frame-id", metavar="ID", help="--trajectory: header.frame_id")
    group.add_argument(
        "--stamp",
        type=float,
        metavar="SECONDS",
        help="--trajectory: header.stamp, when the trajectory starts (default 0: on receipt)",
    )


def check_outputs(args: argparse.Namespace) -> None:
    """Every output path given is usable: not empty, not a folder, its folder exists or can be
    made and is writable, no two outputs share a path, stdout (`-`) taken by one at most; the
    trajectory's options go with --trajectory and hold numbers in range."""
    given = {name: getattr(args, name, None) for name in [*OUTPUTS, "html"]}
    _check_trajectory_options(args)
    piped = [name for name, value in given.items() if value == STDOUT]
    if any(name not in _PIPED for name in piped):
        bad = next(name for name in piped if name not in _PIPED)
        raise UsageError(f"--{bad} -: only --json, --csv and --trajectory can go to stdout")
    if len(piped) > 1:
        raise UsageError(f"--{piped[0]} and --{piped[1]} both name stdout (-): give one a file")
    for option, extra in (("plot", "paper"), ("html", "viz"), ("view", "viz")):
        if getattr(args, option, None):  # the extra that writes it, before any work
            require(extra, f"--{option}")
    seen: dict[Path, str] = {}
    for name, value in given.items():
        if value is None or value == STDOUT:
            continue
        if not value.strip():
            raise UsageError(f"--{name}: give a file name, not an empty string")
        path = Path(value)
        if path.is_dir():
            raise AltsPinError(f"--{name} {value}: is a folder; give a file name inside it")
        if path.exists() and not path.is_file():
            continue  # a device or a pipe (/dev/stdout, /dev/null): written directly
        try:
            key = path.resolve()
        except OSError:  # a relative path in a working folder that was deleted
            raise AltsPinError(
                f"--{name} {value}: the working folder is gone, so a relative path means "
                "nothing; give an absolute one"
            ) from None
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


def _check_trajectory_options(args: argparse.Namespace) -> None:
    used = [o for o in _TRAJECTORY_OPTIONS if getattr(args, o, None) is not None]
    if used and getattr(args, "trajectory", None) is None:
        flags = ", ".join(f"--{o.replace('_', '-')}" for o in used)
        raise UsageError(f"{flags}: only with --trajectory")
    rate, points, stamp = (getattr(args, o, None) for o in ("rate", "points", "stamp"))
    if rate is not None and points is not None:
        raise UsageError("--rate and --points: thin the trajectory by one of them")
    if rate is not None and not (math.isfinite(rate) and rate > 0):
        raise UsageError(f"--rate: expected a positive number of Hz, got {rate:g}")
    if points is not None and points < 2:
        raise UsageError(f"--points: expected a whole number >= 2, got {points}")
    if stamp is not None and not (math.isfinite(stamp) and 0 <= stamp < 2**31):
        raise UsageError(f"--stamp: expected seconds in [0, 2^31), got {stamp:g}")


def to_stdout(args: argparse.Namespace) -> bool:
    """An export goes to stdout (`-`): the command's text then goes to stderr."""
    return any(getattr(args, name, None) == STDOUT for name in _PIPED)


@contextlib.contextmanager
def text_to_stderr(args: argparse.Namespace) -> Iterator[object]:
    """Run the command with its text on stderr when an export takes stdout; yields the stream
    the data goes to."""
    data = sys.stdout
    if not to_stdout(args):
        yield data
        return
    with contextlib.redirect_stdout(sys.stderr):
        yield data


def write_outputs(result: Result, task: Task, args: argparse.Namespace, data=None) -> None:
    """Write each requested file, then the export that goes to stdout (`data`, default stdout);
    the viewer's --html is written by `common.view`."""
    from .. import export

    texts = {
        "json": lambda: result.to_json_text(),
        "csv": lambda: export.csv_text(result),
        "trajectory": lambda: _trajectory(result, args),
    }
    piped = None
    for name in _PIPED:
        path = getattr(args, name)
        if path == STDOUT:
            piped = texts[name]
        elif path is not None:
            print(f"wrote {_write(path, texts[name]())}")
    if args.plot:
        from .. import plots  # matplotlib only when a figure is asked for

        print(f"wrote {plots.run_figure(result, task, args.plot)}")
    if piped is not None:
        stream = sys.stdout if data is None else data
        text = piped()
        if hasattr(stream, "write_data"):
            stream.write_data(text.encode("utf-8"))
        else:
            stream.write(text)
            stream.flush()


def _write(path: str, text: str) -> Path:
    from ..files import write_text

    return write_text(path, text)


def _trajectory(result: Result, args: argparse.Namespace) -> str:
    from .. import export

    msg = export.joint_trajectory(
        result,
        export.thin(result, args.rate, args.points),
        frame_id=args.frame_id or "",
        stamp=args.stamp or 0.0,
    )
    return export.trajectory_text(msg, export.trajectory_format(args.trajectory))
