"""`alts-pin plan`: resolve a task (a paper preset or the user's points), plan it, write files."""

from __future__ import annotations

import argparse
import contextlib
import sys
from dataclasses import replace

import numpy as np

from .. import demo as demo_mod
from ..chains import held_notes
from ..checks import VIA_TOLERANCE
from ..core.config import PROFILES, Config
from ..obstacles import obstacle_label, parse_obstacle
from ..paper.grid import TASKS
from ..paper.presets import DEFAULT_VIA_TIME, paper_task
from ..planner import METHODS, plan
from ..retime import MAX_SCALE, retimed, smallest_scale
from ..taskfile import TaskFile, read_task_file
from ..tasks import Task, make_task, via_pairs
from ..urdf import load_robot
from .base import UsageError
from .common import (
    add_package_dir,
    add_view_options,
    check_view,
    planner_options,
    print_result,
    say_verdict,
    view,
)
from .outputs import add_output_options, check_outputs, text_to_stderr, write_outputs


def add_parser(sub: argparse._SubParsersAction) -> None:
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
    pl.add_argument(
        "--task-file",
        metavar="TOML|JSON",
        help="a whole task (robot, points, weights, method, options) in TOML, or the task a "
        "result of plan --json recorded: planned again; the options given here override it "
        "(docs/robots.md)",
    )
    pl.add_argument(
        "--urdf", metavar="NAME|PATH", help="robot name or URDF file (required without --task-file)"
    )
    pl.add_argument("--frame", help="end-effector frame (default: the robot's)")
    add_package_dir(pl)
    pl.add_argument(
        "--task",
        choices=TASKS,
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
        help="via point (repeatable, one per --via time; one point may serve every time): "
        "joint values, a position x,y,z (m) or a pose x,y,z,roll,pitch,yaw (rad, R = Rz·Ry·Rx)",
    )
    pl.add_argument(
        "--obstacle",
        action="append",
        default=[],
        metavar="KIND:NUMBERS",
        help="an obstacle fixed in the world (repeatable; m, rad): sphere:x,y,z,r, "
        "box:x,y,z,sx,sy,sz[,roll,pitch,yaw] or capsule:x,y,z,r,length[,roll,pitch,yaw], "
        "optionally named, table=box:... (docs/collision.md); with --task-file, they replace "
        "the file's",
    )
    pl.add_argument(
        "--space",
        choices=("joint", "task"),
        help="where a via is scored: joint (default, the paper's: the joint values of its IK) "
        "or task (the frame's position, and orientation for a pose, by FK in the loop)",
    )
    pl.add_argument(
        "--joints",
        metavar="NAMES",
        help="comma-separated planned joints (default: the chain from the base to the frame; "
        "the others are held)",
    )
    pl.add_argument(
        "--cartesian",
        action="store_true",
        help="read 3-value points as Cartesian even when 3 joints are planned",
    )
    pl.add_argument("--duration", type=float, help="seconds (default 5)")
    pl.add_argument("--dt", type=float, help="time step in s (default 0.01)")
    pl.add_argument("--ik-seed", type=int, help="seed of the IK restarts (default 0)")
    pl.add_argument(
        "--ik-from",
        metavar="VALUES",
        help="seed IK from this posture (planned joints or all joints), for --start/--goal tasks",
    )
    pl.add_argument("--task-only", action="store_true", help="print the resolved task, no plan")
    _add_planner_options(pl)
    add_view_options(pl)
    pl.set_defaults(func=run)


