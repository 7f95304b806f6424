"""The settings of the paper's sweeps: one `Run`, a `Grid` of runs, and `make_grid`.

A run is a pure function of its settings (robot, task, method, via times, seed, Γ, options), so
its key in runs.jsonl is those settings as canonical JSON, every option included.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass

from ..core.config import LEGACY, PROFILES, Config, profile_options
from ..errors import AltsPinError
from ..planner import LEARNING, METHODS
from .presets import PAPER_ROBOTS, preset_task

__all__ = [
    "PAPER_VIA_TIMES",
    "PASS_TOL",
    "TASKS",
    "TWO_VIA_TIMES",
    "Grid",
    "Run",
    "SweepError",
    "make_grid",
    "parse_times",
]

#: A via point counts as passed when every planned joint is within this of it (rad), issue 4.
PASS_TOL = 5e-3

TASKS = ("one-via", "two-via")
PAPER_VIA_TIMES = tuple(round(1.25 + 0.05 * k, 2) for k in range(15))  # 1.25 … 1.95 s
TWO_VIA_TIMES = (1.15, 1.60)

# --quick: few via times and seeds and a smaller update budget, so that each robot's one-via
# reproduction takes well under 2 minutes on a 2-core machine (docs/reproduction.md).
# 400 of the default 500 updates: at 300, LWR-PI² missed the UR5 landmark in 6 of 9 runs.
QUICK_VIA_TIMES = (1.25, 1.60, 1.95)
QUICK_SEEDS = {"one-via": 3, "two-via": 5}  # two-via has one row: more seeds for its pass rate
QUICK_UPDATES = 400


#: The profiles that run the learning methods only: the paper's exact methods are eq31's (the
#: same cost and formulation; an exact method explores nothing), run once there.
LEARNING_ONLY = ("paper",)


class SweepError(AltsPinError):
    """A sweep that cannot run: bad grid, unreachable scheduler, missing dask."""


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

    @property
    def config_options(self) -> dict:
        """The options to plan with: the key's, and the `LEGACY` value of each it leaves out."""
        return LEGACY | dict(self.options)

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

    @classmethod
    def from_settings(cls, s: dict) -> Run:
        """The run of a runs.jsonl record's `settings`."""
        opts = tuple(sorted(s["options"].items()))
        return cls(s["robot"], s["task"], s["method"], tuple(s["via"]), s["seed"], s["basis"], opts)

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
    profile: str = "default"  # the named set of options (`core.config.PROFILES`) it runs

    def runs(self) -> list[Run]:
        """All runs, methods innermost so that a partial sweep covers every method; a method
        whose basis cannot meet the constraints (`feasible`) has no run in that row."""
        return [
            Run(self.robot, self.task, m, case, seed, g, self.options)
            for case in self.cases
            for g in self.basis_counts
            for seed in self.seeds
            for m in self.methods
            if self.feasible(m, case, g)
        ]

    def feasible(self, method: str, case: tuple[float, ...], basis: int) -> bool:
        """Whether `method`'s policy on Γ = `basis` kernels has freedom left once its exact
        vias and end at rest are met (weights per joint: 2Γ for iLWR, Γ for LWR); with too
        few, the planner refuses the task, so the sweep leaves that cell empty."""
        config = self.config
        held = (len(case) if config.vias == "exact" else 0) + (2 if config.rest else 0)
        weights = basis * (2 if METHODS[method].kind == "ilwr" else 1)
        return weights > held

    def rows(self) -> list[tuple[tuple[float, ...], int]]:
        """The table's rows: (via times, Γ)."""
        return [(case, g) for case in self.cases for g in self.basis_counts]

    @property
    def config(self) -> Config:
        return Config.from_options(**(LEGACY | dict(self.options)))

    def representatives(self) -> list[Run]:
        """The runs whose full results the trajectory and basis figures draw: one per method.

        The via case nearest 1.5 s, the smallest Γ (where a fixed basis is coarsest) at which the
        method can plan it (`feasible`), and the first seed.
        """
        case = min(self.cases, key=lambda c: (abs(c[0] - 1.5), c))
        out = []
        for m in self.methods:  # the smallest Γ at which the method can plan the case
            g = min((g for g in self.basis_counts if self.feasible(m, case, g)), default=None)
            if g is not None:
                out.append(Run(self.robot, self.task, m, case, self.seeds[0], g, self.options))
        return out


#: Ceilings of a sweep, checked before any run: via times per grid, seeds per setting.
MAX_VIA_TIMES = 1000
MAX_SEEDS = 10_000


