"""``ikgen robots``, ``show``, ``fk`` and ``dh``: the built-in robots, a robot's table, its forward
kinematics, and a URDF converted to a table."""

from __future__ import annotations

import argparse
import math

import numpy as np

from ..errors import IkgenError
from ..method.structure import axis_relations
from ..robot.model import Robot, xyz_rpy
from ..robot import urdf
from ..robot.robotfile import builtin_robots, dump, load, writable_name
from .args import command, finite_pose, joints, tolerance
from .text import exact_pose_lines, fmt, pose_lines, table


# -- robots ------------------------------------------------------------------------------------
def add_robots(sub) -> None:
    """Register ``ikgen robots``."""
    command(sub, "robots", _cmd_robots, "list the built-in robots",
            "List the built-in robots, one per line with a short description.", robot=False)


def _cmd_robots(args: argparse.Namespace) -> int:
    robots = builtin_robots()
    for line in table([[r.name, r.description] for r in robots], right=set()):
        print(line)
    return 0


# -- show --------------------------------------------------------------------------------------
def add_show(sub) -> None:
    """Register ``ikgen show``."""
    command(sub, "show", _cmd_show, "print a robot's DH table, limits and axis relations",
            "Print a robot's standard-DH table (lengths in m, angles in degrees), "
            "joint limits, base and tool transforms, and its axis relations the way "
            "the paper writes them.")


def _frame_line(label: str, m: np.ndarray) -> str:
    xyz, rpy = xyz_rpy(m)
    return (f"{label}: xyz = [{', '.join(fmt(v) for v in xyz)}] m, "
            f"rpy = [{', '.join(fmt(math.degrees(v)) for v in rpy)}] deg (R = Rz(yaw) Ry(pitch) Rx(roll))")


def show_text(robot: Robot) -> str:
    """The text ``ikgen show`` prints for a robot."""
    out = [f"{robot.name}: {robot.description}" if robot.description else robot.name,
           f"{robot.dof} joints, standard DH: A_k = Rotz(theta_k) Transz(d_k) Transx(a_k) Rotx(alpha_k), "
           "theta_k = q_k + offset_k",
           ""]
    sliding = any(j.prismatic for j in robot.joints)
    rows = [["k", "type", "d [m]", "a [m]", "alpha [deg]", "offset [deg]",
             "limits [deg; m if prismatic]" if sliding else "limits [deg]"]]
    for k, j in enumerate(robot.joints, start=1):
        if j.limits is None:
            lim = "-"
        elif j.prismatic:  # a slide: d + q in metres, at the fixed theta shown as its offset
            lim = f"[{fmt(j.limits[0])}, {fmt(j.limits[1])}] m"
        else:
            lim = f"[{fmt(math.degrees(j.limits[0]))}, {fmt(math.degrees(j.limits[1]))}]"
        rows.append([str(k), j.type, fmt(j.d), fmt(j.a), fmt(math.degrees(j.alpha)),
                     fmt(math.degrees(j.offset)), lim])
    out += ["  " + line for line in table(rows, right={0, 2, 3, 4, 5})]
    if sliding:
        out.append("  (a prismatic joint slides: its length is d + q; its theta is fixed at the offset shown)")
    out.append("")
    for label, m in (("base", robot.base), ("tool", robot.tool)):
        if not np.array_equal(m, np.eye(4)):
            out.append(_frame_line(label, m))
    out.append(f"axes: {axis_relations(robot)}")
    return "\n".join(out)


def _cmd_show(args: argparse.Namespace) -> int:
    print(show_text(load(args.robot)))
    return 0


# -- fk ----------------------------------------------------------------------------------------
def add_fk(sub) -> None:
    """Register ``ikgen fk``."""
    p = command(sub, "fk", _cmd_fk, "print the tool pose for given joint values",
                "Forward kinematics: print the 4x4 pose of the tool in the world "
                "(base · A_1 ··· A_n · tool) for the given joint values, every entry at full "
                "precision (pasted into 'ikgen ik --pose' it solves back exactly), or to N "
                "decimals with --digits N.")
    p.add_argument("--q", type=float, nargs="+", required=True, metavar="Q",
                   help="one value per joint, base first (degrees unless --rad; metres for a prismatic joint)")
    p.add_argument("--rad", action="store_true", help="the --q values are in radians")
    p.add_argument("--digits", type=int, metavar="N",
                   help=f"print each entry to N decimals (0 to {MAX_DECIMALS}; 4 as the paper prints poses) "
                        "instead of at full precision")


MAX_DECIMALS = 17  # a float64 has nothing to show beyond the 17th


def _cmd_fk(args: argparse.Namespace) -> int:
    robot = load(args.robot)
    if args.digits is not None and not 0 <= args.digits <= MAX_DECIMALS:
        raise IkgenError(f"--digits must be a whole number from 0 to {MAX_DECIMALS}, got {args.digits}")
    pose = finite_pose(robot.fk(joints(robot, args.q, "--q", args.rad, itemised=True)), "the --q values")
    for line in exact_pose_lines(pose) if args.digits is None else pose_lines(pose, args.digits):
        print(line)
    return 0


# -- dh ----------------------------------------------------------------------------------------
def add_dh(sub) -> None:
    """Register ``ikgen dh``."""
    p = command(sub, "dh", _cmd_dh, "convert a URDF chain to a DH table (and a robot file)",
                "Read the chain from --base to --tip of a URDF, convert it to an exact "
                "standard-DH table with theta offsets and base/tool transforms, and print the "
                "table, the FK check against the URDF, and how close each pair of consecutive "
                "axes is to parallel or perpendicular (to choose --angle-tol). With --out, "
                "write the table as a robot file.", robot=False)
    p.add_argument("urdf", metavar="URDF", help="a URDF file")
    p.add_argument("--out", metavar="FILE", help="write the robot file here (.toml, or .json for JSON)")
    p.add_argument("--parallel-tol", type=float, default=urdf.DEFAULT_PARALLEL_TOL, metavar="RAD",
                   help="convert axes within this of parallel as exactly parallel: not exact, but no far-away "
                        f"common normal (default {urdf.DEFAULT_PARALLEL_TOL:g})")


def _cmd_dh(args: argparse.Namespace) -> int:
    if args.out:
        writable_name(args.out)  # before any work: --out x.yaml is refused, not written as TOML
    parallel_tol = tolerance(args.parallel_tol, "--parallel-tol")
    conv = urdf.convert(urdf.read(args.urdf).chain(args.base, args.tip), parallel_tol)
    print(show_text(conv.robot))
    print()
    print(conv.text())
    if args.out:
        try:
            dump(conv.robot, args.out)
        except OSError as e:
            raise IkgenError(f"cannot write {args.out}: {e.strerror}") from None
        print(f"wrote {args.out}")
        if conv.fk_position_error > 1e-9 or conv.fk_rotation_error > 1e-9:
            print(f"note: {args.out} holds the DH table only, {conv.fk_position_error:.2g} m and "
                  f"{conv.fk_rotation_error:.2g} rad from the URDF's kinematics: a solver generated from it "
                  f"solves the table; generate from the URDF itself for solutions exact on the URDF")
    return 0
