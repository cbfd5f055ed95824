"""The ``ikgen`` command line.

Each sub-command is a ``_cmd_<name>(args) -> int`` function plus an ``_add_<name>(subparsers)``
that registers it; ``_COMMANDS`` lists the registrations. Add a command by writing both and
appending its ``_add_`` function there.

Exit codes: 0 success, 2 bad input (``IkgenError.exit_code``; 3 for ``NoClosedForm``), with a
one-line ``ikgen: error: ...`` on stderr and no traceback; 4 from ``ikgen track`` when the
trajectory it wrote has unreachable or jumping samples.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from typing import Callable, Sequence

import numpy as np

from ._version import __version__
from .errors import IkgenError
from .robot.model import Robot, xyz_rpy
from .robot.robotfile import builtin_robots, dump, load
from .runtime.compile import compile as compile_solver
from .method.classify import classify
from .codegen.generate import generate
from .errors import NoClosedForm
from .method.structure import DEFAULT_ANGLE_TOL, DEFAULT_LENGTH_TOL, Tolerance, axis_relations
from .robot.urdf import DEFAULT_PARALLEL_TOL

ROBOT_HELP = ("a robot file (TOML or JSON), the name of a built-in robot (see 'ikgen robots'), or a URDF file "
              "(with --base and --tip)")


class _Parser(argparse.ArgumentParser):
    """argparse, but usage errors are one line and exit 2 like every other bad input."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"ikgen: error: {message} (see '{self.prog} --help')\n")


def _fmt(x: float, digits: int = 10) -> str:
    """A number with up to ``digits`` significant digits and no '-0'."""
    s = f"{x:.{digits}g}"
    return "0" if s in ("-0", "0") else s


def _table(rows: list[list[str]], right: set[int]) -> list[str]:
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    return ["  ".join(c.rjust(w) if i in right else c.ljust(w) for i, (c, w) in enumerate(zip(r, widths))).rstrip()
            for r in rows]


def joint_values(robot: Robot, q, rad: bool) -> np.ndarray:
    """Joint values as typed on the command line to radians and metres: degrees unless rad, for
    turning joints; a prismatic joint's value is a length in metres either way."""
    q = np.asarray(q, dtype=float)
    return q if rad else np.where([j.prismatic for j in robot.joints], q, np.radians(q))


# -- robots ------------------------------------------------------------------------------------
def _add_robots(sub) -> None:
    p = sub.add_parser("robots", help="list the built-in robots",
                       description="List the built-in robots, one per line with a short description.")
    p.set_defaults(func=_cmd_robots)


def _cmd_robots(args: argparse.Namespace) -> int:
    robots = builtin_robots()
    for line in _table([[r.name, r.description] for r in robots], right=set()):
        print(line)
    return 0


# -- show --------------------------------------------------------------------------------------
def _add_show(sub) -> None:
    p = sub.add_parser("show", help="print a robot's DH table, limits and axis relations",
                       description="Print a robot's standard-DH table (lengths in m, angles in degrees), "
                                   "joint limits, base and tool transforms, and its axis relations the way "
                                   "the paper writes them.")
    p.add_argument("robot", metavar="ROBOT", help=ROBOT_HELP)
    p.set_defaults(func=_cmd_show)


def _frame_line(label: str, m: np.ndarray) -> str:
    xyz, rpy = xyz_rpy(m)
    return (f"{label}: xyz = [{', '.join(_fmt(v) for v in xyz)}] m, "
            f"rpy = [{', '.join(_fmt(math.degrees(v)) for v in rpy)}] deg (R = Rz(yaw) Ry(pitch) Rx(roll))")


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
            lim = f"[{_fmt(j.limits[0])}, {_fmt(j.limits[1])}] m"
        else:
            lim = f"[{_fmt(math.degrees(j.limits[0]))}, {_fmt(math.degrees(j.limits[1]))}]"
        rows.append([str(k), j.type, _fmt(j.d), _fmt(j.a), _fmt(math.degrees(j.alpha)),
                     _fmt(math.degrees(j.offset)), lim])
    out += ["  " + line for line in _table(rows, right={0, 2, 3, 4, 5})]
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
def _add_fk(sub) -> None:
    p = sub.add_parser("fk", help="print the tool pose for given joint values",
                       description="Forward kinematics: print the 4x4 pose of the tool in the world "
                                   "(base · A_1 ··· A_n · tool) for the given joint values, to 4 decimals.")
    p.add_argument("robot", metavar="ROBOT", help=ROBOT_HELP)
    p.add_argument("--q", type=float, nargs="+", required=True, metavar="Q",
                   help="one value per joint, base first (degrees unless --rad; metres for a prismatic joint)")
    p.add_argument("--rad", action="store_true", help="the --q values are in radians")
    p.set_defaults(func=_cmd_fk)


