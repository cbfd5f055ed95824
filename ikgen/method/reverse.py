"""The chain read from tool to base: the same inverse kinematics problem (pose⁻¹), which a robot
with a spherical shoulder (its first three axes through one point) needs, the mirror image of the
spherical wrist the method solves.

With the exact kinematics pose = base · F_0 · J_1(q_1) · F_1 ··· J_n(q_n) · F_n · tool
(``Robot.frames``) and J(q)⁻¹ = J(−q),

    pose⁻¹ = tool⁻¹ · F_n⁻¹ · J_n(−q_n) · F_{n−1}⁻¹ ··· J_1(−q_1) · F_0⁻¹ · base⁻¹,

a chain whose joint k is the original joint n + 1 − k with q'_k = −q_{n+1−k}. ``reversed_robot``
converts it to a standard-DH table the way a URDF is converted (``ikgen.robot.urdf_dh``), its
joint origins and axes kept as the exact kinematics; the generated solver inverts the pose,
solves that chain and maps its joints back (order and sign), so that the user sees the robot as
given.
"""

from __future__ import annotations

import numpy as np

from ..errors import RobotError
from ..robot.model import Robot


def reversed_joint(k: int, n: int) -> int:
    """The joint (0-based) of the reversed chain that is joint k of the original (and back)."""
    return n - 1 - k


def reversed_robot(robot: Robot, parallel_tol: float | None = None) -> Robot:
    """``robot`` read from tool to base, as a DH table with its exact kinematics (module
    docstring); joint k of it is joint n - k of ``robot`` (1-based) turned the other way, with
    the limits mirrored. Revolute joints only (the URDF converter's)."""
    from ..robot.urdf import Chain, UrdfJoint
    from ..robot.urdf_dh import DEFAULT_PARALLEL_TOL, convert

    if any(j.prismatic for j in robot.joints):
        raise RobotError(f"{robot.name}: the chain read from tool to base is converted for revolute joints only")
    n = robot.dof
    fr = robot.frames()
    inv = np.linalg.inv
    origins = [inv(robot.tool) @ inv(fr[n])] + [inv(fr[n - k]) for k in range(1, n)] + [inv(fr[0]) @ inv(robot.base)]
    joints = []
    for k in range(n):
        j = robot.joints[reversed_joint(k, n)]
        limits = None if j.limits is None else (-j.limits[1], -j.limits[0])
        joints.append(UrdfJoint(f"joint{reversed_joint(k, n) + 1}", "revolute", f"link{k}", f"link{k + 1}",
                                origins[k], np.array([0.0, 0.0, 1.0]), limits))
    joints.append(UrdfJoint("base", "fixed", f"link{n}", "base", origins[n], np.array([0.0, 0.0, 1.0]), None))
    chain = Chain(f"{robot.name} read from tool to base", robot.name, "link0", "base", tuple(joints))
    conv = convert(chain, DEFAULT_PARALLEL_TOL if parallel_tol is None else parallel_tol, robot.name, check=False)
    rev = conv.robot.replace(description=f"{robot.name} read from tool to base")
    # a DH table read backwards is a DH table again, exactly, unless the conversion made a pair
    # parallel: then the chain's own frames stay the exact kinematics
    return rev.nominal if not robot.has_exact and not any(p.made_parallel for p in conv.pairs) else rev
