"""`plan(task, method, seed, **options) -> Result`: composes the learning core with a task."""

import functools
import numbers
import time
from collections.abc import Callable
from dataclasses import dataclass
from importlib import metadata
from typing import Literal

import numpy as np
from threadpoolctl import threadpool_limits

from . import arguments, checks, retime
from . import demo as demo_mod
from .core import exact
from .core.alts import BasisLearning, evaluate, learn
from .core.bound import bound, rest_to_rest
from .core.config import Config
from .core.dmp import DMP, demo_derivatives, fit_weights, minimum_jerk, target_forcing
from .core.gauss_newton import local_optimum
from .core.landmark import log3
from .core.learner import Space, policy_phi
from .core.limited import OutsideLimits, within_limits
from .core.optimum import optimum
from .core.problem import Learned, Problem, Targets
from .core.terms import LEARNER_ONSET
from .errors import ConfigError, TaskError
from .limits import plan_bounds
from .problems import joint_space_twin, make_dmp, points_of, problem_of, scale_of
from .reach import Reach, check_vias
from .result import (
    BasisTrial,
    Cost,
    Errors,
    HistoryEntry,
    JointSpacePlan,
    LearnedBasis,
    Optimality,
    Result,
    ViaError,
    ViaPoint,
)
from .taskfile import planner_record, task_record
from .tasks import Task

Solver = Literal["pi2", "exact"]


@dataclass(frozen=True)
class Method:
    """A planning method as data: its label, the policy, the exploration, what happens when the
    cost stalls and how w is found. Consumers ask it (`learns_basis`, `restarts`, `solver`),
    never compare method names."""

    name: str  # the key of METHODS, as in `plan --method`
    label: str  # as tables and figures print it (the paper's names)
    kind: str  # "ilwr" or "lwr"
    dual: bool  # PI²-DP per-basis exploration, else PI² (no exploration with solver "exact")
    basis_learning: BasisLearning
    # how w is found: PI² rollouts (core/alts.py), or eq. (31) solved exactly (core/exact.py)
    solver: Solver = "pi2"

    @property
    def learns_basis(self) -> bool:
        """ALTS: the basis itself is re-estimated when the cost stalls (Algorithm 2)."""
        return self.basis_learning == "gmm"

    @property
    def restarts(self) -> bool:
        """The stall trigger fires at all (a basis change, or the restart control's refit)."""
        return self.basis_learning != "none"


METHODS = {
    m.name: m
    for m in (
        Method("lwr-pi2", "LWR-PI²", "lwr", False, "none"),
        Method("ilwr-pi2", "iLWR-PI²", "ilwr", True, "none"),
        Method("ilwr-pi2-restart", "iLWR-PI² restart", "ilwr", True, "restart"),
        Method("alts", "iLWR-PI²-AL (ALTS)", "ilwr", True, "gmm"),
        Method("ilwr-exact", "iLWR-exact", "ilwr", False, "none", "exact"),
        Method("alts-exact", "ALTS-exact", "ilwr", False, "gmm", "exact"),
    )
}


#: The methods that learn from rollouts (the profiles' learner options apply to them only).
LEARNING = tuple(name for name, m in METHODS.items() if m.solver == "pi2")


