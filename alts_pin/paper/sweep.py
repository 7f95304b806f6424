"""Running a grid: `run_one` plans one run, `sweep` computes the runs missing from runs.jsonl.

Runs are independent, so they go to joblib (locally, `jobs` processes) or to a Dask cluster
through joblib's dask backend (`scheduler`); each finished run is appended to runs.jsonl as it
arrives, in any order. The tables never depend on that order (tables.py sorts by seed).
"""

from __future__ import annotations

import contextlib
import os
import sys
import threading
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path

from ..planner import plan
from ..result import Result
from . import reference as ref_mod
from .grid import Grid, Run, SweepError
from .presets import preset_task
from .runs import RUNS_FILE, append, load_runs, repair

__all__ = ["SweepStats", "run_one", "sweep", "trajectory_cost"]

_VERSION = metadata.version("alts-pin")  # written into every record


def trajectory_cost(task, q) -> float:
    """Acceleration + via + terminal terms of eq. (31) of a plan's positions q (N+1, D): the
    paper's trajectory-only cost, the same measure whatever cost the plan optimised."""
    vq = [v.q for v in task.vias]
    return float(sum(ref_mod.trajectory_terms(q, task.dt, task.goal, task.via_steps, vq).values()))


def run_one(run: Run, keep: bool = False) -> tuple[dict, dict | None]:
    """Plan one run: its runs.jsonl record and, with `keep`, the full result as a dict."""
    task = preset_task(run.robot, run.task, run.via)
    res = plan(task, run.method, seed=run.seed, basis=run.basis, **run.config_options)
    events = {"kept": 0, "reverted": 0}
    marks = []
    for h in res.history:
        if h.basis_event:
            events[h.basis_event] += 1
            marks.append([h.update, h.basis_event])
    record = {
        "key": run.key,
        "settings": run.settings(),
        "cost": res.cost.to_dict(),
        "trajectory_cost": trajectory_cost(task, res.q),
        "errors": res.errors.to_dict(),
        "via_error_rad": max(v.joint_rad for v in res.errors.vias),
        "updates": len(res.history),
        "rollouts": res.rollouts,
        "basis_events": events,
        # learning curve for the figures only (4 significant digits keep runs.jsonl small)
        "curve": {
            "rollouts": [h.rollouts for h in res.history],
            "cost": [float(f"{h.cost:.4g}") for h in res.history],
            "events": marks,
        },
        "wall_s": res.timing["plan_s"],
        "version": _VERSION,
    }
    if res.optimality is not None:  # the certificate, without its (machine-dependent) time
        record["optimality"] = {k: v for k, v in res.optimality.to_dict().items() if k != "seconds"}
    return record, (res.to_dict() if keep else None)


@dataclass
class SweepStats:
    """What a sweep did: runs in the grid, found done, computed now, wall time."""

    total: int
    done_before: int
    computed: int
    elapsed_s: float
    records: dict[str, dict] = field(default_factory=dict, repr=False)


