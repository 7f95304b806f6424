"""`alts-pin` command line: argv in, text and files out, one-line errors.

Every user error (AltsPinError, bad options, unwritable files) ends as exactly one line
`alts-pin: error: ...` on stderr: exit code 2 for bad command-line usage, 1 for bad input data
(unknown robot, malformed URDF, unreachable point, ...). Bugs still show their traceback.
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Sequence
from dataclasses import MISSING, fields
from pathlib import Path

import numpy as np

from . import demo as demo_mod
from .core.config import Config
from .errors import AltsPinError
from .planner import METHODS, plan
from .result import Result
from .robot import KNOWN_ROBOTS, load_robot
from .tasks import PAPER_ROBOTS, Task, make_task, paper_task
from .urdfgen import write_robots

PROG = "alts-pin"


class _UsageError(Exception):
    """A command-line usage error (argparse's own, or ours)."""


class _Parser(argparse.ArgumentParser):
    # argparse prints the usage and exits; we want one line and a return code instead.
    def error(self, message: str) -> None:  # type: ignore[override]
        raise _UsageError(message)


def _build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog=PROG, description="Via-point trajectory learning on Pinocchio robots.")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    r = sub.add_parser("robots", help="list the known robots, or generate their URDFs")
    r.add_argument("--generate", action="store_true", help="write the generated URDFs")
    r.add_argument("--out", default="robots", help="folder for --generate (default: robots)")
    r.set_defaults(func=_cmd_robots)

    pl = sub.add_parser(
        "plan",
        help="plan a via-point trajectory (or, with --task-only, resolve and print the task)",
        description=(
            "Plan a via-point trajectory. A known robot (ur5, scara, planar10) gets the paper's "
            "task "
            "unless --start/--goal are given; any other URDF needs --start, --goal and optionally "
            "--via-point. A point is comma-separated numbers: joint values (rad or m) of the "
            "planned joints, or 3 numbers = a Cartesian position (m, world frame) solved by IK."
        ),
    )
    pl.add_argument("--urdf", required=True, metavar="NAME|PATH", help="robot name or URDF file")
    pl.add_argument("--frame", help="end-effector frame (default: the robot's)")
    _add_package_dir(pl)
    pl.add_argument(
        "--task",
        choices=("one-via", "two-via"),
        default="one-via",
        help="which paper task (default: one-via)",
    )
    pl.add_argument(
        "--via",
        type=float,
        action="append",
        metavar="SECONDS",
        help="via time in s (repeatable; default 1.5, or 1.15 and 1.60 for two-via)",
    )
    pl.add_argument("--start", metavar="VALUES", help="start point, e.g. 0,0,0 or 0.1,0.2,0.3")
    pl.add_argument("--goal", metavar="VALUES", help="goal point")
    pl.add_argument(
        "--via-point",
        action="append",
        default=[],
        metavar="VALUES",
        help="via point (repeatable, one per --via time; one point may serve every time)",
    )
    pl.add_argument(
        "--joints",
        metavar="NAMES",
        help="comma-separated planned joints (default: all joints; others stay at 0)",
    )
    pl.add_argument(
        "--cartesian",
        action="store_true",
        help="read 3-value points as Cartesian even when 3 joints are planned",
    )
    pl.add_argument("--duration", type=float, default=5.0, help="seconds (default 5)")
    pl.add_argument("--dt", type=float, default=0.01, help="time step in s (default 0.01)")
    pl.add_argument("--ik-seed", type=int, default=0, help="seed of the IK restarts (default 0)")
    pl.add_argument("--task-only", action="store_true", help="print the resolved task, no plan")
    g = pl.add_argument_group("planner")
    g.add_argument("--method", choices=tuple(METHODS), default="alts", help="default: alts")
    g.add_argument("--seed", type=int, default=0, help="seed of every random draw (default 0)")
    g.add_argument("--updates", type=int, help=f"PI² updates (default {Config.updates})")
    g.add_argument("--rollouts", type=int, help=f"rollouts per update (default {Config.rollouts})")
    g.add_argument("--basis", type=int, help=f"kernels Γ per joint (default {Config.basis})")
    g.add_argument(
        "--noise", type=float, help=f"RMS forcing exploration (default {Config.noise:g})"
    )
    g.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="any other planner option, e.g. --set anneal=0.05 (see docs/algorithm.md)",
    )
    g.add_argument("--demo", metavar="CSV", help="demonstration: columns t, q1..qD (header ok)")
    g.add_argument("--json", metavar="PATH", help="write the result as JSON")
    g.add_argument("--plot", metavar="PATH.png", help="write a figure of the run (PNG)")
    _add_view_options(pl)
    pl.set_defaults(func=_cmd_plan)
    _add_show_parser(sub)
    _add_reproduce_parser(sub)
    return p


