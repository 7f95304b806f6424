"""`reproduce`: one grid end to end — sweep (resuming), tables, figures, timing.json.

Files in the output folder: runs.jsonl (one line per run), table.md, table.csv, the figures
(*.png), results/*.json (full results of the few runs the trajectory figures draw) and
timing.json (wall times; the only file that differs between two sweeps of the same grid).
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import time
from collections.abc import Iterator, Sequence
from pathlib import Path

from ..files import write_text
from .grid import Grid, SweepError
from .runs import RUNS_FILE, load_runs
from .sweep import SweepStats, sweep
from .tables import Summary, write_tables

__all__ = ["reproduce"]


def reproduce(
    grid: Grid | Sequence[Grid],
    out: str | os.PathLike,
    jobs: int = -1,
    quiet: bool = False,
    scheduler: str | None = None,
    figures: bool = True,
    log=print,
) -> tuple[SweepStats, Summary | list[Summary], list[Path]]:
    """Sweep (resuming), then tables and figures from runs.jsonl, then timing.json.

    `grid` may be several grids of one robot and task, one per profile (`Grid.profile`), that
    share the folder: each is swept, table.md shows each and compares them, the figures draw
    the first and the optimizer gap of all. The summaries come back as a list then.
    """
    out = Path(out)
    grids = [grid] if isinstance(grid, Grid) else list(grid)
    with _one_writer(out):
        stats, summaries, figs = _reproduce(grids, out, jobs, quiet, scheduler, figures, log)
    return stats, summaries[0] if isinstance(grid, Grid) else summaries, figs


@contextlib.contextmanager
def _one_writer(out: Path) -> Iterator[None]:
    """One reproduce per folder at a time: an OS lock on DIR/.lock, held until the end (and
    dropped by the OS if the process dies), so two processes never compute the same runs."""
    out.mkdir(parents=True, exist_ok=True)
    with open(out / ".lock", "a+") as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            fh.seek(0)
            holder = fh.read().strip() or "another process"
            raise SweepError(
                f"{out} is being written by another alts-pin reproduce (pid {holder}): wait for "
                "it to finish, or give another --out"
            ) from None
        fh.seek(0)
        fh.truncate()
        fh.write(str(os.getpid()))
        fh.flush()
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def _reproduce(grids, out, jobs, quiet, scheduler, figures, log):
    t0 = time.perf_counter()
    stats = sweep(grids, out, jobs, quiet, scheduler, log)
    records = load_runs(out / RUNS_FILE)  # the tables come from the file, nothing else
    summaries = write_tables(grids, out, records)
    figs = []
    if figures:
        from .figures import optimizer_gap_figure, write_figures  # matplotlib: never in a worker

        figs = write_figures(grids[0], out, summaries[0], records)
        figs.append(optimizer_gap_figure(grids, records, out))
    keys = {r.key for g in grids for r in g.runs()}
    in_grid = [records[k] for k in sorted(keys) if k in records]
    timing = {
        "runs": len(in_grid),
        "computed_now": stats.computed,
        "sweep_s": round(stats.elapsed_s, 3),
        "total_s": round(time.perf_counter() - t0, 3),
        "sum_of_run_s": round(sum(r["wall_s"] for r in in_grid), 3),
        "jobs": jobs,
        "cpus": os.cpu_count(),
    }
    write_text(out / "timing.json", json.dumps(timing, indent=1) + "\n")
    return stats, summaries, figs
