"""Signed distances of a robot's capsules to the obstacles and to each other, batched, with their
Jacobians: what the clearance cost term and a sequential QP read (`Clearance`).

Distances are in metres, positive apart, negative in overlap (the depth, for two capsules
exactly: the segments' distance minus both radii; for a box, the capsule axis's deepest point in
the box's distance field minus the radius). The capsules hold the robot's collision geometry
(alts_pin/capsules.py), so a distance here never exceeds the geometry's own. Rollouts never touch
Pinocchio: forward kinematics is batched in numpy (alts_pin/kinematics.py).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .capsules import LinkCapsule
from .errors import TaskError
from .kinematics import BatchKinematics
from .obstacles import Obstacle, obstacle_label
from .pairs import REACH, Pair, candidate_pairs, keep_apart
from .proximity import CapsulePairs, robot_capsules
from .robot import Robot
from .tasks import Task

__all__ = ["CHECKED_STEPS", "DEFAULT_MARGIN", "Clearance", "clearance_term"]

#: Clearance the cost asks for by default (m).
DEFAULT_MARGIN = 0.03
#: How many steps of a plan the clearance term reads (evenly spaced; the exact check reads all).
CHECKED_STEPS = 100


class Clearance:
    """The clearance of `robot`'s links to `obstacles` and (`self_collision`) to each other, for
    values of the planned `joints` (the others held at `q_fixed`, nq values).

    `pairs` (P) are the pairs checked (alts_pin/pairs.py), `skipped` the others with their
    reason; `distances(q)` maps q (..., D) to signed distances (..., P) in m, positive apart,
    and `jacobians(q)` to ∂d/∂q (..., P, D); `evaluate(q)` gives both at the cost of one.
    `margin` (m) is the clearance the cost asks for: links that cannot come within it of an
    obstacle are skipped (`out of reach`). Pinocchio is used only here, on a Data of its own.
    """

    def __init__(
        self,
        robot: Robot,
        joints: Sequence[str],
        q_fixed: object = None,
        obstacles: Sequence[Obstacle] = (),
        *,
        margin: float = DEFAULT_MARGIN,
        self_collision: bool = True,
    ) -> None:
        margin = float(margin)
        if not np.isfinite(margin) or margin < 0:
            raise TaskError(f"clearance margin must be zero or more metres, got {margin}")
        self.robot, self.joints = robot, tuple(joints)
        self.obstacles, self.margin = tuple(obstacles), margin
        self.self_collision = bool(self_collision)
        self.kin = BatchKinematics(robot, self.joints, q_fixed)
        self.capsules = robot_capsules(robot)
        if not self.capsules and self.obstacles:
            raise TaskError(
                f"{robot.name} has no collision geometry (<collision> in its URDF): "
                "its clearance to obstacles cannot be computed"
            )
        labels = [obstacle_label(o, k) for k, o in enumerate(self.obstacles)]
        kept, skipped = candidate_pairs(self.kin, self.capsules, labels, self.self_collision)
        kept = self._reachable(kept, skipped)
        reference = self.kin.q_fixed[robot.joint_indices(self.joints)]

        def at_reference(own):
            return CapsulePairs(self.kin, self.capsules, self.obstacles, own).evaluate(
                reference, jacobian=False
            )[0]

        kept = keep_apart(kept, skipped, at_reference, within=margin)
        self.capsule_pairs = CapsulePairs(
            self.kin, self.capsules, self.obstacles, kept, horizon=margin
        )
        self.pairs: tuple[Pair, ...] = self.capsule_pairs.pairs
        self.skipped: tuple[tuple[Pair, str], ...] = tuple(skipped)

    def distances(self, q: object) -> np.ndarray:
        """Signed distances (..., P), m, of every pair at planned-joint values q (..., D)."""
        return self.capsule_pairs.evaluate(np.asarray(q, dtype=float), jacobian=False)[0]

    def jacobians(self, q: object) -> np.ndarray:
        """∂d/∂q (..., P, D) of the distances at q (..., D) (m per rad, or per m)."""
        return self.capsule_pairs.evaluate(np.asarray(q, dtype=float), jacobian=True)[1]

    def evaluate(self, q: object) -> tuple[np.ndarray, np.ndarray]:
        """(distances (..., P), Jacobians (..., P, D)) at q (..., D)."""
        return self.capsule_pairs.evaluate(np.asarray(q, dtype=float), jacobian=True)

    def _reachable(self, kept, skipped):
        """Drop the link–obstacle pairs the planned joints cannot bring within the margin."""
        n = len(self.capsules)
        out = []
        for i, j, pair in kept:
            if j >= n and self._farthest(self.capsules[i], self.obstacles[j - n]) > self.margin:
                skipped.append((pair, REACH))
            else:
                out.append((i, j, pair))
        return out

    def _farthest(self, capsule: LinkCapsule, obstacle: Obstacle) -> float:
        """A lower bound (m) of the capsule's distance to the obstacle at any configuration: the
        distance from the fixed frame above the first moved joint, less the chain's length."""
        kin, model = self.kin, self.robot.model
        path = np.flatnonzero(kin.support[capsule.joint])
        moved = [k for k in path if kin.driven[k]]
        first = moved[0]
        reach = max(np.linalg.norm(capsule.a), np.linalg.norm(capsule.b)) + capsule.radius
        for k in (int(k) for k in path[path >= first]):
            reach += float(np.linalg.norm(model.jointPlacements[k].translation))
            if kin.prismatic[k]:
                travel = np.abs([self.robot.lower[k - 1], self.robot.upper[k - 1]])
                reach += float(max(travel.max(), abs(kin.q_fixed[k - 1])))
        base = kin.held_origin(int(kin.parents[first]))
        centre = np.array(obstacle.position)
        return float(np.linalg.norm(centre - base)) - obstacle.bounding_radius - reach


def clearance_term(task: Task, weight: float, margin: float = DEFAULT_MARGIN):
    """The clearance term of the cost (core/clearance.py) for a task with obstacles, with its
    link–obstacle and self pairs, at CHECKED_STEPS evenly spaced steps; None without obstacles
    or weight (a plan without obstacles is the plan of before, bit for bit)."""
    from .core.clearance import Clearance as Term

    if not task.obstacles or weight <= 0:
        return None
    cl = Clearance(task.robot, task.joints, task.q_fixed, task.obstacles, margin=margin)
    stride = max(1, task.n_steps // CHECKED_STEPS)
    at = np.arange(stride, task.n_steps + 1, stride)
    return Term(
        float(weight), at=at, margin=float(margin), distances=cl.distances, evaluate=cl.evaluate
    )
