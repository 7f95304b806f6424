"""The paper's experiments (Sec. V): sweeps over via times, seeds, methods and Γ, and their tables.

A run is a pure function of its settings (robot, task, method, via times, seed, Γ, options), so
results do not depend on how many processes compute them. `sweep` runs the missing runs of a
`Grid` with joblib (locally, or on a Dask cluster through joblib's dask backend) and appends each
finished run to `runs.jsonl` as one line (flush + fsync), so an interrupted sweep resumes where it
stopped. `write_tables` and `write_figures` read only those lines: an interrupted and resumed
sweep writes the same tables, bit for bit, as an uninterrupted one.

Files in the output folder: runs.jsonl (one line per run), table.md, table.csv, the figures
(*.png), results/*.json (full results of the few runs the trajectory figures draw) and
timing.json (wall times; the only file that differs between two sweeps of the same grid).
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import hashlib
import json
import math
import os
import sys
import time
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from . import __version__
from . import reference as ref_mod
from .core.config import Config
from .errors import AltsPinError
from .planner import METHODS, make_dmp, plan
from .result import Result
from .robot import load_robot
from .tasks import PAPER_ROBOTS, Task, paper_task

__all__ = [
    "PASS_TOL",
    "Grid",
    "Run",
    "SweepError",
    "load_runs",
    "make_grid",
    "parse_times",
    "reproduce",
    "run_one",
    "summarize",
    "sweep",
    "write_figures",
    "write_tables",
]

#: A via point counts as passed when every planned joint is within this of it (rad), issue 4.
PASS_TOL = 5e-3

TASKS = ("one-via", "two-via")
PAPER_VIA_TIMES = tuple(round(1.25 + 0.05 * k, 2) for k in range(15))  # 1.25 … 1.95 s
TWO_VIA_TIMES = (1.15, 1.60)
LABELS = {
    "lwr-pi2": "LWR-PI²",
    "ilwr-pi2": "iLWR-PI²",
    "ilwr-pi2-restart": "iLWR-PI² restart",
    "alts": "iLWR-PI²-AL (ALTS)",
}

# --quick: few via times and seeds and a smaller update budget, so that each robot's one-via
# reproduction takes well under 2 minutes on a 2-core machine (docs/reproduction.md).
# 400 of the default 500 updates: at 300, LWR-PI² missed the UR5 landmark in 6 of 9 runs.
QUICK_VIA_TIMES = (1.25, 1.60, 1.95)
QUICK_SEEDS = {"one-via": 3, "two-via": 5}  # two-via has one row: more seeds for its pass rate
QUICK_UPDATES = 400

RUNS_FILE = "runs.jsonl"


class SweepError(AltsPinError):
    """A sweep that cannot run: bad grid, unreachable scheduler, missing dask."""


# ---- settings ----------------------------------------------------------------------------
@dataclass(frozen=True)
class Run:
    """The settings of one run: everything its result depends on."""

    robot: str
    task: str  # "one-via" or "two-via"
    method: str
    via: tuple[float, ...]  # via time(s), s
    seed: int
    basis: int  # Γ, kernels per joint
    options: tuple[tuple[str, object], ...] = ()  # every other Config option, sorted by name

    def settings(self) -> dict:
        return {
            "robot": self.robot,
            "task": self.task,
            "method": self.method,
            "via": list(self.via),
            "seed": self.seed,
            "basis": self.basis,
            "options": dict(self.options),
        }

    @functools.cached_property
    def key(self) -> str:
        """The identity of a run in runs.jsonl: its settings as canonical JSON."""
        return json.dumps(self.settings(), sort_keys=True, separators=(",", ":"))

    @property
    def slug(self) -> str:
        """A file name for this run's full result."""
        digest = hashlib.sha1(self.key.encode()).hexdigest()[:10]
        via = "-".join(f"{t:.2f}" for t in self.via)
        return f"{self.robot}_{self.task}_{self.method}_v{via}_g{self.basis}_s{self.seed}_{digest}"


