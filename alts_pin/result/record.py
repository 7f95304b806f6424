"""The `Result` record: its fields (the JSON layout, in order), writing it and reading it back."""

from __future__ import annotations

import html
import json
import os
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from ..errors import ResultError
from ..files import write_atomic
from .parts import (
    BasisTrial,
    Cost,
    Errors,
    HistoryEntry,
    LearnedBasis,
    Limits,
    Optimality,
    ViaPoint,
    _plain,
)
from .verdict import html as verdict_html

_ARRAYS = ("t", "q", "qd", "qdd", "start", "goal", "ee_path", "demo", "q_initial")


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

    def to_dict(self) -> dict:
        """The JSON layout: plain lists, numbers and strings, keys in field order."""
        return {f.name: _plain(getattr(self, f.name)) for f in fields(self)}

    def _repr_html_(self) -> str:
        """What a notebook shows for a result: the verdict and every warning first, then cost
        and errors."""
        title = f"<b>{html.escape(self.method)}</b> on {html.escape(self.robot)}, seed {self.seed}"
        vias = ", ".join(
            f"{v.joint_rad:.1e} rad / {v.cartesian_mm:.2f} mm" for v in self.errors.vias
        )
        return f"{title}{verdict_html(self)}cost {self.cost.total:.4e}; vias {vias}"

    def to_json(self, path: str | os.PathLike) -> Path:
        """Write the result as JSON, whole or not at all (`files.write_atomic`)."""
        return write_atomic(path, lambda fh: json.dump(self.to_dict(), fh, indent=1))

    @classmethod
    def from_dict(cls, d: object, source: str = "result") -> Result:
        """A result from its JSON layout; ResultError names `source` and the first bad field."""
        from .reader import Reader  # the reader builds Results: imported when used

        return Reader(source).result(d)

    @classmethod
    def from_json(cls, path: str | os.PathLike) -> Result:
        """Read and check a result written by `to_json`."""
        name = str(path)
        try:
            with open(path, encoding="utf-8") as fh:
                data = json.load(fh)
        except FileNotFoundError:
            raise ResultError(f"result file not found: {name}") from None
        except IsADirectoryError:
            raise ResultError(f"not a result file (a folder?): {name}") from None
        except UnicodeDecodeError:
            raise ResultError(f"{name} is not an alts-pin result (not JSON text)") from None
        except json.JSONDecodeError as exc:
            raise ResultError(f"{name} is not an alts-pin result (bad JSON: {exc})") from None
        return cls.from_dict(data, source=name)
