"""Time scaling: a task's times (duration and via times) stretched by a factor S, the smallest
S ≥ 1 at which a plan within the robot's limits exists, and the line that says so when a task's
own times admit none.

Stretching every time by S — the task's and the formulation's (`hold`, `ramp`, the sigmoid's
`alpha_h`, τ and τ_x: `time_options`) — slows a motion that keeps its shape: its velocities fall
as 1/S and its accelerations as 1/S² (to the dt grid's rounding). Whether a plan within the
limits exists is the feasibility of the QP of `core/limited.py` on the method's initial basis:
bisection over S finds the smallest, and over the first via's time the earliest that works.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .core.config import Config
from .core.limited import within_limits
from .errors import LimitsError, TaskError
from .limits import plan_bounds
from .problems import make_dmp, problem_of
from .reach import Reach
from .tasks import MAX_STEPS, Task

__all__ = ["retimed", "smallest_scale", "stretched", "time_options"]

#: The search ends at this scale (a motion 64 times slower holds any sane limit, or none will).
MAX_SCALE = 64.0
_REL = 1e-3  # bisection ends when the bracket is this narrow (relative), or one step wide


def stretched(task: Task, scale: float) -> Task:
    """The task with its duration and via times × `scale`, each rounded to the dt grid."""
    try:
        s = float(scale)
    except (TypeError, ValueError):
        raise TaskError(f"time scale must be a number, got {scale!r}") from None
    if not (np.isfinite(s) and s > 0):
        raise TaskError(f"time scale must be a positive number, got {scale!r}")
    if s == 1.0:
        return task
    n = max(2, round(task.n_steps * s))
    if n > MAX_STEPS:
        raise TaskError(
            f"time scale {s:g} makes {n} time steps of dt = {task.dt:g} s; at most {MAX_STEPS}"
        )
    vias = tuple(replace(v, t=_on_grid(v.t * s, task.dt)) for v in task.vias)
    return replace(task, duration=n * task.dt, vias=vias)


def time_options(task: Task, scale: float, profile: str | None = None, **options) -> dict:
    """The options of the formulation's times stretched by `scale` as the task's are: `hold`
    and `ramp` (s) ×S, the sigmoid's steepness `alpha_h` (1/s) /S, τ and τ_x ×S where given
    (and τ_x where an end at rest held it at `REST_TAU_STEPS` steps); those given override."""
    config = Config.from_options(profile, **options)
    out = {"hold": config.hold * scale, "ramp": config.ramp * scale}
    out["alpha_h"] = config.alpha_h / scale
    if config.tau is not None:
        out["tau"] = config.tau * scale
    tau_x = make_dmp("ilwr", task, config).tau_x  # as planned at scale 1
    if config.tau_x is not None or tau_x != task.duration / 4:
        out["tau_x"] = tau_x * scale
    return out


def retimed(task: Task, scale: float, profile: str | None = None, **options) -> tuple[Task, dict]:
    """The task with every time × `scale` (`stretched`) and the options to plan it with (the
    given ones and the formulation's times stretched alike: `time_options`)."""
    if scale == 1.0:
        return task, dict(options)
    return stretched(task, scale), options | time_options(task, scale, profile, **options)


def smallest_scale(
    task: Task,
    method: str = "alts",
    *,
    velocity_limit: float | list[float] | None = None,
    acceleration_limit: float | list[float] | None = None,
    profile: str | None = None,
    **options,
) -> float | None:
    """The smallest S ≥ 1 at which a plan of `method` within the robot's limits exists (the
    velocity and acceleration limits given as `plan` takes them), to 0.1 % or one step; None
    where none up to MAX_SCALE does."""
    from .planner import METHODS  # here: the planner imports this module

    if method not in METHODS:
        raise TaskError(f"unknown method {method!r}; known: {', '.join(METHODS)}")
    options = options | {"limits": "plan"}
    bounds = plan_bounds(task.robot, task.joints, velocity_limit, acceleration_limit)
    return _smallest(task, profile, options, METHODS[method].kind, bounds)


def held(task: Task, given: tuple, kind: str, dmp, problem, reach: Reach, bounds) -> Reach:
    """The via check's record with J* under the limits in place of J*; LimitsError with the
    time scale that works where no weights of the basis hold them (`given`: the plan's
    profile and options)."""
    opt, outside = within_limits(dmp, reach.basis, problem, reach.optimum)
    if outside.any():
        raise outside_error(task, given, kind, bounds, outside)
    return replace(reach, optimum=opt)


def outside_error(task: Task, given: tuple, kind: str, bounds, outside) -> LimitsError:
    """The error of a task whose times admit no plan within the limits: which joints, the
    smallest time scale and the earliest first via time that work. `given` is the plan's
    (profile, options)."""
    profile, options = given
    config = Config.from_options(profile, **options)
    names = [task.joints[d] for d in np.flatnonzero(outside)] if len(outside) > 1 else []
    its = "its" if len(names) == 1 else "their"
    who = f" ({', '.join(names)} cannot keep within {its} limits)" if names else ""
    scale = _smallest(task, profile, options, kind, bounds)
    if scale is None:
        how = f"no time scale up to {MAX_SCALE:g} works either: check the limits"
    else:
        how = (
            f"the smallest time scale that works is {scale:.3f} (plan --time-scale "
            f"{scale:.3f}, or --time-scale auto)"
        )
        via = _earliest_via(task, config, kind, bounds)
        if via is not None:
            how += f", or the first via at {via:.2f} s (not {task.vias[0].t:g} s)"
    return LimitsError(
        f"no plan within the robot's limits in {task.duration:g} s{who}: {how}; or plan with "
        "--limits check (limits checked after planning only)",
        scale,
    )


def _holds(task: Task, config: Config, kind: str, bounds) -> bool:
    """A plan within the limits exists on the method's initial basis."""
    dmp = make_dmp(kind, task, config)
    try:
        problem = problem_of(task, config, dmp, bounds)
        basis = dmp.initial_basis(task.n_joints, config.basis)
        return not within_limits(dmp, basis, problem)[1].any()
    except TaskError:  # the constraints cannot be met at these times (too few steps)
        return False


def _smallest(task: Task, profile, options: dict, kind: str, bounds) -> float | None:
    def holds(s: float) -> bool:
        t, opts = retimed(task, s, profile, **options)
        return _holds(t, Config.from_options(profile, **opts), kind, bounds)

    if holds(1.0):
        return 1.0
    lo, hi = 1.0, 1.0
    while True:  # a bracket: doubling until a scale works
        lo, hi = hi, min(2.0 * hi, MAX_SCALE, MAX_STEPS / task.n_steps)
        if hi <= lo:
            return None
        if holds(hi):
            break
    while hi / lo - 1.0 > _REL and round(task.n_steps * hi) - round(task.n_steps * lo) > 1:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if holds(mid) else (mid, hi)
    return round(task.n_steps * hi) / task.n_steps  # the scale of the grid it rounds to


def _earliest_via(task: Task, config: Config, kind: str, bounds) -> float | None:
    """The earliest time of the first via (the others kept) at which a plan within the limits
    exists; None without vias, or where even its latest time admits none."""
    if not task.vias:
        return None
    steps = task.via_steps
    late = (steps[1] if len(steps) > 1 else task.n_steps) - 1

    def ok(step: int) -> bool:
        vias = (replace(task.vias[0], t=step * task.dt), *task.vias[1:])
        return _holds(replace(task, vias=vias), config, kind, bounds)

    bad, good, jump = steps[0], None, 1
    while good is None:  # a bracket: steps later by 1, 2, 4, … up to the next via's
        step = min(bad + jump, late)
        if step <= bad:
            return None
        if ok(step):
            good = step
        else:
            bad, jump = step, 2 * jump
    while good - bad > 1:
        mid = (good + bad) // 2
        bad, good = (bad, mid) if ok(mid) else (mid, good)
    return good * task.dt


def _on_grid(t: float, dt: float) -> float:
    return round(t / dt) * dt
