"""Reading a result's JSON back: every field checked, each error naming the file and the field."""

from __future__ import annotations

import json
import math
import os
from dataclasses import fields

import numpy as np

from ..arguments import is_text
from ..collision_report import CollisionReport
from ..errors import ResultError
from ..files import read_bounded
from ..tasks import MAX_JOINTS, MAX_STEPS
from .parts import (
    BasisTrial,
    Cost,
    Errors,
    HistoryEntry,
    JointLimitsEntry,
    JointSpacePlan,
    LearnedBasis,
    Limits,
    Optimality,
    ViaError,
    ViaPoint,
)
from .record import Result

#: The largest result file read (a 20,000-step plan of 50 joints writes ~170 MB).
MAX_RESULT_BYTES = 256 * 2**20
#: The most JSON values it may hold (that plan has ~6 million numbers): what bounds the memory
#: of parsing it whatever its shape (~100 bytes per value at most, ~1 GB).
MAX_RESULT_VALUES = 10_000_000


def load_json(path: str | os.PathLike) -> object:
    """The JSON of a result file, read within its bounds; ResultError naming the file."""
    name = os.fspath(path)
    data = read_bounded(path, MAX_RESULT_BYTES, "result file", ResultError)
    # every value but the first of a list or an object follows a comma: this bounds them all
    values = data.count(b",") + data.count(b"[") + data.count(b"{") + 1
    if values > MAX_RESULT_VALUES:
        raise ResultError(
            f"{name} holds ~{values:,} JSON values; a result has at most {MAX_RESULT_VALUES:,}"
        )
    try:
        return json.loads(data.decode("utf-8"))
    except UnicodeDecodeError:
        raise ResultError(f"{name} is not an alts-pin result (not UTF-8 JSON text)") from None
    except json.JSONDecodeError as exc:
        raise ResultError(f"{name} is not an alts-pin result (bad JSON: {exc})") from None
    except RecursionError:
        raise ResultError(f"{name} is not an alts-pin result (JSON nested too deep)") from None
    except ValueError as exc:  # e.g. an integer of more digits than Python converts
        raise ResultError(f"{name} is not an alts-pin result ({exc})") from None