def parse_times(text: str) -> tuple[float, ...]:
    """Via times from 'START:STOP:STEP' (STOP included) or a comma-separated list, in s."""
    text = text.strip()
    try:
        if ":" in text:
            parts = [float(x) for x in text.split(":")]
            if len(parts) != 3 or parts[2] <= 0 or parts[1] < parts[0]:
                raise ValueError
            n = (parts[1] - parts[0]) / parts[2] + 1e-9
            if not math.isfinite(n) or n >= MAX_VIA_TIMES:  # before the list is made
                raise SweepError(
                    f"via times {text!r} are {n:.3g} times; at most {MAX_VIA_TIMES} per sweep"
                )
            times = [parts[0] + k * parts[2] for k in range(math.floor(n) + 1)]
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
    profile: str = "default",
) -> Grid:
    """The grid of a reproduction; None means the paper's setting (or the quick one).

    `profile` names the options the runs start from (`options` override them); a profile of
    `LEARNING_ONLY` runs the learning methods only unless `methods` names others.
    """
    robot = robot.lower()
    if robot not in PAPER_ROBOTS:
        raise SweepError(
            f"reproduce knows the paper's robots {', '.join(PAPER_ROBOTS)}, not {robot!r}"
        )
    if task not in TASKS:
        raise SweepError(f"task must be one of {', '.join(TASKS)}, got {task!r}")
    if task == "two-via" and robot == "ur5":
        raise SweepError("the paper has no two-via task for ur5: use --task one-via")
    if profile not in PROFILES:
        raise SweepError(f"unknown profile {profile!r}; known: {', '.join(PROFILES)}")
    if options and "profile" in options:
        raise SweepError("give the profile as make_grid(..., profile=NAME), not as an option")
    if methods is None and profile in LEARNING_ONLY:
        methods = LEARNING
    methods = _methods(methods)
    options = profile_options(profile) | dict(options or {})
    if "basis" in options:
        raise SweepError("give the number of kernels with basis_counts (--basis-counts)")
    if quick and "updates" not in options:
        options["updates"] = QUICK_UPDATES
    # the paper's experiment measures each method against the optimum of its formulation: the
    # limits are checked, not held (the paper's tasks are within them at their via times,
    # tests/test_limits.py; a small basis on two vias admits no plan within them at any time)
    options.setdefault("limits", "check")
    config = Config.from_options(**options)  # validates every option here, not in a worker
    if seeds is None:
        seeds = QUICK_SEEDS[task] if quick else 30
    if isinstance(seeds, bool) or not isinstance(seeds, int) or not 1 <= seeds <= MAX_SEEDS:
        raise SweepError(f"seeds must be a whole number in [1, {MAX_SEEDS}], got {seeds!r}")
    if basis_counts is None:
        counts: tuple[int, ...] = (config.basis,)
    else:
        counts = tuple(sorted({int(g) for g in basis_counts}))
        if not counts or min(counts) < 1:
            raise SweepError(f"basis counts must be whole numbers >= 1, got {basis_counts}")
    cases = _cases(task, via_times, quick)
    for case in cases:  # a bad time fails here with the task's own message
        preset_task(robot, task, case)
    # every option in the key, defaults included: after a change of a default, runs.jsonl's old
    # lines no longer match and are recomputed instead of silently reused; an option added since
    # the paper's protocol is left out at its `LEGACY` value, so that protocol's records keep
    # their keys (its plans are bitwise the same: tests/test_unchanged.py)
    opts = tuple(
        sorted(
            (k, Config.canonical(k, v))
            for k, v in config.to_dict().items()
            if k != "basis" and not (k in LEGACY and v == LEGACY[k])
        )
    )
    return Grid(robot, task, cases, tuple(range(seeds)), methods, counts, opts, quick, profile)


def _methods(methods: Sequence[str] | None) -> tuple[str, ...]:
    """The methods asked for (default: all of METHODS), each known and named once."""
    methods = tuple(methods) if methods else tuple(METHODS)
    unknown = [m for m in methods if m not in METHODS]
    if unknown or len(set(methods)) != len(methods):
        raise SweepError(
            f"methods: unknown or repeated {', '.join(unknown) or 'method'}; known: "
            f"{', '.join(METHODS)}"
        )
    return methods


def _cases(
    task: str, via_times: Sequence[float] | None, quick: bool
) -> tuple[tuple[float, ...], ...]:
    """The via times of each row: one time per row (one-via), or the one pair (two-via)."""
    if task == "two-via":
        times = tuple(via_times) if via_times is not None else TWO_VIA_TIMES
        if len(times) != 2:
            raise SweepError(f"a two-via task takes two via times, got {len(times)}")
        return (tuple(sorted(times)),)
    if via_times is None:
        via_times = QUICK_VIA_TIMES if quick else PAPER_VIA_TIMES
    return tuple((float(t),) for t in via_times)