@dataclass(frozen=True)
class Grid:
    """A sweep: every combination of via case × Γ × seed × method for one robot and task."""

    robot: str
    task: str
    cases: tuple[tuple[float, ...], ...]  # via times of each row
    seeds: tuple[int, ...]
    methods: tuple[str, ...]
    basis_counts: tuple[int, ...]
    options: tuple[tuple[str, object], ...] = ()
    quick: bool = False

    def runs(self) -> list[Run]:
        """All runs, methods innermost so that a partial sweep covers every method."""
        return [
            Run(self.robot, self.task, m, case, seed, g, self.options)
            for case in self.cases
            for g in self.basis_counts
            for seed in self.seeds
            for m in self.methods
        ]

    def rows(self) -> list[tuple[tuple[float, ...], int]]:
        """The table's rows: (via times, Γ)."""
        return [(case, g) for case in self.cases for g in self.basis_counts]

    @property
    def config(self) -> Config:
        return Config.from_options(**dict(self.options))

    def representatives(self) -> list[Run]:
        """The runs whose full results the trajectory and basis figures draw: one per method.

        The via case nearest 1.5 s, the smallest Γ (where a fixed basis is coarsest) and the
        first seed.
        """
        case = min(self.cases, key=lambda c: (abs(c[0] - 1.5), c))
        g = min(self.basis_counts)
        return [
            Run(self.robot, self.task, m, case, self.seeds[0], g, self.options)
            for m in self.methods
        ]


def parse_times(text: str) -> tuple[float, ...]:
    """Via times from 'START:STOP:STEP' (STOP included) or a comma-separated list, in s."""
    text = text.strip()
    try:
        if ":" in text:
            parts = [float(x) for x in text.split(":")]
            if len(parts) != 3 or parts[2] <= 0 or parts[1] < parts[0]:
                raise ValueError
            n = math.floor((parts[1] - parts[0]) / parts[2] + 1e-9)
            times = [parts[0] + k * parts[2] for k in range(n + 1)]
        else:
            times = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise SweepError(
            f"via times: expected START:STOP:STEP (e.g. 1.25:1.95:0.05) or a list like "
            f"1.25,1.5, got {text!r}"
        ) from None
    if not times or not all(math.isfinite(t) for t in times):
        raise SweepError(f"via times: no finite time in {text!r}")
    # round to the microsecond: 1.25 + 3 × 0.05 must be the same key as 1.40
    return tuple(sorted({round(t, 6) for t in times}))