# ---- robots ------------------------------------------------------------------------------
def _cmd_robots(args: argparse.Namespace) -> int:
    if args.generate:
        for path in write_robots(args.out):
            print(f"wrote {path}")
        return 0
    for name in KNOWN_ROBOTS:
        r = load_robot(name)
        print(f"{name:<10} {r.nq:>2} DOF  frame {r.frame:<6} joints {', '.join(r.joint_names)}")
    return 0


# ---- plan --------------------------------------------------------------------------------
def _cmd_plan(args: argparse.Namespace) -> int:
    task = _resolve_task(args)
    _print_task(task)
    if args.task_only:
        return 0
    options = _planner_options(args)
    demo = demo_mod.read_csv(args.demo) if args.demo else None
    result = plan(task, args.method, seed=args.seed, demo=demo, **options)
    _print_result(result)
    for text in result.warnings:
        print(f"{PROG}: warning: {text}", file=sys.stderr)
    if args.json:
        print(f"wrote {result.to_json(args.json)}")
    if args.plot:
        from . import plots  # matplotlib only when a figure is asked for

        print(f"wrote {plots.run_figure(result, task, args.plot)}")
    return _view(result, args, task.robot)


def _planner_options(args: argparse.Namespace) -> dict:
    """Config options from the flags and --set KEY=VALUE (typed by the Config field)."""
    options = {k: getattr(args, k) for k in ("updates", "rollouts", "basis", "noise")}
    options = {k: v for k, v in options.items() if v is not None}
    types = {f.name: f.type for f in fields(Config)}
    for item in args.set:
        key, sep, text = item.partition("=")
        key = key.strip().replace("-", "_")
        if not sep:
            raise _UsageError(f"--set: expected KEY=VALUE, got {item!r}")
        if key not in types:
            Config.from_options(**{key: None})  # raises the unknown-option error with a hint
        options[key] = _typed(text.strip(), types[key], key)
    return options


def _typed(text: str, kind: object, key: str) -> object:
    if text.lower() in ("none", "default") and "None" in str(kind):
        return None
    if kind in (bool, "bool"):
        if text.lower() in ("1", "true", "yes", "on"):
            return True
        if text.lower() in ("0", "false", "no", "off"):
            return False
        raise _UsageError(f"--set {key}: expected true or false, got {text!r}")
    try:
        return int(text) if kind in (int, "int") else float(text)
    except ValueError:
        raise _UsageError(f"--set {key}: expected a number, got {text!r}") from None


def _print_result(r: Result) -> None:
    """A short summary: method, updates, basis changes, cost terms, errors, wall time."""
    events = [h["basis_event"] for h in r.history if h["basis_event"]]
    kept, reverted = events.count("kept"), events.count("reverted")
    what = "basis changes" if r.method == "alts" else "restarts"
    changes = f"; {what} {kept} kept / {reverted} reverted" if events else ""
    print(
        f"\n{r.method}, seed {r.seed}: {len(r.history)} updates, {r.rollouts} rollouts{changes}; "
        f"{r.timing['plan_s']:.2f} s"
    )
    terms = "  ".join(f"{k} {v:.3e}" for k, v in r.cost["terms"].items())
    print(f"cost {r.cost['total']:.4e} (demonstration {r.cost['initial']:.3e}): {terms}")
    for v in r.errors["vias"]:
        print(f"via at {v['t']:.2f} s: {v['joint_rad']:.2e} rad, {v['cartesian_mm']:.3f} mm")
    e = r.errors
    print(
        f"goal: {e['goal_rad']:.2e} rad, |qd| {e['goal_velocity']:.2e} rad/s, {e['goal_mm']:.3f} mm"
    )


def _parse_values(text: str, option: str) -> np.ndarray:
    try:
        values = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise _UsageError(f"{option}: expected comma-separated numbers, got {text!r}") from None
    if not values:
        raise _UsageError(f"{option}: expected comma-separated numbers, got {text!r}")
    return np.asarray(values)


