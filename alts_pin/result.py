"""`Result`: everything a plan produced, as typed parts; its JSON file, validated and atomic.

The parts are frozen dataclasses. They also read like the dicts they replaced
(`result.cost["total"]` is `result.cost.total`), so scripts written against the JSON keep working.
JSON is made and read here only: `to_dict` / `to_json` write the layout the files have always had,
`from_dict` / `from_json` check every field and raise `ResultError` naming the file and the field.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from .core.alts import Update
from .errors import ResultError


class _Part:
    """Read access by key, as on the dicts the JSON holds: `part["name"]`, `keys()`, `get`."""

    def __getitem__(self, key: str) -> object:
        if key not in self.keys():
            raise KeyError(key)
        return getattr(self, key)

    def keys(self) -> list[str]:
        return [f.name for f in fields(self)]  # type: ignore[arg-type]

    def get(self, key: str, default: object = None) -> object:
        return getattr(self, key) if key in self.keys() else default

    def to_dict(self) -> dict:
        return {k: _plain(getattr(self, k)) for k in self.keys()}


@dataclass(frozen=True)
class Cost(_Part):
    """Eq. (31) of the final policy: total, each term, and the demonstration's (LfD) total."""

    total: float
    terms: dict[str, float]
    initial: float


@dataclass(frozen=True)
class ViaError(_Part):
    """How far the plan passes one via point: max joint error (rad) and Cartesian (mm)."""

    t: float
    joint_rad: float
    cartesian_mm: float


@dataclass(frozen=True)
class Errors(_Part):
    """Via and goal errors in joint space (rad, max over joints) and Cartesian space (mm)."""

    vias: tuple[ViaError, ...]
    goal_rad: float
    goal_velocity: float
    goal_mm: float


@dataclass(frozen=True)
class ViaPoint(_Part):
    """A via point of the task: time (s), planned-joint values, position (m, world) or None."""

    t: float
    q: np.ndarray
    position: np.ndarray | None


@dataclass(frozen=True)
class HistoryEntry(Update, _Part):
    """One PI² update (the core's `Update`): cost after it, rollouts so far, basis event."""


@dataclass(frozen=True)
class LearnedBasis(_Part):
    """Kernel centres and widths on the phase axis, (D, Γ)."""

    centers: np.ndarray
    widths: np.ndarray


@dataclass(frozen=True)
class BasisTrial(_Part):
    """A basis tried by basis learning at `update`, its refit cost, and whether it was kept."""

    update: int
    centers: np.ndarray
    widths: np.ndarray
    cost_before: float
    cost_after: float
    kept: bool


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
    timing: dict = field(default_factory=dict)  # {"plan_s": seconds}
    versions: dict = field(default_factory=dict)
    urdf: str | None = None  # the URDF file for robots loaded from a path
    warnings: list[str] = field(default_factory=list)  # what the user should know, e.g. a joint
    # that cannot reach its via point

    def to_dict(self) -> dict:
        """The JSON layout: plain lists, numbers and strings, keys in field order."""
        return {f.name: _plain(getattr(self, f.name)) for f in fields(self)}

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
    def from_dict(cls, d: object, source: str = "result") -> Result:
        """A result from its JSON layout; ResultError names `source` and the first bad field."""
        return _Reader(source).result(d)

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


def _plain(value: object) -> object:
    """JSON-ready form of a part's value."""
    if isinstance(value, _Part):
        return value.to_dict()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    return value


