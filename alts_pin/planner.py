"""`plan(task, method, seed, **options) -> Result`: composes the learning core with a task."""

import time
from dataclasses import dataclass
from importlib import metadata

import numpy as np
from threadpoolctl import threadpool_limits

from . import demo as demo_mod
from .core import cost as cost_mod
from .core.alts import BasisLearning, Problem, learn
from .core.config import Config
from .core.dmp import DMP, demo_derivatives, fit_weights, minimum_jerk, target_forcing
from .errors import ConfigError
from .result import (
    BasisTrial,
    Cost,
    Errors,
    HistoryEntry,
    LearnedBasis,
    Result,
    ViaError,
    ViaPoint,
)
from .tasks import Task


@dataclass(frozen=True)
class Method:
    """A planning method as data: its label, the policy, the exploration and what happens when
    the cost stalls. Consumers ask it (`learns_basis`, `restarts`), never compare method names."""

    name: str  # the key of METHODS, as in `plan --method`
    label: str  # as tables and figures print it (the paper's names)
    kind: str  # "ilwr" or "lwr"
    dual: bool  # PI²-DP per-basis exploration, else PI²
    basis_learning: BasisLearning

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
    )
}


def make_dmp(kind: str, task: Task, config: Config) -> DMP:
    """The DMP for a task: phase time base τ = duration, transformation τ_x = duration / 4."""
    return DMP(
        kind,
        task.duration,
        task.dt,
        tau=config.tau or task.duration,
        tau_x=config.tau_x or task.duration / 4,
        alpha_x=config.alpha_x,
        rho=config.rho,
        alpha_h=config.alpha_h,
    )


def plan(
    task: Task,
    method: str = "alts",
    seed: int = 0,
    demo: tuple[np.ndarray, np.ndarray] | None = None,
    **options,
) -> Result:
    """Learn a trajectory for `task` with `method`; options are `Config` fields.

    `demo` is a user's demonstration (t (M,), q (M, D)); by default a minimum-jerk motion from
    start to goal over the task duration. The same seed gives bitwise the same result.
    """
    if method not in METHODS:
        raise ConfigError(f"unknown method {method!r}; known: {', '.join(METHODS)}")
    config = Config.from_options(**options)
    m = METHODS[method]
    t0 = time.perf_counter()
    with threadpool_limits(1):  # one thread: BLAS/OpenMP oversubscribed the 2 cores here
        dmp = make_dmp(m.kind, task, config)
        problem = _problem(task, config)
        warnings = _unreachable_vias(task, problem.scale)
        basis = dmp.initial_basis(task.n_joints, config.basis)
        demo_q, w = _imitate(dmp, task, basis, demo, config)
        out = learn(
            dmp, problem, basis, w, config, np.random.default_rng(seed), m.dual, m.basis_learning
        )
    plan_s = time.perf_counter() - t0
    return _result(task, method, seed, config, dmp, out, demo_q, plan_s, warnings)


def _problem(task: Task, config: Config) -> Problem:
    """The task as the core sees it: start, goal, via targets on the grid, forcing scale."""
    x0, g = np.asarray(task.start, float), np.asarray(task.goal, float)
    targets = cost_mod.Targets(
        g,
        np.array(task.via_steps, dtype=int),
        np.array([v.q for v in task.vias]).reshape(-1, len(g)),
    )
    return Problem(x0, targets, _scale(x0, g, config))


def _result(task, method, seed, config, dmp, out, demo_q, plan_s, warnings) -> Result:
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
        vias=[ViaPoint(v.t, np.asarray(v.q), v.position) for v in task.vias],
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
        timing={"plan_s": plan_s},
        versions=_versions(),
        urdf=str(task.robot.urdf_path) if task.robot.urdf_path else None,
        warnings=warnings,
    )


def _scale(x0: np.ndarray, g: np.ndarray, config: Config) -> np.ndarray:
    """The forcing scale per joint: (g − x0) as in the paper, or 1 without goal scaling."""
    return g - x0 if config.goal_scaling else np.ones_like(g)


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
        q = demo_mod.on_grid(*demo, dmp.t, len(task.joints))
    qd, qdd = demo_derivatives(q, task.dt)
    x0_d, g_d = q[:, 0], q[:, -1]
    f = target_forcing(dmp, q, qd, qdd, g_d)
    w = fit_weights(dmp.rows(basis), f, _scale(x0_d, g_d, config), config.ridge)
    return q, w


def _errors(task: Task, q: np.ndarray, qd: np.ndarray, ee: np.ndarray) -> Errors:
    """Via and goal errors in joint space (rad, max over joints) and Cartesian space (mm)."""
    vias = []
    for v, m in zip(task.vias, task.via_steps, strict=True):
        target = v.position if v.position is not None else task.robot.position(task.full_q(v.q))
        mm = float(1e3 * np.linalg.norm(ee[m] - np.asarray(target)))
        vias.append(ViaError(v.t, float(np.abs(q[m] - v.q).max()), mm))
    goal_xyz = task.robot.position(task.full_q(task.goal))
    return Errors(
        tuple(vias),
        goal_rad=float(np.abs(q[-1] - task.goal).max()),
        goal_velocity=float(np.abs(qd[-1]).max()),
        goal_mm=float(1e3 * np.linalg.norm(ee[-1] - goal_xyz)),
    )


def _versions() -> dict:
    out = {}
    for dist in ("alts-pin", "pin", "numpy", "scipy", "scikit-learn"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = None
    return out