def plan(
    task: Task,
    method: str = "alts",
    seed: int = 0,
    demo: tuple[np.ndarray, np.ndarray] | None = None,
    *,
    acceleration_limit: float | list[float] | None = None,
    velocity_limit: float | list[float] | None = None,
    via_tolerance: tuple[float, float] = checks.VIA_TOLERANCE,
    progress: Callable[[int, int], None] | None = None,
    profile: str | None = None,
    **options,
) -> Result:
    """Learn a trajectory for `task` with `method`; options are `Config` fields.

    `demo` is a user's demonstration (t (M,), q (M, D)); by default a minimum-jerk motion from
    start to goal over the task duration. The same seed gives bitwise the same result. Every
    result carries its certificate (`Result.optimality`), computed after the plan's timing, and
    its safety verdict: `Result.limits` (velocity and position limits of the URDF, accelerations
    against `acceleration_limit`, velocities also against `velocity_limit`), `Result.collisions`
    (the exact check at every step against `task.obstacles` and the robot itself) and
    `Result.ok` (limits held, every moving joint's velocity limit known, every via within
    `via_tolerance` = (rad, mm), no collision); what fails is also a line of
    `Result.warnings`. Nothing is raised for those: the caller decides (the CLI's --strict exits
    3). `progress(u, U)` is called before each PI² update u of U (the CLI's progress bar).
    `profile` names a set of options (`core.config.PROFILES`: "paper" is the paper's protocol)
    that `options` override.
    """
    arguments.plan_arguments(
        task, method, seed, demo, acceleration_limit, via_tolerance, progress, profile, options
    )
    arguments.limit_argument(velocity_limit, "velocity_limit")
    if method not in METHODS:
        raise ConfigError(f"unknown method {method!r}; known: {', '.join(METHODS)}")
    seed = _seed(seed)
    config = Config.from_options(profile, **options)
    m = METHODS[method]
    t0 = time.perf_counter()
    with threadpool_limits(1):  # one thread: BLAS/OpenMP oversubscribed the 2 cores here
        dmp = make_dmp(m.kind, task, config)
        checks.check_grid(task, dmp)
        checks.check_points_clear(task)
        bounds = plan_bounds(task.robot, task.joints, velocity_limit, acceleration_limit)
        if any(v.space == "task" for v in task.vias) or task.obstacles:
            bounds = None  # a cost the QP cannot hold (landmarks, clearance): limits checked
        onset = 1.0 if m.solver == "exact" else LEARNER_ONSET  # a penalty's margin
        problem = problem_of(task, config, dmp, bounds, onset)
        # a task in task space: its joint-space twin (the landmarks' IK), start and comparison
        twin = None if problem.cost.quadratic else problem_of(joint_space_twin(task), config, dmp)
        warnings = _unreachable_vias(task, problem.scale)
        basis = dmp.initial_basis(task.n_joints, config.basis)
        # before any learning: vias the basis cannot reach; the optimum serves the certificate
        tol = checks.tolerance(via_tolerance)[0]
        stuck = np.flatnonzero(problem.scale == 0)  # no forcing: `_unreachable_vias` says why
        said = frozenset(
            k for k, v in enumerate(task.vias) if np.any(np.abs(v.q - task.start)[stuck] > 1e-9)
        )
        reach = check_vias(task, dmp, twin or problem, basis, tol, points_of(task), said)
        warnings += reach.warnings
        if twin is None and problem.targets.limits is not None:  # J* under the limits
            reach = retime.held(task, (profile, options), m.kind, dmp, problem, reach, bounds)
        demo_q, w = _imitate(dmp, task, basis, demo, config)
        start = None  # the learners' start where it is the local reference
        if twin is not None and m.solver != "exact":
            # in task space the learners adapt the joint-space plan of the same task (the
            # landmarks' IK, solved exactly): what they learn is the redundancy of the landmark
            w = reach.optimum.w
            if problem.cost.weight("clearance") > 0:
                # with obstacles they start from the local reference: from the joint-space plan,
                # which runs through them, exploration alone ended 15-58 % above it (§16)
                start = local_reference(dmp, basis, problem, twin, reach.optimum)
                w = start.w
        rng = np.random.default_rng(seed)
        if m.solver == "exact" and m.learns_basis and twin is not None:
            # its basis search prices each basis by the exact optimum of a quadratic cost
            raise ConfigError(
                f"{method} searches bases by the exact optimum of a quadratic cost; this task's "
                "cost is not quadratic (task-space vias or obstacles): plan it with ilwr-exact "
                "or a learner"
            )
        if m.solver == "exact":
            known = (
                reach.optimum
                if twin is None
                else local_reference(dmp, basis, problem, twin, reach.optimum)
            )
            try:
                out = exact.solve(dmp, problem, basis, w, config, rng, m.basis_learning, known)
            except OutsideLimits:  # the searched basis and the initial one both failed
                raise retime.outside_error(
                    task, (profile, options), m.kind, bounds, np.ones(1, bool)
                ) from None
        else:
            tick = None if progress is None else lambda u: progress(u, config.updates)
            out = learn(dmp, problem, basis, w, config, rng, m.dual, m.basis_learning, tick)
        plan_s = time.perf_counter() - t0
        fin = out.final
        checks.check_trajectory(task, fin.q[0].T, fin.qd[0].T, fin.qdd[0].T)
        # timed apart: not in plan_s
        known = start if start is not None and out.basis is basis else None
        optimality = certificate(dmp, problem, out, reach if twin is None else None, twin, known)
        twin_plan = None if twin is None else _twin_plan(dmp, basis, twin, reach.optimum, fin)
    res = _result(task, method, seed, config, dmp, out, demo_q, plan_s, warnings, optimality)
    res.joint_space = twin_plan
    checks_given = {"acceleration_limit": acceleration_limit, "velocity_limit": velocity_limit}
    res.task = task_record(task) | planner_record(method, seed, res.config, checks_given)
    if via_tolerance != checks.VIA_TOLERANCE:
        res.task["checks"]["via_tolerance"] = [float(x) for x in via_tolerance]
    res.limits, res.ok, unsafe = checks.verdict(
        task,
        res.t,
        res.q,
        res.qd,
        res.qdd,
        res.errors,
        acceleration_limit,
        via_tolerance,
        velocity_limit,
    )
    res.warnings.extend(unsafe)
    t1 = time.perf_counter()
    res.collisions, clear = checks.collision_verdict(task, res.t, res.q)
    res.timing["collision_s"] = time.perf_counter() - t1
    res.ok = res.ok and clear
    res.warnings.extend(line for line in res.collisions.warnings() if res.collisions.verified)
    return res


