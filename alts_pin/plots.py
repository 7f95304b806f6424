"""Matplotlib figures of the paper's Sec. V: error bars, learning curves, bases, trajectories.

Figures are built with `matplotlib.figure.Figure` and the Agg canvas, never pyplot: no global
state, no GUI backend, safe in any process, and a notebook's own backend is left alone. Every
function returns the Figure and writes it as PNG when given a path. Only the CLI and
experiments.py import this module.
"""

from __future__ import annotations

import io
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from PIL import Image

from .core.basis import Basis, normalized_kernels, uniform
from .core.config import Config
from .result import Result
from .tasks import Task

__all__ = [
    "arm_snapshots",
    "bases",
    "cost_vs_basis",
    "cost_vs_via",
    "joint_trajectories",
    "learning_curves",
    "run_figure",
    "save",
    "track_3d",
]

COLORS = {
    "lwr-pi2": "tab:blue",
    "ilwr-pi2": "tab:orange",
    "ilwr-pi2-restart": "tab:purple",
    "alts": "tab:red",  # the paper draws iLWR-PI²-AL in red
}
LABELS = {
    "lwr-pi2": "LWR-PI²",
    "ilwr-pi2": "iLWR-PI²",
    "ilwr-pi2-restart": "iLWR-PI² restart",
    "alts": "iLWR-PI²-AL (ALTS)",
}
DEMO_COLOR = "tab:green"  # the paper's LfD trajectory is green


def _color(method: str) -> str:
    return COLORS.get(method, "black")


def _label(method: str) -> str:
    return LABELS.get(method, method)


