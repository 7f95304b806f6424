"""A grid's numbers from runs.jsonl's records alone: one `Cell` per row and method, the Mean
row, and the reference columns (recomputed from the task, single-threaded).

Every cell sums its runs in seed order, so an interrupted and resumed sweep gives the same
numbers, bit for bit, as an uninterrupted one, whatever the number of jobs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from threadpoolctl import threadpool_limits

from ..core.bound import bound as bound_of
from ..problems import make_dmp, problem_of
from . import reference as ref_mod
from .grid import PASS_TOL, Grid
from .presets import preset_task

__all__ = ["Cell", "Summary", "summarize"]


@dataclass
class Cell:
    """One method on one row: final and trajectory-only costs over seeds, via errors."""

    n: int
    cost_mean: float
    cost_std: float
    traj_mean: float
    traj_std: float
    via_err_median: float
    passed: int
    terms: dict[str, float]  # mean of each term of eq. (31)
    # the certificate's means (None when a run has none, e.g. a record from before it)
    optimizer_gap: float | None = None  # cost / J* − 1, J* the optimum of the run's final basis
    basis_gap: float | None = None  # J* / bound − 1, bound the optimum over any DMP trajectory
    smoothness: float | None = None  # Σ q̈² / the rest-to-rest minimum through the same points


@dataclass
class Summary:
    """The numbers of table.md / table.csv, computed from the records alone."""

    grid: Grid
    rows: list[tuple[tuple[float, ...], int]]
    cells: dict[tuple[int, str], Cell]  # (row index, method) -> cell
    mean: dict[str, Cell]  # the Mean row: every run of the method pooled
    reference: list[float]  # exact minimum-acceleration trajectory cost per row
    soft_bound: list[float]  # unconstrained minimum of the trajectory terms per row
    dmp_bound: list[float]  # minimum of the grid's cost without its basis term, any DMP, per row
    missing: int


def _cell(recs: list[dict]) -> Cell:
    recs = sorted(recs, key=lambda r: r["settings"]["seed"])  # a fixed order: fixed sums
    cost = np.array([r["cost"]["total"] for r in recs])
    traj = np.array([r["trajectory_cost"] for r in recs])
    err = np.array([r["via_error_rad"] for r in recs])
    terms = {
        k: float(np.mean([r["cost"]["terms"][k] for r in recs])) for k in recs[0]["cost"]["terms"]
    }
    certified = all(r.get("optimality") for r in recs)
    gaps = [
        float(np.mean([r["optimality"][k] for r in recs]))
        if certified and all(r["optimality"].get(k) is not None for r in recs)
        else None
        for k in ("optimizer_gap", "basis_gap", "smoothness")
    ]
    return Cell(
        len(recs),
        float(cost.mean()),
        float(cost.std(ddof=1)) if len(recs) > 1 else 0.0,
        float(traj.mean()),
        float(traj.std(ddof=1)) if len(recs) > 1 else 0.0,
        float(np.median(err)),
        int((err <= PASS_TOL).sum()),
        terms,
        *gaps,
    )


def summarize(grid: Grid, records: dict[str, dict]) -> Summary:
    """Aggregate the grid's runs found in `records` (runs outside the grid are ignored)."""
    rows = grid.rows()
    index = {row: i for i, row in enumerate(rows)}
    groups: dict[tuple[int, str], list[dict]] = {}
    missing = 0
    for run in grid.runs():
        rec = records.get(run.key)
        if rec is None:
            missing += 1
            continue
        groups.setdefault((index[(run.via, run.basis)], run.method), []).append(rec)
    cells = {k: _cell(v) for k, v in groups.items()}
    mean = {}
    for m in grid.methods:
        pooled = [r for (i, mm), v in sorted(groups.items()) if mm == m for r in v]
        if pooled:
            mean[m] = _cell(pooled)
    refs, soft, bound = [], [], []
    config = grid.config
    # one BLAS thread: the same bits in every process, whatever its thread settings
    with threadpool_limits(1):
        for case, _ in rows:
            task = preset_task(grid.robot, grid.task, case)
            refs.append(ref_mod.for_task(task).cost)
            soft.append(ref_mod.soft_for_task(task).cost)
            dmp = make_dmp("ilwr", task, config)  # the transformation system every method uses
            bound.append(bound_of(dmp, problem_of(task, config, dmp)).total)
    return Summary(grid, rows, cells, mean, refs, soft, bound, missing)
