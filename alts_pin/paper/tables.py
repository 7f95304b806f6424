"""The tables of a grid (table.md, table.csv) from its `Summary` (paper/summary.py), which is
computed from runs.jsonl's records alone: a resumed sweep writes the same tables, bit for bit."""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from ..files import write_text
from ..planner import METHODS
from ..result.parts import percent
from .grid import PASS_TOL, Grid
from .runs import RUNS_FILE, load_runs
from .summary import Cell, Summary, summarize

__all__ = [
    "Cell",
    "Summary",
    "headline",
    "summarize",
    "table_csv",
    "table_markdown",
    "write_tables",
]


# ---- table.md --------------------------------------------------------------------------------
def _label(method: str) -> str:
    return METHODS[method].label


def _row_label(grid: Grid, row: tuple[tuple[float, ...], int]) -> str:
    case, g = row
    times = " & ".join(f"{t:.2f}" for t in case)
    return f"{times}, Γ = {g}" if len(grid.basis_counts) > 1 else times


def _pm(mean: float, std: float) -> str:
    return f"{mean:.2e} ± {std:.1e}"


def _md_table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    return lines + ["| " + " | ".join(r) + " |" for r in rows]


def _head(g: Grid) -> str:
    return "via times [s]" if g.task == "two-via" else "via time [s]"


def table_markdown(s: Summary) -> str:
    """table.md: Tables I–III's layout, the trajectory-only table, pass rates and cost shares."""
    g = s.grid
    cfg = g.config
    n_seeds = len(g.seeds)
    gammas = ", ".join(str(x) for x in g.basis_counts)
    answer = "best noiseless policy seen" if cfg.best else "final (noiseless) policy"
    lines = [
        f"# {g.robot}, {g.task}, profile {g.profile}: final cost of {cost_name(cfg)} when the "
        "algorithm stops",
        "",
        f"Mean ± standard deviation over {n_seeds} seeds (0…{n_seeds - 1}) of each run's "
        f"{answer}; {cfg.updates} updates × {cfg.rollouts} rollouts; Γ = {gammas} "
        f"kernels per joint. {'QUICK grid (reduced). ' if g.quick else ''}"
        f"Computed from runs.jsonl ({len(g.runs()) - s.missing} of {len(g.runs())} runs).",
        "",
        f"Profile {g.profile}: learner {cfg.learner}, exploration {cfg.noise:g} (RMS forcing) "
        f"× {cfg.anneal:g} at the end, covariance adaptation {cfg.adapt:g}, basis race "
        f"{cfg.race} updates, stall patience {cfg.patience} (docs/algorithm.md §12); "
        f"{_formulation(cfg)}.",
        "",
    ]
    lines += _final_cost_section(s)
    lines += _trajectory_section(s)
    lines += _optimum_section(s)
    lines += _certificate_section(s)
    lines += _smoothness_section(s)
    lines += _via_section(s)
    lines += _terms_section(s)
    return "\n".join(lines) + "\n"


def cost_name(cfg) -> str:
    """What a grid's runs minimise, in words."""
    if cfg.vias == "soft" and not cfg.rest and cfg.weight_forcing > 0:
        return "eq. (31)"
    return "the smooth cost (acceleration; exact vias, an end at rest)"


def _formulation(cfg) -> str:
    if cfg.gating == "sigmoid" and cfg.goal_system == "step":
        return "the paper's formulation (eq. 2's gating, the goal from t = 0)"
    return (
        f"the rest-to-rest formulation (forcing held for {cfg.hold:g} s and ramped over "
        f"{cfg.ramp:g} s at each end, a minimum-jerk goal system; docs/algorithm.md §13)"
    )