def make_grid(
    robot: str,
    task: str = "one-via",
    via_times: Sequence[float] | None = None,
    seeds: int | None = None,
    methods: Sequence[str] | None = None,
    basis_counts: Sequence[int] | None = None,
    options: dict | None = None,
    quick: bool = False,
) -> Grid:
    """The grid of a reproduction; None means the paper's setting (or the quick one)."""
    robot = robot.lower()
    if robot not in PAPER_ROBOTS:
        raise SweepError(
            f"reproduce knows the paper's robots {', '.join(PAPER_ROBOTS)}, not {robot!r}"
        )
    if task not in TASKS:
        raise SweepError(f"task must be one of {', '.join(TASKS)}, got {task!r}")
    if task == "two-via" and robot == "ur5":
        raise SweepError("the paper has no two-via task for ur5: use --task one-via")
    methods = tuple(methods) if methods else tuple(METHODS)
    unknown = [m for m in methods if m not in METHODS]
    if unknown or len(set(methods)) != len(methods):
        raise SweepError(
            f"methods: unknown or repeated {', '.join(unknown) or 'method'}; known: "
            f"{', '.join(METHODS)}"
        )
    options = dict(options or {})
    if "basis" in options:
        raise SweepError("give the number of kernels with basis_counts (--basis-counts)")
    if quick and "updates" not in options:
        options["updates"] = QUICK_UPDATES
    config = Config.from_options(**options)  # validates every option here, not in a worker
    if seeds is None:
        seeds = QUICK_SEEDS[task] if quick else 30
    if seeds < 1:
        raise SweepError(f"seeds must be >= 1, got {seeds}")
    if basis_counts is None:
        counts: tuple[int, ...] = (config.basis,)
    else:
        counts = tuple(sorted({int(g) for g in basis_counts}))
        if not counts or min(counts) < 1:
            raise SweepError(f"basis counts must be whole numbers >= 1, got {basis_counts}")
    if task == "two-via":
        times = tuple(via_times) if via_times is not None else TWO_VIA_TIMES
        if len(times) != 2:
            raise SweepError(f"a two-via task takes two via times, got {len(times)}")
        cases: tuple[tuple[float, ...], ...] = (tuple(sorted(times)),)
    else:
        if via_times is None:
            via_times = QUICK_VIA_TIMES if quick else PAPER_VIA_TIMES
        cases = tuple((float(t),) for t in via_times)
    for case in cases:  # a bad time fails here with the task's own message
        _task(robot, task, case)
    # every option in the key, defaults included: after a change of a default, runs.jsonl's old
    # lines no longer match and are recomputed instead of silently reused
    opts = tuple(sorted((k, _canonical(k, v)) for k, v in config.to_dict().items() if k != "basis"))
    return Grid(robot, task, cases, tuple(range(seeds)), methods, counts, opts, quick)


_FLOAT_OPTIONS = {f.name for f in dataclasses.fields(Config) if "float" in str(f.type)}


def _canonical(name: str, value: object) -> object:
    """5 and 5.0 are one setting: float options as floats, so that both give one key."""
    if name in _FLOAT_OPTIONS and value is not None and not isinstance(value, bool):
        return float(value)
    return value


# ---- one run -----------------------------------------------------------------------------
@functools.cache
def _robot(name: str):
    """The robot, loaded once per process (each joblib / dask worker has its own cache)."""
    return load_robot(name)


@functools.lru_cache(maxsize=64)
def _task(robot: str, task: str, via: tuple[float, ...]) -> Task:
    return paper_task(_robot(robot), via=via, two_via=task == "two-via")


def trajectory_cost(terms: dict) -> float:
    """Acceleration + via + terminal terms of eq. (31): total − forcing − basis."""
    return float(sum(terms[k] for k in ref_mod.TRAJECTORY_TERMS))


def run_one(run: Run, keep: bool = False) -> tuple[dict, dict | None]:
    """Plan one run: its runs.jsonl record and, with `keep`, the full result as a dict."""
    task = _task(run.robot, run.task, run.via)
    res = plan(task, run.method, seed=run.seed, basis=run.basis, **dict(run.options))
    events = {"kept": 0, "reverted": 0}
    marks = []
    for h in res.history:
        if h["basis_event"]:
            events[h["basis_event"]] += 1
            marks.append([h["update"], h["basis_event"]])
    record = {
        "key": run.key,
        "settings": run.settings(),
        "cost": res.cost,
        "trajectory_cost": trajectory_cost(res.cost["terms"]),
        "errors": res.errors,
        "via_error_rad": max(v["joint_rad"] for v in res.errors["vias"]),
        "updates": len(res.history),
        "rollouts": res.rollouts,
        "basis_events": events,
        # learning curve for the figures only (4 significant digits keep runs.jsonl small)
        "curve": {
            "rollouts": [h["rollouts"] for h in res.history],
            "cost": [float(f"{h['cost']:.4g}") for h in res.history],
            "events": marks,
        },
        "wall_s": res.timing["plan_s"],
        "version": __version__,
    }
    return record, (res.to_dict() if keep else None)