def _resolve_task(args: argparse.Namespace) -> Task:
    """The task the `plan` arguments describe: a paper preset or a custom task."""
    robot = load_robot(args.urdf, frame=args.frame, package_dirs=args.package_dir)
    custom = args.start is not None or args.goal is not None or args.via_point
    if not custom:
        if robot.name not in PAPER_ROBOTS:
            raise _UsageError(
                f"robot {robot.name!r} has no paper task: give --start, --goal "
                "(and --via-point with --via) as comma-separated values"
            )
        if args.joints or args.cartesian:
            raise _UsageError("--joints and --cartesian apply only with --start/--goal")
        if (args.duration, args.dt) != (5.0, 0.01):
            raise _UsageError("the paper's tasks use --duration 5 --dt 0.01")
        two_via = args.task == "two-via"
        return paper_task(robot, args.via, two_via, np.random.default_rng(args.ik_seed))

    if args.task != "one-via":
        raise _UsageError("--task applies to the paper's tasks, not with --start/--goal")
    if args.start is None or args.goal is None:
        raise _UsageError("a custom task needs both --start and --goal")
    start = _parse_values(args.start, "--start")
    goal = _parse_values(args.goal, "--goal")
    points = [_parse_values(v, "--via-point") for v in args.via_point]
    times = list(args.via or [])
    if points and not times:
        if len(points) > 1:
            raise _UsageError("give one --via SECONDS for each --via-point")
        times = [1.5]
    if times and not points:
        raise _UsageError("--via needs a --via-point for a custom task")
    if len(points) == 1:
        points = points * len(times)
    if len(points) != len(times):
        raise _UsageError(
            f"{len(points)} --via-point values for {len(times)} --via times: give one point "
            "per time, or a single point for every time"
        )
    joints = (
        None if args.joints is None else [j.strip() for j in args.joints.split(",") if j.strip()]
    )
    return make_task(
        robot,
        start,
        goal,
        list(zip(times, points, strict=True)),
        joints=joints,
        duration=args.duration,
        dt=args.dt,
        rng=np.random.default_rng(args.ik_seed),
        cartesian=True if args.cartesian else None,
    )


def _print_task(task: Task) -> None:
    """Print the task: planned joints, each point in joint space (rad) and its FK (mm)."""
    r = task.robot
    vias = len(task.vias)
    print(
        f"robot {r.name} ({r.nq} DOF), frame {r.frame}; {vias} via point{'s' * (vias != 1)}; "
        f"duration {task.duration:g} s, dt {task.dt:g} s ({task.n_steps} steps)"
    )
    print(f"planned joints: {', '.join(task.joints)}")
    fixed = [j for j in r.joint_names if j not in task.joints]
    if fixed:
        idx = r.joint_indices(fixed)
        held = ", ".join(f"{j} = {v:g}" for j, v in zip(fixed, task.q_fixed[idx], strict=True))
        print(f"held joints: {held}")
    if r.name == "ur5" and r.model.existFrame("base"):
        print("(the paper gives UR5 points in the URDF's base frame: (-x, -y, z) of these)")
    rows = [("start", 0.0, task.start, None)]
    rows += [(f"via {k}", v.t, v.q, v.position) for k, v in enumerate(task.vias, 1)]
    rows += [("goal", task.duration, task.goal, None)]
    print(f"{'point':<7} {'t [s]':>6}  {'ee x, y, z [mm] (world)':<28} q [rad]")
    for label, t, q, landmark in rows:
        p = r.position(task.full_q(q)) * 1e3
        xyz = ", ".join(f"{x:8.2f}" for x in p)
        qs = " ".join(f"{round(x, 6) + 0.0:+.6f}" for x in q)  # no "-0.000000" for -1e-17
        print(f"{label:<7} {t:6.2f}  {xyz:<28} {qs}")
        if landmark is not None and np.linalg.norm(p / 1e3 - landmark) > 1e-6:
            # Should not happen (IK reaches 1e-9 m); say so rather than print a silent mismatch.
            print(f"        (landmark {', '.join(f'{x * 1e3:.2f}' for x in landmark)} mm)")


