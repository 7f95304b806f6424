"""Which via points a formulation and its basis can reach, checked before planning.

A plan of the rest-to-rest formulation holds still for `hold` s at each end: a via there is
refused. Otherwise the exact optimum of the task's cost on the initial basis (`core.optimum`,
which the certificate reuses) says what the basis can do: a soft via it misses by more than the
tolerance (the paper's gating has faded), or a via it passes only by a motion more than `ROUGH`
times as rough as the rest-to-rest minimum through the same points (the kernels are too wide
for a via that close to the end), is a warning that names the latest via time that works.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .core.bound import Bound, rest_to_rest
from .core.dmp import DMP
from .core.optimum import Optimum, optimum
from .core.problem import Problem, Targets
from .errors import TaskError
from .tasks import Task

#: A plan that spends more than this × the rest-to-rest minimum acceleration through the same
#: points has kernels too wide for its vias.
ROUGH = 2.0


@dataclass(frozen=True)
class Reach:
    """The exact optimum on the initial basis, the rest-to-rest bound, and the warnings."""

    basis: object  # the basis it was solved on
    optimum: Optimum | None  # None where the cost is not quadratic
    smooth: Bound
    warnings: list[str]


def check_vias(
    task: Task,
    dmp: DMP,
    problem: Problem,
    basis,
    tol_rad: float,
    points: Targets,
    said: frozenset[int] = frozenset(),
) -> Reach:
    """Refuse vias in the held ends; warn of vias the basis misses or reaches only roughly.
    `problem` is the task's (its joint-space twin's where it has landmarks); `points` every
    via's joint values, for the rest-to-rest bound through them; `said` the vias whose miss
    the caller has explained already (a joint without forcing)."""
    _held_ends(task, dmp)
    opt = optimum(dmp, basis, problem) if problem.cost.quadratic else None
    smooth = rest_to_rest(problem.x0, points, dmp.n_steps, dmp.dt)
    warnings = []
    if opt is not None and task.vias:
        for k in np.flatnonzero(_bad(dmp, basis, problem, opt, smooth, tol_rad)):
            if int(k) in said:
                continue
            warnings.append(_warning(task, dmp, basis, problem, int(k), tol_rad))
    return Reach(basis, opt, smooth, warnings)


def _held_ends(task: Task, dmp: DMP) -> None:
    if dmp.gating_kind != "ramp" or dmp.hold <= 0:
        return
    first, last = dmp.hold + 0.5 * dmp.dt, task.duration - dmp.hold - 0.5 * dmp.dt
    for v in task.vias:
        if not first < v.t < last:
            raise TaskError(
                f"via at {v.t:g} s lies where every plan holds still (the first and last "
                f"{dmp.hold:g} s, option hold): give a via time in ({dmp.hold:g}, "
                f"{task.duration - dmp.hold:g}) s"
            )


def _bad(dmp, basis, problem, opt, smooth, tol_rad) -> np.ndarray:
    """Per via: missed by the optimum (soft vias), or, with exact vias, passed only by a plan
    more than ROUGH times the rest-to-rest minimum (blamed on the via nearest an end), (V,)."""
    missed = opt.via_errors > tol_rad
    if not any(t.name == "via" for t in problem.cost.constraints):
        return missed  # eq. (31)'s plans are rough anyway: only a miss counts
    if _roughness(problem, opt, smooth) > ROUGH:
        tg = problem.targets
        ends = np.minimum(tg.via_index, dmp.n_steps - tg.via_index)
        missed = missed | (ends == ends.min())
    return missed


def _roughness(problem: Problem, opt: Optimum, smooth: Bound) -> float:
    """Σ q̈² of the optimum over the rest-to-rest minimum's (0 without an acceleration term)."""
    w_acc = problem.cost.weight("acceleration")
    if w_acc <= 0 or "acceleration" not in opt.terms or smooth.terms["acceleration"] <= 1e-12:
        return 0.0  # (no motion asked: nothing to be rough about)
    return 2.0 * opt.terms["acceleration"] / w_acc / smooth.terms["acceleration"]


def _warning(task: Task, dmp: DMP, basis, problem: Problem, k: int, tol_rad: float) -> str:
    """The warning of via k, with the latest (or earliest) step it can be moved to."""
    tg, n = problem.targets, dmp.n_steps
    m = int(tg.via_index[k])
    late = m > n // 2

    def ok(step: int) -> bool:
        idx = tg.via_index.copy()
        idx[k] = step
        if len(set(idx.tolist())) != len(idx):
            return False
        moved = replace(problem, targets=Targets(tg.goal, idx, tg.via_q))
        opt = optimum(dmp, basis, moved)
        smooth = rest_to_rest(moved.x0, moved.targets, n, dmp.dt)
        return not _bad(dmp, basis, moved, opt, smooth, tol_rad).any()

    good, bad = n // 2, m  # the middle of the motion is assumed to work
    while abs(bad - good) > 1:
        mid = (good + bad) // 2
        good, bad = (mid, bad) if ok(mid) else (good, mid)
    which = "latest" if late else "earliest"
    opt = optimum(dmp, basis, problem)
    if opt.via_errors[k] > tol_rad:
        why = f"its best plan misses it by {opt.via_errors[k]:.2e} rad"
    else:
        rough = _roughness(problem, opt, rest_to_rest(problem.x0, tg, n, dmp.dt))
        why = f"its best plan through it is {rough:.1f}× as rough as the smoothest one"
    return (
        f"via at {task.vias[k].t:g} s: the basis cannot reach it ({why}; Γ = {basis.n_kernels} "
        f"kernels over {task.duration:g} s); the {which} via time that works is "
        f"{good * dmp.dt:.2f} s, or plan with more kernels (--basis)"
    )
