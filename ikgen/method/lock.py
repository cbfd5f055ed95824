"""Locked joints: joints whose values the solver takes as run-time inputs instead of solving for.

A seven-joint arm has a one-parameter family of configurations for each pose; with one joint's
value given, the other six are a six-joint chain again. A locked joint at either end of the chain
folds into the base or tool transform at run time. With the exact kinematics
(``ikgen.robot.model``)

    pose = base · F_0 · J_1(q_1) · F_1 ··· J_n(q_n) · F_n · tool,

locking joints 1 … h and n − t + 1 … n leaves the chain of joints h + 1 … n − t, whose target is

    H⁻¹ · pose · T⁻¹,   H = base · F_0 · J_1 F_1 ··· J_h F_h,   T = J_{n−t+1} F_{n−t+1} ··· J_n F_n · tool

(H = base and T = tool when nothing is locked at that end). That chain is an ordinary robot,
classified and solved as any other (read from tool to base if it needs to be); the solver computes
H and T from the locked values at each call. A joint in the middle of the chain would change the
remaining chain's own table with its value, so it is refused, with the reason.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable

import numpy as np

from ..errors import NoClosedForm, RobotError
from ..robot.model import Calibration, Robot, joint_motion


class MiddleJoint(NoClosedForm):
    """A joint to lock that is not at an end of the chain (nor next to locked joints that reach one)."""

    WHY = ("a locked joint folds into the base or tool transform only at an end of the chain (or next to locked "
           "joints that reach one); in the middle, its value would change the rest of the chain's table")


@dataclass(frozen=True)
class Locked:
    """A robot with some joints locked: ``joints`` (0-based, ascending) are run-time inputs, the
    first ``head`` of them at the base end and the other ``tail`` at the tool end; ``chain`` is
    the robot the solver solves (joints head + 1 … dof − tail, 1-based, with the base and tool of
    the module docstring)."""

    robot: Robot
    joints: tuple[int, ...]
    head: int
    tail: int
    chain: Robot

    @property
    def numbers(self) -> tuple[int, ...]:
        """The locked joints, 1-based (as on the command line)."""
        return tuple(k + 1 for k in self.joints)

    def head_frames(self) -> list[np.ndarray]:
        """base · F_0 and F_1 … F_h: H is their product with J_1 … J_h in between."""
        fr = self.robot.frames()
        return [self.robot.base @ fr[0]] + fr[1:self.head + 1] if self.head else []

    def tail_frames(self) -> list[np.ndarray]:
        """F_{n−t+1} … F_n · tool: T = J_{n−t+1} F_{n−t+1} ··· J_n (F_n · tool)."""
        if not self.tail:
            return []
        fr = self.robot.frames()
        n = self.robot.dof
        out = fr[n - self.tail + 1:]
        out[-1] = out[-1] @ self.robot.tool
        return out


def _numbers(joints: Iterable[int], robot: Robot) -> tuple[int, ...]:
    """The 1-based joint numbers as sorted 0-based indices; RobotError for a bad one."""
    out = []
    for j in joints:
        if isinstance(j, bool) or not isinstance(j, (int, np.integer)):
            raise RobotError(f"{robot.name}: a locked joint is a joint number (1 to {robot.dof}), got {j!r}")
        if not 1 <= j <= robot.dof:
            raise RobotError(f"{robot.name}: cannot lock joint {j}: the robot has joints 1 to {robot.dof}")
        if j - 1 in out:
            raise RobotError(f"{robot.name}: joint {j} is locked twice")
        out.append(int(j) - 1)
    if not out:
        raise RobotError(f"{robot.name}: no joint to lock")
    if len(out) >= robot.dof:
        raise RobotError(f"{robot.name}: locking every joint leaves nothing to solve")
    return tuple(sorted(out))


def _axis(robot: Robot, q: np.ndarray, j: int) -> tuple[np.ndarray, np.ndarray]:
    """A point on joint j's axis (0-based) and its direction, in the world, at configuration q."""
    fr = robot.frames()
    t = robot.base @ fr[0]
    for i in range(j):
        t = t @ joint_motion(robot.joints[i].prismatic, q[i]) @ fr[i + 1]
    return t[:3, 3], t[:3, 2]


