"""The `Result` record: its fields (the JSON layout, in order), writing it and reading it back."""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from .. import arguments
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

    def to_dict(self) -> dict:
        """The JSON layout: plain lists, numbers and strings, keys in field order."""
        return {f.name: _plain(getattr(self, f.name)) for f in fields(self)}

    def _repr_html_(self) -> str:
        """What a notebook shows for a result: the verdict first, then cost and errors."""
        verdict = {True: "ok", False: "NOT OK", None: "not checked"}[self.ok]
        bad = [j for j in (self.limits.joints if self.limits else ()) if not j.ok]
        lines = [
            f"<b>{self.method}</b> on {self.robot}, seed {self.seed}: <b>{verdict}</b>",
            f"cost {self.cost.total:.4e}; vias "
            + ", ".join(
                f"{v.joint_rad:.1e} rad / {v.cartesian_mm:.2f} mm" for v in self.errors.vias
            ),
            *(f"limit: {j.joint} {j.worst} {j.ratio:.2f}× at {j.t:.2f} s" for j in bad),
            *(f"warning: {w}" for w in self.warnings),
        ]
        return "<br>".join(lines)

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