def _cmd_fk(args: argparse.Namespace) -> int:
    robot = load(args.robot)
    q = np.array(args.q, dtype=float)
    if q.size != robot.dof:
        raise IkgenError(f"{robot.name} has {robot.dof} joints, but --q gave {q.size} value{'s' * (q.size != 1)}")
    if not np.all(np.isfinite(q)):
        raise IkgenError(f"--q values must be finite numbers, got {' '.join(_fmt(v) for v in q)}")
    pose = robot.fk(joint_values(robot, q, args.rad))
    for row in pose:
        # Adding 0.0 turns a rounded -0.0 into 0.0, so no entry prints as "-0.0000".
        print(" ".join(f"{round(v, 4) + 0.0:9.4f}" for v in row))
    return 0


# -- classify ----------------------------------------------------------------------------------
def _add_tol(p) -> None:
    p.add_argument("--angle-tol", type=float, default=DEFAULT_ANGLE_TOL, metavar="RAD",
                   help=f"alpha within this of 0, ±90° or 180° counts as that value (default {DEFAULT_ANGLE_TOL:g})")
    p.add_argument("--length-tol", type=float, default=DEFAULT_LENGTH_TOL, metavar="M",
                   help=f"a or d within this of 0 counts as 0 (default {DEFAULT_LENGTH_TOL:g} m)")


def _tol(args) -> Tolerance:
    for name in ("angle_tol", "length_tol"):
        v = getattr(args, name)
        if not (math.isfinite(v) and v >= 0):
            raise IkgenError(f"--{name.replace('_', '-')} must be a finite number >= 0, got {v}")
    return Tolerance(angle=args.angle_tol, length=args.length_tol)


def _add_classify(sub) -> None:
    p = sub.add_parser("classify", help="decide whether the robot has a closed-form inverse, and how",
                       description="Print the axis relations and the plan of basic problems that solves the "
                                   "robot's inverse kinematics (the paper's Figure 2), or the reason there is "
                                   "no closed form. Exit 0 when there is one, 3 when there is not.")
    p.add_argument("robot", metavar="ROBOT", help=ROBOT_HELP)
    p.add_argument("--json", action="store_true", help="print the plan (or the reason) as JSON")
    _add_tol(p)
    p.set_defaults(func=_cmd_classify)


def _cmd_classify(args: argparse.Namespace) -> int:
    robot = load(args.robot)
    tol = _tol(args)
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
    print(f"axes: {plan.relations}")
    print(plan.describe())
    print(f"(alpha tolerance {tol.angle:g} rad, length tolerance {tol.length:g} m)")
    return 0


# -- generate ----------------------------------------------------------------------------------
def _add_generate(sub) -> None:
    p = sub.add_parser("generate", help="write the robot's solver in Python (numba) and/or C",
                       description="Classify the robot, derive its solver and write it: <name>_ik.py "
                                   "(Python, numba) and/or <name>_ik.h and <name>_ik.c (C99).")
    p.add_argument("robot", metavar="ROBOT", help=ROBOT_HELP)
    p.add_argument("--lang", choices=["python", "c", "all"], default="all", help="which solver to write (default all)")
    p.add_argument("--out", default=".", metavar="DIR", help="directory to write into (default: current)")
    _add_tol(p)
    p.set_defaults(func=_cmd_generate)


