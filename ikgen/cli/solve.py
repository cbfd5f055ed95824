"""``ikgen classify``, ``generate`` and ``ik``: the plan, the generated solver, and one pose solved."""

from __future__ import annotations

import argparse
import json
import re
import sys

import numpy as np

from ..codegen.backends import DEFAULT_LANGUAGE, languages, require_real
from ..codegen.precision import DEFAULT_REAL, REALS
from ..codegen.generate import generate
from ..errors import IkgenError, NoClosedForm
from ..method.classify import classify
from ..method.structure import axis_relations
from ..robot.model import normalize_name
from ..robot.robotfile import load
from ..runtime.compile import compile as compile_solver
from ..runtime.tolerances import TYPED_POSE_TOL
from .args import command, add_runtime, add_tolerances, finite_pose, joints, tolerances, typed_pose
from .text import pose_lines, table


# -- classify ----------------------------------------------------------------------------------
def add_classify(sub) -> None:
    """Register ``ikgen classify``."""
    p = command(sub, "classify", _cmd_classify, "decide whether the robot has a closed-form inverse, and how",
                "Print the axis relations and the plan of basic problems that solves the "
                "robot's inverse kinematics (the paper's Figure 2), or the reason there is "
                "no closed form. Exit 0 when there is one, 3 when there is not.")
    p.add_argument("--json", action="store_true", help="print the plan (or the reason) as JSON")
    add_tolerances(p)


def _cmd_classify(args: argparse.Namespace) -> int:
    robot = load(args.robot)
    tol = tolerances(args, robot)
    try:
        plan = classify(robot, tol)
    except NoClosedForm as e:
        if args.json:
            print(json.dumps({"closed_form": False, "robot": robot.name, "reason": e.reason, "step": e.step,
                              "joints": list(e.joints), "relations": axis_relations(robot, tol)}, indent=2,
                             ensure_ascii=False))
        else:
            print(f"axes: {axis_relations(robot, tol)}")
            print(f"no closed form: {e.reason}")
        return e.exit_code
    if args.json:
        print(json.dumps(plan.to_dict(), indent=2, ensure_ascii=False))
        return 0
    print(f"axes: {axis_relations(robot, tol) if plan.reversed else plan.relations}")
    print(plan.describe())
    print(f"(alpha tolerance {tol.angle:g} rad, length tolerance {tol.length:g} m)")
    return 0


# -- generate ----------------------------------------------------------------------------------
def add_generate(sub) -> None:
    """Register ``ikgen generate``."""
    p = command(sub, "generate", _cmd_generate, "write the robot's solver in Python (numba) and/or C",
                "Classify the robot, derive its solver and write it: <name>_ik.py "
                "(Python, numba) and/or <name>_ik.h and <name>_ik.c (C99).")
    p.add_argument("--lang", choices=languages() + ["all"], default=DEFAULT_LANGUAGE,
                   help=f"which solver to write (default {DEFAULT_LANGUAGE})")
    p.add_argument("--out", default=".", metavar="DIR", help="directory to write into (default: current)")
    p.add_argument("--prefix", metavar="NAME",
                   help="the solver's name: its files (NAME_ik.c, NAME_ik.py) and C functions (NAME_ik, ...); "
                        "a C identifier (default: the robot's name)")
    p.add_argument("--real", choices=list(REALS), default=DEFAULT_REAL,
                   help="the C solver's floating-point type: double, or float for a controller whose FPU has "
                        "single precision only; its tolerances follow from the type's epsilon "
                        f"(default {DEFAULT_REAL}; float writes the C alone)")
    add_tolerances(p)


def _regenerate(args: argparse.Namespace) -> str:
    """The command line that writes these files again (without --lang and --out)."""
    import shlex

    from ..method.structure import DEFAULT_ANGLE_TOL

    words = ["ikgen", "generate", getattr(args, "robot_arg", args.robot.name)]
    for flag, value, default in (("--base", args.base, None), ("--tip", args.tip, None),
                                 ("--calibration", args.calibration, None),
                                 ("--prefix", args.prefix, None), ("--real", args.real, DEFAULT_REAL),
                                 ("--angle-tol", args.angle_tol, DEFAULT_ANGLE_TOL),
                                 ("--length-tol", args.length_tol, None)):
        if value is not None and value != default:
            words += [flag, f"{value:g}" if isinstance(value, float) else str(value)]
    return shlex.join(words)