def _add_planner_options(pl: argparse.ArgumentParser) -> None:
    g = pl.add_argument_group("planner")
    g.add_argument("--method", choices=tuple(METHODS), help="default: alts")
    g.add_argument("--seed", type=int, help="seed of every random draw (default 0)")
    g.add_argument(
        "--profile",
        choices=tuple(PROFILES),
        help="a named set of options: 'paper' is the paper's protocol (fixed annealed "
        "exploration, per-step credit, last policy); default: ours (docs/algorithm.md §12)",
    )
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
    g.add_argument(
        "--demo",
        metavar="CSV",
        help="demonstration: columns t, then one per planned joint (a header names them; "
        "docs/robots.md)",
    )
    g.add_argument(
        "--demo-time",
        choices=("scale", "exact"),
        default="scale",
        help="a demonstration of another duration: scale its times to the task's (default) "
        "or refuse it",
    )
    s = pl.add_argument_group("safety (docs/robots.md)")
    s.add_argument(
        "--progress",
        action="store_true",
        help="a progress bar on stderr even when it is not a terminal (on a terminal: always, "
        "for plans longer than a second)",
    )
    s.add_argument(
        "--strict",
        action="store_true",
        help="exit 3 when a limit is exceeded, a moving joint has no known velocity limit "
        "(unverified) or a via is missed (the files are still written)",
    )
    s.add_argument(
        "--acceleration-limit",
        metavar="A|A1,..,AD",
        help="check |q̈| against this (rad/s² or m/s²; one value, or one per planned joint)",
    )
    s.add_argument(
        "--velocity-limit",
        metavar="V|V1,..,VD",
        help="check |q̇| against this too (rad/s or m/s; one value, or one per planned joint): "
        "it tightens the URDF's limits and stands in where the URDF has none",
    )
    s.add_argument(
        "--limits",
        choices=("plan", "check"),
        help="plan (default; check with --profile paper or eq31): the plan is held to the "
        "robot's limits (position range, velocity, and acceleration where given), the exact "
        "methods by a QP, the learners by a limit term; check: plan freely, check after",
    )
    s.add_argument(
        "--time-scale",
        metavar="S|auto",
        help="stretch the task's duration and via times by S (velocities fall as 1/S, "
        "accelerations as 1/S²); auto: the smallest S >= 1 at which a plan within the limits "
        "exists (said in one line)",
    )
    s.add_argument(
        "--via-tolerance",
        metavar="RAD,MM",
        help="a via counts as passed within this joint and Cartesian error (default 1e-3,1)",
    )
    add_output_options(pl.add_argument_group("outputs"))


def run(args: argparse.Namespace) -> int:
    check_outputs(args)  # before any work: a bad path must not throw a plan away
    with text_to_stderr(args) as data:  # an export on stdout (-): the text on stderr
        return _run(args, data)


def _run(args: argparse.Namespace, data: object) -> int:
    file = read_task_file(args.task_file) if args.task_file else None
    task = _resolve_task(args, file)
    given = planner_options(args)
    if args.limits is not None:
        given["limits"] = args.limits
    # the command line's --profile replaces the file's profile and options; the rest add to them
    options = given if file is None or "profile" in given else file.options() | given
    checks = {} if file is None else file.checks
    method = _first(args.method, file and file.method, "alts")
    velocity_limit = _first(
        _optional_values(args.velocity_limit, "--velocity-limit"), checks.get("velocity_limit")
    )
    acceleration_limit = _first(
        _optional_values(args.acceleration_limit, "--acceleration-limit"),
        checks.get("acceleration_limit"),
    )
    if args.time_scale is not None:
        task, options = _retimed(
            task, args.time_scale, method, velocity_limit, acceleration_limit, options
        )
    _print_task(task)
    if args.task_only:
        return 0
    if args.html or args.view:  # the meshes load (or fail, named) before the plan is made
        check_view(task.robot, task.n_steps, task.dt)
    demo = None
    if args.demo:
        demo = demo_mod.read_csv(
            args.demo,
            joints=task.joints,
            duration=task.duration,
            exact_time=args.demo_time == "exact",
        )
        if demo.note:
            print(f"demonstration: {demo.note}")
    tolerance = (
        checks.get("via_tolerance", VIA_TOLERANCE)
        if args.via_tolerance is None
        else _parse_values(args.via_tolerance, "--via-tolerance")
    )
    with _progress_bar(args.progress or sys.stderr.isatty()) as progress:
        result = plan(
            task,
            method,
            seed=_first(args.seed, file and file.seed, 0),
            demo=demo,
            acceleration_limit=acceleration_limit,
            velocity_limit=velocity_limit,
            via_tolerance=tuple(float(x) for x in tolerance),
            progress=progress,
            **options,
        )
    print_result(result)
    write_outputs(result, task, args, data)
    code = view(result, args, task.robot)
    return say_verdict(result, args.strict) or code


