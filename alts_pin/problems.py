"""The task as the core sees it: the DMP of a method, the cost of a config (its terms, the
landmarks in task space), the `Problem` (targets, forcing scale, goal system's drive), the points
a plan must pass in joint space (the smoothness certificate's) and the joint-space twin of a
task-space task."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .clearance import clearance_term
from .core import cost as cost_mod
from .core.config import TERM_NAMES, Config
from .core.dmp import DMP
from .core.problem import Bounds, Problem, Targets
from .landmarks import landmark_term
from .tasks import Task

__all__ = ["joint_space_twin", "make_cost", "make_dmp", "points_of", "problem_of", "scale_of"]


#: With an end at rest held exactly (`rest`), τ_x is at least this many steps: the spring's Euler
#: step then damps at most a quarter of the velocity (c·dt = α_x dt / τ_x ≤ 0.25); at c·dt = 1
#: (τ_x = T/4 on a 100-step grid) it damps all of it, q̇_N follows from q_N and the two end
#: constraints are one.
REST_TAU_STEPS = 100


def make_dmp(kind: str, task: Task, config: Config) -> DMP:
    """The DMP for a task: phase time base τ = duration, transformation τ_x = duration / 4 (with
    an exact end at rest, at least REST_TAU_STEPS steps), the config's gating and goal system."""
    tau_x = config.tau_x or task.duration / 4
    if config.tau_x is None and config.rest:
        tau_x = max(tau_x, REST_TAU_STEPS * task.dt)
    return DMP(
        kind,
        task.duration,
        task.dt,
        tau=config.tau or task.duration,
        tau_x=tau_x,
        alpha_x=config.alpha_x,
        rho=config.rho,
        alpha_h=config.alpha_h,
        gating_kind=config.gating,
        hold=config.hold,
        ramp=config.ramp,
        goal_system=config.goal_system,
        alpha_s=config.alpha_s,
    )


def make_cost(task: Task, config: Config, limited: bool = False) -> cost_mod.Cost:
    """The cost of the config's weights (`weight_NAME`): the joint-space vias exact where asked
    (or priced), the end at rest exact where asked, the task-space vias' landmark term, and
    the limit term where the plan is `limited` (held to the robot's limits)."""
    weights = {name: getattr(config, f"weight_{name}") for name in TERM_NAMES}
    if not limited:
        weights["limits"] = 0.0
    joint_vias = any(v.space == "joint" for v in task.vias)
    if not joint_vias:  # nothing to price
        weights["via"] = 0.0
    exact = set()
    if config.vias == "exact" and joint_vias:
        exact.add("via")
    if config.rest:
        exact.add("terminal")
    cost = cost_mod.of_weights(weights, exact)
    landmark = landmark_term(
        task, config.weight_via, config.weight_landmark, config.weight_orientation
    )
    clearance = clearance_term(task, config.weight_clearance, config.clearance_margin)
    coupled = tuple(t for t in (landmark, clearance) if t is not None)
    if not coupled:
        return cost
    terms = list(cost.terms)
    at = next((k for k, t in enumerate(terms) if t.name == "basis"), len(terms))
    return cost_mod.Cost((*terms[:at], *coupled, *terms[at:]))


def problem_of(
    task: Task, config: Config, dmp: DMP, limits: Bounds | None = None, onset: float = 1.0
) -> Problem:
    """The task as the core sees it: start, goal, via targets on the grid, forcing scale, the
    cost and the goal system's drive; held to `limits` where given (with limits="plan"), its
    limit term from the share `onset` of each (`LimitTerm`)."""
    x0, g = np.asarray(task.start, float), np.asarray(task.goal, float)
    joint = [k for k, v in enumerate(task.vias) if v.space == "joint"]
    limits = limits if config.limits == "plan" else None
    cost = make_cost(task, config, limits is not None)
    if onset != 1.0:
        cost = cost_mod.Cost(
            tuple(replace(t, onset=onset) if t.name == "limits" else t for t in cost.terms)
        )
    targets = _targets(task, joint)
    if limits is not None:
        targets = replace(targets, limits=limits)
    return Problem(x0, targets, scale_of(x0, g, config), cost, dmp.goal_forcing(x0, g))


def points_of(task: Task) -> Targets:
    """Every via's joint values (a landmark's IK) as targets: the points a plan passes in joint
    space, those of the smoothness certificate."""
    return _targets(task, range(len(task.vias)))


def joint_space_twin(task: Task) -> Task:
    """The task with every via met in joint space (a landmark by its IK) and no obstacle: the
    plan a task-space or clearance plan is compared with and starts from."""
    vias = tuple(replace(v, space="joint") for v in task.vias)
    return replace(task, vias=vias, obstacles=())  # no clearance: the quadratic cost


def _targets(task: Task, which) -> Targets:
    g = np.asarray(task.goal, float)
    which = list(which)
    return Targets(
        g,
        np.array([task.via_steps[k] for k in which], dtype=int),
        np.array([task.vias[k].q for k in which]).reshape(-1, len(g)),
    )


def scale_of(x0: np.ndarray, g: np.ndarray, config: Config) -> np.ndarray:
    """The forcing scale per joint: (g − x0) as in the paper, or 1 without goal scaling."""
    return g - x0 if config.goal_scaling else np.ones_like(g)