# ---- show, --html, --view ----------------------------------------------------------------
def _add_view_options(parser: argparse.ArgumentParser) -> None:
    g = parser.add_argument_group("viewing (docs/viewing.md)")
    g.add_argument(
        "--html", metavar="PATH", help="write a self-contained HTML animation (opens offline)"
    )
    g.add_argument(
        "--view",
        action="store_true",
        help="start a live meshcat viewer, print its URL and keep it until Ctrl-C",
    )


def _add_package_dir(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--package-dir",
        action="append",
        default=[],
        metavar="DIR",
        help="folder that package:// mesh URIs of a URDF resolve against (repeatable)",
    )


def _add_show_parser(sub: argparse._SubParsersAction) -> None:
    sh = sub.add_parser(
        "show",
        help="replay a saved result (from plan --json): summary, --html, --view",
        description="Replay a result written by `alts-pin plan --json`.",
    )
    sh.add_argument("result", metavar="RESULT.json", help="a result written by plan --json")
    _add_package_dir(sh)
    _add_view_options(sh)
    sh.set_defaults(func=_cmd_show)


def _cmd_show(args: argparse.Namespace) -> int:
    result = _read_result(args.result)
    _print_result(result)
    if not (args.html or args.view):
        print("(add --html PATH to write an animation, or --view for a live viewer)")
        return 0
    from . import viz  # the viewer is an optional face: import it only when asked for

    robot = viz.robot_of(result, package_dirs=args.package_dir)
    return _view(result, args, robot)


def _read_result(path: str) -> Result:
    """A result file, or one-line errors for a missing, unreadable or garbled file."""
    import json

    try:
        with open(path, encoding="utf-8") as fh:
            data = json.load(fh)
        if not isinstance(data, dict):
            raise ValueError(f"expected a JSON object, got {type(data).__name__}")
        needed = [f.name for f in fields(Result) if f.default is f.default_factory is MISSING]
        missing = [k for k in needed if k not in data]
        if missing:
            more = f" and {len(missing) - 4} more" if len(missing) > 4 else ""
            raise ValueError(f"no {', '.join(missing[:4])}{more}")
        return Result.from_dict(data)
    except FileNotFoundError:
        raise AltsPinError(f"result file not found: {path}") from None
    except IsADirectoryError:
        raise AltsPinError(f"not a result file (a folder?): {path}") from None
    except UnicodeDecodeError:
        raise AltsPinError(f"{path} is not an alts-pin result (not JSON text)") from None
    except json.JSONDecodeError as exc:
        raise AltsPinError(f"{path} is not an alts-pin result (bad JSON: {exc})") from None
    except (TypeError, ValueError, KeyError, AttributeError) as exc:
        raise AltsPinError(f"{path} is not an alts-pin result ({exc})") from None


def _view(result: Result, args: argparse.Namespace, robot: object) -> int:
    """Write --html and/or serve --view for a result; 0 when done (Ctrl-C ends --view)."""
    if not (args.html or args.view):
        return 0
    from . import viz

    scene = viz.animate(result, robot)
    if args.html:
        print(f"wrote {scene.write_html(args.html)}")
    if args.view:
        _serve(result, robot)
    return 0


def _serve(result: Result, robot: object) -> None:
    import signal
    import time

    from . import viz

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