def _final_cost_section(s: Summary) -> list[str]:
    """Tables I–III: final cost per row and method (two-via: and seeds passing both vias)."""
    g = s.grid
    methods = list(g.methods)
    two = g.task == "two-via"
    header = [_head(g)] + [_label(m) for m in methods]
    if two:
        header += [f"passed, {_label(m)}" for m in methods]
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
    lines = _md_table(header, body)
    # relative to the method that learns its basis: ALTS, the paper's method
    learner = next((m for m in methods if METHODS[m].learns_basis and m in s.mean), None)
    if learner is not None:
        base = s.mean[learner].cost_mean
        ratios = ", ".join(
            f"{_label(m)} {s.mean[m].cost_mean / base:.3f}" for m in methods if m in s.mean
        )
        lines += ["", f"Mean row relative to ALTS: {ratios}."]
    return lines


def _trajectory_section(s: Summary) -> list[str]:
    lines = [
        "",
        "## Trajectory-only cost: acceleration + via + terminal terms of eq. (31)",
        "",
        "The same runs without the forcing and basis terms, beside the exact minimum-acceleration "
        "trajectory that meets every via and the goal exactly at rest on the same grid "
        "(`alts_pin.paper.reference`), and the unconstrained minimum of these three terms (a lower "
        "bound for any trajectory from rest).",
        "",
    ]
    extra = ["reference (exact)", "lower bound"]
    fixed = [lambda i: f"{s.reference[i]:.3e}", lambda i: f"{s.soft_bound[i]:.3e}"]
    mean = [f"{np.mean(s.reference):.3e}", f"{np.mean(s.soft_bound):.3e}"]
    return lines + _method_table(s, extra, fixed, mean, lambda c, i: _fmt_cell(c, "traj"))


def _optimum_section(s: Summary) -> list[str]:
    lines = [
        "",
        f"## Distance to the optimum of {cost_name(s.grid.config)}",
        "",
        "Each method's mean cost without its (tiny) basis term, as a multiple of the minimum of "
        "the same terms over every trajectory of the transformation system (the forcing is then "
        "the one that makes the DMP follow the trajectory; `alts_pin.core.bound`): a lower bound "
        "no DMP can beat.",
        "",
    ]
    mean_bound = float(np.mean(s.dmp_bound))

    def ratio(c: Cell | None, i: int | None) -> str:
        return _fmt_ratio(c, mean_bound if i is None else s.dmp_bound[i])

    fixed = [lambda i: f"{s.dmp_bound[i]:.3e}"]
    return lines + _method_table(s, ["bound"], fixed, [f"{mean_bound:.3e}"], ratio)


def _certificate_section(s: Summary) -> list[str]:
    lines = [
        "",
        "## Distance to the optimum of its basis (certificate)",
        "",
        "Every run's certificate (`Result.optimality`): its final cost as a multiple of J*, the "
        "exact minimum of eq. (31) over the weights on the run's final basis "
        "(`alts_pin.core.optimum`), then how far J* lies above the minimum over any trajectory "
        "of the transformation system (`alts_pin.core.bound`), both with that basis's basis "
        "term. Cells: mean cost / J* · mean J* / bound − 1 over the seeds. The first is what the "
        "optimizer left on its basis (1.00× for the exact methods), the second what the basis "
        "leaves to any DMP.",
        "",
    ]
    gaps = lambda c, i: _fmt_gaps(c)  # noqa: E731
    return lines + _method_table(s, [], [], [], gaps)


def _smoothness_section(s: Summary) -> list[str]:
    lines = [
        "",
        "## Smoothness: Σ q̈² as a multiple of the rest-to-rest minimum through the same points",
        "",
        "Every run's smoothness certificate (`Result.optimality.smoothness`): the plan's sum of "
        "squared accelerations over the grid against that of the trajectory of least "
        "acceleration from rest through every via exactly, ending at rest at the goal on the "
        "same grid (`alts_pin.core.bound.rest_to_rest`), mean over the seeds.",
        "",
    ]
    fmt = lambda c, i: "—" if c is None or c.smoothness is None else f"{c.smoothness:.2f}×"  # noqa: E731
    return lines + _method_table(s, [], [], [], fmt)