@contextlib.contextmanager
def _backend(scheduler: str | None) -> Iterator[None]:
    """joblib's dask backend on the cluster at `scheduler`, else joblib's default (loky)."""
    if scheduler is None:
        yield
        return
    try:
        from dask.distributed import Client
    except ImportError:
        raise SweepError(
            "--scheduler needs dask's distributed scheduler, which is not installed: "
            "pip install 'alts-pin[dask]'"
        ) from None
    import joblib

    try:
        client = Client(scheduler, timeout="20s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise SweepError(f"cannot reach the dask scheduler at {scheduler}: {exc}") from None
    try:
        with joblib.parallel_config(backend="dask"):
            yield
    finally:
        client.close()


def _execute(todo: list[Run], keep: set[str], jobs: int, scheduler: str | None) -> Iterator:
    """(record, result) of each run as it finishes, in any order."""
    if jobs == 1 and scheduler is None:
        for run in todo:  # no worker processes: simplest to debug, same results
            yield run_one(run, run.key in keep)
        return
    from joblib import Parallel, delayed

    with _backend(scheduler):
        par = Parallel(n_jobs=-1 if scheduler else jobs, return_as="generator_unordered")
        if scheduler:  # a cluster's workers are not ours to stop
            yield from par(delayed(run_one)(run, run.key in keep) for run in todo)
            return
        me = os.getpid()
        yield from par(delayed(_local_run)(run, run.key in keep, me) for run in todo)


_WATCHED = False


def _local_run(run: Run, keep: bool, parent: int) -> tuple[dict, dict | None]:
    """`run_one` in a local worker process, which ends itself within a second of the sweep's
    process dying (a SIGKILL leaves no handler to stop it)."""
    global _WATCHED
    if not _WATCHED and os.getpid() != parent:
        _WATCHED = True
        threading.Thread(target=_end_with, args=(parent,), daemon=True).start()
    return run_one(run, keep)


def _end_with(parent: int) -> None:
    # the sweep's process is our parent: when it dies we are given to another (a zombie parent
    # would still answer os.kill; a new parent pid is certain)
    while os.getppid() == parent:
        time.sleep(1.0)
    os._exit(1)


def _progress(total: int, initial: int, desc: str, quiet: bool):
    from tqdm import tqdm

    off = quiet or not (hasattr(sys.stderr, "isatty") and sys.stderr.isatty())
    return tqdm(
        total=total, initial=initial, desc=desc, unit="run", disable=off, file=sys.stderr,
        dynamic_ncols=True, smoothing=0.1,
    )  # fmt: skip


def sweep(
    grid: Grid | Sequence[Grid],
    out: str | os.PathLike,
    jobs: int = -1,
    quiet: bool = False,
    scheduler: str | None = None,
    log=print,
) -> SweepStats:
    """Compute the grid's runs missing from `out`/runs.jsonl, appending each as it finishes;
    several grids of one robot and task (one per profile) are swept as one."""
    if jobs == 0 or jobs < -1:
        raise SweepError(f"jobs must be >= 1 or -1 (all cores), got {jobs}")
    grids = [grid] if isinstance(grid, Grid) else list(grid)
    grid = grids[0]
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / RUNS_FILE
    repair(path)
    records = load_runs(path, warn=_warn)
    runs = list({r.key: r for g in grids for r in g.runs()}.values())  # in order, each once
    todo = [r for r in runs if r.key not in records]
    keep = {r.key for g in grids for r in g.representatives()}
    results_dir = out / "results"
    cores = os.cpu_count() or 1
    workers = "dask cluster" if scheduler else f"{cores if jobs == -1 else jobs} job(s)"
    profiles = f" ({' + '.join(g.profile for g in grids)} profiles)" if len(grids) > 1 else ""
    log(
        f"{grid.robot} {grid.task}{profiles}: {len(runs)} runs, {len(runs) - len(todo)} already in "
        f"{path}, {len(todo)} to do on {workers}"
    )
    t0 = time.perf_counter()
    n = 0
    if todo:
        bar = _progress(len(runs), len(runs) - len(todo), f"{grid.robot} {grid.task}", quiet)
        try:
            with open(path, "a", encoding="utf-8") as fh, _cluster_failures(scheduler, path):
                for record, result in _execute(todo, keep, jobs, scheduler):
                    if result is not None:  # before the line: a listed run has its result file
                        results_dir.mkdir(exist_ok=True)
                        run = Run.from_settings(record["settings"])
                        Result.from_dict(result).to_json(results_dir / f"{run.slug}.json")
                    append(fh, record)
                    records.setdefault(record["key"], record)
                    n += 1
                    bar.update(1)
        finally:
            bar.close()
    elapsed = time.perf_counter() - t0
    return SweepStats(len(runs), len(runs) - len(todo), n, elapsed, records)


@contextlib.contextmanager
def _cluster_failures(scheduler: str | None, path: Path) -> Iterator[None]:
    """A run that fails on a Dask cluster, or the cluster lost, as one SweepError line (the
    runs finished so far are in `path`); locally, a failure is a bug and keeps its traceback."""
    try:
        yield
    except Exception as exc:
        if scheduler is None or isinstance(exc, SweepError):
            raise
        first = (str(exc).strip().splitlines() or [""])[0]
        raise SweepError(
            f"the sweep on the dask cluster at {scheduler} stopped: {type(exc).__name__}: "
            f"{first}; the finished runs are in {path}: rerun the same command to resume"
        ) from None


def _warn(message: str) -> None:
    print(f"alts-pin: warning: {message}", file=sys.stderr)
