"""`Result`: everything a plan produced, and its JSON file (written atomically)."""

import json
import os
import tempfile
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np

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
    vias: list[dict]  # {"t", "q", "position" or None}
    ee_path: np.ndarray
    cost: dict  # {"total": float, "terms": {term: float}, "initial": float}
    errors: dict  # via and goal errors, joint space (rad) and Cartesian (mm)
    history: list[dict]
    basis: dict  # {"centers", "widths"} as learned, (D, Γ) lists
    bases: list[dict] = field(default_factory=list)  # every basis tried by basis learning
    demo: np.ndarray | None = None  # the demonstration on the grid, (N+1, D)
    q_initial: np.ndarray | None = None  # the LfD policy before learning, (N+1, D)
    rollouts: int = 0
    timing: dict = field(default_factory=dict)
    versions: dict = field(default_factory=dict)
    urdf: str | None = None  # the URDF file for robots loaded from a path
    warnings: list[str] = field(default_factory=list)  # what the user should know, e.g. a joint
    # that cannot reach its via point

    def to_dict(self) -> dict:
        d = asdict(self)
        for k in _ARRAYS:
            if d[k] is not None:
                d[k] = np.asarray(d[k]).tolist()
        return d

    def to_json(self, path: str | os.PathLike) -> Path:
        """Write the result as JSON: a temporary file in the same folder, then a rename."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
        try:
            with os.fdopen(fd, "w") as fh:
                json.dump(self.to_dict(), fh, indent=1)
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        return path

    @classmethod
    def from_dict(cls, d: dict) -> "Result":
        names = {f.name for f in fields(cls)}
        kw = {k: v for k, v in d.items() if k in names}
        for k in _ARRAYS:
            if kw.get(k) is not None:
                kw[k] = np.asarray(kw[k], dtype=float)
        return cls(**kw)

    @classmethod
    def from_json(cls, path: str | os.PathLike) -> "Result":
        """Read a result written by `to_json`."""
        with open(path) as fh:
            return cls.from_dict(json.load(fh))
