"""Robots on Pinocchio: loading (`load_robot`), forward kinematics, Jacobians and IK.

The only module (with the viewer) that imports Pinocchio. Models are built kinematics-only
(~1 ms); meshes are read lazily, on first access of `Robot.visual_model` / `collision_model`.
Every configuration is a plain (nq,) array: all supported robots have nq == nv (1-DOF joints).
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
import pinocchio as pin

from .errors import IKError, RobotError, TaskError
from .urdfgen import GENERATORS

__all__ = ["KNOWN_ROBOTS", "ROBOTS_DIR", "Robot", "load_robot"]

#: Known robot names and their default end-effector frames.
KNOWN_ROBOTS: dict[str, str] = {"ur5": "tool0", "scara": "ee", "planar10": "ee"}

#: Committed URDFs of the generated robots (present in a source checkout / editable install).
ROBOTS_DIR = Path(__file__).resolve().parents[1] / "robots"

_REVOLUTE = {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"}
_TWO_PI = 2.0 * math.pi


@dataclass(eq=False)
class Robot:
    """A kinematic model with one end-effector frame; build it with `load_robot`."""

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
        fid = _frame_id(self.model, frame, self.name)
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
            with _c_stderr_captured() as log:
                if self.urdf_path is not None:
                    return pin.buildGeomFromUrdf(
                        self.model, str(self.urdf_path), kind, package_dirs=dirs
                    )
                return pin.buildGeomFromUrdfString(
                    self.model, self.urdf_xml, kind, package_dirs=dirs
                )
        except (ValueError, RuntimeError, OSError) as exc:
            why = _first_line(str(exc)) or _urdfdom_reason(log)
            raise RobotError(f"cannot load the geometry of {self.name}: {why}") from None


# ---- loading -----------------------------------------------------------------------------
def load_robot(
    name_or_path: str | os.PathLike[str],
    frame: str | None = None,
    package_dirs: Sequence[str | os.PathLike[str]] | None = None,
) -> Robot:
    """Load a known robot (`ur5`, `scara`, `planar10`) or any URDF file, kinematics only.

    Default frame: `tool0` for ur5, `ee` for scara/planar10, and for another URDF the last link
    (BODY frame) attached to the last joint of the kinematic chain. `package://` URIs resolve
    against `package_dirs`, then the file's folder and its parents.
    """
    extra = tuple(str(Path(d)) for d in (package_dirs or ()))
    key = str(name_or_path).lower() if isinstance(name_or_path, str) else None
    if key in KNOWN_ROBOTS:
        if key == "ur5":
            path, dirs = _ur5_urdf()
            model = _build_from_file(path)
            return _make_robot("ur5", model, frame or "tool0", path, (*extra, *dirs))
        path = ROBOTS_DIR / f"{key}.urdf"
        if path.is_file():
            model = _build_from_file(path)
            return _make_robot(key, model, frame or "ee", path, (*extra, str(ROBOTS_DIR)))
        # Non-editable install: robots/ is not shipped, the generator text is the same model.
        xml = GENERATORS[key]()
        model = _build_from_xml(xml, key)
        return _make_robot(key, model, frame or "ee", None, extra, xml)

    path = Path(name_or_path)
    text = str(name_or_path)
    looks_like_path = (
        not isinstance(name_or_path, str)
        or os.sep in text
        or "/" in text
        or path.suffix.lower() in (".urdf", ".xml")
        or path.exists()
    )
    if not looks_like_path:
        raise RobotError(
            f"unknown robot {text!r}: known robots are {', '.join(KNOWN_ROBOTS)} "
            "(or give the path of a URDF file)"
        )
    if not path.exists():
        raise RobotError(f"URDF file not found: {text}")
    if not path.is_file():
        raise RobotError(f"not a URDF file (a folder?): {text}")
    path = path.resolve()
    model = _build_from_file(path)
    parents = [str(p) for p in (path.parent, *list(path.parents)[1:3])]
    name = model.name or path.stem
    return _make_robot(name, model, frame or _last_frame(model), path, (*extra, *parents))


def _ur5_urdf() -> tuple[Path, tuple[str, ...]]:
    """Path of example-robot-data's UR5 URDF and its package folder, without loading meshes."""
    try:
        from example_robot_data.robots_loader import ROBOTS
        from example_robot_data.utils import getModelPath
    except ImportError as exc:
        raise RobotError(
            f"ur5 needs the package example-robot-data-loaders (pip install it): {exc}"
        ) from None
    loader = ROBOTS["ur5"]
    sub = os.path.join(loader.path, loader.urdf_subpath, loader.urdf_filename)
    try:
        model_path = getModelPath(sub)
    except OSError as exc:
        raise RobotError(f"example-robot-data's UR5 URDF not found: {exc}") from None
    # URDF meshes are package://example-robot-data/robots/..., so the package folder is ../..
    return Path(os.path.normpath(os.path.join(model_path, sub))), (
        os.path.normpath(os.path.join(model_path, "../..")),
    )


