"""Robots on Pinocchio: forward kinematics, Jacobians, IK, limits and lazy geometry models.

Build one with `alts_pin.urdf.load_robot`. Models are kinematics-only (~1 ms); meshes are read
lazily, on first access of `Robot.visual_model` / `collision_model`. Every configuration is a
plain (nq,) array: all supported robots have nq == nv (1-DOF joints). With urdf.py (and the
viewer), the only module that imports Pinocchio.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import tempfile
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
import pinocchio as pin

from .errors import IKError, RobotError, TaskError

__all__ = ["Robot", "c_stderr_captured", "frame_id_of", "urdfdom_reason"]

_REVOLUTE = {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"}
_TWO_PI = 2.0 * math.pi


@dataclass(eq=False)
class Robot:
    """A kinematic model with one end-effector frame; build it with `urdf.load_robot`."""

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
    # URDF text when the model was built from memory (no file), for the lazy geometry models.
    urdf_xml: str | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        revolute = np.zeros(self.model.nq, dtype=bool)
        for joint in list(self.model.joints)[1:]:
            if joint.shortname() in _REVOLUTE:
                revolute[joint.idx_q] = True
        self._revolute = revolute

    # ---- basic facts ---------------------------------------------------------------------
    @property
    def nq(self) -> int:
        """Number of configuration components (== nv for every supported robot)."""
        return self.model.nq

    @property
    def revolute(self) -> np.ndarray:
        """Boolean mask (nq,) of revolute components (angles that may be shifted by 2π)."""
        return self._revolute.copy()

    def neutral(self) -> np.ndarray:
        """Pinocchio's neutral configuration (zeros for our robots), clipped into the limits."""
        return np.clip(pin.neutral(self.model), self.lower, self.upper)

    def default_q_fixed(self) -> np.ndarray:
        """The configuration holding the joints a task does not plan: 0 clipped into the limits."""
        return np.clip(np.zeros(self.nq), self.lower, self.upper)

    def full_configurations(
        self, joints: Sequence[str], values: object, q_fixed: object = None
    ) -> np.ndarray:
        """Full configurations (..., nq) from values (..., D) of the named `joints`.

        The other joints stay at `q_fixed` (nq,), by default at `default_q_fixed()`.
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
        return out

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

    def random_q(self, rng: np.random.Generator | None = None) -> np.ndarray:
        """A configuration drawn uniformly within the limits (±π where a limit is infinite)."""
        rng = np.random.default_rng() if rng is None else rng
        lo, hi = self._sampling_box()
        return lo + rng.random(self.nq) * (hi - lo)

    def _sampling_box(self) -> tuple[np.ndarray, np.ndarray]:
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
        qq = pin.neutral(self.model) if q is None else self.check_q(q)
        pin.framesForwardKinematics(self.model, self.data, qq)
        return self.data.oMf[fid].copy()

    def fk(self, q: object) -> pin.SE3:
        """Placement of the end-effector frame in the world at configuration `q`."""
        pin.framesForwardKinematics(self.model, self.data, self.check_q(q))
        return self.data.oMf[self.frame_id].copy()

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
        """Frame Jacobian (6, nv), LOCAL_WORLD_ALIGNED: rows v (3) then ω (3), in world axes."""
        pin.computeJointJacobians(self.model, self.data, self.check_q(q))
        pin.updateFramePlacement(self.model, self.data, self.frame_id)
        return np.array(
            pin.getFrameJacobian(self.model, self.data, self.frame_id, pin.LOCAL_WORLD_ALIGNED)
        )

    # ---- inverse kinematics --------------------------------------------------------------
    def ik(
        self,
        target: object,
        q0: object = None,
        rng: np.random.Generator | None = None,
        *,
        joints: Sequence[str] | None = None,
        tol: float = 1e-9,
        max_iter: int = 300,
        restarts: int = 20,
        damping: float = 1e-10,
    ) -> np.ndarray:
        """Configuration (nq,) putting the frame at `target`: a 3-vector (position) or an SE3.

        Damped least squares from `q0` (default neutral), stopping when the error norm (metres;
        for an SE3 the norm of log6) is below `tol`; only `joints` move (default all). Revolute
        angles are then shifted by 2π into the limits, nearest the seed, and limits are checked;
        failures restart from configurations drawn from `rng` (default seeded 0). IKError says
        how far the best attempt stayed.
        """
        is_pose = isinstance(target, pin.SE3)
        goal = target.copy() if is_pose else _check_point(target, f"{self.name} IK target")
        active = np.arange(self.nq) if joints is None else self.joint_indices(joints)
        seed = self.neutral() if q0 is None else self.check_q(q0)
        rng = np.random.default_rng(0) if rng is None else rng
        lo, hi = self._sampling_box()

        best_q, best_err = seed, math.inf
        for attempt in range(restarts + 1):
            start = seed.copy()
            if attempt > 0:
                start[active] = lo[active] + rng.random(active.size) * (hi[active] - lo[active])
            q = self._dls(start, goal, is_pose, active, tol, max_iter, damping)
            q = self._into_limits(q, seed)  # nearest the caller's seed: stay on its branch
            err = self._ik_error(q, goal, is_pose)
            if err < best_err:
                best_q, best_err = q, err
            # Wrapping by 2π and clipping a rounding slack may cost a few ulps: allow for them.
            if err <= tol * (1 + 1e-6) + 1e-14:
                return q
        raise IKError(self._ik_failure(goal, is_pose, best_q, restarts + 1))

    def _residual(
        self, q: np.ndarray, goal: object, is_pose: bool, active: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Error vector e and its Jacobian de/dq over the active joints."""
        # computeJointJacobians also runs the forward kinematics; computeFrameJacobian left
        # data.oMi stale here, so the frame placement lagged one iteration behind.
        pin.computeJointJacobians(self.model, self.data, q)
        M = pin.updateFramePlacement(self.model, self.data, self.frame_id)
        if is_pose:
            J = pin.getFrameJacobian(self.model, self.data, self.frame_id, pin.LOCAL)
            iMd = M.actInv(goal)
            e = -pin.log6(iMd).vector  # error of the current pose, in the local frame
            J = pin.Jlog6(iMd.inverse()) @ J
        else:
            J = pin.getFrameJacobian(self.model, self.data, self.frame_id, pin.LOCAL_WORLD_ALIGNED)
            J = J[:3]
            e = M.translation - goal
        return e, J[:, active]

    def _dls(self, q, goal, is_pose, active, tol, max_iter, damping) -> np.ndarray:
        q = q.copy()
        best, since = math.inf, 0
        v = np.zeros(self.model.nv)
        for _ in range(max_iter):
            e, J = self._residual(q, goal, is_pose, active)
            err = float(np.linalg.norm(e))
            if err <= tol:
                break
            # Stop an attempt that no longer improves (unreachable target, local minimum).
            if err < best * (1 - 1e-6):
                best, since = err, 0
            else:
                since += 1
                if since >= 25:
                    break
            # Levenberg-Marquardt-like damping: strong far from the target (robust near
            # singularities), vanishing close to it (quadratic convergence).
            lam = damping + 1e-3 * err * err
            JJt = J @ J.T + lam * np.eye(J.shape[0])
            dq = -J.T @ np.linalg.solve(JJt, e)
            step = float(np.linalg.norm(dq))
            if step > 0.5:  # rad (or m): keep each step in the linear regime
                dq *= 0.5 / step
            v[:] = 0.0
            v[active] = dq
            q = pin.integrate(self.model, q, v)
        return q

    def _into_limits(self, q: np.ndarray, seed: np.ndarray) -> np.ndarray:
        """Shift revolute angles by 2π multiples into the limits (nearest the seed), then clip."""
        q = q.copy()
        slack = 1e-10
        for j in np.flatnonzero(self._revolute):
            lo, hi = self.lower[j], self.upper[j]
            if not (np.isfinite(lo) and np.isfinite(hi)):
                continue
            kmin = math.ceil((lo - slack - q[j]) / _TWO_PI)
            kmax = math.floor((hi + slack - q[j]) / _TWO_PI)
            if kmin <= kmax:
                k = min(max(round((seed[j] - q[j]) / _TWO_PI), kmin), kmax)
                q[j] += k * _TWO_PI
        # Clipping moves q only by the slack, or (out of limits) makes the error visible.
        return np.clip(q, self.lower, self.upper)

    def _ik_error(self, q: np.ndarray, goal: object, is_pose: bool) -> float:
        pin.framesForwardKinematics(self.model, self.data, q)
        M = self.data.oMf[self.frame_id]
        if is_pose:
            return float(np.linalg.norm(pin.log6(M.actInv(goal)).vector))
        return float(np.linalg.norm(M.translation - goal))

    def _ik_failure(self, goal: object, is_pose: bool, q: np.ndarray, attempts: int) -> str:
        M = self.fk(q)
        where = goal.translation if is_pose else goal
        dist = np.linalg.norm(M.translation - where) * 1e3
        msg = (
            f"IK for {self.name} (frame {self.frame}): no configuration within the joint limits "
            f"reaches ({', '.join(f'{x * 1e3:.2f}' for x in where)}) mm; the best of {attempts} "
            f"attempts stayed {dist:.3f} mm away"
        )
        if is_pose:
            angle = np.degrees(np.linalg.norm(pin.log3(M.rotation.T @ goal.rotation)))
            msg += f" and {angle:.3f}° in orientation"
        return msg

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
        dirs = list(self.package_dirs)
        try:
            with c_stderr_captured() as log:
                if self.urdf_path is not None:
                    return pin.buildGeomFromUrdf(
                        self.model, str(self.urdf_path), kind, package_dirs=dirs
                    )
                return pin.buildGeomFromUrdfString(
                    self.model, self.urdf_xml, kind, package_dirs=dirs
                )
        except (ValueError, RuntimeError, OSError) as exc:
            why = _first_line(str(exc)) or urdfdom_reason(log)
            raise RobotError(f"cannot load the geometry of {self.name}: {why}") from None


# ---- shared with urdf.py (which imports this module, never the reverse) ------------------
def frame_id_of(model: pin.Model, frame: str, robot: str) -> int:
    """Id of the named frame of `model`; RobotError listing the available frames if absent."""
    # getFrameId returns nframes for an unknown name instead of failing: check first.
    if not model.existFrame(frame):
        links = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
        shown = links[-12:][::-1]
        more = f" and {len(links) - len(shown)} more" if len(links) > len(shown) else ""
        raise RobotError(
            f"{robot} has no frame {frame!r}; available frames include {', '.join(shown)}{more}"
        )
    return model.getFrameId(frame)


def _check_point(p: object, what: str) -> np.ndarray:
    arr = np.asarray(p, dtype=float)
    if arr.shape != (3,):
        raise TaskError(
            f"{what}: expected 3 Cartesian coordinates (x, y, z) in m, got shape {arr.shape}"
        )
    if not np.isfinite(arr).all():
        raise TaskError(f"{what}: coordinates must be finite, got {arr.tolist()}")
    return arr.copy()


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
    with tempfile.TemporaryFile() as tmp:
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


def _first_line(text: str) -> str:
    return text.strip().splitlines()[0] if text.strip() else ""