class _Reader:
    """Checks a result's JSON field by field; each error names the file and the field."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, where: str, what: str) -> ResultError:
        return ResultError(f"{self.source} is not a valid alts-pin result: {where} {what}")

    def obj(self, d: object, where: str, keys: tuple[str, ...]) -> dict:
        if not isinstance(d, dict):
            raise self.fail(where or "the file", f"must be a JSON object, got {_kind(d)}")
        missing = [k for k in keys if k not in d]
        if missing:
            raise self.fail(where or "the file", f"lacks {', '.join(map(repr, missing))}")
        return d

    def num(self, v: object, where: str) -> float:
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise self.fail(where, f"must be a number, got {_kind(v)}")
        if not math.isfinite(v):
            raise self.fail(where, f"must be finite, got {v}")
        return float(v)

    def int_(self, v: object, where: str) -> int:
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.fail(where, f"must be a whole number, got {_kind(v)}")
        return v

    def typed(self, v: object, kind: type, where: str, optional: bool = False) -> object:
        if (
            (v is None and optional)
            or (isinstance(v, kind) and not isinstance(v, bool))
            or (kind is bool and isinstance(v, bool))
        ):
            return v
        raise self.fail(where, f"must be a {kind.__name__}, got {_kind(v)}")

    def array(self, v: object, where: str, shape: tuple[int | None, ...]) -> np.ndarray:
        try:
            arr = np.asarray(v, dtype=float)
        except (TypeError, ValueError):
            raise self.fail(where, "must be an array of numbers") from None
        ok = arr.ndim == len(shape) and all(
            n is None or n == m for n, m in zip(shape, arr.shape, strict=False)
        )
        if not ok:
            want = " × ".join("n" if n is None else str(n) for n in shape)
            raise self.fail(where, f"must have shape ({want}), got {arr.shape}")
        if not np.isfinite(arr).all():
            raise self.fail(where, "must hold finite numbers only")
        return arr

    def items(self, v: object, where: str) -> list:
        if not isinstance(v, list):
            raise self.fail(where, f"must be a list, got {_kind(v)}")
        return v

    # ---- the parts ---------------------------------------------------------------------------
    def cost(self, d: object) -> Cost:
        d = self.obj(d, "cost", ("total", "terms", "initial"))
        terms = d["terms"]
        if not isinstance(terms, dict):
            raise self.fail("cost.terms", f"must be a JSON object, got {_kind(terms)}")
        terms = {k: self.num(v, f"cost.terms.{k}") for k, v in terms.items()}
        return Cost(
            self.num(d["total"], "cost.total"), terms, self.num(d["initial"], "cost.initial")
        )

    def errors(self, d: object) -> Errors:
        d = self.obj(d, "errors", ("vias", "goal_rad", "goal_velocity", "goal_mm"))
        vias = []
        for k, e in enumerate(self.items(d["vias"], "errors.vias")):
            w = f"errors.vias[{k}]"
            e = self.obj(e, w, ("t", "joint_rad", "cartesian_mm"))
            vias.append(ViaError(*(self.num(e[n], f"{w}.{n}") for n in ViaError.__annotations__)))
        return Errors(
            tuple(vias),
            *(self.num(d[n], f"errors.{n}") for n in ("goal_rad", "goal_velocity", "goal_mm")),
        )

    def via(self, d: object, k: int, n_joints: int) -> ViaPoint:
        w = f"vias[{k}]"
        d = self.obj(d, w, ("t", "q", "position"))
        pos = None if d["position"] is None else self.array(d["position"], f"{w}.position", (3,))
        return ViaPoint(self.num(d["t"], f"{w}.t"), self.array(d["q"], f"{w}.q", (n_joints,)), pos)

    def entry(self, d: object, k: int) -> HistoryEntry:
        w = f"history[{k}]"
        d = self.obj(d, w, ("update", "cost", "rollouts", "basis_changed", "basis_event"))
        return HistoryEntry(
            self.int_(d["update"], f"{w}.update"),
            self.num(d["cost"], f"{w}.cost"),
            self.int_(d["rollouts"], f"{w}.rollouts"),
            self.typed(d["basis_changed"], bool, f"{w}.basis_changed"),
            self.typed(d["basis_event"], str, f"{w}.basis_event", optional=True),
        )

    def kernels(self, d: dict, where: str, n_joints: int) -> tuple[np.ndarray, np.ndarray]:
        c = self.array(d["centers"], f"{where}.centers", (n_joints, None))
        w = self.array(d["widths"], f"{where}.widths", c.shape)
        return c, w

    def trial(self, d: object, k: int, n_joints: int) -> BasisTrial:
        w = f"bases[{k}]"
        keys = ("update", "centers", "widths", "cost_before", "cost_after", "kept")
        d = self.obj(d, w, keys)
        return BasisTrial(
            self.int_(d["update"], f"{w}.update"),
            *self.kernels(d, w, n_joints),
            self.num(d["cost_before"], f"{w}.cost_before"),
            self.num(d["cost_after"], f"{w}.cost_after"),
            self.typed(d["kept"], bool, f"{w}.kept"),
        )

    def result(self, d: object) -> Result:
        required = tuple(f.name for f in fields(Result) if f.name in _REQUIRED)
        d = self.obj(d, "", required)
        names = self.items(d["joint_names"], "joint_names")
        n = len(names)
        t = self.array(d["t"], "t", (None,))
        traj = {k: self.array(d[k], k, (len(t), n)) for k in ("q", "qd", "qdd")}
        optional = {
            k: self.array(d[k], k, (len(t), n))
            for k in ("demo", "q_initial")
            if d.get(k) is not None
        }
        basis = self.obj(d["basis"], "basis", ("centers", "widths"))
        return Result(
            robot=self.typed(d["robot"], str, "robot"),
            frame=self.typed(d["frame"], str, "frame"),
            joint_names=[self.typed(x, str, f"joint_names[{k}]") for k, x in enumerate(names)],
            method=self.typed(d["method"], str, "method"),
            seed=self.int_(d["seed"], "seed"),
            config=self.typed(d["config"], dict, "config"),
            dt=self.num(d["dt"], "dt"),
            duration=self.num(d["duration"], "duration"),
            t=t,
            **traj,
            start=self.array(d["start"], "start", (n,)),
            goal=self.array(d["goal"], "goal", (n,)),
            vias=[self.via(v, k, n) for k, v in enumerate(self.items(d["vias"], "vias"))],
            ee_path=self.array(d["ee_path"], "ee_path", (len(t), 3)),
            cost=self.cost(d["cost"]),
            errors=self.errors(d["errors"]),
            history=[self.entry(h, k) for k, h in enumerate(self.items(d["history"], "history"))],
            basis=LearnedBasis(*self.kernels(basis, "basis", n)),
            bases=[
                self.trial(b, k, n) for k, b in enumerate(self.items(d.get("bases", []), "bases"))
            ],
            rollouts=self.int_(d.get("rollouts", 0), "rollouts"),
            timing=self.typed(d.get("timing", {}), dict, "timing"),
            versions=self.typed(d.get("versions", {}), dict, "versions"),
            urdf=self.typed(d.get("urdf"), str, "urdf", optional=True),
            warnings=[
                self.typed(x, str, f"warnings[{k}]")
                for k, x in enumerate(self.items(d.get("warnings", []), "warnings"))
            ],
            **optional,
        )


# Fields a result file must have; the others were added later and have defaults.
_REQUIRED = frozenset(
    "robot frame joint_names method seed config dt duration t q qd qdd start goal vias ee_path "
    "cost errors history basis".split()
)


def _kind(v: object) -> str:
    """How a JSON value reads in an error message."""
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true/false"
    if isinstance(v, str):
        return f"the text {v[:40]!r}"
    return {dict: "an object", list: "a list"}.get(type(v), type(v).__name__)