def _cmd_generate(args: argparse.Namespace) -> int:
    robot = load(args.robot)
    if args.prefix is not None:
        if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", args.prefix) or normalize_name(args.prefix) != args.prefix:
            raise IkgenError(f"--prefix {args.prefix!r}: a solver's name is a lower-case C identifier "
                             f"(letters, digits and _, not a keyword), such as {normalize_name(args.prefix)!r}")
        robot = robot.replace(name=args.prefix)
    if args.lang != "all":
        try:
            require_real(args.lang, args.real)
        except ValueError as e:
            raise IkgenError(f"--real {args.real}: {e}") from None
    try:
        g = generate(robot, args.lang, args.out, tolerances(args, robot), regenerate=_regenerate(args), real=args.real)
    except OSError as e:
        raise IkgenError(f"cannot write into {args.out}: {e.strerror}") from None
    print(f"{robot.name}: {g.plan.relations}")
    for line in g.plan.describe().splitlines():
        print("  " + line)
    for p in g.paths:
        print(f"wrote {p}")
    print(f"generated in {g.seconds * 1000:.0f} ms")
    return 0


# -- ik ----------------------------------------------------------------------------------------
def add_ik(sub) -> None:
    """Register ``ikgen ik``."""
    p = command(sub, "ik", _cmd_ik, "solve one pose and print every solution",
                "Solve the inverse kinematics of one pose with the robot's generated solver "
                "and print every solution in degrees, like the paper's tables. Give the pose "
                "as 16 (or 12) row-major numbers with --pose, or as joint values with --q "
                "(the pose is then their forward kinematics). A --pose whose rotation part is "
                f"off orthonormal by at most {TYPED_POSE_TOL:g} (max |R^T R - I|; a pose printed to 4 "
                "decimals is) is solved as its nearest rotation, with a note on stderr.")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--pose", type=float, nargs="+", metavar="T", help="the 4x4 tool pose, row-major (metres)")
    g.add_argument("--q", type=float, nargs="+", metavar="Q",
                   help="joint values whose pose to solve (degrees unless --rad; metres for a prismatic joint)")
    p.add_argument("--rad", action="store_true", help="--q values and the printed solutions in radians")
    add_runtime(p, "the generated C (compiled with cc) or the generated Python under numba")


def _cmd_ik(args: argparse.Namespace) -> int:
    robot = load(args.robot)
    err = None
    if args.q is not None:
        pose = finite_pose(robot.fk(joints(robot, args.q, "--q", args.rad)), "the --q values")
    else:
        pose, err = typed_pose(args.pose)
    solver = compile_solver(robot, args.backend)
    if err is not None:  # after the solver: a robot without a closed form gets its one error line only
        print(f"ikgen: note: the pose's rotation is {err:.2g} from orthonormal (max |R^T R - I|); "
              "solving its nearest rotation", file=sys.stderr)
    try:
        sols = solver.ik(pose)
    except ValueError as e:  # the solver's own pose check: a pose of these tolerances passes it
        raise IkgenError(str(e)) from None
    print("pose:")
    for line in pose_lines(pose):
        print("  " + line)
    unit = "rad" if args.rad else "deg"
    rows = [["No."] + [f"d{k + 1} [m]" if j.prismatic else f"θ{k + 1} [{unit}]" for k, j in enumerate(robot.joints)]]
    for i, s in enumerate(sols, start=1):
        vals = s if args.rad else np.where([j.prismatic for j in robot.joints], s, np.degrees(s))
        rows.append([str(i)] + [f"{round(x, 4) + 0.0:.4f}" for x in vals])
    print(f"{len(sols)} solution{'s' * (len(sols) != 1)} ({solver.backend}):")
    if len(sols):
        for line in table(rows, right=set(range(robot.dof + 1))):
            print("  " + line)
    else:
        far = float(np.linalg.norm(pose[:3, 3]))
        reach = robot.reach()
        if far > reach:  # beyond any configuration: say by how much, and what a wrong unit looks like
            print(f"  the pose is {far:.4g} m from the world origin, beyond the arm's reach ({reach:.4g} m at "
                  f"most){': a pose in millimetres?' if far > 100 * reach else ''}")
    return 0