def _figure(w: float, h: float) -> Figure:
    fig = Figure(figsize=(w, h), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save(fig: Figure, path: str | os.PathLike) -> Path:
    """Write `fig` as PNG (a temporary file, then a rename: never a half-written figure)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{os.getpid()}.png")
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    # a 256-colour palette looks the same for line plots and makes the files ~2.5× smaller
    Image.open(buf).convert("RGB").quantize(256).save(tmp, format="PNG", optimize=True)
    os.replace(tmp, path)
    return path


def _done(fig: Figure, path) -> Figure | Path:
    return save(fig, path) if path is not None else fig


# ---- sweeps ------------------------------------------------------------------------------
def cost_vs_via(
    series: Mapping[str, Sequence[tuple[float, float, float]]],
    path: str | os.PathLike | None = None,
    title: str = "final cost against via time",
):
    """Fig. 3 / 9: mean final cost ± one standard deviation per via time, one series per method.

    series: method → [(via time, mean, std), ...].
    """
    fig = _figure(7.5, 4.2)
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
            color=_color(m), label=_label(m),
        )  # fmt: skip
    ax.set_yscale("log")
    ax.set_xlabel("via time [s]")
    ax.set_ylabel("final cost, eq. (31)")
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return _done(fig, path)


def cost_vs_basis(
    per_method: Mapping[str, Sequence[tuple[int, Sequence[float], Sequence[float]]]],
    path: str | os.PathLike | None = None,
    tol: float = 5e-3,
    title: str = "cost and via error against Γ",
):
    """The Γ sweep: final cost (mean ± std), max joint via error (median, quartiles), pass rate.

    per_method: method → [(Γ, costs over seeds, via errors over seeds), ...].
    """
    fig = _figure(12, 3.8)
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
        kw = {"color": _color(m), "label": _label(m)}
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
    return _done(fig, path)


def learning_curves(
    curves: Mapping[str, Sequence[Mapping]],
    path: str | os.PathLike | None = None,
    title: str = "cost during learning",
):
    """Fig. 4 / 10 / 14: cost of the noiseless policy against rollouts, one panel per method.

    curves: method → one {"rollouts", "cost", "events"} per seed (as in runs.jsonl). The line is
    the mean over seeds, the band their range; × marks a basis change that was kept, ○ one that
    was reverted (ALTS), or a restart of the control.
    """
    methods = [m for m, c in curves.items() if c]
    cols = min(len(methods), 2) or 1
    rows = int(np.ceil(len(methods) / cols)) or 1
    fig = _figure(5.2 * cols, 3.4 * rows)
    axes = np.atleast_1d(fig.subplots(rows, cols, sharey=True, squeeze=False)).ravel()
    for ax, m in zip(axes, methods, strict=False):
        runs = curves[m]
        length = min(len(c["cost"]) for c in runs)
        cost = np.array([c["cost"][:length] for c in runs], float)
        roll = np.array([c["rollouts"][:length] for c in runs], float)
        x = roll.mean(axis=0)
        ax.fill_between(x, cost.min(axis=0), cost.max(axis=0), color=_color(m), alpha=0.2, lw=0)
        ax.plot(x, cost.mean(axis=0), color=_color(m), lw=1.5, label=f"mean of {len(runs)} seeds")
        for kind, marker in (("kept", "x"), ("reverted", "o")):
            pts = [
                (c["rollouts"][u - 1], c["cost"][u - 1])
                for c in runs
                for u, ev in c["events"]
                if ev == kind and u <= length
            ]
            if pts:
                px, py = zip(*pts, strict=True)
                what = "basis change" if m == "alts" else "restart"
                ax.scatter(px, py, marker=marker, s=22, color="k", lw=0.8, zorder=3,
                           facecolors="none" if marker == "o" else None,
                           label=f"{what} {kind} ({len(pts)})")  # fmt: skip
        ax.set_yscale("log")
        ax.set_title(_label(m), fontsize=10)
        ax.set_xlabel("rollouts")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    for ax in axes[len(methods) :]:
        ax.set_visible(False)
    axes[0].set_ylabel("cost, eq. (31)")
    if rows > 1:
        axes[cols].set_ylabel("cost, eq. (31)")
    fig.suptitle(title, fontsize=10)
    return _done(fig, path)


# ---- one run's details -------------------------------------------------------------------
def _via_phase(result: Result, t: float) -> float:
    """The phase at t: iLWR s = min(t / (ϱ τ), 1), LWR s = exp(−α_x t / (3 τ)) (core/dmp.py)."""
    cfg = result.config
    tau = cfg.get("tau") or result.duration
    if result.method == "lwr-pi2":
        return float(np.exp(-cfg.get("alpha_x", Config.alpha_x) / 3.0 * t / tau))
    return min(t / (cfg.get("rho", Config.rho) * tau), 1.0)


def _n_kernels(result: Result) -> int:
    return len(result.basis["centers"][0])


def _moving_joints(task: Task, limit: int) -> list[int]:
    """The joints that move most (start → goal and through the vias), at most `limit`."""
    pts = np.vstack([task.start, *[v.q for v in task.vias], task.goal])
    span = pts.max(axis=0) - pts.min(axis=0)
    order = np.argsort(-span, kind="stable")
    return sorted(int(j) for j in order[:limit] if span[j] > 0) or [0]


def bases(
    result: Result,
    task: Task,
    path: str | os.PathLike | None = None,
    joints: Sequence[int] | None = None,
):
    """Fig. 8 / 13: normalized kernels γ_i(s) on the phase axis before and after learning.

    Rows: the uniform start, the first basis tried by basis learning, the final basis; columns:
    up to three joints; dashed lines mark the via points' phases.
    """
    s = np.linspace(0.0, 1.0, 400)
    c_final = np.asarray(result.basis["centers"], float)
    w_final = np.asarray(result.basis["widths"], float)
    D, n_k = c_final.shape
    js = list(joints) if joints is not None else _moving_joints(task, 3)
    stages = [("uniform start", uniform(D, n_k))]
    if result.bases:
        b0 = result.bases[0]
        flag = "kept" if b0["kept"] else "reverted"
        stages.append(
            (f"first basis learned (update {b0['update']}, {flag})",
             Basis(np.asarray(b0["centers"], float), np.asarray(b0["widths"], float)))
        )  # fmt: skip
    kept = sum(1 for b in result.bases if b["kept"])
    stages.append(
        (f"final basis ({kept} of {len(result.bases)} changes kept)", Basis(c_final, w_final))
    )
    fig = _figure(4.0 * len(js), 2.4 * len(stages))
    axes = fig.subplots(len(stages), len(js), sharex=True, squeeze=False)
    via_s = [_via_phase(result, v.t) for v in task.vias]
    for r, (name, b) in enumerate(stages):
        gamma = normalized_kernels(s, b)  # (D, len(s), Γ)
        for c, j in enumerate(js):
            ax = axes[r, c]
            ax.plot(s, gamma[j], lw=1.0)
            for vs in via_s:
                ax.axvline(vs, color="k", ls="--", lw=0.8)
            ax.set_ylim(-0.03, 1.03)
            ax.grid(True, alpha=0.3)
            if r == 0:
                ax.set_title(f"joint {task.joints[j]}", fontsize=10)
            if c == 0:
                ax.set_ylabel(f"γ_i(s)\n{name}", fontsize=8)
            if r == len(stages) - 1:
                ax.set_xlabel("phase s = min(t / (ϱτ), 1)")
    fig.suptitle(
        f"{_label(result.method)}, {result.robot}, seed {result.seed}: meta-basis functions "
        f"(Γ = {n_k}); dashed: via points",
        fontsize=10,
    )
    return _done(fig, path)


def joint_trajectories(
    results: Mapping[str, Result],
    task: Task,
    path: str | os.PathLike | None = None,
):
    """Fig. 5 / 15: each joint against time, the demonstration (green) and each learned motion.

    Via points are marked +, the goal ○.
    """
    first = next(iter(results.values()))
    D = first.q.shape[1]
    cols = min(D, 5)
    rows = int(np.ceil(D / cols))
    fig = _figure(3.3 * cols, 2.6 * rows)
    axes = fig.subplots(rows, cols, sharex=True, squeeze=False).ravel()
    for j in range(D):
        ax = axes[j]
        if first.demo is not None:
            ax.plot(first.t, first.demo[:, j], color=DEMO_COLOR, lw=2.0, alpha=0.7,
                    label="demonstration (LfD)")  # fmt: skip
        for m, r in results.items():
            ax.plot(r.t, r.q[:, j], color=_color(m), lw=1.2, label=_label(m))
        for v in task.vias:
            ax.plot([v.t], [v.q[j]], "k+", ms=10, mew=1.5)
        ax.plot([task.duration], [task.goal[j]], "ko", mfc="none", ms=6)
        ax.set_title(task.joints[j], fontsize=9)
        ax.grid(True, alpha=0.3)
    for ax in axes[D:]:
        ax.set_visible(False)
    for ax in axes[(rows - 1) * cols : D]:
        ax.set_xlabel("t [s]")
    axes[0].set_ylabel("q [rad]")
    axes[0].legend(fontsize=7)
    fig.suptitle(
        f"{first.robot}: joint trajectories, Γ = {_n_kernels(first)}, seed {first.seed} "
        "(+ via points, ○ goal)",
        fontsize=10,
    )
    return _done(fig, path)


def _chain(task: Task, q: np.ndarray) -> np.ndarray:
    """World positions (K, 3) of every joint frame and the end-effector at planned values q."""
    robot = task.robot
    full = task.full_q(q)
    pts = [robot.frame_placement(name, full).translation for name in robot.joint_names]
    pts.append(robot.position(full))
    return np.array(pts)


def _instants(task: Task) -> list[float]:
    times = [0.0, *(v.t for v in task.vias), 0.5 * task.duration, task.duration]
    return sorted(set(round(t, 6) for t in times))


def arm_snapshots(
    results: Mapping[str, Result],
    task: Task,
    path: str | os.PathLike | None = None,
    times: Sequence[float] | None = None,
):
    """Fig. 11 / 12: a planar arm (x–y plane) drawn at a few instants, its ee path and the vias.

    One panel per method; darker = later. Via points ×, goal ○ (Cartesian, cm).
    """
    times = list(times) if times is not None else _instants(task)
    fig = _figure(5.0 * len(results), 4.8)
    axes = fig.subplots(1, len(results), squeeze=False).ravel()
    for ax, (m, r) in zip(axes, results.items(), strict=True):
        ee = 100 * r.ee_path
        ax.plot(ee[:, 0], ee[:, 1], color=_color(m), lw=1.5, label="end-effector path")
        for k, t in enumerate(times):
            i = round(t / r.dt)
            pts = 100 * _chain(task, r.q[i])
            shade = 0.25 + 0.75 * k / max(len(times) - 1, 1)
            ax.plot(pts[:, 0], pts[:, 1], "-o", color=(0, 0, 0, shade), ms=2.5, lw=1.2)
            ax.annotate(
                f"{t:g} s", pts[-1, :2], fontsize=7, xytext=(3, 3), textcoords="offset points"
            )
        for v, mstep in zip(task.vias, task.via_steps, strict=True):
            target = 100 * (
                v.position if v.position is not None else task.robot.position(task.full_q(v.q))
            )
            ax.plot(target[0], target[1], "x", color="k", ms=10, mew=2)
            ax.plot(ee[mstep, 0], ee[mstep, 1], ".", color=_color(m), ms=8)
        goal = 100 * task.robot.position(task.full_q(task.goal))
        ax.plot(goal[0], goal[1], "o", mfc="none", color="k", ms=8)
        err = max(e["cartesian_mm"] for e in r.errors["vias"])
        ax.set_title(f"{_label(m)}: worst via miss {err:.2f} mm", fontsize=10)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x [cm]")
        ax.set_ylabel("y [cm]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    first = next(iter(results.values()))
    fig.suptitle(
        f"{task.robot.name}, Γ = {_n_kernels(first)}, seed {first.seed}: the arm at "
        f"{', '.join(f'{t:g}' for t in times)} s (× via points, ○ goal)",
        fontsize=10,
    )
    return _done(fig, path)


def track_3d(
    results: Mapping[str, Result],
    task: Task,
    path: str | os.PathLike | None = None,
):
    """Fig. 16: the 3-D end-effector track of each method, the landmark (red), start and goal.

    The arm is drawn (grey) at the via time.
    """
    fig = _figure(5.2 * len(results), 5.0)
    # the same box for every panel, so that the tracks compare at a glance
    pts = [1000 * r.ee_path for r in results.values()]
    pts += [1000 * _chain(task, r.q[m]) for r in results.values() for m in task.via_steps]
    allp = np.vstack(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = 0.05 * (hi - lo).max()
    lo, hi = lo - pad, hi + pad
    for k, (m, r) in enumerate(results.items()):
        ax = fig.add_subplot(1, len(results), k + 1, projection="3d")
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(lo[2], hi[2])
        ax.set_box_aspect(hi - lo)  # metric: a millimetre is as long on every axis
        ax.tick_params(labelsize=7)
        ee = 1000 * r.ee_path
        ax.plot(ee[:, 0], ee[:, 1], ee[:, 2], color=_color(m), lw=1.8, label="tool0 track")
        for v, mstep in zip(task.vias, task.via_steps, strict=True):
            arm = 1000 * _chain(task, r.q[mstep])
            ax.plot(arm[:, 0], arm[:, 1], arm[:, 2], "-o", color="0.5", ms=2.5, lw=1.5)
            land = 1000 * (
                v.position if v.position is not None else task.robot.position(task.full_q(v.q))
            )
            ax.scatter(*land, color="red", s=60, depthshade=False, label=f"landmark at {v.t:g} s")
        ax.scatter(*ee[0], color="k", marker="^", s=30, label="start")
        ax.scatter(*ee[-1], color="k", marker="s", s=30, label="end")
        err = max(e["cartesian_mm"] for e in r.errors["vias"])
        ax.set_title(f"{_label(m)}: landmark missed by {err:.2f} mm", fontsize=10)
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm]")
        ax.set_zlabel("z [mm]")
        ax.legend(fontsize=7, loc="upper left")
    first = next(iter(results.values()))
    fig.suptitle(
        f"{task.robot.name}, Γ = {_n_kernels(first)}, seed {first.seed}: end-effector track "
        "(world frame)",
        fontsize=10,
    )
    return _done(fig, path)


def run_figure(result: Result, task: Task, path: str | os.PathLike | None = None):
    """One run at a glance (`alts-pin plan --plot`): joints, learning curve, basis, ee path."""
    fig = _figure(12, 7.5)
    grid = fig.add_gridspec(2, 2)
    ax_q = fig.add_subplot(grid[0, 0])
    m = result.method
    for j in range(result.q.shape[1]):
        color = f"C{j % 10}"
        if result.demo is not None:
            ax_q.plot(result.t, result.demo[:, j], color=color, lw=1, ls=":", alpha=0.8)
        ax_q.plot(result.t, result.q[:, j], color=color, lw=1.4, label=task.joints[j])
        for v in task.vias:
            ax_q.plot([v.t], [v.q[j]], "k+", ms=9, mew=1.5)
    ax_q.set_xlabel("t [s]")
    ax_q.set_ylabel("q [rad]")
    ax_q.set_title("joints: learned (solid), demonstration (dotted), + vias", fontsize=9)
    ax_q.grid(True, alpha=0.3)
    ax_q.legend(fontsize=6, ncol=2)

    ax_c = fig.add_subplot(grid[0, 1])
    roll = [h["rollouts"] for h in result.history]
    cost = [h["cost"] for h in result.history]
    if roll:
        ax_c.plot(roll, cost, color=_color(m), lw=1.4)
        for h in result.history:
            if h["basis_event"]:
                ax_c.plot(h["rollouts"], h["cost"], "x" if h["basis_event"] == "kept" else "o",
                          color="k", mfc="none", ms=6)  # fmt: skip
        ax_c.set_yscale("log")
    ax_c.set_xlabel("rollouts")
    ax_c.set_ylabel("cost, eq. (31)")
    ax_c.set_title(f"learning: {result.cost['initial']:.3e} → {result.cost['total']:.3e} "
                   "(× basis kept, ○ reverted)", fontsize=9)  # fmt: skip
    ax_c.grid(True, which="both", alpha=0.3)

    ax_b = fig.add_subplot(grid[1, 0])
    b = Basis(np.asarray(result.basis["centers"], float), np.asarray(result.basis["widths"], float))
    s = np.linspace(0.0, 1.0, 400)
    j = _moving_joints(task, 1)[0]
    ax_b.plot(s, normalized_kernels(s, b)[j], lw=1.0)
    for v in task.vias:
        ax_b.axvline(_via_phase(result, v.t), color="k", ls="--", lw=0.8)
    ax_b.set_xlabel("phase s")
    ax_b.set_ylabel("γ_i(s)")
    kind = "exponential phase (LWR)" if m == "lwr-pi2" else "s = min(t/(ϱτ), 1)"
    ax_b.set_title(f"final kernels of joint {task.joints[j]} ({kind}); dashed: vias", fontsize=9)
    ax_b.grid(True, alpha=0.3)

    ax_p = fig.add_subplot(grid[1, 1])
    ee = 1000 * result.ee_path
    spread = ee.max(axis=0) - ee.min(axis=0)
    a, c = (0, 1) if spread[2] < 0.05 * max(spread.max(), 1e-9) else sorted(np.argsort(-spread)[:2])
    names = "xyz"
    ax_p.plot(ee[:, a], ee[:, c], color=_color(m), lw=1.4, label="end-effector")
    for v in task.vias:
        p = 1000 * (v.position if v.position is not None else task.robot.position(task.full_q(v.q)))
        ax_p.plot(p[a], p[c], "kx", ms=9, mew=2)
    goal = 1000 * task.robot.position(task.full_q(task.goal))
    ax_p.plot(goal[a], goal[c], "ko", mfc="none", ms=7)
    ax_p.plot(ee[0, a], ee[0, c], "k^", ms=6)
    ax_p.set_aspect("equal", adjustable="datalim")
    ax_p.set_xlabel(f"{names[a]} [mm]")
    ax_p.set_ylabel(f"{names[c]} [mm]")
    worst = max((e["cartesian_mm"] for e in result.errors["vias"]), default=0.0)
    ax_p.set_title(f"end-effector path (× vias, worst miss {worst:.2f} mm; ○ goal)", fontsize=9)
    ax_p.grid(True, alpha=0.3)
    fig.suptitle(f"{result.robot}, {_label(m)}, seed {result.seed}", fontsize=11)
    return _done(fig, path)