def _via_section(s: Summary) -> list[str]:
    lines = [
        "",
        f"## Via points: seeds passing every via (max joint error ≤ {PASS_TOL:g} rad), "
        "and the median max joint error",
        "",
    ]
    passes = lambda c, i: _fmt_pass(c, True)  # noqa: E731
    return lines + _method_table(s, [], [], [], passes, mean_label="**All**")


def _method_table(s: Summary, extra, fixed, mean, fmt, mean_label: str = "**Mean**") -> list[str]:
    """A table with a row per grid row and a mean row: the row label, `extra` columns (`fixed`
    gives row i's, `mean` the mean row's), then one column per method, `fmt(cell, i)` (i None
    on the mean row)."""
    g = s.grid
    header = [_head(g), *extra] + [_label(m) for m in g.methods]
    body = [
        [_row_label(g, row), *(f(i) for f in fixed)]
        + [fmt(s.cells.get((i, m)), i) for m in g.methods]
        for i, row in enumerate(s.rows)
    ]
    body.append([mean_label, *mean] + [fmt(s.mean.get(m), None) for m in g.methods])
    return _md_table(header, body)


def _terms_section(s: Summary) -> list[str]:
    lines = [
        "",
        "## Where the final cost comes from: mean of each term over all runs",
        "",
    ]
    terms = list(next(iter(s.mean.values())).terms) if s.mean else []
    share = "forcing" in terms
    header = ["method", *terms] + (["forcing share"] if share else [])
    body = []
    for m in s.grid.methods:
        c = s.mean.get(m)
        if c is None:
            continue
        total = sum(c.terms.values())
        row = [_label(m), *(f"{c.terms[k]:.3e}" for k in terms)]
        body.append(row + ([f"{c.terms['forcing'] / total:.0%}"] if share else []))
    return lines + _md_table(header, body)


def _fmt_cell(c: Cell | None, what: str) -> str:
    if c is None:
        return "—"
    text = _pm(c.cost_mean, c.cost_std) if what == "cost" else _pm(c.traj_mean, c.traj_std)
    return text


def _fmt_ratio(c: Cell | None, bound: float) -> str:
    return "—" if c is None else f"{(c.cost_mean - c.terms.get('basis', 0.0)) / bound:.2f}×"


def _fmt_gaps(c: Cell | None) -> str:
    if c is None or c.optimizer_gap is None or c.basis_gap is None:
        return "—"
    return f"{1 + c.optimizer_gap:.2f}× · {percent(c.basis_gap)}"


def _fmt_pass(c: Cell | None, median: bool = False) -> str:
    if c is None:
        return "—"
    text = f"{c.passed}/{c.n}"
    return f"{text} ({c.via_err_median:.1e})" if median else text


# ---- table.csv, files, terminal ----------------------------------------------------------------
# each method's columns of table.csv, after its name
_CSV_FIELDS = (
    "n", "cost_mean", "cost_std", "traj_mean", "traj_std", "via_err_median", "pass_rate",
    "optimizer_gap_mean", "basis_gap_mean", "smoothness_mean",
)  # fmt: skip