# ---- reproduce ---------------------------------------------------------------------------
def _add_reproduce_parser(sub: argparse._SubParsersAction) -> None:
    rp = sub.add_parser(
        "reproduce",
        help="the paper's experiments: sweeps, tables and figures (parallel, resumable)",
        description=(
            "Run the paper's Sec. V sweeps for one robot: every via time × seed × method (× Γ), "
            "in parallel, each finished run appended to DIR/runs.jsonl; after an interruption "
            "the same command computes only the missing runs. Writes DIR/table.md, "
            "DIR/table.csv and the figures (PNG). See docs/reproduction.md."
        ),
    )
    rp.add_argument("--robot", required=True, choices=PAPER_ROBOTS)
    rp.add_argument("--task", choices=("one-via", "two-via"), default="one-via")
    rp.add_argument(
        "--via-times",
        metavar="START:STOP:STEP|LIST",
        help="via times in s (default 1.25:1.95:0.05; two-via: 1.15,1.60)",
    )
    rp.add_argument("--seeds", type=int, metavar="N", help="seeds 0..N-1 per setting (default 30)")
    rp.add_argument(
        "--methods", metavar="LIST", help=f"comma-separated (default {','.join(METHODS)})"
    )
    rp.add_argument(
        "--basis-counts", metavar="LIST", help="sweep Γ, the kernels per joint, e.g. 4,6,10,15"
    )
    rp.add_argument("--jobs", type=int, default=-1, help="parallel jobs (default -1: all cores)")
    rp.add_argument("--out", metavar="DIR", help="output folder (default out/reproduce/ROBOT-TASK)")
    rp.add_argument(
        "--quick",
        action="store_true",
        help="reduced grid: 3 via times, 3 seeds (two-via: 5), 400 updates (explicit flags win)",
    )
    rp.add_argument("--quiet", action="store_true", help="no progress bar")
    rp.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on a Dask cluster through joblib's dask backend, e.g. tcp://host:8786",
    )
    rp.add_argument("--no-figures", action="store_true", help="tables only")
    rp.add_argument("--updates", type=int, help=f"PI² updates (default {Config.updates})")
    rp.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="any other planner option for every run, e.g. --set noise=5",
    )
    rp.set_defaults(func=_cmd_reproduce, rollouts=None, basis=None, noise=None)


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from . import experiments as ex  # joblib, tqdm and matplotlib only for this command

    options = _planner_options(args)
    if "basis" in options:
        raise _UsageError("give the number of kernels with --basis-counts, not --set basis=")
    times = ex.parse_times(args.via_times) if args.via_times else None
    methods = [m.strip() for m in args.methods.split(",") if m.strip()] if args.methods else None
    counts = None
    if args.basis_counts:
        try:
            counts = [int(x) for x in args.basis_counts.split(",") if x.strip()]
        except ValueError:
            raise _UsageError(
                f"--basis-counts: expected whole numbers like 4,6,10, got {args.basis_counts!r}"
            ) from None
    grid = ex.make_grid(
        args.robot, args.task, times, args.seeds, methods, counts, options, quick=args.quick
    )
    out = Path(args.out or f"out/reproduce/{args.robot}-{args.task}")
    try:
        _, summary, figs = ex.reproduce(
            grid, out, args.jobs, args.quiet, args.scheduler, figures=not args.no_figures
        )
    except KeyboardInterrupt:
        raise ex.SweepError(
            f"interrupted; the finished runs are in {out / ex.RUNS_FILE}: run the same command "
            "again to resume"
        ) from None
    print("\n".join(ex.headline(summary)))
    for path in (out / "table.md", out / "table.csv", *figs):
        print(f"wrote {path}")
    return 0


# ---- entry point -------------------------------------------------------------------------
_VALUE_OPTIONS = ("--start", "--goal", "--via-point")
_NEGATIVE = re.compile(r"^-\d|^-\.\d")


def _join_negative_values(argv: list[str]) -> list[str]:
    # argparse takes "--start -0.1,0.2" for two options; glue a value that starts with a minus
    # sign and a digit to its option ("--start=-0.1,0.2").
    out: list[str] = []
    i = 0
    while i < len(argv):
        a = argv[i]
        if a in _VALUE_OPTIONS and i + 1 < len(argv) and _NEGATIVE.match(argv[i + 1]):
            out.append(f"{a}={argv[i + 1]}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def _error(message: str, code: int) -> int:
    first = " ".join(str(message).split())  # one line, whatever the message held
    print(f"{PROG}: error: {first}", file=sys.stderr)
    return code


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code (0 ok, 1 bad input, 2 bad usage)."""
    args_list = list(sys.argv[1:] if argv is None else argv)
    parser = _build_parser()
    try:
        args = parser.parse_args(_join_negative_values(args_list))
        if args.command is None:
            raise _UsageError(
                "choose a command: robots, plan, show or reproduce (see alts-pin --help)"
            )
        return args.func(args)
    except _UsageError as exc:
        return _error(str(exc), 2)
    except AltsPinError as exc:
        return _error(str(exc), 1)
    except OSError as exc:
        return _error(f"{exc.strerror or exc}: {exc.filename or ''}".rstrip(": "), 1)
    except KeyboardInterrupt:
        return _error("interrupted", 130)
    except SystemExit as exc:  # --help / --version: argparse's normal exits
        return exc.code if isinstance(exc.code, int) else 0


if __name__ == "__main__":
    sys.exit(main())