# ---- runs.jsonl ----------------------------------------------------------------------------
def load_runs(path: str | os.PathLike) -> dict[str, dict]:
    """Records of runs.jsonl by key; the first of duplicate keys wins, a torn line is skipped."""
    out: dict[str, dict] = {}
    path = Path(path)
    if not path.exists():
        return out
    with open(path, encoding="utf-8") as fh:
        for line in fh:
            if not line.endswith("\n"):
                break  # a line cut by a kill: not a finished run
            try:
                rec = json.loads(line)
            except json.JSONDecodeError:
                continue
            if isinstance(rec, dict) and "key" in rec:
                out.setdefault(rec["key"], rec)
    return out


def _repair(path: Path) -> None:
    """Cut a torn last line (a kill during a write) so that the next line starts cleanly."""
    if not path.exists() or path.stat().st_size == 0:
        return
    with open(path, "rb+") as fh:
        data = fh.read()
        if data.endswith(b"\n"):
            return
        fh.truncate(data.rfind(b"\n") + 1)


def _append(fh, record: dict) -> None:
    # One write per line, then flush and fsync: a finished run survives a kill or power cut.
    fh.write(json.dumps(record, separators=(",", ":")) + "\n")
    fh.flush()
    os.fsync(fh.fileno())


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


# ---- running -------------------------------------------------------------------------------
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
            "pip install dask distributed"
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
        yield from par(delayed(run_one)(run, run.key in keep) for run in todo)


def _progress(total: int, initial: int, desc: str, quiet: bool):
    from tqdm import tqdm

    off = quiet or not (hasattr(sys.stderr, "isatty") and sys.stderr.isatty())
    return tqdm(
        total=total, initial=initial, desc=desc, unit="run", disable=off, file=sys.stderr,
        dynamic_ncols=True, smoothing=0.1,
    )  # fmt: skip


