"""``ikgen track``: a Cartesian path under an S-curve, solved into a joint trajectory (CSV)."""

from __future__ import annotations

import argparse
import math
import sys
import time

from ..errors import IkgenError
from ..robot.robotfile import load
from ..runtime.compile import compile as compile_solver
from .args import command, add_runtime, joints, positive

TRACK_FLAGGED = 4  # exit code: the trajectory was written, but some samples are unreachable or jump


def add_track(sub) -> None:
    """Register ``ikgen track``."""
    p = command(sub, "track", _cmd_track,
                "plan a Cartesian path under an S-curve and solve it into a joint trajectory",
                "Sample a Cartesian path (a path file: line, arc or curve) under a 7- or "
                "15-segment S-curve speed law every dt seconds, solve each pose with the "
                "solution nearest the previous one, and write time, s, the tool pose, the "
                "joints and their velocity, acceleration and jerk as CSV (SI units, radians). "
                f"Exit 0 when every sample is reached without a jump, {TRACK_FLAGGED} when some "
                "are not (the CSV is still written and its status column marks them), 2 on "
                "bad input, 3 when the robot has no closed form.")
    p.add_argument("--path", required=True, metavar="PATH.toml", help="the path file (see the README)")
    p.add_argument("--law", choices=["s15", "s7"], default="s15",
                   help="15-segment (sine jerk, default) or 7-segment (square jerk) S-curve")
    p.add_argument("--vmax", type=float, required=True, metavar="V", help="largest path speed [m/s]")
    p.add_argument("--amax", type=float, required=True, metavar="A", help="largest path acceleration [m/s²]")
    p.add_argument("--jmax", type=float, required=True, metavar="J", help="largest path jerk [m/s³]")
    p.add_argument("--n", type=float, default=1.0,
                   help="s15: the jerk rises and falls in 1/n seconds (Equation 47; default 1)")
    p.add_argument("--dt", type=float, default=0.002, metavar="SECONDS", help="sample period (default 0.002)")
    p.add_argument("--time-scale", default="1", metavar="F|auto",
                   help="run the speed law F times slower (--vmax/F, --amax/F², --jmax/F³), or 'auto': as much "
                        "slower as keeps every joint within its speed and acceleration limits (the robot "
                        "file's vmax and amax, a URDF's velocity limits; default 1)")
    p.add_argument("--start-q", type=float, nargs="+", required=True, metavar="Q",
                   help="the start configuration, one value per joint (degrees unless --rad); the path starts "
                        "at its tool pose")
    p.add_argument("--rad", action="store_true", help="--start-q and --max-jump in radians")
    p.add_argument("--max-jump", type=float, default=None, metavar="DEG",
                   help="a joint moving more than this in one step is flagged as a jump (default 28.6479 = 0.5 rad)")
    p.add_argument("--out", required=True, metavar="FILE.csv", help="the CSV file to write")
    p.add_argument("--plot", metavar="FILE.png", help="also draw the path and joint curves (needs matplotlib)")
    add_runtime(p, "the solver backend")
    p.add_argument("--lock", type=int, action="append", metavar="J",
                   help="lock joint J (1-based; repeat for several) at its --start-q value for the whole path "
                        "(default for a robot with seven joints: the classifier's free joint, which ik_nearest "
                        "moves only where it must)")
    p.add_argument("--progress", action="store_true",
                   help="show a progress bar on stderr even when it is not a terminal")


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


def _time_scale(text: str) -> float:
    """--time-scale's number (> 0), or IkgenError."""
    try:
        f = float(text)
    except ValueError:
        f = math.nan
    if not (math.isfinite(f) and f > 0):
        raise IkgenError(f"--time-scale must be a number > 0 or 'auto', got {text!r}")
    return f


def _cmd_track(args: argparse.Namespace) -> int:
    # sympy (curves) and the solver load here, not when the command line starts
    from ..motion.follow import DEFAULT_MAX_JUMP
    from ..motion.paths import load_path
    from ..motion.scurve import law as speed_law
    from ..motion.track import scaled_law, track

    robot = load(args.robot)
    q0 = joints(robot, args.start_q, "--start-q", args.rad)
    if args.max_jump is None:
        max_jump = DEFAULT_MAX_JUMP
    else:
        max_jump = args.max_jump if args.rad else math.radians(args.max_jump)
    positive(max_jump, "--max-jump", shown=args.max_jump)
    for name in ("vmax", "amax", "jmax", "n", "dt"):
        positive(getattr(args, name), f"--{name}")
    if args.plot:
        from ..motion.plot import require_matplotlib
        require_matplotlib()  # before the work, not after it
    auto = args.time_scale == "auto"
    scale = 1.0 if auto else _time_scale(args.time_scale)
    if auto and not any(j.vmax or j.amax for j in robot.joints):
        raise IkgenError(f"--time-scale auto: {robot.name} has no joint speed or acceleration limits "
                         "(vmax, amax in the robot file; velocity limits in a URDF)")
    path = load_path(args.path).build(robot.fk(q0))
    try:
        law = speed_law(args.law, path.length, args.vmax / scale, args.amax / scale**2, args.jmax / scale**3, args.n)
    except (ArithmeticError, ValueError) as e:  # limits so far apart that the S-curve's arithmetic breaks down
        raise IkgenError(f"no {args.law} S-curve for --vmax {args.vmax:g} --amax {args.amax:g} --jmax {args.jmax:g} "
                         f"--n {args.n:g} over {path.length:.6g} m: the numbers are too far apart ({e})") from None
    show = args.progress or sys.stderr.isatty()
    progress = _Progress(f"ikgen track {robot.name}", 0.0 if args.progress else 0.5) if show else None
    solver = compile_solver(robot, args.backend, lock=args.lock) if args.lock else None
    result = track(robot, path, law, q0, dt=args.dt, solver=solver, backend=args.backend, max_jump=max_jump,
                   progress=progress)
    # slower by the excess (speeds scale with 1/F, accelerations 1/F²): once is exact but for the
    # finite differences and the last sample's rounding, so at most three times
    for _ in range(3 if auto else 0):
        excess = result.speed_excess
        if excess <= 1.0:
            break
        scale *= excess * (1 + 1e-6)
        law = scaled_law(law, excess * (1 + 1e-6))
        result = track(robot, path, law, q0, dt=args.dt, solver=solver, backend=args.backend, max_jump=max_jump,
                       progress=progress)
    try:
        result.write_csv(args.out)
    except OSError as e:
        raise IkgenError(f"cannot write {args.out}: {e.strerror}") from None
    n = len(result.t)
    ik = result.seconds["ik"]
    print(f"{robot.name}: {path.describe()}")
    print(law.describe())
    if scale != 1.0:
        print(f"time scale {scale:.4g}{' (auto: the joints within their speed and acceleration limits)' if auto else ''}")
    print(f"{n} samples every {args.dt:g} s: IK {ik:.3g} s ({1e6 * ik / n:.3g} µs per sample); "
          f"max position error {result.err_pos.max():.2g} m, max rotation error {result.err_rot.max():.2g} rad")
    print(f"wrote {args.out}")
    if args.plot:
        from ..motion.plot import plot_track
        plot_track(result, args.plot)
        print(f"wrote {args.plot}")
    if not result.ok:
        print(f"ikgen: error: {result.problems()}", file=sys.stderr)
        return TRACK_FLAGGED
    return 0
