"""Matplotlib figures of one plan (`alts-pin plan --plot`), and what every figure shares.

Figures are built with `matplotlib.figure.Figure` and the Agg canvas, never pyplot: no global
state, no GUI backend, safe in any process, and a notebook's own backend is left alone. Every
function returns the Figure and writes it as PNG when given a path. The colours, labels and
helpers here are shared with the paper's figures (alts_pin/paper/figures.py). Only the CLI and
the paper wing import this module.
"""

from __future__ import annotations

import io
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from PIL import Image

from .core.basis import Basis, normalized_kernels, uniform
from .core.config import Config
from .files import write_bytes
from .planner import METHODS
from .result import Result
from .tasks import Task

__all__ = [
    "COLORS",
    "DEMO_COLOR",
    "bases",
    "finish",
    "kernel_count",
    "method_color",
    "method_label",
    "new_figure",
    "run_figure",
    "save",
]

COLORS = {
    "lwr-pi2": "tab:blue",
    "ilwr-pi2": "tab:orange",
    "ilwr-pi2-restart": "tab:purple",
    "alts": "tab:red",  # the paper draws iLWR-PI²-AL in red
    "ilwr-exact": "tab:gray",
    "alts-exact": "tab:brown",
}
DEMO_COLOR = "tab:green"  # the paper's LfD trajectory is green


def method_color(method: str) -> str:
    """The colour of a method in every figure (black for a method without one)."""
    return COLORS.get(method, "black")


def method_label(method: str) -> str:
    """A method's name as figures print it: `Method.label` (the paper's names)."""
    return METHODS[method].label if method in METHODS else method


def _is_lwr(method: str) -> bool:
    return method in METHODS and METHODS[method].kind == "lwr"


def new_figure(w: float, h: float) -> Figure:
    """An empty figure of w × h inches on its own Agg canvas."""
    fig = Figure(figsize=(w, h), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save(fig: Figure, path: str | os.PathLike) -> Path:
    """Write `fig` as PNG, whole or not at all (`files.write_bytes`: no temporary file left)."""
    buf, png = io.BytesIO(), io.BytesIO()
    fig.savefig(buf, format="png")
    # a 256-colour palette looks the same for line plots and makes the files ~2.5× smaller
    Image.open(buf).convert("RGB").quantize(256).save(png, format="PNG", optimize=True)
    return write_bytes(path, png.getvalue())


def finish(fig: Figure, path) -> Figure | Path:
    """`fig` written to `path` (returns the path), or `fig` itself when `path` is None."""
    return save(fig, path) if path is not None else fig


def _via_phase(result: Result, t: float) -> float:
    """The phase at t: iLWR s = min(t / (ϱ τ), 1), LWR s = exp(−α_x t / (3 τ)) (core/dmp.py)."""
    cfg = result.config
    tau = cfg.get("tau") or result.duration
    if _is_lwr(result.method):
        return float(np.exp(-cfg.get("alpha_x", Config.alpha_x) / 3.0 * t / tau))
    return min(t / (cfg.get("rho", Config.rho) * tau), 1.0)


def kernel_count(result: Result) -> int:
    """Γ, the kernels per joint of a result's final basis."""
    return len(result.basis.centers[0])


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
    c_final = np.asarray(result.basis.centers, float)
    w_final = np.asarray(result.basis.widths, float)
    D, n_k = c_final.shape
    js = list(joints) if joints is not None else _moving_joints(task, 3)
    stages = [("uniform start", uniform(D, n_k))]
    if result.bases:
        b0 = result.bases[0]
        flag = "kept" if b0.kept else "reverted"
        stages.append(
            (f"first basis learned (update {b0.update}, {flag})",
             Basis(np.asarray(b0.centers, float), np.asarray(b0.widths, float)))
        )  # fmt: skip
    kept = sum(1 for b in result.bases if b.kept)
    stages.append(
        (f"final basis ({kept} of {len(result.bases)} changes kept)", Basis(c_final, w_final))
    )
    fig = new_figure(4.0 * len(js), 2.4 * len(stages))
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
        f"{method_label(result.method)}, {result.robot}, seed {result.seed}: meta-basis functions "
        f"(Γ = {n_k}); dashed: via points",
        fontsize=10,
    )
    return finish(fig, path)