def _retimed(task: Task, text: str, method: str, velocity, acceleration, options: dict):
    """The task stretched by --time-scale S, or by the smallest S that works (auto), and the
    options with the formulation's times stretched alike (`retime.retimed`)."""
    opts = {k: v for k, v in options.items() if k != "profile"}
    profile = options.get("profile")
    if text.strip().lower() == "auto":
        scale = smallest_scale(
            task,
            method,
            velocity_limit=velocity,
            acceleration_limit=acceleration,
            profile=profile,
            **{k: v for k, v in opts.items() if k != "limits"},
        )
        if scale is None:
            raise UsageError(
                f"--time-scale auto: no time scale up to {MAX_SCALE:g} gives a plan within the "
                "limits; check the limits (--velocity-limit, --acceleration-limit)"
            )
    else:
        scale = float(_parse_values(text, "--time-scale")[0])
        if not scale > 0 or "," in text:
            raise UsageError(f"--time-scale: expected a positive number or auto, got {text!r}")
    out, opts = retimed(task, scale, profile, **opts)
    auto = text.strip().lower() == "auto"
    how = " (the smallest at which a plan within the limits exists)" if auto else ""
    print(
        f"time scale {out.duration / task.duration:.4g}{how}: duration {out.duration:g} s"
        + "".join(f", via {v.t:g} s" for v in out.vias)
    )
    return out, opts | ({"profile": profile} if profile else {})


def _first(*values: object) -> object:
    """The first value that is not None: the command line's, the task file's, the default."""
    return next((v for v in values if v is not None), None)


@contextlib.contextmanager
def _progress_bar(wanted: bool, delay: float = 1.0):
    """A tqdm bar of the PI² updates on stderr, shown once a plan has run a second; the
    callback `plan(progress=...)` takes, or None."""
    if not wanted:
        yield None
        return
    from tqdm import tqdm

    bar = None

    def tick(u: int, total: int) -> None:
        nonlocal bar
        if bar is None:
            out = getattr(sys.stderr, "raw", sys.stderr)  # our own text: its \r are kept
            bar = tqdm(total=total, desc="PI² updates", unit="upd", delay=delay, file=out)
        bar.update(u + 1 - bar.n)

    try:
        yield tick
        if bar is not None:
            bar.update(bar.total - bar.n)  # the last update is done when plan returns
    finally:
        if bar is not None:
            bar.close()


def _optional_values(text: str | None, option: str) -> object:
    if text is None:
        return None
    values = _parse_values(text, option)
    return float(values[0]) if values.size == 1 else values


def _parse_values(text: str, option: str) -> np.ndarray:
    """Comma-separated finite numbers; an empty entry ("0,,0") is a typo, not a skip."""
    parts = [x.strip() for x in text.split(",")]
    try:
        if not text.strip() or not all(parts):
            raise ValueError
        values = [float(x) for x in parts]
    except ValueError:
        raise UsageError(f"{option}: expected comma-separated numbers, got {text!r}") from None
    return np.asarray(values)