def _cmd_generate(args: argparse.Namespace) -> int:
    robot = load(args.robot)
    try:
        g = generate(robot, args.lang, args.out, _tol(args))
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
def _add_ik(sub) -> None:
    p = sub.add_parser("ik", help="solve one pose and print every solution",
                       description="Solve the inverse kinematics of one pose with the robot's generated solver "
                                   "and print every solution in degrees, like the paper's tables. Give the pose "
                                   "as 16 (or 12) row-major numbers with --pose, or as joint values with --q "
                                   "(the pose is then their forward kinematics).")
    p.add_argument("robot", metavar="ROBOT", help=ROBOT_HELP)
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--pose", type=float, nargs="+", metavar="T", help="the 4x4 tool pose, row-major (metres)")
    g.add_argument("--q", type=float, nargs="+", metavar="Q", help="joint values whose pose to solve (degrees unless --rad; metres for a prismatic joint)")
    p.add_argument("--rad", action="store_true", help="--q values and the printed solutions in radians")
    p.add_argument("--backend", choices=["numba", "c"], default="c",
                   help="the generated C (compiled with cc) or the generated Python under numba (default c)")
    p.set_defaults(func=_cmd_ik)


def _cmd_ik(args: argparse.Namespace) -> int:
    robot = load(args.robot)
    if args.q is not None:
        q = np.array(args.q, dtype=float)
        if q.size != robot.dof or not np.all(np.isfinite(q)):
            raise IkgenError(f"{robot.name} has {robot.dof} joints: --q needs {robot.dof} finite values, got {q.size}")
        pose = robot.fk(joint_values(robot, q, args.rad))
    else:
        v = np.array(args.pose, dtype=float)
        if v.size not in (12, 16) or not np.all(np.isfinite(v)):
            raise IkgenError(f"--pose needs 16 (or 12) finite row-major numbers, got {v.size}")
        pose = np.vstack([v[:12].reshape(3, 4), [0, 0, 0, 1]])
    solver = compile_solver(robot, args.backend)
    sols = solver.ik(pose)
    print("pose:")
    for row in pose:
        print("  " + " ".join(f"{round(x, 4) + 0.0:9.4f}" for x in row))
    unit = "rad" if args.rad else "deg"
    rows = [["No."] + [f"d{k + 1} [m]" if j.prismatic else f"θ{k + 1} [{unit}]" for k, j in enumerate(robot.joints)]]
    for i, s in enumerate(sols, start=1):
        vals = s if args.rad else np.where([j.prismatic for j in robot.joints], s, np.degrees(s))
        rows.append([str(i)] + [f"{round(x, 4) + 0.0:.4f}" for x in vals])
    print(f"{len(sols)} solution{'s' * (len(sols) != 1)} ({solver.backend}):")
    if len(sols):
        for line in _table(rows, right=set(range(robot.dof + 1))):
            print("  " + line)
    return 0


# -- dh ----------------------------------------------------------------------------------------
def _add_dh(sub) -> None:
    p = sub.add_parser("dh", help="convert a URDF chain to a DH table (and a robot file)",
                       description="Read the chain from --base to --tip of a URDF, convert it to an exact "
                                   "standard-DH table with theta offsets and base/tool transforms, and print the "
                                   "table, the FK check against the URDF, and how close each pair of consecutive "
                                   "axes is to parallel or perpendicular (to choose --angle-tol). With --out, "
                                   "write the table as a robot file.")
    p.add_argument("urdf", metavar="URDF", help="a URDF file")
    p.add_argument("--out", metavar="FILE", help="write the robot file here (.toml, or .json for JSON)")
    p.add_argument("--parallel-tol", type=float, default=DEFAULT_PARALLEL_TOL, metavar="RAD",
                   help="convert axes within this of parallel as exactly parallel: not exact, but no far-away "
                        f"common normal (default {DEFAULT_PARALLEL_TOL:g})")
    p.set_defaults(func=_cmd_dh)


def _cmd_dh(args: argparse.Namespace) -> int:
    from .robot import urdf

    if not (math.isfinite(args.parallel_tol) and args.parallel_tol >= 0):
        raise IkgenError(f"--parallel-tol must be a finite number >= 0, got {args.parallel_tol}")
    conv = urdf.convert(urdf.read(args.urdf).chain(args.base, args.tip), args.parallel_tol)
    print(show_text(conv.robot))
    print()
    print(conv.text())
    if args.out:
        try:
            dump(conv.robot, args.out)
        except OSError as e:
            raise IkgenError(f"cannot write {args.out}: {e.strerror}") from None
        print(f"wrote {args.out}")
    return 0


