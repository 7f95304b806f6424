"""What the sub-commands share: the one-line usage error, common options, the result summary
and the viewer hand-off."""

from __future__ import annotations

import argparse
import sys

from ..core.config import Config
from ..errors import ConfigError
from ..planner import METHODS
from ..result import Result

PROG = "alts-pin"


class UsageError(Exception):
    """A command-line usage error (argparse's own, or ours): exit code 2."""


class Parser(argparse.ArgumentParser):
    # argparse prints the usage and exits; we want one line and a return code instead.
    def error(self, message: str) -> None:  # type: ignore[override]
        raise UsageError(message)


def add_view_options(parser: argparse.ArgumentParser) -> None:
    g = parser.add_argument_group("viewing (docs/viewing.md)")
    g.add_argument(
        "--html", metavar="PATH", help="write a self-contained HTML animation (opens offline)"
    )
    g.add_argument(
        "--view",
        action="store_true",
        help="start a live meshcat viewer, print its URL and keep it until Ctrl-C",
    )


def add_package_dir(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--package-dir",
        action="append",
        default=[],
        metavar="DIR",
        help="folder that package:// mesh URIs of a URDF resolve against (repeatable)",
    )


def planner_options(args: argparse.Namespace) -> dict:
    """Config options from the flags and --set KEY=VALUE (typed by `Config.parse`)."""
    options = {k: getattr(args, k) for k in ("updates", "rollouts", "basis", "noise")}
    options = {k: v for k, v in options.items() if v is not None}
    for item in args.set:
        key, sep, text = item.partition("=")
        key = key.strip().replace("-", "_")
        if not sep:
            raise UsageError(f"--set: expected KEY=VALUE, got {item!r}")
        try:
            options[key] = Config.parse(key, text)
        except ConfigError as exc:  # a malformed command line: exit 2, as argparse's own errors
            raise UsageError(f"--set {exc}") from None
    return options


def print_result(r: Result) -> None:
    """A short summary: method, updates, basis changes, cost terms, errors, wall time."""
    events = [h.basis_event for h in r.history if h.basis_event]
    kept, reverted = events.count("kept"), events.count("reverted")
    method = METHODS.get(r.method)
    what = "basis changes" if method is None or method.learns_basis else "restarts"
    changes = f"; {what} {kept} kept / {reverted} reverted" if events else ""
    seconds = r.timing.get("plan_s")
    took = f"; {seconds:.2f} s" if isinstance(seconds, int | float) else ""
    counts = f"{len(r.history)} updates, {r.rollouts} rollouts"
    print(f"\n{r.method}, seed {r.seed}: {counts}{changes}{took}")
    terms = "  ".join(f"{k} {v:.3e}" for k, v in r.cost.terms.items())
    print(f"cost {r.cost.total:.4e} (demonstration {r.cost.initial:.3e}): {terms}")
    for v in r.errors.vias:
        print(f"via at {v.t:.2f} s: {v.joint_rad:.2e} rad, {v.cartesian_mm:.3f} mm")
    e = r.errors
    print(f"goal: {e.goal_rad:.2e} rad, |qd| {e.goal_velocity:.2e} rad/s, {e.goal_mm:.3f} mm")


def view(result: Result, args: argparse.Namespace, robot: object) -> int:
    """Write --html and/or serve --view for a result; 0 when done (Ctrl-C ends --view)."""
    if not (args.html or args.view):
        return 0
    from .. import viz

    scene = viz.animate(result, robot)
    if args.html:
        print(f"wrote {scene.write_html(args.html)}")
    if args.view:
        serve(result, robot)
    return 0


def serve(result: Result, robot: object) -> None:
    import signal
    import time

    from .. import viz

    def _terminate(signum: int, frame: object) -> None:
        raise KeyboardInterrupt  # run the finally blocks: the server is stopped

    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        with viz.live_viewer() as live:
            viz.animate(result, robot, live.viewer)
            try:  # from the first line on, Ctrl-C is the normal way out
                print(f"meshcat viewer: {live.url} (server pid {live.pid}); press Ctrl-C to stop")
                sys.stdout.flush()
                while True:
                    time.sleep(3600)
            except KeyboardInterrupt:
                print("stopped the meshcat viewer")
    finally:
        signal.signal(signal.SIGTERM, previous)