def _turns_neighbours(robot: Robot, k: int) -> str:
    """How the angle and the distance between the axes of joints k - 1 and k + 1 (0-based) change
    as joint k turns or slides: the reason a lock of joint k would change the rest of the chain's
    table ("" where neither changes)."""
    values = (0.0, math.pi / 2) if not robot.joints[k].prismatic else (0.0, 0.1 * robot.scale)
    rel = []
    for v in values:
        q = np.zeros(robot.dof)
        q[k] = v
        (p1, z1), (p2, z2) = _axis(robot, q, k - 1), _axis(robot, q, k + 1)
        angle = math.degrees(math.acos(max(-1.0, min(1.0, float(z1 @ z2)))))
        nrm = np.cross(z1, z2)
        dist = (abs(float((p2 - p1) @ nrm)) / float(np.linalg.norm(nrm)) if np.linalg.norm(nrm) > 1e-9
                else float(np.linalg.norm(np.cross(p2 - p1, z1))))
        rel.append((angle, dist if dist > 1e-12 * robot.scale else 0.0))
    (a0, d0), (a1, d1) = rel
    unit = "deg" if not robot.joints[k].prismatic else "m"
    shown = f"{math.degrees(values[1]):g}°" if unit == "deg" else f"{values[1]:g} m"
    if abs(a0 - a1) > 1e-6 or abs(d0 - d1) > 1e-9 * robot.scale:
        return (f" (axes {k} and {k + 2}: {a0:.4g}° and {d0:.4g} m apart with joint {k + 1} at 0, {a1:.4g}° and "
                f"{d1:.4g} m with it at {shown})")
    return ""


def lock(robot: Robot, joints: Iterable[int]) -> Locked:
    """``robot`` with ``joints`` (1-based) locked. A locked joint must be at an end of the chain,
    or next to other locked joints that reach it (NoClosedForm, with the reason, otherwise)."""
    idx = _numbers(joints, robot)
    n = robot.dof
    head = next(h for h in range(n + 1) if h not in idx)
    tail = next(t for t in range(n + 1) if n - 1 - t not in idx)
    middle = [k for k in idx if head <= k < n - tail]
    if middle:
        many = len(middle) > 1
        raise MiddleJoint(f"joint{'s' * many} {', '.join(str(k + 1) for k in middle)} {'are' if many else 'is'} in the "
                          f"middle of the chain: {MiddleJoint.WHY}" + "".join(_turns_neighbours(robot, k) for k in middle),
                          0, tuple(k + 1 for k in middle))
    keep = range(head, n - tail)
    fr = robot.frames()
    base = np.eye(4) if head else robot.base
    tool = np.eye(4) if tail else robot.tool
    cal = exact = None
    if robot.calibration is not None:
        c = robot.calibration
        cal = Calibration(len(keep), **{f: [getattr(c, f)[k] for k in keep] for f in Calibration.FIELDS})
    elif robot.exact_ is not None:
        exact = [np.eye(4) if head else fr[0]] + fr[head + 1:n - tail + 1]
    chain = Robot(robot.name, [robot.joints[k] for k in keep], robot.description, base, tool,
                  calibration=cal, exact=exact)
    return Locked(robot, idx, head, len(idx) - head, chain)


def lock_order(robot: Robot) -> list[int]:
    """The joints (1-based) tried, in this order, as the one locked joint of a robot with one
    joint more than six: the last joint, then the first (the ends; a joint in the middle cannot
    be locked, see ``lock``)."""
    return [robot.dof, 1]


def lockable(robot: Robot, tol=None) -> list[tuple[int, object]]:
    """For each joint of ``robot`` (1-based, in joint order): the plan of the robot with that joint
    locked, or the ``NoClosedForm`` that says why there is none."""
    from .classify import classify

    out = []
    for j in range(1, robot.dof + 1):
        try:
            out.append((j, classify(robot, tol, lock=[j])))
        except NoClosedForm as e:
            out.append((j, e))
    return out