def _seed(seed: object) -> int:
    """A seed as numpy's generators take it: a whole number >= 0 (numpy integers accepted)."""
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0:
        raise ConfigError(f"seed must be a whole number >= 0, got {seed!r}")
    return int(seed)


def certificate(
    dmp: DMP,
    problem: Problem,
    out: Learned,
    reach: Reach | None = None,
    twin: Problem | None = None,
    reference=None,
    points: Targets | None = None,
):
    """How good a learned policy is: its cost against J* of its final basis (`core.optimum`;
    where the cost is not quadratic, a local optimum by Gauss–Newton from the joint-space
    twin's optimum) and that against the any-trajectory bound (`core.bound`), both with the
    basis's basis term, so that cost ≥ optimum ≥ bound compare like with like; and how smooth
    it is: its Σ q̈² against the rest-to-rest minimum through the same points (the landmarks'
    IK in task space; `core.bound.rest_to_rest`). What the via check computed is reused, and
    the local `reference` where the plan solved it already (the learners' start)."""
    t0 = time.perf_counter()
    opt = out.optimum if reference is None else reference  # solved already
    if opt is None and reach is not None and reach.basis is out.basis:
        opt = reach.optimum  # the learner kept its basis: J* was solved before it started
    if opt is None:
        opt = (
            optimum(dmp, out.basis, problem)
            if twin is None
            else local_reference(dmp, out.basis, problem, twin)
        )
    if twin is None:  # the reference under the limits where the plan is held to them
        opt = within_limits(dmp, out.basis, problem, opt)[0]
    basis_term = opt.terms.get("basis", 0.0)
    lower = bound(dmp, problem).total + basis_term
    cost = float(out.final.total[0])
    if reach is not None:
        smooth = reach.smooth
    else:
        points = points or (twin or problem).targets
        smooth = rest_to_rest(problem.x0, points, dmp.n_steps, dmp.dt)
    qdd = out.final.qdd[0, :, : dmp.n_steps]
    acceleration = float(np.einsum("dt,dt->", qdd, qdd))
    return Optimality(
        optimum=opt.total,
        basis_term=basis_term,
        bound=lower,
        optimizer_gap=cost / opt.total - 1.0,
        basis_gap=opt.total / lower - 1.0,
        via_error=opt.via_error,
        seconds=time.perf_counter() - t0,
        acceleration=acceleration,
        smooth_bound=smooth.terms["acceleration"],
        smoothness=_ratio(acceleration, smooth.terms["acceleration"]),
        kind=opt.kind,
        gradient_norm=opt.gradient_norm,
    )


def local_reference(dmp: DMP, basis, problem: Problem, twin: Problem, start=None):
    """The reference of a cost that is not quadratic (task-space landmarks): its local optimum
    by Gauss–Newton from the optimum of its joint-space twin on the same basis (`start`, where
    it is solved already)."""
    start = optimum(dmp, basis, twin) if start is None else start
    return local_optimum(dmp, basis, problem, start.w)


def _twin_plan(dmp: DMP, basis, twin: Problem, opt, fin) -> JointSpacePlan:
    """The joint-space plan of a task-space task (its twin's optimum on the initial basis) beside
    the plan: Σ q̈² and joint travel Σ_d ∫ |q̇_d| dt of each, and the twin's cost."""
    opt = opt if opt is not None else optimum(dmp, basis, twin)
    space = Space.of(dmp, basis, dual=False)
    roll = evaluate(dmp, space, twin, policy_phi(space, opt.w))

    def acc(r) -> float:
        return float((r.qdd[0, :, : dmp.n_steps] ** 2).sum())

    def travel(r) -> float:
        return float(np.abs(np.diff(r.q[0], axis=-1)).sum())

    return JointSpacePlan(opt.total, acc(roll), travel(roll), acc(fin), travel(fin))


def _ratio(acceleration: float, least: float) -> float | None:
    """Σ q̈² over the least through the same points; a task that needs no motion (the least is
    0) gives 1 to a plan that stays still and no ratio otherwise."""
    if least > 1e-12:
        return acceleration / least
    return 1.0 if acceleration <= 1e-12 else None


