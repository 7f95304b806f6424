"""The figures of the paper's Sec. V for a grid: error bars, Γ sweep, learning curves, motions.

`write_figures` draws them from runs.jsonl and the full results of the few representative runs
(results/*.json, recomputed when missing). Drawn like every figure of the package
(alts_pin/plots.py: Agg canvas, no pyplot); the kernels figure is plots.bases, a figure of one
plan that notebooks draw too.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from ..errors import ResultError
from ..planner import LEARNING, METHODS
from ..plots import bases, finish, method_color, method_label, new_figure
from ..result import Result
from .grid import PASS_TOL, Grid
from .motion import arm_snapshots, joint_trajectories, track_3d
from .presets import preset_task
from .runs import RUNS_FILE, load_runs
from .sweep import run_one
from .tables import Summary, summarize

__all__ = [
    "cost_vs_basis",
    "cost_vs_via",
    "learning_curves",
    "optimizer_gap_curves",
    "optimizer_gap_figure",
    "write_figures",
]


def _learns_basis(method: str) -> bool:
    return method in METHODS and METHODS[method].learns_basis


def write_figures(
    grid: Grid,
    out: str | os.PathLike,
    summary: Summary | None = None,
    records: dict[str, dict] | None = None,
) -> list[Path]:
    """The figures of the paper's Sec. V for this grid, from `out`/runs.jsonl (or the records
    given) and results/*.json."""
    out = Path(out)
    if records is None:
        records = load_runs(out / RUNS_FILE)
    s = summary or summarize(grid, records)
    written = []
    if len(grid.cases) > 1 and s.cells:
        written.append(_via_figure(grid, s, out))
    if len(grid.basis_counts) > 1 and s.cells:
        written.append(_gamma_figure(grid, records, out))
    written.append(_curves_figure(grid, records, out))
    rep = grid.representatives()
    results = _representative_results(grid, out)
    task = preset_task(grid.robot, grid.task, rep[0].via)
    written.append(joint_trajectories(results, task, out / "trajectories.png"))
    # the basis of the method that learns it; the other methods keep theirs: nothing to compare
    learner = next((m for m in results if _learns_basis(m)), None)
    if learner is not None:
        written.append(bases(results[learner], task, out / "bases.png"))
    # the paper's pair: the LWR baseline beside the basis learner (LWR first), both by PI²
    pair = {
        m: results[m]
        for m in sorted(results, key=_learns_basis)
        if METHODS[m].solver == "pi2" and (METHODS[m].kind == "lwr" or _learns_basis(m))
    } or results
    if grid.robot in ("planar10", "scara"):
        written.append(arm_snapshots(pair, task, out / "arm.png"))
    if grid.robot == "ur5":
        written.append(track_3d(pair, task, out / "track3d.png"))
    return written


def _via_figure(grid: Grid, s: Summary, out: Path) -> Path:
    """cost_vs_via.png: each method's cells along the via times."""
    series = {
        m: [
            (case[0], s.cells[(i, m)].cost_mean, s.cells[(i, m)].cost_std)
            for i, (case, _) in enumerate(s.rows)
            if (i, m) in s.cells
        ]
        for m in grid.methods
    }
    title = f"{grid.robot}: final cost against via time ({len(grid.seeds)} seeds)"
    return cost_vs_via(series, out / "cost_vs_via.png", title=title)


def _gamma_figure(grid: Grid, records: dict[str, dict], out: Path) -> Path:
    """gamma_sweep.png: each method's costs and via errors over seeds, per Γ."""
    per = {}
    for m in grid.methods:
        pts = []
        for gam in grid.basis_counts:
            recs = [
                records[r.key] for r in grid.runs()
                if r.method == m and r.basis == gam and r.key in records
            ]  # fmt: skip
            if recs:
                pts.append(
                    (gam, [r["cost"]["total"] for r in recs], [r["via_error_rad"] for r in recs])
                )
        per[m] = pts
    title = f"{grid.robot} {grid.task}: cost and via error against Γ ({len(grid.seeds)} seeds)"
    return cost_vs_basis(per, out / "gamma_sweep.png", tol=PASS_TOL, title=title)


def _curves_figure(grid: Grid, records: dict[str, dict], out: Path) -> Path:
    """learning_curves.png: every seed's curve at the representatives' via case and Γ."""
    rep = grid.representatives()
    via, gam = rep[0].via, rep[0].basis
    curves, levels = {}, {}
    for m in grid.methods:
        recs = [
            records[r.key] for r in grid.runs()
            if r.method == m and r.via == via and r.basis == gam and r.key in records
        ]  # fmt: skip
        curves[m] = [r["curve"] for r in recs]
        if recs and METHODS[m].solver == "exact":  # no curve: its cost is a level to reach
            levels[m] = float(np.mean([r["cost"]["total"] for r in recs]))
    label = " & ".join(f"{t:.2f}" for t in via)
    return learning_curves(
        curves, out / "learning_curves.png",
        title=f"{grid.robot}: cost during learning, via at {label} s, Γ = {gam}", levels=levels,
    )  # fmt: skip


def _representative_results(grid: Grid, out: Path) -> dict[str, Result]:
    """Full results of the representative runs: read from results/, recomputed if missing or
    damaged (runs are reproducible)."""
    results = {}
    for run in grid.representatives():
        path = out / "results" / f"{run.slug}.json"
        try:
            results[run.method] = Result.from_json(path)
        except ResultError:  # missing (a sweep on a dask cluster, a deleted folder) or damaged
            _, d = run_one(run, keep=True)
            res = Result.from_dict(d)
            res.to_json(path)
            results[run.method] = res
    return results


# ---- the figures -------------------------------------------------------------------------------
def cost_vs_via(
    series: Mapping[str, Sequence[tuple[float, float, float]]],
    path: str | os.PathLike | None = None,
    title: str = "final cost against via time",
):
    """Fig. 3 / 9: mean final cost ± one standard deviation per via time, one series per method.

    series: method → [(via time, mean, std), ...].
    """
    fig = new_figure(7.5, 4.2)
    ax = fig.add_subplot()
    n = max(len(series), 1)
    for k, (m, pts) in enumerate(series.items()):
        if not pts:
            continue
        t, mean, std = (np.array(x, float) for x in zip(*pts, strict=True))
        shift = (k - (n - 1) / 2) * 0.006  # side by side, not on top of each other
        lower = np.minimum(std, 0.95 * mean)  # a log axis cannot show mean − std ≤ 0
        ax.errorbar(
            t + shift, mean, yerr=[lower, std], fmt="o-", ms=4, capsize=3, lw=1.2,
            color=method_color(m), label=method_label(m),
        )  # fmt: skip
    ax.set_yscale("log")
    ax.set_xlabel("via time [s]")
    ax.set_ylabel("final cost, eq. (31)")
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return finish(fig, path)


def cost_vs_basis(
    per_method: Mapping[str, Sequence[tuple[int, Sequence[float], Sequence[float]]]],
    path: str | os.PathLike | None = None,
    tol: float = 5e-3,
    title: str = "cost and via error against Γ",
):
    """The Γ sweep: final cost (mean ± std), max joint via error (median, quartiles), pass rate.

    per_method: method → [(Γ, costs over seeds, via errors over seeds), ...].
    """
    fig = new_figure(12, 3.8)
    ax_c, ax_e, ax_p = fig.subplots(1, 3)
    n = max(len(per_method), 1)
    for k, (m, pts) in enumerate(per_method.items()):
        if not pts:
            continue
        g = np.array([p[0] for p in pts], float)
        shift = (k - (n - 1) / 2) * 0.12
        cost = [np.asarray(p[1], float) for p in pts]
        err = [np.asarray(p[2], float) for p in pts]
        mean = np.array([c.mean() for c in cost])
        std = np.array([c.std(ddof=1) if len(c) > 1 else 0.0 for c in cost])
        kw = {"color": method_color(m), "label": method_label(m)}
        ax_c.errorbar(g + shift, mean, yerr=[np.minimum(std, 0.95 * mean), std], fmt="o-",
                      ms=4, capsize=3, **kw)  # fmt: skip
        med = np.array([np.median(e) for e in err])
        q1 = np.array([np.percentile(e, 25) for e in err])
        q3 = np.array([np.percentile(e, 75) for e in err])
        ax_e.errorbar(g + shift, med, yerr=[med - q1, q3 - med], fmt="o-", ms=4, capsize=3, **kw)
        ax_p.plot(g + shift, [np.mean(e <= tol) for e in err], "o-", ms=4, **kw)
    ax_e.axhline(tol, color="k", ls="--", lw=0.8, label=f"pass: {tol:g} rad")
    for ax, ylabel in (
        (ax_c, "final cost, eq. (31): mean ± std"),
        (ax_e, "max joint via error [rad]: median, quartiles"),
        (ax_p, "fraction of seeds passing every via"),
    ):
        ax.set_xlabel("kernels per joint Γ")
        ax.set_ylabel(ylabel)
        ax.grid(True, which="both", alpha=0.3)
    ax_c.set_yscale("log")
    ax_e.set_yscale("log")
    ax_p.set_ylim(-0.05, 1.05)
    ax_e.legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    return finish(fig, path)


def learning_curves(
    curves: Mapping[str, Sequence[Mapping]],
    path: str | os.PathLike | None = None,
    title: str = "cost during learning",
    levels: Mapping[str, float] | None = None,
):
    """Fig. 4 / 10 / 14: cost of the noiseless policy against rollouts, one panel per method.

    curves: method → one {"rollouts", "cost", "events"} per seed (as in runs.jsonl). The line is
    the mean over seeds, the band their range; × marks a basis change that was kept, ○ one that
    was reverted (ALTS), or a restart of the control. Methods without updates (the exact
    methods) have no panel; `levels` (method → cost, e.g. their mean final cost) are drawn as
    dashed lines in every panel.
    """
    methods = [m for m, c in curves.items() if any(x["cost"] for x in c)]  # exact: no curve
    cols = min(len(methods), 2) or 1
    rows = int(np.ceil(len(methods) / cols)) or 1
    fig = new_figure(5.2 * cols, 3.4 * rows)
    axes = np.atleast_1d(fig.subplots(rows, cols, sharey=True, squeeze=False)).ravel()
    for ax, m in zip(axes, methods, strict=False):
        runs = curves[m]
        length = min(len(c["cost"]) for c in runs)
        cost = np.array([c["cost"][:length] for c in runs], float)
        roll = np.array([c["rollouts"][:length] for c in runs], float)
        x = roll.mean(axis=0)
        ax.fill_between(
            x, cost.min(axis=0), cost.max(axis=0), color=method_color(m), alpha=0.2, lw=0
        )
        ax.plot(
            x, cost.mean(axis=0), color=method_color(m), lw=1.5, label=f"mean of {len(runs)} seeds"
        )
        for kind, marker in (("kept", "x"), ("reverted", "o")):
            pts = [
                (c["rollouts"][u - 1], c["cost"][u - 1])
                for c in runs
                for u, ev in c["events"]
                if ev == kind and u <= length
            ]
            if pts:
                px, py = zip(*pts, strict=True)
                what = "basis change" if _learns_basis(m) else "restart"
                ax.scatter(px, py, marker=marker, s=22, color="k", lw=0.8, zorder=3,
                           facecolors="none" if marker == "o" else None,
                           label=f"{what} {kind} ({len(pts)})")  # fmt: skip
        for lm, level in (levels or {}).items():
            ax.axhline(level, color=method_color(lm), ls="--", lw=1.0, label=method_label(lm))
    return _finish_panels(fig, axes, methods, cols, "cost, eq. (31)", title, path)


#: Γ of the optimizer-gap figure on a Γ sweep: where the uniform optimum passes both vias and
#: the paper's PI²-DP did not (docs/reproduction.md §6).
GAP_BASIS = 5


def optimizer_gap_figure(grids: Sequence[Grid], records: dict[str, dict], out: Path) -> Path:
    """optimizer_gap.png: each learning method's gap to J* against rollouts, one line per
    profile, at the representatives' via case (Γ = GAP_BASIS on a Γ sweep)."""
    g0 = grids[0]
    via = g0.representatives()[0].via
    gam = GAP_BASIS if len(g0.basis_counts) > 1 and GAP_BASIS in g0.basis_counts else None
    gam = gam or g0.representatives()[0].basis
    series: dict[str, dict[str, list[tuple[list, list]]]] = {}
    for g in grids:
        for r in g.runs():
            rec = records.get(r.key)
            if r.via != via or r.basis != gam or rec is None or r.method not in LEARNING:
                continue
            opt = (rec.get("optimality") or {}).get("optimum")
            if opt:
                gaps = [c / opt - 1.0 for c in rec["curve"]["cost"]]
                series.setdefault(r.method, {}).setdefault(g.profile, []).append(
                    (rec["curve"]["rollouts"], gaps)
                )
    label = " & ".join(f"{t:.2f}" for t in via)
    title = f"{g0.robot} {g0.task}: optimizer gap during learning, via at {label} s, Γ = {gam}"
    return optimizer_gap_curves(series, out / "optimizer_gap.png", title=title)


def optimizer_gap_curves(
    series: Mapping[str, Mapping[str, list[tuple[list, list]]]],
    path: str | os.PathLike | None = None,
    title: str = "optimizer gap during learning",
):
    """Cost / J* − 1 against rollouts: a panel per method, per profile the mean over seeds
    (line) and their range (band). series: method → profile → [(rollouts, gaps)] per seed;
    J* is that of the run's final basis (for ALTS, of the basis it ended on)."""
    methods = list(series)
    cols = min(len(methods), 2) or 1
    rows = int(np.ceil(len(methods) / cols)) or 1
    fig = new_figure(5.2 * cols, 3.4 * rows)
    axes = np.atleast_1d(fig.subplots(rows, cols, sharey=True, squeeze=False)).ravel()
    styles = ("-", "--", ":")
    for ax, m in zip(axes, methods, strict=False):
        for k, (profile, runs) in enumerate(series[m].items()):
            x = np.linspace(0, min(r[0][-1] for r in runs), 200)[1:]
            y = np.array([np.interp(x, r[0], r[1]) for r in runs])
            y = np.maximum(y, 1e-4)  # the log axis: an exact optimum is drawn at its floor
            ax.fill_between(x, y.min(axis=0), y.max(axis=0), color=method_color(m),
                            alpha=0.15 if k else 0.3, lw=0)  # fmt: skip
            ax.plot(x, y.mean(axis=0), color=method_color(m), ls=styles[k % 3], lw=1.5,
                    label=f"{profile}: mean of {len(runs)} seeds")  # fmt: skip
    return _finish_panels(fig, axes, methods, cols, "cost / J* − 1", title, path)


def _finish_panels(fig, axes, methods, cols: int, ylabel: str, title: str, path):
    """One panel per method against rollouts, on a log axis; the unused panels hidden."""
    for ax, m in zip(axes, methods, strict=False):
        ax.set_yscale("log")
        ax.set_title(method_label(m), fontsize=10)
        ax.set_xlabel("rollouts")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    for ax in axes[len(methods) :]:
        ax.set_visible(False)
    for ax in axes[::cols]:  # the first panel of each row
        ax.set_ylabel(ylabel)
    fig.suptitle(title, fontsize=10)
    return finish(fig, path)