def _add_links(p) -> None:
    """--base and --tip, for a URDF: every command that takes a robot has them (see build_parser)."""
    p.add_argument("--base", metavar="LINK", help="URDF only: the chain's base link (default: the root link)")
    p.add_argument("--tip", metavar="LINK",
                   help="URDF only: the chain's tip link (default: the one leaf below the base, if there is one)")


# -- track -------------------------------------------------------------------------------------
TRACK_FLAGGED = 4  # exit code: the trajectory was written, but some samples are unreachable or jump


def _add_track(sub) -> None:
    p = sub.add_parser("track", help="plan a Cartesian path under an S-curve and solve it into a joint trajectory",
                       description="Sample a Cartesian path (a path file: line, arc or curve) under a 7- or "
                                   "15-segment S-curve speed law every dt seconds, solve each pose with the "
                                   "solution nearest the previous one, and write time, s, the tool pose, the "
                                   "joints and their velocity, acceleration and jerk as CSV (SI units, radians). "
                                   f"Exit 0 when every sample is reached without a jump, {TRACK_FLAGGED} when some "
                                   "are not (the CSV is still written and its status column marks them), 2 on "
                                   "bad input, 3 when the robot has no closed form.")
    p.add_argument("robot", metavar="ROBOT", help=ROBOT_HELP)
    p.add_argument("--path", required=True, metavar="PATH.toml", help="the path file (see the README)")
    p.add_argument("--law", choices=["s15", "s7"], default="s15",
                   help="15-segment (sine jerk, default) or 7-segment (square jerk) S-curve")
    p.add_argument("--vmax", type=float, required=True, metavar="V", help="largest path speed [m/s]")
    p.add_argument("--amax", type=float, required=True, metavar="A", help="largest path acceleration [m/s²]")
    p.add_argument("--jmax", type=float, required=True, metavar="J", help="largest path jerk [m/s³]")
    p.add_argument("--n", type=float, default=1.0,
                   help="s15: the jerk rises and falls in 1/n seconds (Equation 47; default 1)")
    p.add_argument("--dt", type=float, default=0.002, metavar="SECONDS", help="sample period (default 0.002)")
    p.add_argument("--start-q", type=float, nargs="+", required=True, metavar="Q",
                   help="the start configuration, one value per joint (degrees unless --rad); the path starts "
                        "at its tool pose")
    p.add_argument("--rad", action="store_true", help="--start-q and --max-jump in radians")
    p.add_argument("--max-jump", type=float, default=None, metavar="DEG",
                   help="a joint moving more than this in one step is flagged as a jump (default 28.6479 = 0.5 rad)")
    p.add_argument("--out", required=True, metavar="FILE.csv", help="the CSV file to write")
    p.add_argument("--plot", metavar="FILE.png", help="also draw the path and joint curves (needs matplotlib)")
    p.add_argument("--backend", choices=["numba", "c"], default="c", help="the solver backend (default c)")
    p.add_argument("--progress", action="store_true",
                   help="show a progress bar on stderr even when it is not a terminal")
    p.set_defaults(func=_cmd_track)