def _resolve_task(args: argparse.Namespace, file: TaskFile | None = None) -> Task:
    """The task the `plan` arguments describe: a task file's (the arguments given override it),
    the paper's preset when no point is given (the library refuses robots and grids it has no
    preset for), else the user's points."""
    if args.ik_seed is not None and args.ik_seed < 0:
        raise UsageError(f"--ik-seed: expected a whole number >= 0, got {args.ik_seed}")
    if file is not None:
        if args.task != "one-via":
            raise UsageError("--task applies to the paper's tasks, not with --task-file")
        return TaskFile(_overridden(file.spec, args), file.where).task()
    if args.urdf is None:
        raise UsageError("plan needs --urdf NAME|PATH (or --task-file)")
    robot = load_robot(args.urdf, frame=args.frame, package_dirs=args.package_dir)
    rng = np.random.default_rng(_first(args.ik_seed, 0))
    duration, dt = _first(args.duration, 5.0), _first(args.dt, 0.01)
    if args.start is None and args.goal is None and not args.via_point:
        if args.joints or args.cartesian or args.ik_from:
            raise UsageError("--joints, --cartesian and --ik-from apply only with --start/--goal")
        two_via = args.task == "two-via"
        task = paper_task(robot, args.via, two_via, rng, duration=duration, dt=dt)
        task = replace(task, obstacles=_obstacles(args))
        if args.space is None:
            return task
        return replace(task, vias=tuple(replace(v, space=args.space) for v in task.vias))
    if args.task != "one-via":
        raise UsageError("--task applies to the paper's tasks, not with --start/--goal")
    seed = None if args.ik_from is None else _parse_values(args.ik_from, "--ik-from")
    if args.start is None or args.goal is None:
        raise UsageError("a custom task needs both --start and --goal")
    points = [_parse_values(v, "--via-point") for v in args.via_point]
    return make_task(
        robot,
        _parse_values(args.start, "--start"),
        _parse_values(args.goal, "--goal"),
        via_pairs(args.via or [], points, default_time=DEFAULT_VIA_TIME),
        joints=_joint_names(args.joints),
        duration=duration,
        dt=dt,
        rng=rng,
        cartesian=True if args.cartesian else None,
        seed=seed,
        space=args.space or "joint",
        obstacles=_obstacles(args),
    )


def _obstacles(args: argparse.Namespace) -> tuple:
    """The --obstacle arguments as obstacles (a TaskError names a bad one)."""
    return tuple(parse_obstacle(text) for text in args.obstacle)


def _joint_names(text: str | None) -> list[str] | None:
    joints = None if text is None else [j.strip() for j in text.split(",")]
    if joints is not None and not all(joints):
        raise UsageError(f"--joints: expected comma-separated joint names, got {text!r}")
    return joints


def _overridden(spec: dict, args: argparse.Namespace) -> dict:
    """A task file's dict with what the command line gives instead."""
    spec = dict(spec)
    given = {
        "robot": args.urdf,
        "frame": args.frame,
        "joints": _joint_names(args.joints),
        "duration": args.duration,
        "dt": args.dt,
        "space": args.space,
        "ik_seed": args.ik_seed,
        "cartesian": True if args.cartesian else None,
    }
    for key in ("start", "goal", "ik_from"):
        text = getattr(args, key)
        if text is not None:
            given[key] = [float(x) for x in _parse_values(text, f"--{key.replace('_', '-')}")]
    if args.obstacle:  # the command line's obstacles replace the file's
        given["obstacles"] = [o.to_dict() for o in _obstacles(args)]
    if args.package_dir:
        given["package_dirs"] = [*spec.get("package_dirs", []), *args.package_dir]
    if args.via_point:  # the command line's vias replace the file's
        points = [_parse_values(v, "--via-point") for v in args.via_point]
        pairs = via_pairs(args.via or [], points, default_time=DEFAULT_VIA_TIME)
        given["via"] = [{"t": t, "point": [float(x) for x in p]} for t, p in pairs]
    elif args.via:  # new times for the file's vias: one time each, or one via at every time
        old = spec.get("via", [])
        if len(old) not in (1, len(args.via)):
            raise UsageError(
                f"--via: {len(args.via)} time(s) for the task file's {len(old)} via(s): give one "
                "time per via, or --via-point too"
            )
        old = old * len(args.via) if len(old) == 1 else old
        given["via"] = [{**v, "t": t} for v, t in zip(old, args.via, strict=True)]
    spec.update({k: v for k, v in given.items() if v is not None})
    if args.space is not None:  # every via in the space asked for
        spec["via"] = [{**v, "space": args.space} for v in spec.get("via", [])]
    return spec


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
    for note in held_notes(r, task.joints):
        print(note)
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
    for k, o in enumerate(task.obstacles):
        print(f"{obstacle_label(o, k)}: {o.spec()}")