def sweep(
    grid: Grid,
    out: str | os.PathLike,
    jobs: int = -1,
    quiet: bool = False,
    scheduler: str | None = None,
    log=print,
) -> SweepStats:
    """Compute the grid's runs missing from `out`/runs.jsonl, appending each as it finishes."""
    if jobs == 0 or jobs < -1:
        raise SweepError(f"jobs must be >= 1 or -1 (all cores), got {jobs}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / RUNS_FILE
    _repair(path)
    records = load_runs(path)
    runs = grid.runs()
    todo = [r for r in runs if r.key not in records]
    keep = {r.key for r in grid.representatives()}
    results_dir = out / "results"
    cores = os.cpu_count() or 1
    workers = "dask cluster" if scheduler else f"{cores if jobs == -1 else jobs} job(s)"
    log(
        f"{grid.robot} {grid.task}: {len(runs)} runs, {len(runs) - len(todo)} already in "
        f"{path}, {len(todo)} to do on {workers}"
    )
    t0 = time.perf_counter()
    n = 0
    if todo:
        bar = _progress(len(runs), len(runs) - len(todo), f"{grid.robot} {grid.task}", quiet)
        try:
            with open(path, "a", encoding="utf-8") as fh:
                for record, result in _execute(todo, keep, jobs, scheduler):
                    if result is not None:  # before the line: a listed run has its result file
                        results_dir.mkdir(exist_ok=True)
                        run = _run_of(record)
                        Result.from_dict(result).to_json(results_dir / f"{run.slug}.json")
                    _append(fh, record)
                    records.setdefault(record["key"], record)
                    n += 1
                    bar.update(1)
        finally:
            bar.close()
    elapsed = time.perf_counter() - t0
    return SweepStats(len(runs), len(runs) - len(todo), n, elapsed, records)


def _run_of(record: dict) -> Run:
    s = record["settings"]
    opts = tuple(sorted(s["options"].items()))
    return Run(s["robot"], s["task"], s["method"], tuple(s["via"]), s["seed"], s["basis"], opts)


# ---- tables ----------------------------------------------------------------------------------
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


@dataclass
class Summary:
    """The numbers of table.md / table.csv, computed from the records alone."""

    grid: Grid
    rows: list[tuple[tuple[float, ...], int]]
    cells: dict[tuple[int, str], Cell]  # (row index, method) -> cell
    mean: dict[str, Cell]  # the Mean row: every run of the method pooled
    reference: list[float]  # exact minimum-acceleration trajectory cost per row
    soft_bound: list[float]  # unconstrained minimum of the trajectory terms per row
    dmp_bound: list[float]  # minimum of eq. (31) without the basis term, any DMP, per row
    missing: int


def _cell(recs: list[dict]) -> Cell:
    recs = sorted(recs, key=lambda r: r["settings"]["seed"])  # a fixed order: fixed sums
    cost = np.array([r["cost"]["total"] for r in recs])
    traj = np.array([r["trajectory_cost"] for r in recs])
    err = np.array([r["via_error_rad"] for r in recs])
    terms = {
        k: float(np.mean([r["cost"]["terms"][k] for r in recs])) for k in recs[0]["cost"]["terms"]
    }
    return Cell(
        len(recs),
        float(cost.mean()),
        float(cost.std(ddof=1)) if len(recs) > 1 else 0.0,
        float(traj.mean()),
        float(traj.std(ddof=1)) if len(recs) > 1 else 0.0,
        float(np.median(err)),
        int((err <= PASS_TOL).sum()),
        terms,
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
            task = _task(grid.robot, grid.task, case)
            refs.append(ref_mod.for_task(task).cost)
            soft.append(ref_mod.soft_for_task(task).cost)
            dmp = make_dmp("ilwr", task, config)  # the transformation system every method uses
            forcing = (dmp.tau_x, dmp.alpha_x)
            bound.append(ref_mod.soft_for_task(task, forcing=forcing).cost)
    return Summary(grid, rows, cells, mean, refs, soft, bound, missing)


def _row_label(grid: Grid, row: tuple[tuple[float, ...], int]) -> str:
    case, g = row
    times = " & ".join(f"{t:.2f}" for t in case)
    return f"{times}, Γ = {g}" if len(grid.basis_counts) > 1 else times


def _pm(mean: float, std: float) -> str:
    return f"{mean:.2e} ± {std:.1e}"


def _md_table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    return lines + ["| " + " | ".join(r) + " |" for r in rows]


def table_markdown(s: Summary) -> str:
    """table.md: Tables I–III's layout, the trajectory-only table, pass rates and cost shares."""
    g = s.grid
    cfg = g.config
    methods = [m for m in g.methods]
    head = "via times [s]" if g.task == "two-via" else "via time [s]"
    n_seeds = len(g.seeds)
    gammas = ", ".join(str(x) for x in g.basis_counts)
    lines = [
        f"# {g.robot}, {g.task}: final cost of eq. (31) when the algorithm stops",
        "",
        f"Mean ± standard deviation over {n_seeds} seeds (0…{n_seeds - 1}) of each run's final "
        f"(noiseless) policy; {cfg.updates} updates × {cfg.rollouts} rollouts; Γ = {gammas} "
        f"kernels per joint. {'QUICK grid (reduced). ' if g.quick else ''}"
        f"Computed from runs.jsonl ({len(g.runs()) - s.missing} of {len(g.runs())} runs).",
        "",
    ]
    two = g.task == "two-via"
    header = [head] + [LABELS[m] for m in methods]
    if two:
        header += [f"passed, {LABELS[m]}" for m in methods]
    body = []
    for i, row in enumerate(s.rows):
        line = [_row_label(g, row)]
        line += [_fmt_cell(s.cells.get((i, m)), "cost") for m in methods]
        if two:
            line += [_fmt_pass(s.cells.get((i, m))) for m in methods]
        body.append(line)
    mean_line = ["**Mean**"] + [_fmt_cell(s.mean.get(m), "cost") for m in methods]
    if two:
        mean_line += [_fmt_pass(s.mean.get(m)) for m in methods]
    body.append(mean_line)
    lines += _md_table(header, body)
    if "alts" in s.mean:
        base = s.mean["alts"].cost_mean
        ratios = ", ".join(
            f"{LABELS[m]} {s.mean[m].cost_mean / base:.3f}" for m in methods if m in s.mean
        )
        lines += ["", f"Mean row relative to ALTS: {ratios}."]

    lines += [
        "",
        "## Trajectory-only cost: acceleration + via + terminal terms of eq. (31)",
        "",
        "The same runs without the forcing and basis terms, beside the exact minimum-acceleration "
        "trajectory that meets every via and the goal exactly at rest on the same grid "
        "(`alts_pin.reference`), and the unconstrained minimum of these three terms (a lower bound "
        "for any trajectory from rest).",
        "",
    ]
    header = [head, "reference (exact)", "lower bound"] + [LABELS[m] for m in methods]
    body = []
    for i, row in enumerate(s.rows):
        line = [_row_label(g, row), f"{s.reference[i]:.3e}", f"{s.soft_bound[i]:.3e}"]
        line += [_fmt_cell(s.cells.get((i, m)), "traj") for m in methods]
        body.append(line)
    body.append(
        ["**Mean**", f"{np.mean(s.reference):.3e}", f"{np.mean(s.soft_bound):.3e}"]
        + [_fmt_cell(s.mean.get(m), "traj") for m in methods]
    )
    lines += _md_table(header, body)

    lines += [
        "",
        "## Distance to the optimum of eq. (31)",
        "",
        "Each method's mean of eq. (31) without its (tiny) basis term, as a multiple of the "
        "minimum of the same four terms over every trajectory of the transformation system "
        "(the forcing is then the one that makes the DMP follow the trajectory; "
        "`alts_pin.reference.soft_optimum` with `forcing`): a lower bound no DMP can beat.",
        "",
    ]
    header = [head, "bound"] + [LABELS[m] for m in methods]
    body = []
    for i, row in enumerate(s.rows):
        line = [_row_label(g, row), f"{s.dmp_bound[i]:.3e}"]
        line += [_fmt_ratio(s.cells.get((i, m)), s.dmp_bound[i]) for m in methods]
        body.append(line)
    mean_bound = float(np.mean(s.dmp_bound))
    body.append(
        ["**Mean**", f"{mean_bound:.3e}"] + [_fmt_ratio(s.mean.get(m), mean_bound) for m in methods]
    )
    lines += _md_table(header, body)

    lines += [
        "",
        f"## Via points: seeds passing every via (max joint error ≤ {PASS_TOL:g} rad), "
        "and the median max joint error",
        "",
    ]
    header = [head] + [LABELS[m] for m in methods]
    body = []
    for i, row in enumerate(s.rows):
        body.append([_row_label(g, row)] + [_fmt_pass(s.cells.get((i, m)), True) for m in methods])
    body.append(["**All**"] + [_fmt_pass(s.mean.get(m), True) for m in methods])
    lines += _md_table(header, body)

    lines += [
        "",
        "## Where the final cost comes from: mean of each term of eq. (31) over all runs",
        "",
    ]
    terms = list(next(iter(s.mean.values())).terms) if s.mean else []
    header = ["method", *terms, "forcing share"]
    body = []
    for m in methods:
        c = s.mean.get(m)
        if c is None:
            continue
        total = sum(c.terms.values())
        body.append(
            [LABELS[m], *(f"{c.terms[k]:.3e}" for k in terms), f"{c.terms['forcing'] / total:.0%}"]
        )
    lines += _md_table(header, body)
    return "\n".join(lines) + "\n"


def _fmt_cell(c: Cell | None, what: str) -> str:
    if c is None:
        return "—"
    text = _pm(c.cost_mean, c.cost_std) if what == "cost" else _pm(c.traj_mean, c.traj_std)
    return text


def _fmt_ratio(c: Cell | None, bound: float) -> str:
    return "—" if c is None else f"{(c.cost_mean - c.terms['basis']) / bound:.2f}×"


def _fmt_pass(c: Cell | None, median: bool = False) -> str:
    if c is None:
        return "—"
    text = f"{c.passed}/{c.n}"
    return f"{text} ({c.via_err_median:.1e})" if median else text


def table_csv(s: Summary) -> str:
    """table.csv: one line per row and the Mean row; floats written exactly (repr)."""
    g = s.grid
    cols = ["row", "via", "basis", "reference", "lower_bound", "dmp_bound"]
    for m in g.methods:
        cols += [
            f"{m}_n",
            f"{m}_cost_mean",
            f"{m}_cost_std",
            f"{m}_traj_mean",
            f"{m}_traj_std",
            f"{m}_via_err_median",
            f"{m}_pass_rate",
        ]
    lines = [",".join(cols)]

    def fields(c: Cell | None) -> list[str]:
        if c is None:
            return ["0"] + [""] * 6
        vals = (c.cost_mean, c.cost_std, c.traj_mean, c.traj_std, c.via_err_median, c.passed / c.n)
        return [str(c.n)] + [repr(v) for v in vals]

    for i, (case, gam) in enumerate(s.rows):
        line = [
            str(i),
            " ".join(f"{t:g}" for t in case),
            str(gam),
            repr(s.reference[i]),
            repr(s.soft_bound[i]),
            repr(s.dmp_bound[i]),
        ]
        for m in g.methods:
            line += fields(s.cells.get((i, m)))
        lines.append(",".join(line))
    line = ["mean", "", ""]
    line += [repr(float(np.mean(x))) for x in (s.reference, s.soft_bound, s.dmp_bound)]
    for m in g.methods:
        line += fields(s.mean.get(m))
    lines.append(",".join(line))
    return "\n".join(lines) + "\n"


def write_tables(
    grid: Grid, out: str | os.PathLike, records: dict[str, dict] | None = None
) -> Summary:
    """table.md and table.csv from `out`/runs.jsonl (or the records given)."""
    out = Path(out)
    if records is None:
        records = load_runs(out / RUNS_FILE)
    s = summarize(grid, records)
    _write_atomic(out / "table.md", table_markdown(s))
    _write_atomic(out / "table.csv", table_csv(s))
    return s


# ---- figures ---------------------------------------------------------------------------------
def _representative_results(grid: Grid, out: Path) -> dict[str, Result]:
    """Full results of the representative runs: read from results/, recomputed if missing."""
    results = {}
    for run in grid.representatives():
        path = out / "results" / f"{run.slug}.json"
        if path.exists():
            results[run.method] = Result.from_json(path)
        else:  # e.g. a sweep on a dask cluster, or a deleted folder: runs are reproducible
            _, d = run_one(run, keep=True)
            res = Result.from_dict(d)
            res.to_json(path)
            results[run.method] = res
    return results


def write_figures(grid: Grid, out: str | os.PathLike, summary: Summary | None = None) -> list[Path]:
    """The figures of the paper's Sec. V for this grid, from runs.jsonl and results/*.json."""
    from . import plots  # matplotlib only here, never in a worker

    out = Path(out)
    records = load_runs(out / RUNS_FILE)
    s = summary or summarize(grid, records)
    written = []
    methods = list(grid.methods)
    if len(grid.cases) > 1 and s.cells:
        series = {
            m: [
                (case[0], s.cells[(i, m)].cost_mean, s.cells[(i, m)].cost_std)
                for i, (case, _) in enumerate(s.rows)
                if (i, m) in s.cells
            ]
            for m in methods
        }
        title = f"{grid.robot}: final cost against via time ({len(grid.seeds)} seeds)"
        written.append(plots.cost_vs_via(series, out / "cost_vs_via.png", title=title))
    if len(grid.basis_counts) > 1 and s.cells:
        per = {}
        for m in methods:
            pts = []
            for gam in grid.basis_counts:
                recs = [
                    records[r.key] for r in grid.runs()
                    if r.method == m and r.basis == gam and r.key in records
                ]  # fmt: skip
                if recs:
                    pts.append(
                        (
                            gam,
                            [r["cost"]["total"] for r in recs],
                            [r["via_error_rad"] for r in recs],
                        )
                    )
            per[m] = pts
        title = f"{grid.robot} {grid.task}: cost and via error against Γ ({len(grid.seeds)} seeds)"
        written.append(plots.cost_vs_basis(per, out / "gamma_sweep.png", tol=PASS_TOL, title=title))
    rep = grid.representatives()
    curves = {}
    for m in methods:
        via, gam = rep[0].via, rep[0].basis
        recs = [
            records[r.key] for r in grid.runs()
            if r.method == m and r.via == via and r.basis == gam and r.key in records
        ]  # fmt: skip
        curves[m] = [r["curve"] for r in recs]
    label = " & ".join(f"{t:.2f}" for t in rep[0].via)
    written.append(
        plots.learning_curves(
            curves, out / "learning_curves.png",
            title=f"{grid.robot}: cost during learning, via at {label} s, Γ = {rep[0].basis}",
        )
    )  # fmt: skip
    results = _representative_results(grid, out)
    task = _task(grid.robot, grid.task, rep[0].via)
    written.append(plots.joint_trajectories(results, task, out / "trajectories.png"))
    if "alts" in results:  # the other methods keep their basis: nothing to compare
        written.append(plots.bases(results["alts"], task, out / "bases.png"))
    pair = {m: results[m] for m in ("lwr-pi2", "alts") if m in results} or results
    if grid.robot in ("planar10", "scara"):
        written.append(plots.arm_snapshots(pair, task, out / "arm.png"))
    if grid.robot == "ur5":
        written.append(plots.track_3d(pair, task, out / "track3d.png"))
    return written


# ---- all of it ---------------------------------------------------------------------------------
def reproduce(
    grid: Grid,
    out: str | os.PathLike,
    jobs: int = -1,
    quiet: bool = False,
    scheduler: str | None = None,
    figures: bool = True,
    log=print,
) -> tuple[SweepStats, Summary, list[Path]]:
    """Sweep (resuming), then tables and figures from runs.jsonl, then timing.json."""
    out = Path(out)
    t0 = time.perf_counter()
    stats = sweep(grid, out, jobs, quiet, scheduler, log)
    records = load_runs(out / RUNS_FILE)  # the tables come from the file, nothing else
    summary = write_tables(grid, out, records)
    figs = write_figures(grid, out, summary) if figures else []
    in_grid = [records[r.key] for r in grid.runs() if r.key in records]
    timing = {
        "runs": len(in_grid),
        "computed_now": stats.computed,
        "sweep_s": round(stats.elapsed_s, 3),
        "total_s": round(time.perf_counter() - t0, 3),
        "sum_of_run_s": round(sum(r["wall_s"] for r in in_grid), 3),
        "jobs": jobs,
        "cpus": os.cpu_count(),
    }
    _write_atomic(out / "timing.json", json.dumps(timing, indent=1) + "\n")
    return stats, summary, figs


def headline(summary: Summary) -> Iterable[str]:
    """Lines for the terminal: the Mean row per method, with pass rates."""
    for m in summary.grid.methods:
        c = summary.mean.get(m)
        if c is None:
            continue
        yield (
            f"  {m:<17} mean cost {c.cost_mean:.3e} ± {c.cost_std:.1e}   trajectory-only "
            f"{c.traj_mean:.3e}   vias passed {c.passed}/{c.n}"
        )
    ref = float(np.mean(summary.reference))
    yield f"  {'reference':<17} trajectory-only {ref:.3e} (exact minimum acceleration)"
    bound = float(np.mean(summary.dmp_bound))
    yield f"  {'bound':<17} mean cost {bound:.3e} (eq. 31 without basis term, any DMP)"
