"""The `Result` record: its fields (the JSON layout, in order), writing it and reading it back."""

from __future__ import annotations

import html
import json
import math
import os
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from .. import arguments
from ..collision_report import CollisionReport
from ..errors import AltsPinError, ResultError
from ..files import write_atomic
from .parts import (
    BasisTrial,
    Cost,
    Errors,
    HistoryEntry,
    JointSpacePlan,
    LearnedBasis,
    Limits,
    Optimality,
    ViaPoint,
    _plain,
)
from .verdict import html as verdict_html

_ARRAYS = ("t", "q", "qd", "qdd", "start", "goal", "ee_path", "demo", "q_initial")


def _non_finite(value: object, where: str = "") -> str | None:
    """The JSON path of the first number that is NaN or inf in a plain JSON-ready value."""
    if isinstance(value, float):
        return None if math.isfinite(value) else (where or "the value")
    if isinstance(value, dict):
        items = ((f"{where}.{k}" if where else str(k), v) for k, v in value.items())
    elif isinstance(value, list):
        items = ((f"{where}[{k}]", v) for k, v in enumerate(value))
    else:
        return None
    return next((w for k, v in items if (w := _non_finite(v, k))), None)


@dataclass
class Result:
    """A planned joint trajectory on the task grid with its cost, history and learned basis.

    Arrays are (N+1, D) for q, qd, qdd (semi-implicit Euler, q[0] = start) and (N+1, 3) for the
    end-effector path (metres, world frame).
    """

    robot: str
    frame: str
    joint_names: list[str]
    method: str
    seed: int
    config: dict
    dt: float
    duration: float
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    start: np.ndarray
    goal: np.ndarray
    vias: list[ViaPoint]
    ee_path: np.ndarray
    cost: Cost
    errors: Errors
    history: list[HistoryEntry]
    basis: LearnedBasis  # as learned
    bases: list[BasisTrial] = field(default_factory=list)  # every basis tried by basis learning
    demo: np.ndarray | None = None  # the demonstration on the grid, (N+1, D)
    q_initial: np.ndarray | None = None  # the LfD policy before learning, (N+1, D)
    rollouts: int = 0
    timing: dict = field(default_factory=dict)  # {"plan_s": s, "certificate_s": s}
    versions: dict = field(default_factory=dict)
    urdf: str | None = None  # the URDF file for robots loaded from a path
    warnings: list[str] = field(default_factory=list)  # what the user should know, e.g. a joint
    # that cannot reach its via point
    optimality: Optimality | None = None  # the certificate; None in files written before it
    limits: Limits | None = None  # the limit check; None in files written before it
    ok: bool | None = None  # limits held and every via passed (see `planner.plan`); None: unknown
    urdf_sha256: str | None = None  # of the robot's URDF text when planned: `show` compares it
    best_update: int | None = None  # the update whose policy is the answer (option `best`);
    # None: the last policy is the answer
    joint_space: JointSpacePlan | None = None  # a task-space plan's twin in joint space
    # the task as a task file's dict (`alts_pin.taskfile`), its method, seed, options and
    # checks included: `plan --task-file RESULT.json` plans it again; None in older files
    task: dict | None = None
    # the exact collision check at every step (alts_pin/collision.py); None in older files
    collisions: CollisionReport | None = None

    @property
    def obstacles(self) -> tuple:
        """The task's obstacles (alts_pin/obstacles.py), as its record holds them."""
        from ..obstacles import obstacles_from_dicts

        return obstacles_from_dicts((self.task or {}).get("obstacles", []))

    def to_dict(self) -> dict:
        """The JSON layout: plain lists, numbers and strings, keys in field order."""
        return {f.name: _plain(getattr(self, f.name)) for f in fields(self)}

    def __repr__(self) -> str:
        verdict = {True: "ok", False: "NOT OK", None: "not checked"}[self.ok]
        vias = ", ".join(
            f"{v.joint_rad:.1e} rad / {v.cartesian_mm:.2f} mm" for v in self.errors.vias
        )
        return (
            f"Result({self.robot!r}, {self.method!r}, seed {self.seed}: {verdict}; "
            f"{len(self.joint_names)} joints × {len(self.t)} steps of {self.dt:g} s\n"
            f"  cost {self.cost.total:.4e} (demonstration {self.cost.initial:.3e}); "
            f"{len(self.history)} updates, {self.rollouts} rollouts\n"
            f"  vias {vias or 'none'}; goal {self.errors.goal_mm:.3f} mm)"
        )

    def sample(self, t: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, q̇, q̈ at time(s) `t` (s, within [0, duration]): (D,) each, or (len(t), D).

        As the semi-implicit Euler integrator steps the grid (q̇ᵢ₊₁ = q̇ᵢ + dt q̈ᵢ, then
        qᵢ₊₁ = qᵢ + dt q̇ᵢ₊₁): on [tᵢ, tᵢ₊₁), q̈ holds q̈ᵢ, q̇ goes linearly from q̇ᵢ to q̇ᵢ₊₁ and
        q linearly from qᵢ to qᵢ₊₁ (at the speed q̇ᵢ₊₁); at the grid times the result's own
        values come back exactly.
        """
        grid = np.asarray(self.t, dtype=float)
        times = np.asarray(t, dtype=float)
        lo, hi = float(grid[0]), float(grid[-1])
        if (
            not np.all(np.isfinite(times))
            or times.min(initial=lo) < lo
            or times.max(initial=hi) > hi
        ):
            raise AltsPinError(f"sample times must be within [{lo:g}, {hi:g}] s")
        i = np.clip(np.searchsorted(grid, times, side="right") - 1, 0, len(grid) - 1)
        nxt = np.minimum(i + 1, len(grid) - 1)
        s = (times - grid[i])[..., None]
        q, qd, qdd = (np.asarray(a, dtype=float) for a in (self.q, self.qd, self.qdd))
        return q[i] + s * qd[nxt], qd[i] + s * qdd[i], qdd[i].copy()

    def to_csv(self, path: str | os.PathLike[str]) -> Path:
        """Write t, q, q̇, q̈ per joint as CSV (`alts_pin.export.write_csv`); return the path."""
        from ..export import write_csv

        return write_csv(self, path)

    def to_trajectory(self, path: str | os.PathLike[str]) -> Path:
        """Write the ROS `JointTrajectory` (`alts_pin.export.write_trajectory`: YAML for a
        .yaml / .yml path, else JSON); return the path."""
        from ..export import write_trajectory

        return write_trajectory(self, path)

    def _repr_html_(self) -> str:
        """What a notebook shows for a result: the verdict and every warning first, then cost
        and errors."""
        title = f"<b>{html.escape(self.method)}</b> on {html.escape(self.robot)}, seed {self.seed}"
        vias = ", ".join(
            f"{v.joint_rad:.1e} rad / {v.cartesian_mm:.2f} mm" for v in self.errors.vias
        )
        return f"{title}{verdict_html(self)}cost {self.cost.total:.4e}; vias {vias}"

    def to_json_text(self) -> str:
        """The result as JSON text. A result holding NaN or inf (a plan never does; an edited
        one may) is refused with ResultError naming the field: JSON has no such numbers, and a
        file that `from_json` would refuse is never written."""
        d = self.to_dict()
        try:
            return json.dumps(d, indent=1, allow_nan=False)
        except ValueError:  # the field is looked for only then: a walk of every number
            where = _non_finite(d) or "a number"
            raise ResultError(
                f"cannot write the result as JSON: {where} is not a finite number"
            ) from None

    def to_json(self, path: str | os.PathLike) -> Path:
        """Write the result as JSON, whole or not at all (`files.write_atomic`); `path` is a
        file name (a str or a path), never an open file or a descriptor."""
        arguments.path(path, "path", ResultError)
        text = self.to_json_text()
        return write_atomic(path, lambda fh: fh.write(text))

    @classmethod
    def from_dict(cls, d: object, source: str = "result") -> Result:
        """A result from its JSON layout; ResultError names `source` and the first bad field."""
        from .reader import Reader  # the reader builds Results: imported when used

        return Reader(source).result(d)

    @classmethod
    def from_json(cls, path: str | os.PathLike) -> Result:
        """Read and check a result written by `to_json`: a regular file of at most
        MAX_RESULT_BYTES and MAX_RESULT_VALUES JSON values (checked before it is parsed)."""
        from .reader import load_json  # the reader builds Results: imported when used

        arguments.path(path, "path", ResultError)
        name = os.fspath(path)
        return cls.from_dict(load_json(path), source=name)
