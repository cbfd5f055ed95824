"""Arguments shared by the sub-commands, and their checks (each written once).

The checks run inside the commands, after the robot is read, and raise ``IkgenError``: the
command line then prints one ``ikgen: error: ...`` line and exits 2.
"""

from __future__ import annotations

import argparse
import math
from typing import Callable, Collection, Sequence

import numpy as np

from ..codegen.backends import DEFAULT_RUNTIME, runtimes
from ..errors import IkgenError
from ..method.structure import DEFAULT_ANGLE_TOL, DEFAULT_LENGTH_FRACTION, DEFAULT_LENGTH_TOL, Tolerance, default_tolerance
from ..robot.model import Robot
from ..runtime.poses import nearest_pose, rotation_error
from ..runtime.tolerances import ORTHO_TOL, TYPED_POSE_TOL
from .text import fmt

ROBOT_HELP = ("a robot file (TOML or JSON), the name of a built-in robot (see 'ikgen robots'), or a URDF file "
              "(with --base and --tip)")


def command(sub, name: str, func: Callable[[argparse.Namespace], int], help: str, description: str,
            robot: bool = True) -> argparse.ArgumentParser:
    """A sub-command's parser, running ``func``; its first argument is ROBOT unless ``robot`` is false."""
    p = sub.add_parser(name, help=help, description=description)
    if robot:
        p.add_argument("robot", metavar="ROBOT", help=ROBOT_HELP)
    p.set_defaults(func=func)
    return p


def add_links(p: argparse.ArgumentParser) -> None:
    """--base and --tip, for a URDF, and --calibration: every command that takes a robot has them."""
    if any(a.dest == "robot" for a in p._actions):
        p.add_argument("--calibration", metavar="YAML",
                       help="a UR arm's kinematics calibration file (the ROS driver's my_robot_calibration.yaml): "
                            "the robot's exact kinematics, ROBOT its nominal table")
    p.add_argument("--base", metavar="LINK", help="URDF only: the chain's base link (default: the root link)")
    p.add_argument("--tip", metavar="LINK",
                   help="URDF only: the chain's tip link (default: the one leaf below the base, if there is one)")


def add_tolerances(p: argparse.ArgumentParser) -> None:
    """--angle-tol and --length-tol, the classifier's tolerances."""
    p.add_argument("--angle-tol", type=float, default=DEFAULT_ANGLE_TOL, metavar="RAD",
                   help=f"alpha within this of 0, ±90° or 180° counts as that value (default {DEFAULT_ANGLE_TOL:g})")
    p.add_argument("--length-tol", type=float, default=None, metavar="M",
                   help=f"a or d within this of 0 counts as 0 (default {DEFAULT_LENGTH_TOL:g} m, or "
                        f"{DEFAULT_LENGTH_FRACTION:g} of the robot's size if that is less)")


def add_runtime(p: argparse.ArgumentParser, help: str) -> None:
    """--backend: the runtime that builds and loads the generated solver (``help`` without the default)."""
    p.add_argument("--backend", choices=runtimes(), default=DEFAULT_RUNTIME, help=f"{help} (default {DEFAULT_RUNTIME})")


def tolerance(value: float, flag: str) -> float:
    """A tolerance: a finite number >= 0."""
    if not (math.isfinite(value) and value >= 0):
        raise IkgenError(f"{flag} must be a finite number >= 0, got {value}")
    return value


def tolerances(args: argparse.Namespace, robot: Robot) -> Tolerance:
    """The classifier's tolerances from --angle-tol and --length-tol (default: ``robot``'s)."""
    length = default_tolerance(robot).length if args.length_tol is None else args.length_tol
    return Tolerance(angle=tolerance(args.angle_tol, "--angle-tol"), length=tolerance(length, "--length-tol"))


def positive(value: float, flag: str, shown: float | None = None) -> float:
    """A finite number > 0; ``shown``: the value as typed, when ``value`` is it converted (to radians)."""
    if not (math.isfinite(value) and value > 0):
        raise IkgenError(f"{flag} must be a finite number > 0, got {value if shown is None else shown:g}")
    return value


def numbers(values: Sequence[float], sizes: Collection[int], error: str) -> np.ndarray:
    """A flag's values as an array: as many as one of ``sizes``, all finite, or ``IkgenError(error)``."""
    v = np.array(values, dtype=float)
    if v.size not in sizes or not np.all(np.isfinite(v)):
        raise IkgenError(error)
    return v


def joint_values(robot: Robot, q, rad: bool) -> np.ndarray:
    """Joint values as typed on the command line to radians and metres: degrees unless rad, for
    turning joints; a prismatic joint's value is a length in metres either way."""
    q = np.asarray(q, dtype=float)
    return q if rad else np.where([j.prismatic for j in robot.joints], q, np.radians(q))


def joints(robot: Robot, values: Sequence[float], flag: str, rad: bool, itemised: bool = False) -> np.ndarray:
    """One finite value per joint from ``flag``, in radians and metres (see ``joint_values``).

    ``itemised``: a wrong count and a value that is not finite are two different messages."""
    n = len(values)
    if itemised:
        if n != robot.dof:
            raise IkgenError(f"{robot.name} has {robot.dof} joints, but {flag} gave {n} value{'s' * (n != 1)}")
        q = numbers(values, (n,), f"{flag} values must be finite numbers, got {' '.join(fmt(v) for v in values)}")
    else:
        q = numbers(values, (robot.dof,), f"{robot.name} has {robot.dof} joints: {flag} needs {robot.dof} finite "
                                          f"values, got {n}")
    return joint_values(robot, q, rad)


def typed_pose(values: Sequence[float], flag: str = "--pose") -> tuple[np.ndarray, float | None]:
    """16 (or 12, the top three rows) row-major numbers as the rigid pose to solve, and how far
    their rotation part was from orthonormal (max |R^T R - I|) when it had to be projected onto
    the nearest rotation (``ikgen.nearest_pose``, within ``TYPED_POSE_TOL``), else None.

    ``IkgenError`` for another count, NaN or inf, a bottom row off [0 0 0 1], a rotation part
    farther from orthonormal, or a reflection."""
    n = len(values)
    if n not in (12, 16):
        raise IkgenError(f"{flag} needs 16 (or 12) finite row-major numbers, got {n}")
    v = np.array(values, dtype=float)
    pose = np.vstack([v.reshape(-1, 4), [0.0, 0.0, 0.0, 1.0]])[:4]
    try:
        rigid = nearest_pose(pose, TYPED_POSE_TOL)
    except ValueError as e:
        raise IkgenError(f"{flag}: {e}") from None
    err = rotation_error(pose)
    return rigid, (err if err > ORTHO_TOL else None)


def finite_pose(pose: np.ndarray, what: str) -> np.ndarray:
    """``pose`` when every entry is finite, else ``IkgenError`` (joint values so large their
    forward kinematics overflows)."""
    if not np.isfinite(pose).all():
        raise IkgenError(f"the pose of {what} is not finite (a value too large?)")
    return pose
