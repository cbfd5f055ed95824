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
    add_lock(p)
    add_tolerances(p)


def add_lock(p: argparse.ArgumentParser) -> None:
    """--lock J, as often as needed."""
    p.add_argument("--lock", type=int, action="append", metavar="J",
                   help="lock joint J (1-based; repeat for several): its value becomes a run-time input of the "
                        "solver instead of an unknown; a joint at an end of the chain (default for a robot with "
                        "seven joints: the last joint, else the first, whichever leaves a closed form)")


def _lockable_lines(robot, tol, plan) -> tuple[list[str], list[dict]]:
    """For a seven-joint robot classified without --lock: each joint as the locked one, in words
    and as JSON."""
    from ..method.lock import MiddleJoint, lock_order, lockable

    lines = [f"{robot.dof} joints: one is locked, its value a run-time input (tried in the order "
             f"{', '.join(map(str, lock_order(robot)))}; --lock J chooses). Each joint as the locked one:"]
    out = []
    middle = []
    for j, res in lockable(robot, tol):
        if isinstance(res, MiddleJoint):
            middle.append(j)
            out.append({"joint": j, "closed_form": False, "reason": res.reason})
            continue
        if middle:
            lines.append(f"  joint{'s' * (len(middle) > 1)} {middle[0]}{'-' + str(middle[-1]) if len(middle) > 1 else ''}: "
                         f"in the middle of the chain: {MiddleJoint.WHY}")
            middle = []
        if isinstance(res, NoClosedForm):
            lines.append(f"  joint {j}: no closed form: {res.reason}")
            out.append({"joint": j, "closed_form": False, "reason": res.reason})
        else:
            chosen = " (chosen)" if plan is not None and plan.locked == (j,) else ""
            lines.append(f"  joint {j}: a closed form, at most {res.max_solutions} solutions{chosen}")
            out.append({"joint": j, "closed_form": True, "max_solutions": res.max_solutions})
    return lines, out


def _cmd_classify(args: argparse.Namespace) -> int:
    robot = load(args.robot)
    tol = tolerances(args, robot)
    every = robot.dof == 7 and not args.lock  # the classifier chooses the locked joint: show each
    try:
        plan = classify(robot, tol, args.lock)
    except NoClosedForm as e:
        lines, each = _lockable_lines(robot, tol, None) if every else ([], [])
        if args.json:
            print(json.dumps({"closed_form": False, "robot": robot.name, "reason": e.reason, "step": e.step,
                              "joints": list(e.joints), "relations": axis_relations(robot, tol),
                              **({"lockable": each} if every else {})}, indent=2, ensure_ascii=False))
        else:
            print(f"axes: {axis_relations(robot, tol)}")
            for line in lines:
                print(line)
            print(f"no closed form: {e.reason}")
        return e.exit_code
    lines, each = _lockable_lines(robot, tol, plan) if every else ([], [])
    if args.json:
        print(json.dumps({**plan.to_dict(), **({"lockable": each} if every else {})}, indent=2, ensure_ascii=False))
        return 0
    print(f"axes: {axis_relations(robot, tol) if plan.reversed or plan.locked else plan.relations}")
    for line in lines:
        print(line)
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
    add_lock(p)
    add_tolerances(p)


def _regenerate(args: argparse.Namespace) -> str:
    """The command line that writes these files again (without --lang and --out)."""
    import shlex

    from ..method.structure import DEFAULT_ANGLE_TOL

    words = ["ikgen", "generate", getattr(args, "robot_arg", args.robot.name)]
    for flag, value, default in (("--base", args.base, None), ("--tip", args.tip, None),
                                 ("--calibration", args.calibration, None),
                                 ("--prefix", args.prefix, None), ("--real", args.real, DEFAULT_REAL),
                                 *(("--lock", j, None) for j in args.lock or ()),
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
    tol = tolerances(args, robot)
    try:
        g = generate(robot, args.lang, args.out, tol, regenerate=_regenerate(args), real=args.real, lock=args.lock)
    except OSError as e:
        raise IkgenError(f"cannot write into {args.out}: {e.strerror}") from None
    print(f"{robot.name}: {axis_relations(robot, tol) if g.plan.reversed or g.plan.locked else g.plan.relations}")
    if g.plan.locked and not args.lock:
        import shlex

        words = ["ikgen", "classify", getattr(args, "robot_arg", robot.name)]
        for flag, value in (("--base", args.base), ("--tip", args.tip), ("--calibration", args.calibration)):
            words += [flag, value] if value is not None else []
        print(f"  {robot.dof} joints: joint {g.plan.locked[0]} locked, the first that leaves a closed form "
              f"(--lock J chooses another; '{shlex.join(words)}' lists them)")
    for line in g.plan.describe().splitlines():
        print("  " + line)
    for p in g.paths:
        print(f"wrote {p}")
    print(f"generated in {g.seconds * 1000:.0f} ms")
    return 0


# -- ik ----------------------------------------------------------------------------------------
def _locked_values(args: argparse.Namespace, robot, locked: tuple[int, ...]):
    """The locked joints' values for ``ikgen ik``: --locked, else those of --q; None for a solver
    without locked joints."""
    from .args import joint_values

    if not locked:
        if args.locked is not None:
            raise IkgenError(f"--locked: {robot.name}'s solver locks no joint (lock one with --lock J)")
        return None
    many = len(locked) > 1
    which = f"joint{'s' * many} {', '.join(map(str, locked))}"
    if args.locked is None:
        if args.q is None:
            raise IkgenError(f"{which} {'are' if many else 'is'} locked: give {'their values' if many else 'its value'} "
                             f"with --locked ({'degrees' if not args.rad else 'radians'})")
        return joints(robot, args.q, "--q", args.rad)[[j - 1 for j in locked]]
    if len(args.locked) != len(locked) or not all(np.isfinite(args.locked)):
        raise IkgenError(f"--locked needs {len(locked)} finite value{'s' * many}, one for {which}, got "
                         f"{' '.join(f'{v:g}' for v in args.locked)}")
    sub = robot.replace(joints=[robot.joints[j - 1] for j in locked])
    return joint_values(sub, args.locked, args.rad)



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
    add_lock(p)
    p.add_argument("--locked", type=float, nargs="+", metavar="V",
                   help="the locked joints' values, in joint order (degrees unless --rad; default with --q: "
                        "theirs)")
    add_runtime(p, "the generated C (compiled with cc) or the generated Python under numba")


def _cmd_ik(args: argparse.Namespace) -> int:
    robot = load(args.robot)
    err = None
    if args.q is not None:
        pose = finite_pose(robot.fk(joints(robot, args.q, "--q", args.rad)), "the --q values")
    else:
        pose, err = typed_pose(args.pose)
    solver = compile_solver(robot, args.backend, lock=args.lock)
    locked = _locked_values(args, robot, solver.locked)
    if err is not None:  # after the solver: a robot without a closed form gets its one error line only
        print(f"ikgen: note: the pose's rotation is {err:.2g} from orthonormal (max |R^T R - I|); "
              "solving its nearest rotation", file=sys.stderr)
    try:
        sols = solver.ik(pose) if locked is None else solver.ik(pose, locked)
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
