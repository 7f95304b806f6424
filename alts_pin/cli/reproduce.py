"""`alts-pin reproduce`: the paper's sweeps, tables and figures (parallel, resumable)."""

from __future__ import annotations

import argparse
import os
import signal
from pathlib import Path

from ..core.config import PROFILES, Config
from ..errors import OutputError
from ..paper.grid import TASKS
from ..paper.presets import PAPER_ROBOTS
from ..planner import METHODS
from .common import UsageError, planner_options, require


def add_parser(sub: argparse._SubParsersAction) -> None:
    rp = sub.add_parser(
        "reproduce",
        help="the paper's experiments: sweeps, tables and figures (parallel, resumable)",
        description=(
            "Run the paper's Sec. V sweeps for one robot: every via time × seed × method (× Γ), "
            "in parallel, each finished run appended to DIR/runs.jsonl; after an interruption "
            "the same command computes only the missing runs. Writes DIR/table.md, "
            "DIR/table.csv and the figures (PNG). See docs/reproduction.md."
        ),
    )
    rp.add_argument("--robot", required=True, choices=PAPER_ROBOTS)
    rp.add_argument("--task", choices=TASKS, default="one-via")
    rp.add_argument(
        "--via-times",
        metavar="START:STOP:STEP|LIST",
        help="via times in s (default 1.25:1.95:0.05; two-via: 1.15,1.60)",
    )
    rp.add_argument("--seeds", type=int, metavar="N", help="seeds 0..N-1 per setting (default 30)")
    rp.add_argument(
        "--methods", metavar="LIST", help=f"comma-separated (default {','.join(METHODS)})"
    )
    rp.add_argument(
        "--basis-counts", metavar="LIST", help="sweep Γ, the kernels per joint, e.g. 4,6,10,15"
    )
    rp.add_argument("--jobs", type=int, default=-1, help="parallel jobs (default -1: all cores)")
    rp.add_argument("--out", metavar="DIR", help="output folder (default out/reproduce/ROBOT-TASK)")
    rp.add_argument(
        "--quick",
        action="store_true",
        help="reduced grid: 3 via times, 3 seeds (two-via: 5), 400 updates (explicit flags win)",
    )
    rp.add_argument("--quiet", action="store_true", help="no progress bar")
    rp.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on a Dask cluster through joblib's dask backend, e.g. tcp://host:8786",
    )
    rp.add_argument("--no-figures", action="store_true", help="tables only")
    rp.add_argument(
        "--profiles",
        metavar="LIST",
        default="default,eq31,paper",
        help="the option profiles to run, first is the main one (default default,eq31,paper; "
        f"known: {', '.join(PROFILES)})",
    )
    rp.add_argument("--updates", type=int, help=f"PI² updates (default {Config.updates})")
    rp.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="any other planner option for every run, e.g. --set noise=5",
    )
    rp.set_defaults(func=run, rollouts=None, basis=None, noise=None)


def run(args: argparse.Namespace) -> int:
    require("paper", "alts-pin reproduce")
    if args.scheduler:
        require("dask", "--scheduler")
    # joblib, tqdm and matplotlib only for this command
    from ..paper.grid import SweepError, make_grid, parse_times
    from ..paper.reproduce import reproduce
    from ..paper.runs import RUNS_FILE
    from ..paper.tables import headline

    options = planner_options(args)  # make_grid refuses basis=: Γ is --basis-counts
    times = parse_times(args.via_times) if args.via_times else None
    methods = None
    if args.methods is not None:
        methods = [m.strip() for m in args.methods.split(",")]
        if not all(methods):
            raise UsageError(
                f"--methods: expected comma-separated method names, got {args.methods!r}"
            )
    jobs_cap = 4 * (os.cpu_count() or 1)
    if args.jobs == 0 or args.jobs < -1 or args.jobs > jobs_cap:
        raise UsageError(
            f"--jobs: expected -1 (every core) or 1 to {jobs_cap} (4 per core), got {args.jobs}"
        )
    counts = None
    if args.basis_counts:
        try:
            counts = [int(x) for x in args.basis_counts.split(",") if x.strip()]
        except ValueError:
            raise UsageError(
                f"--basis-counts: expected whole numbers like 4,6,10, got {args.basis_counts!r}"
            ) from None
    profiles = [p.strip() for p in args.profiles.split(",") if p.strip()]
    bad = [p for p in profiles if p not in PROFILES] or len(set(profiles)) != len(profiles)
    if not profiles or bad:
        raise UsageError(
            f"--profiles: expected distinct names among {', '.join(PROFILES)}, "
            f"got {args.profiles!r}"
        )
    if "profile" in options:
        raise UsageError("--set profile=...: give the profiles with --profiles")
    grids = [
        make_grid(args.robot, args.task, times, args.seeds, methods, counts, options, args.quick, p)
        for p in profiles
    ]
    out = _output_folder(args.out or f"out/reproduce/{args.robot}-{args.task}")
    _quiet_resource_tracker()
    previous = signal.signal(signal.SIGTERM, _as_interrupt)  # SIGTERM ends like Ctrl-C
    try:
        _, summaries, figs = reproduce(
            grids, out, args.jobs, args.quiet, args.scheduler, figures=not args.no_figures
        )
    except OSError as exc:
        if exc.filename:
            raise
        # runs.jsonl is appended by the sweep with the file's name unsaid: the folder is
        raise OutputError(exc.errno, exc.strerror or str(exc), str(out)) from None
    except KeyboardInterrupt:
        if args.jobs != 1:
            _stop_workers()
        raise SweepError(
            f"interrupted; the finished runs are in {out / RUNS_FILE}: run the same command "
            "again to resume"
        ) from None
    finally:
        signal.signal(signal.SIGTERM, previous)
    for summary in summaries:
        print(f"profile {summary.grid.profile}:")
        print("\n".join(headline(summary)))
    tables = [out / "table.md", out / "table.csv"]
    tables += [out / f"table-{s.grid.profile}.csv" for s in summaries[1:]]
    for path in (*tables, *figs):
        print(f"wrote {path}")
    return 0


def _output_folder(value: str) -> Path:
    """The output folder, absolute. Where the working folder was deleted, the process moves
    into the output folder: joblib's workers start in the parent's working folder."""
    out = Path(value)
    try:
        os.getcwd()
    except FileNotFoundError:
        if not out.is_absolute():
            raise UsageError(
                f"--out {value}: the working folder is gone, so a relative path means nothing; "
                "give an absolute one"
            ) from None
        out.mkdir(parents=True, exist_ok=True)
        os.chdir(out)
    return out


def _quiet_resource_tracker() -> None:
    """loky's resource tracker (a process of its own) cleans up after a SIGKILLed sweep and
    says so in four lines of UserWarning; what it cleans is joblib's own, so it says nothing."""
    quiet = "ignore:resource_tracker:UserWarning"
    current = os.environ.get("PYTHONWARNINGS", "")
    if quiet not in current:
        os.environ["PYTHONWARNINGS"] = f"{current},{quiet}" if current else quiet


def _as_interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def _stop_workers() -> None:
    """End joblib's worker processes now, not when their idle timeout comes (minutes)."""
    try:
        from joblib.externals.loky import get_reusable_executor
    except ImportError:  # pragma: no cover - joblib always ships loky
        return
    get_reusable_executor().shutdown(wait=False, kill_workers=True)
