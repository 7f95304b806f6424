"""What the sub-commands share: the one-line usage error, common options, the result summary
and its verdict, and the viewer hand-off."""

from __future__ import annotations

import argparse
import sys

from ..core.config import Config, profile_options
from ..errors import AltsPinError, ConfigError
from ..planner import METHODS, Method
from ..result import Result
from ..result.parts import percent
from ..result.verdict import passed, summary
from .base import PROG, UsageError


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
    g.add_argument(
        "--full-meshes",
        action="store_true",
        help="draw the robot's mesh files as they are (default: simplified to what a page "
        "carries, ~2-5 MB)",
    )


def add_package_dir(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--package-dir",
        action="append",
        default=[],
        metavar="DIR",
        help="folder that package:// mesh URIs of a URDF resolve against (repeatable)",
    )


#: What each extra brings (pyproject.toml), by the modules a command needs from it.
EXTRAS = {
    "viz": ("meshcat", "trimesh", "fast_simplification"),
    "paper": ("matplotlib", "joblib"),
    "dask": ("dask", "distributed"),
}


def require(extra: str, what: str) -> None:
    """AltsPinError naming the extra to install when a module of `extra` is missing."""
    import importlib.util

    missing = [m for m in EXTRAS[extra] if importlib.util.find_spec(m) is None]
    if missing:
        verb = "is" if len(missing) == 1 else "are"
        raise AltsPinError(
            f"{what} needs {', '.join(missing)}, which {verb} not installed: "
            f"pip install 'alts-pin[{extra}]'"
        )


def planner_options(args: argparse.Namespace) -> dict:
    """Config options from the flags and --set KEY=VALUE (typed by `Config.parse`)."""
    options = {k: getattr(args, k) for k in ("updates", "rollouts", "basis", "noise")}
    options = {k: v for k, v in options.items() if v is not None}
    if getattr(args, "profile", None):
        options["profile"] = args.profile
    for item in args.set:
        key, sep, text = item.partition("=")
        key = key.strip().replace("-", "_")
        if not sep:
            raise UsageError(f"--set: expected KEY=VALUE, got {item!r}")
        try:
            if key == "profile":  # a named set of options (core.config.PROFILES), not one
                options[key] = text.strip()
                profile_options(options[key])  # known, or the error that lists them
                continue
            options[key] = Config.parse(key, text)
        except ConfigError as exc:  # a malformed command line: exit 2, as argparse's own errors
            raise UsageError(f"--set {exc}") from None
    return options


def print_result(r: Result) -> None:
    """A short summary: method, updates, basis changes, cost terms, certificate, errors, time,
    and the verdict (its warnings: `say_verdict`)."""
    method = METHODS.get(r.method)
    print(f"\n{r.method}, seed {r.seed}: {_progress(r, method)}{_took(r)}")
    terms = "  ".join(f"{k} {v:.3e}" for k, v in r.cost.terms.items())
    print(f"cost {r.cost.total:.4e} (demonstration {r.cost.initial:.3e}): {terms}")
    if r.optimality is not None:
        print(certificate_line(r, method))
        if r.optimality.smooth_bound is not None:
            print(smoothness_line(r))
    for v in r.errors.vias:
        if v.space == "task":  # a landmark: the frame's error is what counts
            turn = "" if v.orientation_deg is None else f", {v.orientation_deg:.3f}°"
            print(f"via at {v.t:.2f} s (task space): {v.cartesian_mm:.3f} mm{turn}")
        else:
            print(f"via at {v.t:.2f} s: {v.joint_rad:.2e} rad, {v.cartesian_mm:.3f} mm")
    e = r.errors
    print(f"goal: {e.goal_rad:.2e} rad, |qd| {e.goal_velocity:.2e} rad/s, {e.goal_mm:.3f} mm")
    print(f"verdict: {summary(r)}")


def say_verdict(r: Result, strict: bool) -> int:
    """Print the result's warnings on stderr; with `strict`, 3 (and why) unless it passed."""
    for text in r.warnings:
        print(f"{PROG}: warning: {text}", file=sys.stderr)
    state = passed(r)
    if not strict or state:
        return 0
    why = "is not safe to run as it is" if state is False else "holds no verdict to check"
    print(f"{PROG}: error: the plan {why} (--strict)", file=sys.stderr)
    return 3


def _progress(r: Result, method: Method | None) -> str:
    """What the learning did: updates, rollouts and basis changes, or the exact solve."""
    if method is not None and method.solver == "exact":
        kept = sum(1 for b in r.bases if b.kept)
        search = f"; basis search {len(r.bases)} steps, {kept} kept" if r.bases else ""
        return f"weights solved exactly, no rollouts{search}"
    events = [h.basis_event for h in r.history if h.basis_event]
    kept, reverted = events.count("kept"), events.count("reverted")
    what = "basis changes" if method is None or method.learns_basis else "restarts"
    changes = f"; {what} {kept} kept / {reverted} reverted" if events else ""
    answer = (
        "" if r.best_update is None else f"; the answer is the policy of update {r.best_update}"
    )
    return f"{len(r.history)} updates, {r.rollouts} rollouts{changes}{answer}"