class Reader:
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
        try:
            x = float(v)
        except OverflowError:  # an integer beyond any float
            x = math.inf
        if not math.isfinite(x):
            raise self.fail(where, f"must be finite, got {_short(v)}")
        return x

    def int_(self, v: object, where: str) -> int:
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.fail(where, f"must be a whole number, got {_kind(v)}")
        if abs(v) >= 2**63:
            raise self.fail(where, f"must be below 2^63, got {_short(v)}")
        return v

    def typed(self, v: object, kind: type, where: str, optional: bool = False) -> object:
        if isinstance(v, str) and kind is str and not is_text(v):
            raise self.fail(where, "must be text, got a lone surrogate (no UTF-8 text)")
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
        except (TypeError, ValueError, OverflowError):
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
            nums = (self.num(e[n], f"{w}.{n}") for n in ("t", "joint_rad", "cartesian_mm"))
            deg = e.get("orientation_deg")
            deg = None if deg is None else self.num(deg, f"{w}.orientation_deg")
            vias.append(ViaError(*nums, deg, self.space(e.get("space", "joint"), f"{w}.space")))
        return Errors(
            tuple(vias),
            *(self.num(d[n], f"errors.{n}") for n in ("goal_rad", "goal_velocity", "goal_mm")),
        )

    def via(self, d: object, k: int, n_joints: int) -> ViaPoint:
        w = f"vias[{k}]"
        d = self.obj(d, w, ("t", "q", "position"))
        pos = None if d["position"] is None else self.array(d["position"], f"{w}.position", (3,))
        rot = d.get("rotation")
        rot = None if rot is None else self.array(rot, f"{w}.rotation", (3, 3))
        return ViaPoint(
            self.num(d["t"], f"{w}.t"),
            self.array(d["q"], f"{w}.q", (n_joints,)),
            pos,
            rot,
            self.space(d.get("space", "joint"), f"{w}.space"),
        )

    def space(self, v: object, where: str) -> str:
        v = self.typed(v, str, where)
        if v not in ("joint", "task"):
            raise self.fail(where, f"must be joint or task, got {v!r}")
        return v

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

    def optimality(self, d: object) -> Optimality | None:
        if d is None:  # written before the certificate existed
            return None
        keys = tuple(f.name for f in fields(Optimality) if f.name != "kind")
        later = ("acceleration", "smooth_bound", "smoothness", "gradient_norm")  # added later
        d = self.obj(d, "optimality", tuple(k for k in keys if k not in later))
        kind = self.typed(d.get("kind", "optimum"), str, "optimality.kind")
        if kind not in ("optimum", "local", "limited"):
            raise self.fail("optimality.kind", f"must be optimum, local or limited, got {kind!r}")
        values = {
            k: None if k in later and d.get(k) is None else self.num(d[k], f"optimality.{k}")
            for k in keys
        }
        return Optimality(**values, kind=kind)

    def joint_space(self, d: object) -> JointSpacePlan | None:
        if d is None:
            return None
        keys = tuple(f.name for f in fields(JointSpacePlan))
        d = self.obj(d, "joint_space", keys)
        return JointSpacePlan(*(self.num(d[k], f"joint_space.{k}") for k in keys))

    def limits(self, d: object) -> Limits | None:
        if d is None:  # results written before the limit check
            return None
        d = self.obj(d, "limits", ("ok", "joints"))
        out = []
        for k, j in enumerate(self.items(d["joints"], "limits.joints")):
            w = f"limits.joints[{k}]"
            j = self.obj(j, w, _LIMIT_FIELDS)
            present = (*_LIMIT_FIELDS, *(n for n in _LIMIT_TIMES if n in j))
            out.append(
                JointLimitsEntry(**{n: self.limit_field(n, j[n], f"{w}.{n}") for n in present})
            )
        return Limits(self.typed(d["ok"], bool, "limits.ok"), tuple(out))

    def limit_field(self, name: str, v: object, where: str) -> object:
        if name in ("joint", "worst"):
            return self.typed(v, str, where)
        if v is None and name in ("lower", "upper", "velocity_limit", "acceleration_limit"):
            return None  # not given, or unbounded (a continuous joint)
        if v is None and name in _LIMIT_TIMES:
            return None  # that limit is not given
        return self.num(v, where)

    def collisions(self, d: object) -> CollisionReport | None:
        if d is None:
            return None
        try:
            return CollisionReport.from_dict(d, "collisions")
        except ResultError as exc:
            raise ResultError(f"{self.source} is not a valid alts-pin result: {exc}") from None

    def result(self, d: object) -> Result:
        required = tuple(f.name for f in fields(Result) if f.name in _REQUIRED)
        d = self.obj(d, "", required)
        names = self.items(d["joint_names"], "joint_names")
        n = len(names)
        if n > MAX_JOINTS:
            raise self.fail("joint_names", f"names {n} joints; a plan has at most {MAX_JOINTS}")
        t = self.array(d["t"], "t", (None,))
        if len(t) > MAX_STEPS + 1:
            raise self.fail("t", f"has {len(t)} times; a plan has at most {MAX_STEPS + 1}")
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
            optimality=self.optimality(d.get("optimality")),
            limits=self.limits(d.get("limits")),
            ok=self.typed(d.get("ok"), bool, "ok", optional=True),
            urdf_sha256=self.typed(d.get("urdf_sha256"), str, "urdf_sha256", optional=True),
            best_update=None
            if d.get("best_update") is None
            else self.int_(d["best_update"], "best_update"),
            joint_space=self.joint_space(d.get("joint_space")),
            task=self.typed(d.get("task"), dict, "task", optional=True),
            collisions=self.collisions(d.get("collisions")),
            **optional,
        )


# Each limit's time of peak, added later: optional (files written before lack them).
_LIMIT_TIMES = ("position_t", "velocity_t", "acceleration_t")
_LIMIT_FIELDS = tuple(f.name for f in fields(JointLimitsEntry) if f.name not in _LIMIT_TIMES)

# Fields a result file must have; the others were added later and have defaults.
_REQUIRED = frozenset(
    "robot frame joint_names method seed config dt duration t q qd qdd start goal vias ee_path "
    "cost errors history basis".split()
)


def _short(v: object) -> str:
    text = repr(v)
    return text if len(text) <= 40 else f"{text[:37]}..."


def _kind(v: object) -> str:
    """How a JSON value reads in an error message."""
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true/false"
    if isinstance(v, str):
        return f"the text {v[:40]!r}"
    return {dict: "an object", list: "a list"}.get(type(v), type(v).__name__)