class _Progress:
    """A one-line progress bar on stderr, redrawn at most ten times a second, first drawn once the
    run has taken ``delay`` seconds (so a short run on a terminal shows none)."""

    def __init__(self, label: str, delay: float = 0.0) -> None:
        self.label, self.last, self.delay, self.shown = label, 0.0, delay, False
        self.start: float | None = None

    def __call__(self, done: int, total: int) -> None:
        now = time.monotonic()
        if self.start is None:
            self.start = now
        if not self.shown and now - self.start < self.delay:
            return
        if done < total and now - self.last < 0.1:
            return
        self.last, self.shown = now, True
        frac = done / total if total else 1.0
        bar = "#" * int(30 * frac)
        sys.stderr.write(f"\r{self.label} [{bar:<30}] {100 * frac:5.1f}% {done}/{total}")
        if done >= total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def _cmd_track(args: argparse.Namespace) -> int:
    from .motion.follow import DEFAULT_MAX_JUMP
    from .motion.paths import load_path
    from .motion.scurve import law as speed_law
    from .motion.track import track

    robot = load(args.robot)
    q = np.array(args.start_q, dtype=float)
    if q.size != robot.dof or not np.all(np.isfinite(q)):
        raise IkgenError(f"{robot.name} has {robot.dof} joints: --start-q needs {robot.dof} finite values, "
                         f"got {q.size}")
    q0 = joint_values(robot, q, args.rad)
    if args.max_jump is None:
        max_jump = DEFAULT_MAX_JUMP
    else:
        max_jump = args.max_jump if args.rad else math.radians(args.max_jump)
    if not (math.isfinite(max_jump) and max_jump > 0):
        raise IkgenError(f"--max-jump must be a finite number > 0, got {args.max_jump:g}")
    for name in ("vmax", "amax", "jmax", "n", "dt"):
        v = getattr(args, name)
        if not (math.isfinite(v) and v > 0):
            raise IkgenError(f"--{name} must be a finite number > 0, got {v:g}")
    if args.plot:
        from .motion.plot import require_matplotlib
        require_matplotlib()  # before the work, not after it
    path = load_path(args.path).build(robot.fk(q0))
    law = speed_law(args.law, path.length, args.vmax, args.amax, args.jmax, args.n)
    show = args.progress or sys.stderr.isatty()
    progress = _Progress(f"ikgen track {robot.name}", 0.0 if args.progress else 0.5) if show else None
    result = track(robot, path, law, q0, dt=args.dt, backend=args.backend, max_jump=max_jump, progress=progress)
    try:
        result.write_csv(args.out)
    except OSError as e:
        raise IkgenError(f"cannot write {args.out}: {e.strerror}") from None
    n = len(result.t)
    ik = result.seconds["ik"]
    print(f"{robot.name}: {path.describe()}")
    print(law.describe())
    print(f"{n} samples every {args.dt:g} s: IK {ik:.3g} s ({1e6 * ik / n:.3g} µs per sample); "
          f"max position error {result.err_pos.max():.2g} m, max rotation error {result.err_rot.max():.2g} rad")
    print(f"wrote {args.out}")
    if args.plot:
        from .motion.plot import plot_track
        plot_track(result, args.plot)
        print(f"wrote {args.plot}")
    if not result.ok:
        print(f"ikgen: error: {result.problems()}", file=sys.stderr)
        return TRACK_FLAGGED
    return 0


_COMMANDS: list[Callable] = [_add_robots, _add_show, _add_fk, _add_classify, _add_generate, _add_ik, _add_dh,
                             _add_track]


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every registered sub-command."""
    parser = _Parser(prog="ikgen", description="Generate closed-form inverse-kinematics solvers from a robot's "
                                               "standard Denavit-Hartenberg table.")
    parser.add_argument("--version", action="version", version=f"ikgen {__version__}")
    sub = parser.add_subparsers(title="commands", dest="command", metavar="COMMAND", required=True,
                                parser_class=_Parser)
    for add in _COMMANDS:
        add(sub)
    for p in sub.choices.values():  # every command that reads a robot: --base/--tip for a URDF
        if any(a.dest in ("robot", "urdf") for a in p._actions):
            _add_links(p)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ikgen command line; returns the exit code."""
    for stream in (sys.stdout, sys.stderr):
        # Axis relations print as ⊥ and ∥: never die on a terminal that cannot show them.
        if hasattr(stream, "reconfigure"):
            stream.reconfigure(errors="replace")
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as e:  # --help, --version and usage errors: argparse has printed already
        return e.code if isinstance(e.code, int) else 0
    try:
        if isinstance(getattr(args, "robot", None), str):
            # ROBOT is read once, here, for every command (a URDF with its --base/--tip chain); the
            # commands' own load(args.robot) then passes the Robot through.
            args.robot = load(args.robot, base_link=args.base, tip_link=args.tip)
        return args.func(args)
    except IkgenError as e:
        print("ikgen: error: " + " ".join(str(e).split("\n")), file=sys.stderr)
        return e.exit_code
    except BrokenPipeError:  # e.g. `ikgen robots | head -1`: stop quietly, as cat would
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except KeyboardInterrupt:
        return 130
