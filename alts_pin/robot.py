"""Robots on Pinocchio: configurations, forward kinematics, Jacobians, IK, lazy geometry models.

Build one with `alts_pin.urdf.load_robot`. Models are kinematics-only (~1 ms); meshes are read
lazily, on first access of `Robot.visual_model` / `collision_model`. A configuration is a plain
(nq,) array of angles (rad) and displacements (m), one number per movable joint in Pinocchio's
order. Pinocchio's own configuration differs in two ways, converted here at the edges
(`model_q`, `angles`): a continuous joint is (cos θ, sin θ) there, and a mimic joint, which
Pinocchio sees as a free joint, is set from its master (q = multiplier · q_master + offset).
Pinocchio is imported here, in ik.py, chains.py and urdf.py, and by the viewer.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
import pinocchio as pin

from . import ik as ik_mod
from . import meshes, urdfdoc
from .chains import frame_id_of
from .errors import RobotError, TaskError

__all__ = ["Mimic", "Robot", "c_stderr_captured", "frame_id_of", "urdfdom_reason"]

_REVOLUTE = {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"}
#: Continuous joints: nq = 2 (cos θ, sin θ), nv = 1.
CONTINUOUS = {
    "JointModelRUBX",
    "JointModelRUBY",
    "JointModelRUBZ",
    "JointModelRevoluteUnboundedUnaligned",
}


@dataclass(frozen=True)
class Mimic:
    """A URDF `<mimic>`: `joint` follows `master` as q = multiplier · q_master + offset."""

    joint: str
    master: str
    multiplier: float = 1.0
    offset: float = 0.0


@dataclass(eq=False)
class Robot:
    """A kinematic model with one end-effector frame; build it with `urdf.load_robot`.

    `builtin` is the built-in name (`ur5`, `scara`, `planar10`) or None for a user's URDF;
    `default_joints` are the joints a task plans by default (the movable joints from the base
    to `frame`, mimic joints excepted); `mimic` lists the joints that follow another.
    """

    name: str
    model: pin.Model = field(repr=False)
    data: pin.Data = field(repr=False)
    frame: str
    frame_id: int
    urdf_path: Path | None
    package_dirs: tuple[str, ...] = field(repr=False)
    joint_names: tuple[str, ...] = field(repr=False)
    lower: np.ndarray = field(repr=False)
    upper: np.ndarray = field(repr=False)
    velocity_limit: np.ndarray = field(repr=False)
    # The checked URDF text the model was built from (`urdfdoc`): the geometry models are built
    # from it too, never from the file again.
    urdf_xml: str | None = field(default=None, repr=False)
    builtin: str | None = None
    mimic: tuple[Mimic, ...] = field(default=(), repr=False)
    default_joints: tuple[str, ...] = field(default=(), repr=False)
    urdf_sha256: str | None = field(default=None, repr=False)  # of the URDF bytes as read

    def __post_init__(self) -> None:
        joints = list(self.model.joints)[1:]
        if len(joints) != len(self.joint_names) or self.model.nv != len(joints):
            raise RobotError(f"{self.name}: one configuration number per 1-DOF joint expected")
        kinds = [j.shortname() for j in joints]
        self._revolute = np.array([k in _REVOLUTE or k in CONTINUOUS for k in kinds], dtype=bool)
        self._continuous = np.array([k in CONTINUOUS for k in kinds], dtype=bool)
        # Index maps between our angles (one per joint) and Pinocchio's q (cos/sin pairs).
        self._q_at = np.array([j.idx_q for j in joints], dtype=int)
        self._cont = np.flatnonzero(self._continuous)
        self._plain = np.flatnonzero(~self._continuous)
        idx = {n: k for k, n in enumerate(self.joint_names)}
        self._mimic_idx = np.array([idx[m.joint] for m in self.mimic], dtype=int)
        self._master_idx = np.array([idx[m.master] for m in self.mimic], dtype=int)
        self._mimic_mul = np.array([m.multiplier for m in self.mimic], dtype=float)
        self._mimic_off = np.array([m.offset for m in self.mimic], dtype=float)
        if not self.default_joints:
            self.default_joints = self.free_joints

    # ---- basic facts ---------------------------------------------------------------------
    @property
    def nq(self) -> int:
        """Number of joint values in a configuration (Pinocchio's own count is `model.nq`)."""
        return len(self.joint_names)

    @property
    def revolute(self) -> np.ndarray:
        """Boolean mask (nq,) of revolute components (angles that may be shifted by 2π)."""
        return self._revolute.copy()

    @property
    def continuous(self) -> np.ndarray:
        """Boolean mask (nq,) of continuous joints (revolute without limits)."""
        return self._continuous.copy()

    @property
    def free_joints(self) -> tuple[str, ...]:
        """The joints that can be planned: every joint but the mimic ones."""
        mimics = {m.joint for m in self.mimic}
        return tuple(n for n in self.joint_names if n not in mimics)

    def neutral(self) -> np.ndarray:
        """Pinocchio's neutral configuration, clipped into the limits: zero for every joint kind
        we load (revolute, prismatic, continuous), so the held configuration itself."""
        return self.default_q_fixed()

    def middle(self) -> np.ndarray:
        """The middle of each joint's limits (0 where a limit is infinite)."""
        finite = np.isfinite(self.lower) & np.isfinite(self.upper)
        mid = np.zeros(self.nq)
        mid[finite] = 0.5 * (self.lower[finite] + self.upper[finite])
        return self.follow_mimic(mid)

    def default_q_fixed(self) -> np.ndarray:
        """The configuration holding the joints a task does not plan: 0 clipped into the limits."""
        return self.follow_mimic(np.clip(np.zeros(self.nq), self.lower, self.upper))

    # ---- configurations ------------------------------------------------------------------
    def follow_mimic(self, q: np.ndarray) -> np.ndarray:
        """`q` (..., nq) with every mimic joint set from its master (a copy if one changes)."""
        if not self.mimic:
            return q
        q = np.array(q, dtype=float)
        q[..., self._mimic_idx] = self._mimic_mul * q[..., self._master_idx] + self._mimic_off
        return q

    def model_q(self, q: object) -> np.ndarray:
        """Pinocchio's configuration(s) (..., model.nq) of joint values (..., nq): continuous
        joints as (cos, sin), mimic joints from their master. What `pin.*` functions take."""
        arr = self.follow_mimic(np.asarray(q, dtype=float))
        if not self._cont.size:
            return arr
        out = np.empty((*arr.shape[:-1], self.model.nq))
        out[..., self._q_at[self._plain]] = arr[..., self._plain]
        theta = arr[..., self._cont]
        out[..., self._q_at[self._cont]] = np.cos(theta)
        out[..., self._q_at[self._cont] + 1] = np.sin(theta)
        return out

    def angles(self, qm: object) -> np.ndarray:
        """Joint values (..., nq) of Pinocchio configuration(s) (..., model.nq)."""
        arr = np.asarray(qm, dtype=float)
        if not self._cont.size:
            return arr.copy()
        out = np.empty((*arr.shape[:-1], self.nq))
        out[..., self._plain] = arr[..., self._q_at[self._plain]]
        at = self._q_at[self._cont]
        out[..., self._cont] = np.arctan2(arr[..., at + 1], arr[..., at])
        return out

    def full_configurations(
        self, joints: Sequence[str], values: object, q_fixed: object = None
    ) -> np.ndarray:
        """Full configurations (..., nq) from values (..., D) of the named `joints`.

        The other joints stay at `q_fixed` (nq,), by default at `default_q_fixed()`; mimic
        joints follow their master.
        """
        arr = np.asarray(values, dtype=float)
        names = list(joints)
        if arr.ndim == 0 or arr.shape[-1] != len(names):
            raise TaskError(
                f"expected {len(names)} planned joint values ({', '.join(names)}), "
                f"got shape {arr.shape}"
            )
        idx = self.joint_indices(names)
        base = self.default_q_fixed() if q_fixed is None else self.check_q(q_fixed)
        out = np.broadcast_to(base, (*arr.shape[:-1], self.nq)).copy()
        out[..., idx] = arr
        return self.follow_mimic(out)

    def posture(self, values: object, joints: Sequence[str] | None = None, base: object = None):
        """A full configuration (nq,) from nq values, from values of `joints`, or from a
        {joint name: value} mapping; the other joints from `base` (default
        `default_q_fixed()`), mimic joints from their master. TaskError names what is expected.
        """
        q = self.default_q_fixed() if base is None else self.check_q(base)
        mapping = isinstance(values, Mapping)
        try:
            arr = np.array(list(values.values()) if mapping else values, dtype=float)
        except (TypeError, ValueError):
            raise TaskError(f"joint values must be numbers, got {values!r}") from None
        if arr.ndim != 1:
            raise TaskError(f"expected a list of joint values, got shape {arr.shape}")
        if mapping:
            names = list(values)
        elif arr.size == self.nq:
            names = list(self.joint_names)
        elif joints is not None and arr.size == len(joints):
            names = list(joints)
        else:
            some = f"{len(joints)} planned ({', '.join(joints)}) or " if joints else ""
            raise TaskError(
                f"expected {some}{self.nq} joint values ({', '.join(self.joint_names)}), "
                f"got {arr.size}"
            )
        q[self.joint_indices(names)] = arr
        return self.follow_mimic(self.check_q(q))

    def joint_indices(self, names: Sequence[str]) -> np.ndarray:
        """Configuration indices of the named joints, in the given order (TaskError if unknown)."""
        idx = []
        for n in names:
            if n not in self.joint_names:
                raise TaskError(
                    f"{self.name} has no joint {n!r}; its joints are {', '.join(self.joint_names)}"
                )
            idx.append(self.joint_names.index(n))
        return np.asarray(idx, dtype=int)

    def check_plannable(self, names: Sequence[str]) -> None:
        """TaskError if one of the named joints mimics another (it cannot move on its own)."""
        for m in self.mimic:
            if m.joint in names:
                raise TaskError(
                    f"{self.name}: joint {m.joint!r} mimics {m.master!r} and follows it; "
                    f"plan {m.master!r} instead"
                )

    def random_q(self, rng: np.random.Generator | None = None) -> np.ndarray:
        """A configuration drawn uniformly within the limits (±π where a limit is infinite)."""
        rng = np.random.default_rng() if rng is None else rng
        lo, hi = self.sampling_box()
        return self.follow_mimic(lo + rng.random(self.nq) * (hi - lo))

    def sampling_box(self) -> tuple[np.ndarray, np.ndarray]:
        """The limits, with ±π where a limit is infinite (continuous joints): where IK restarts."""
        lo = np.where(np.isfinite(self.lower), self.lower, -math.pi)
        hi = np.where(np.isfinite(self.upper), self.upper, math.pi)
        return lo, hi

    # ---- validation ----------------------------------------------------------------------
    def check_q(self, q: object) -> np.ndarray:
        """`q` as a float (nq,) array; TaskError on a wrong length or a non-finite value."""
        arr = np.asarray(q, dtype=float)
        if arr.ndim != 1 or arr.shape[0] != self.nq:
            got = arr.shape[0] if arr.ndim == 1 else f"an array of shape {arr.shape}"
            raise TaskError(
                f"{self.name}: expected {self.nq} joint values ({', '.join(self.joint_names)}), "
                f"got {got}"
            )
        bad = ~np.isfinite(arr)
        if bad.any():
            j = int(np.flatnonzero(bad)[0])
            raise TaskError(
                f"{self.name}: joint values must be finite, got {self.joint_names[j]} = {arr[j]}"
            )
        return arr.copy()

    # ---- kinematics ----------------------------------------------------------------------
    def frame_placement(self, frame: str, q: object = None) -> pin.SE3:
        """Placement in the world of any frame of the model at `q` (default: neutral)."""
        fid = frame_id_of(self.model, frame, self.name)
        qq = pin.neutral(self.model) if q is None else self.model_q(self.check_q(q))
        pin.framesForwardKinematics(self.model, self.data, qq)
        return self.data.oMf[fid].copy()

    def fk(self, q: object) -> pin.SE3:
        """Placement of the end-effector frame in the world at configuration `q`."""
        pin.framesForwardKinematics(self.model, self.data, self.model_q(self.check_q(q)))
        return self.data.oMf[self.frame_id].copy()

    def __repr__(self) -> str:
        where = self.builtin or (self.urdf_path.name if self.urdf_path else "URDF text")
        return f"Robot({self.name!r}, {self.nq} joints, frame {self.frame!r}, from {where})"

    def position(self, q: object) -> np.ndarray:
        """End-effector position (3,) in the world, metres."""
        return self.fk(q).translation.copy()

    def positions(self, Q: object) -> np.ndarray:
        """End-effector positions (M, 3) for an (M, nq) array of configurations."""
        arr = np.asarray(Q, dtype=float)
        if arr.ndim != 2:
            raise TaskError(f"{self.name}: expected an (M, {self.nq}) array, got shape {arr.shape}")
        return np.array([self.position(q) for q in arr]).reshape(len(arr), 3)

    def jacobian(self, q: object) -> np.ndarray:
        """Frame Jacobian (6, nq) d(v, ω)/dq, LOCAL_WORLD_ALIGNED (world axes); a mimic joint's
        motion counts in its master's column (its own column is zero)."""
        pin.computeJointJacobians(self.model, self.data, self.model_q(self.check_q(q)))
        pin.updateFramePlacement(self.model, self.data, self.frame_id)
        J = pin.getFrameJacobian(self.model, self.data, self.frame_id, pin.LOCAL_WORLD_ALIGNED)
        return self.with_mimic_columns(np.array(J))

    def with_mimic_columns(self, J: np.ndarray) -> np.ndarray:
        """Pinocchio's Jacobian (rows, nv) as the derivative in our joint values (mimic moved
        into the master's column); unchanged without mimic joints."""
        if not self.mimic:
            return J
        J = J.copy()
        for k, master, mul in zip(self._mimic_idx, self._master_idx, self._mimic_mul, strict=True):
            J[:, master] += mul * J[:, k]
            J[:, k] = 0.0
        return J

    def ik(
        self,
        target: object,
        q0: object = None,
        rng: np.random.Generator | None = None,
        *,
        joints: Sequence[str] | None = None,
        seeds: Sequence[object] = (),
        tol: float = 1e-9,
        max_iter: int = 300,
        restarts: int = 20,
        damping: float = 1e-10,
    ) -> np.ndarray:
        """Configuration (nq,) putting the frame at `target`: a 3-vector (position) or an SE3.

        Damped least squares moving only `joints` (default: all but mimic joints), the others
        held at `q0` (default neutral). Tried from `q0`, then from each of `seeds` (postures,
        nq values), the neutral posture and the middle of the limits, then from `restarts`
        configurations drawn from `rng` (default seeded 0). Stops at an error norm below `tol`
        (m; for an SE3 the norm of log6); revolute angles are shifted by 2π into the limits,
        nearest `q0`. IKError says how far the best attempt stayed, and whether the point lies
        beyond the chain's reach.
        """
        return ik_mod.solve(self, target, q0, rng, joints, seeds, tol, max_iter, restarts, damping)

    # ---- geometry (lazy: reads meshes) ---------------------------------------------------
    @cached_property
    def visual_model(self) -> pin.GeometryModel:
        """Visual geometry (meshes resolved against `package_dirs`), loaded on first use."""
        return self._geometry(pin.GeometryType.VISUAL)

    @cached_property
    def collision_model(self) -> pin.GeometryModel:
        """Collision geometry, loaded on first use."""
        return self._geometry(pin.GeometryType.COLLISION)

    def _geometry(self, kind: pin.GeometryType) -> pin.GeometryModel:
        """The geometry of the checked URDF text; every mesh found and bounded first, a failure
        naming the mesh and the reason (`meshes`)."""
        text = self.urdf_xml
        if text is None and self.urdf_path is not None:  # a Robot built by hand from a file
            text = urdfdoc.read(self.urdf_path).text
        refs = meshes.references(text, kind == pin.GeometryType.VISUAL)
        dirs = meshes.search_dirs(self.package_dirs, self.urdf_path, refs)
        files = meshes.check(refs, dirs, self.name)
        try:
            with c_stderr_captured() as log:
                return pin.buildGeomFromUrdfString(self.model, text, kind, package_dirs=dirs)
        except (ValueError, RuntimeError, OSError) as exc:
            raise meshes.failure(self.name, exc, urdfdom_reason(log), refs, files) from None


# ---- urdfdom writes its parse errors to the C-level stderr: capture them -----------------
# Here, not in urdf.py: the lazy geometry models parse the URDF again (urdf.py and viz use it).
@contextlib.contextmanager
def c_stderr_captured() -> Iterator[list[str]]:
    """Redirect file descriptor 2 while Pinocchio parses; yields a list filled with the text."""
    log: list[str] = []
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError, AttributeError):
        yield log  # no usable fd 2 (embedded interpreter): nothing to capture
        return
    try:
        tmp = tempfile.TemporaryFile()
    except OSError:  # no descriptor or temporary folder left (TMPDIR gone): the parse still runs
        os.close(saved)
        yield log
        return
    with tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield log
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            log.append(tmp.read().decode("utf-8", errors="replace"))


def urdfdom_reason(log: list[str]) -> str:
    """The `Error: ...` lines urdfdom printed, joined on one line."""
    text = "".join(log)
    reasons = [
        line.split("Error:", 1)[1].strip()
        for line in text.splitlines()
        if line.strip().startswith("Error:")
    ]
    return "; ".join(r for r in reasons if r)