def table_csv(s: Summary) -> str:
    """table.csv: one line per row and the Mean row; floats written exactly (repr)."""
    g = s.grid
    cols = ["row", "via", "basis", "reference", "lower_bound", "dmp_bound"]
    cols += [f"{m}_{k}" for m in g.methods for k in _CSV_FIELDS]
    lines = [",".join(cols)]

    def fields(c: Cell | None) -> list[str]:
        if c is None:
            return ["0"] + [""] * (len(_CSV_FIELDS) - 1)
        vals = (c.cost_mean, c.cost_std, c.traj_mean, c.traj_std, c.via_err_median, c.passed / c.n)
        gaps = ("" if v is None else repr(v) for v in (c.optimizer_gap, c.basis_gap, c.smoothness))
        return [str(c.n), *(repr(v) for v in vals), *gaps]

    for i, (case, gam) in enumerate(s.rows):
        line = [str(i), " ".join(f"{t:g}" for t in case), str(gam)]
        line += [repr(x[i]) for x in (s.reference, s.soft_bound, s.dmp_bound)]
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
    grid: Grid | Sequence[Grid], out: str | os.PathLike, records: dict[str, dict] | None = None
) -> Summary | list[Summary]:
    """table.md and table.csv from `out`/runs.jsonl (or the records given).

    Several grids (one per profile): table.md holds each one's tables, then their comparison;
    table.csv is the first one's, table-PROFILE.csv each other's. Returns their summaries.
    """
    out = Path(out)
    if records is None:
        records = load_runs(out / RUNS_FILE)
    grids = [grid] if isinstance(grid, Grid) else list(grid)
    summaries = [summarize(g, records) for g in grids]
    text = "\n".join(table_markdown(s) for s in summaries)
    if len(summaries) > 1:
        text += "\n" + "\n".join(_profiles_section(summaries)) + "\n"
    write_text(out / "table.md", text)
    for k, s in enumerate(summaries):
        name = "table.csv" if k == 0 else f"table-{s.grid.profile}.csv"
        write_text(out / name, table_csv(s))
    return summaries[0] if isinstance(grid, Grid) else summaries


def _profiles_section(summaries: list[Summary]) -> list[str]:
    """Each method under each profile: mean cost, optimizer gap, smoothness, vias passed."""
    names = [s.grid.profile for s in summaries]
    lines = [
        "",
        f"# The profiles side by side: {', '.join(names)}",
        "",
        "Per method and profile, the Mean row over every run: mean final cost (of the profile's "
        "own cost: " + "; ".join(f"{n}, {cost_name(s.grid.config)}" for n, s in zip(
            names, summaries, strict=True)) + "), mean optimizer gap (cost / J* of the run's "
        "final basis − 1), smoothness (Σ q̈² / the rest-to-rest minimum through the same points) "
        "and seeds passing every via; — where a profile does not run the method.",
        "",
    ]  # fmt: skip
    kinds = ("cost", "gap", "smoothness", "passed")
    header = ["method"] + [f"{what}, {n}" for what in kinds for n in names]
    methods = dict.fromkeys(m for s in summaries for m in s.grid.methods)
    body = []
    for m in methods:
        cells = [s.mean.get(m) for s in summaries]
        if all(c is None for c in cells):
            continue
        row = [_label(m)]
        row += ["—" if c is None else f"{c.cost_mean:.3e}" for c in cells]
        row += ["—" if c is None or c.optimizer_gap is None else f"{c.optimizer_gap:.3f}"
                for c in cells]  # fmt: skip
        row += ["—" if c is None or c.smoothness is None else f"{c.smoothness:.2f}×"
                for c in cells]  # fmt: skip
        row += ["—" if c is None else f"{c.passed}/{c.n}" for c in cells]
        body.append(row)
    return lines + _md_table(header, body)


def headline(summary: Summary) -> Iterable[str]:
    """Lines for the terminal: the Mean row per method, with pass rates."""
    for m in summary.grid.methods:
        c = summary.mean.get(m)
        if c is None:
            continue
        gaps = "" if c.optimizer_gap is None else f"   {_fmt_gaps(c)} (cost/J* · J*/bound − 1)"
        yield (
            f"  {m:<17} mean cost {c.cost_mean:.3e} ± {c.cost_std:.1e}   trajectory-only "
            f"{c.traj_mean:.3e}   vias passed {c.passed}/{c.n}{gaps}"
        )
    ref = float(np.mean(summary.reference))
    yield f"  {'reference':<17} trajectory-only {ref:.3e} (exact minimum acceleration)"
    bound = float(np.mean(summary.dmp_bound))
    yield f"  {'bound':<17} mean cost {bound:.3e} (without the basis term, any DMP)"