def _result(task, method, seed, config, dmp, out, demo_q, plan_s, warnings, optimality) -> Result:
    """The typed result of a learning run: trajectories (N+1, D), cost, errors, history."""
    fin = out.final
    q = fin.q[0].T
    ee = task.robot.positions(task.full_q(q))
    return Result(
        robot=task.robot.name,
        frame=task.robot.frame,
        joint_names=list(task.joints),
        method=method,
        seed=int(seed),
        config=config.to_dict(),
        dt=task.dt,
        duration=task.duration,
        t=dmp.t.copy(),
        q=q,
        qd=fin.qd[0].T,
        qdd=fin.qdd[0].T,
        start=np.asarray(task.start, float),
        goal=np.asarray(task.goal, float),
        vias=[ViaPoint(v.t, np.asarray(v.q), v.position, v.rotation, v.space) for v in task.vias],
        ee_path=ee,
        cost=Cost(
            float(fin.total[0]),
            {k: float(v[0]) for k, v in fin.terms.items()},
            float(out.initial.total[0]),
        ),
        errors=_errors(task, q, fin.qd[0].T, ee),
        history=[HistoryEntry(**vars(u)) for u in out.history],
        basis=LearnedBasis(out.basis.centers, out.basis.widths),
        bases=[
            BasisTrial(
                b.update, b.basis.centers, b.basis.widths, b.cost_before, b.cost_after, b.kept
            )
            for b in out.bases
        ],
        demo=demo_q.T,
        q_initial=out.initial.q[0].T,
        rollouts=out.rollouts,
        timing={"plan_s": plan_s, "certificate_s": optimality.seconds},
        versions=_versions(),
        urdf=str(task.robot.urdf_path) if task.robot.urdf_path else None,
        warnings=warnings,
        optimality=optimality,
        urdf_sha256=task.robot.urdf_sha256,
        best_update=out.best_update,
    )


def _unreachable_vias(task: Task, scale: np.ndarray) -> list[str]:
    """Say which joints cannot move at all (scale 0: g = x0) although a via asks them to."""
    out = []
    for d in np.flatnonzero(scale == 0):
        off = max((abs(v.q[d] - task.start[d]) for v in task.vias), default=0.0)
        if off > 1e-9:
            out.append(
                f"joint {task.joints[d]} starts where it ends, so the paper's (g - x0) forcing "
                f"scale gives it no forcing and it cannot reach its via point(s) ({off:.3g} away); "
                "plan with goal_scaling=False (--set goal_scaling=false)"
            )
    return out


def _imitate(dmp: DMP, task: Task, basis, demo, config: Config):
    """The demonstration on the grid and the LfD weights that reproduce it (Algorithm 1, 3–8).

    A user's demonstration is fitted with its own start and end as (x0, g), so the weights
    generalise to the task's start and goal as any DMP does.
    """
    if demo is None:
        q = minimum_jerk(task.start, task.goal, dmp.t, task.duration)
    else:
        try:
            t_demo, q_demo = demo
        except (TypeError, ValueError):
            raise TaskError(
                "demo must be a pair (t (M,), q (M, D)) of arrays, or alts_pin.demo.read_csv(path)"
            ) from None
        q = demo_mod.on_grid(t_demo, q_demo, dmp.t, len(task.joints))
    qd, qdd = demo_derivatives(q, task.dt)
    x0_d, g_d = q[:, 0], q[:, -1]
    f = target_forcing(dmp, q, qd, qdd, g_d)
    drive = dmp.goal_forcing(x0_d, g_d)  # what the goal system drives: the rest is forcing
    if drive is not None:
        f = f - drive
    w = fit_weights(dmp.rows(basis), f, scale_of(x0_d, g_d, config), config.ridge)
    return q, w


def _errors(task: Task, q: np.ndarray, qd: np.ndarray, ee: np.ndarray) -> Errors:
    """Via and goal errors in joint space (rad, max over joints) and Cartesian space (mm)."""
    vias = []
    for v, m in zip(task.vias, task.via_steps, strict=True):
        target = task.via_position(v)
        mm = float(1e3 * np.linalg.norm(ee[m] - np.asarray(target)))
        deg = None
        if v.rotation is not None:
            rot = task.robot.fk(task.full_q(q[m])).rotation
            deg = float(np.degrees(np.linalg.norm(log3(v.rotation.T @ rot))))
        vias.append(ViaError(v.t, float(np.abs(q[m] - v.q).max()), mm, deg, v.space))
    goal_xyz = task.robot.position(task.full_q(task.goal))
    return Errors(
        tuple(vias),
        goal_rad=float(np.abs(q[-1] - task.goal).max()),
        goal_velocity=float(np.abs(qd[-1]).max()),
        goal_mm=float(1e3 * np.linalg.norm(ee[-1] - goal_xyz)),
    )


@functools.lru_cache(maxsize=1)
def _versions_cached() -> tuple:
    return tuple(_versions_now().items())


def _versions() -> dict:
    """The versions of the packages a result depends on (read once per process: 60 ms)."""
    return dict(_versions_cached())


def _versions_now() -> dict:
    out = {}
    for dist in ("alts-pin", "pin", "numpy", "scipy", "scikit-learn"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = None
    return out