def _took(r: Result) -> str:
    seconds, cert = r.timing.get("plan_s"), r.timing.get("certificate_s")
    if not isinstance(seconds, int | float):
        return ""
    extra = f" (+ {1e3 * cert:.0f} ms certificate)" if isinstance(cert, int | float) else ""
    return f"; {seconds:.2f} s{extra}"


def certificate_line(r: Result, method: Method | None) -> str:
    """The certificate in words: the cost against J* of its basis, that against any DMP."""
    o = r.optimality
    basis = f"that basis is within {percent(o.basis_gap)} of any DMP trajectory"
    what = "the optimum of its basis"
    if o.kind == "limited":  # the limits bind: J* of the QP (core/limited.py)
        what = "the optimum of its basis under the robot's limits"
    if o.kind == "local":  # a cost that is not quadratic in w: no exact minimum to name
        grad = "" if o.gradient_norm is None else f", |∇J| {o.gradient_norm:.1e}"
        what = f"a local optimum of its basis (Gauss–Newton{grad})"
        # the bound leaves the landmarks out: it holds, but it is no measure of the basis
        left = [
            w
            for k, w in (("landmark", "landmarks"), ("clearance", "clearance"))
            if k in r.cost.terms
        ]
        out = " and ".join(left or ["landmarks"])
        basis = f"no DMP trajectory costs less than {_num(o.bound)} (its {out} left out)"
    if method is not None and method.solver == "exact":
        return f"cost {_num(r.cost.total)} = {what}; {basis}"
    exact = _exact_twin(method)
    how = f"--method {exact.name} reaches it" if exact else "its exact weights reach it"
    ratio = f"{1 + o.optimizer_gap:.2f}×"
    optimum = f"{what} ({_num(o.optimum)}; {how})"
    return f"cost {_num(r.cost.total)} = {ratio} {optimum}; {basis}"


def smoothness_line(r: Result) -> str:
    """The smoothness certificate in words: Σ q̈² against the rest-to-rest minimum."""
    o = r.optimality
    ratio = "" if o.smoothness is None else f" = {o.smoothness:.2f}×"
    points = "the same points"
    if any(v.space == "task" for v in r.errors.vias):  # the plan may pass a landmark elsewhere
        points = "the landmarks' IK"
    return (
        f"smoothness: Σq̈² {_num(o.acceleration)}{ratio} the rest-to-rest minimum through "
        f"{points} ({_num(o.smooth_bound)})"
    )


def _exact_twin(method: Method | None) -> Method | None:
    """The exact method that solves a fixed basis of this method's kind (None if the method
    changes its basis, or no exact method has its kind)."""
    if method is None or method.learns_basis:
        return None
    return next(
        (
            m
            for m in METHODS.values()
            if m.solver == "exact" and m.kind == method.kind and m.basis_learning == "none"
        ),
        None,
    )


def _num(x: float) -> str:
    """3 significant digits, exponent without '+' and leading zeros: 3.52e6."""
    text = f"{x:.3g}"
    mant, e, exp = text.partition("e")
    return f"{mant}e{int(exp)}" if e else text


def check_view(robot: object, n_steps: int, dt: float) -> None:
    """Before planning, what --html / --view will need: the robot's meshes load (a failure
    names the mesh and the reason) and the animation stays within its bound."""
    from ..viz.scene import check_scene

    check_scene(robot, n_steps, dt)


def view(result: Result, args: argparse.Namespace, robot: object) -> int:
    """Write --html and/or serve --view for a result; 0 when done (Ctrl-C ends --view)."""
    if not (args.html or args.view):
        return 0
    require("viz", "--html" if args.html else "--view")
    from .. import viz

    meshes = "full" if args.full_meshes else "light"
    scene = viz.animate(result, robot, meshes=meshes)
    if args.html:
        path = scene.write_html(args.html)
        print(f"wrote {path}")
        note = viz.large_page_note(path, meshes)
        if note:
            print(f"{PROG}: warning: {note}", file=sys.stderr)
    if args.view:
        serve(result, robot, meshes)
    return 0


def serve(result: Result, robot: object, meshes: str = "light") -> None:
    import signal
    import time

    from .. import viz

    def _terminate(signum: int, frame: object) -> None:
        raise KeyboardInterrupt  # run the finally blocks: the server is stopped

    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        with viz.live_viewer() as live:
            viz.animate(result, robot, live.viewer, meshes=meshes)
            try:  # from the first line on, Ctrl-C is the normal way out
                print(f"meshcat viewer: {live.url} (server pid {live.pid}); press Ctrl-C to stop")
                sys.stdout.flush()
                while True:
                    time.sleep(3600)
            except KeyboardInterrupt:
                print("stopped the meshcat viewer")
    finally:
        signal.signal(signal.SIGTERM, previous)