def run_figure(result: Result, task: Task, path: str | os.PathLike | None = None):
    """One run at a glance (`alts-pin plan --plot`): joints, learning curve, basis, ee path."""
    fig = new_figure(12, 7.5)
    grid = fig.add_gridspec(2, 2)
    _joints_panel(fig.add_subplot(grid[0, 0]), result, task)
    _learning_panel(fig.add_subplot(grid[0, 1]), result)
    _kernels_panel(fig.add_subplot(grid[1, 0]), result, task)
    _path_panel(fig.add_subplot(grid[1, 1]), result, task)
    fig.suptitle(f"{result.robot}, {method_label(result.method)}, seed {result.seed}", fontsize=11)
    return finish(fig, path)


def _joints_panel(ax_q, result: Result, task: Task) -> None:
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


def _learning_panel(ax_c, result: Result) -> None:
    roll = [h.rollouts for h in result.history]
    cost = [h.cost for h in result.history]
    if roll:
        ax_c.plot(roll, cost, color=method_color(result.method), lw=1.4)
        for h in result.history:
            if h.basis_event:
                ax_c.plot(h.rollouts, h.cost, "x" if h.basis_event == "kept" else "o",
                          color="k", mfc="none", ms=6)  # fmt: skip
        ax_c.set_yscale("log")
    ax_c.set_xlabel("rollouts")
    ax_c.set_ylabel("cost, eq. (31)")
    ax_c.set_title(f"learning: {result.cost.initial:.3e} → {result.cost.total:.3e} "
                   "(× basis kept, ○ reverted)", fontsize=9)  # fmt: skip
    ax_c.grid(True, which="both", alpha=0.3)


def _kernels_panel(ax_b, result: Result, task: Task) -> None:
    b = Basis(np.asarray(result.basis.centers, float), np.asarray(result.basis.widths, float))
    s = np.linspace(0.0, 1.0, 400)
    j = _moving_joints(task, 1)[0]
    ax_b.plot(s, normalized_kernels(s, b)[j], lw=1.0)
    for v in task.vias:
        ax_b.axvline(_via_phase(result, v.t), color="k", ls="--", lw=0.8)
    ax_b.set_xlabel("phase s")
    ax_b.set_ylabel("γ_i(s)")
    kind = "exponential phase (LWR)" if _is_lwr(result.method) else "s = min(t/(ϱτ), 1)"
    ax_b.set_title(f"final kernels of joint {task.joints[j]} ({kind}); dashed: vias", fontsize=9)
    ax_b.grid(True, alpha=0.3)


def _path_panel(ax_p, result: Result, task: Task) -> None:
    ee = 1000 * result.ee_path
    spread = ee.max(axis=0) - ee.min(axis=0)
    a, c = (0, 1) if spread[2] < 0.05 * max(spread.max(), 1e-9) else sorted(np.argsort(-spread)[:2])
    names = "xyz"
    ax_p.plot(ee[:, a], ee[:, c], color=method_color(result.method), lw=1.4, label="end-effector")
    for v in task.vias:
        p = 1000 * (task.via_position(v))
        ax_p.plot(p[a], p[c], "kx", ms=9, mew=2)
    goal = 1000 * task.robot.position(task.full_q(task.goal))
    ax_p.plot(goal[a], goal[c], "ko", mfc="none", ms=7)
    ax_p.plot(ee[0, a], ee[0, c], "k^", ms=6)
    ax_p.set_aspect("equal", adjustable="datalim")
    ax_p.set_xlabel(f"{names[a]} [mm]")
    ax_p.set_ylabel(f"{names[c]} [mm]")
    worst = max((e.cartesian_mm for e in result.errors.vias), default=0.0)
    ax_p.set_title(f"end-effector path (× vias, worst miss {worst:.2f} mm; ○ goal)", fontsize=9)
    ax_p.grid(True, alpha=0.3)