def _build_from_file(path: Path) -> pin.Model:
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise RobotError(f"malformed URDF {path}: not well-formed XML ({exc})") from None
    except OSError as exc:
        raise RobotError(f"cannot read URDF {path}: {exc.strerror or exc}") from None
    _check_root(root, str(path))
    with _c_stderr_captured() as log:
        try:
            return pin.buildModelFromUrdf(str(path))
        except (ValueError, RuntimeError) as exc:
            error = exc
    raise RobotError(f"malformed URDF {path}: {_urdfdom_reason(log) or error}")


def _build_from_xml(xml: str, name: str) -> pin.Model:
    _check_root(ET.fromstring(xml), name)
    with _c_stderr_captured() as log:
        try:
            return pin.buildModelFromXML(xml)
        except (ValueError, RuntimeError) as exc:
            error = exc
    raise RobotError(f"malformed URDF for {name}: {_urdfdom_reason(log) or error}")


def _check_root(root: ET.Element, where: str) -> None:
    if root.tag != "robot":
        raise RobotError(f"malformed URDF {where}: root element is <{root.tag}>, expected <robot>")


def _make_robot(
    name: str,
    model: pin.Model,
    frame: str,
    path: Path | None,
    package_dirs: tuple[str, ...],
    xml: str | None = None,
) -> Robot:
    if model.nq != model.nv:
        kinds = sorted({j.shortname() for j in model.joints if j.nq != j.nv})
        raise RobotError(
            f"{name}: nq = {model.nq} but nv = {model.nv} ({', '.join(kinds)}); continuous, "
            "spherical, planar and floating joints are not supported: use bounded revolute or "
            "prismatic joints"
        )
    if model.nq == 0:
        raise RobotError(f"{name}: the URDF has no movable joint")
    names: list[str] = []
    for jid in range(1, model.njoints):
        joint, jname = model.joints[jid], model.names[jid]
        names += [jname] if joint.nq == 1 else [f"{jname}[{i}]" for i in range(joint.nq)]
    fid = _frame_id(model, frame, name)
    return Robot(
        name=name,
        model=model,
        data=model.createData(),
        frame=frame,
        frame_id=fid,
        urdf_path=path,
        package_dirs=tuple(dict.fromkeys(package_dirs)),  # dedupe, keep order
        joint_names=tuple(names),
        lower=np.array(model.lowerPositionLimit, dtype=float),
        upper=np.array(model.upperPositionLimit, dtype=float),
        velocity_limit=np.array(model.velocityLimit, dtype=float),
        urdf_xml=xml,
    )


def _frame_id(model: pin.Model, frame: str, robot: str) -> int:
    # getFrameId returns nframes for an unknown name instead of failing: check first.
    if not model.existFrame(frame):
        links = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
        shown = links[-12:][::-1]
        more = f" and {len(links) - len(shown)} more" if len(links) > len(shown) else ""
        raise RobotError(
            f"{robot} has no frame {frame!r}; available frames include {', '.join(shown)}{more}"
        )
    return model.getFrameId(frame)


def _last_frame(model: pin.Model) -> str:
    """Name of the last BODY frame attached to the last joint (the tip of the last chain)."""
    last = model.njoints - 1
    bodies = [
        f.name for f in model.frames if f.type == pin.FrameType.BODY and f.parentJoint == last
    ]
    return bodies[-1] if bodies else model.frames[len(model.frames) - 1].name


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
@contextlib.contextmanager
def _c_stderr_captured() -> Iterator[list[str]]:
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


def _urdfdom_reason(log: list[str]) -> str:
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
