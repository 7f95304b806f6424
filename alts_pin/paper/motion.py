"""The paper's figures of one run's motion: joints against time (Figs. 5/15), arm snapshots
(Figs. 11/12) and the UR5's 3-D track (Fig. 16), for a few methods side by side."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence

import numpy as np

from ..plots import DEMO_COLOR, finish, kernel_count, method_color, method_label, new_figure
from ..result import Result
from ..tasks import Task

__all__ = ["arm_snapshots", "joint_trajectories", "track_3d"]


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
    fig = new_figure(3.3 * cols, 2.6 * rows)
    axes = fig.subplots(rows, cols, sharex=True, squeeze=False).ravel()
    for j in range(D):
        ax = axes[j]
        if first.demo is not None:
            ax.plot(first.t, first.demo[:, j], color=DEMO_COLOR, lw=2.0, alpha=0.7,
                    label="demonstration (LfD)")  # fmt: skip
        for m, r in results.items():
            ax.plot(r.t, r.q[:, j], color=method_color(m), lw=1.2, label=method_label(m))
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
        f"{first.robot}: joint trajectories, Γ = {kernel_count(first)}, seed {first.seed} "
        "(+ via points, ○ goal)",
        fontsize=10,
    )
    return finish(fig, path)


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
    fig = new_figure(5.0 * len(results), 4.8)
    axes = fig.subplots(1, len(results), squeeze=False).ravel()
    for ax, (m, r) in zip(axes, results.items(), strict=True):
        ee = 100 * r.ee_path
        ax.plot(ee[:, 0], ee[:, 1], color=method_color(m), lw=1.5, label="end-effector path")
        for k, t in enumerate(times):
            i = round(t / r.dt)
            pts = 100 * _chain(task, r.q[i])
            shade = 0.25 + 0.75 * k / max(len(times) - 1, 1)
            ax.plot(pts[:, 0], pts[:, 1], "-o", color=(0, 0, 0, shade), ms=2.5, lw=1.2)
            ax.annotate(
                f"{t:g} s", pts[-1, :2], fontsize=7, xytext=(3, 3), textcoords="offset points"
            )
        for v, mstep in zip(task.vias, task.via_steps, strict=True):
            target = 100 * (task.via_position(v))
            ax.plot(target[0], target[1], "x", color="k", ms=10, mew=2)
            ax.plot(ee[mstep, 0], ee[mstep, 1], ".", color=method_color(m), ms=8)
        goal = 100 * task.robot.position(task.full_q(task.goal))
        ax.plot(goal[0], goal[1], "o", mfc="none", color="k", ms=8)
        err = max(e.cartesian_mm for e in r.errors.vias)
        ax.set_title(f"{method_label(m)}: worst via miss {err:.2f} mm", fontsize=10)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x [cm]")
        ax.set_ylabel("y [cm]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    first = next(iter(results.values()))
    fig.suptitle(
        f"{task.robot.name}, Γ = {kernel_count(first)}, seed {first.seed}: the arm at "
        f"{', '.join(f'{t:g}' for t in times)} s (× via points, ○ goal)",
        fontsize=10,
    )
    return finish(fig, path)


def track_3d(
    results: Mapping[str, Result],
    task: Task,
    path: str | os.PathLike | None = None,
):
    """Fig. 16: the 3-D end-effector track of each method, the landmark (red), start and goal.

    The arm is drawn (grey) at the via time.
    """
    fig = new_figure(5.2 * len(results), 5.0)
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
        ax.plot(ee[:, 0], ee[:, 1], ee[:, 2], color=method_color(m), lw=1.8, label="tool0 track")
        for v, mstep in zip(task.vias, task.via_steps, strict=True):
            arm = 1000 * _chain(task, r.q[mstep])
            ax.plot(arm[:, 0], arm[:, 1], arm[:, 2], "-o", color="0.5", ms=2.5, lw=1.5)
            land = 1000 * (task.via_position(v))
            ax.scatter(*land, color="red", s=60, depthshade=False, label=f"landmark at {v.t:g} s")
        ax.scatter(*ee[0], color="k", marker="^", s=30, label="start")
        ax.scatter(*ee[-1], color="k", marker="s", s=30, label="end")
        err = max(e.cartesian_mm for e in r.errors.vias)
        ax.set_title(f"{method_label(m)}: landmark missed by {err:.2f} mm", fontsize=10)
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm]")
        ax.set_zlabel("z [mm]")
        ax.legend(fontsize=7, loc="upper left")
    first = next(iter(results.values()))
    fig.suptitle(
        f"{task.robot.name}, Γ = {kernel_count(first)}, seed {first.seed}: end-effector track "
        "(world frame)",
        fontsize=10,
    )
    return finish(fig, path)
