"""A URDF chain (``ikgen.robot.urdf.Chain``) converted to an exact standard-DH table, and the report on it.

The conversion (``convert``) places the DH frames on the joint axes of the zero configuration, all in
the base link's frame:

* frame 0: z along axis 1, origin the foot of the base link's origin on axis 1, x the base link's
  x (or y) made perpendicular to z; ``base`` is this frame.
* frame k (1 <= k < n): z along axis k+1; x along the common normal of axes k and k+1, of its two
  directions the one nearer x_{k-1} (so that |offset_k| <= 90°; a_k may then be negative); origin
  where that normal meets axis k+1. Parallel axes have no unique common normal: the one through the
  previous origin is taken (d_k = 0). Intersecting axes give a_k = 0.
* frame n: z along axis n, origin the foot of the tip link's origin on axis n, x the tip link's x
  (or y) made perpendicular to z; ``tool`` is the tip link in this frame.

Each DH row is then read off the relative transform of consecutive frames. Every frame is rigid in
its link and each z is the URDF axis itself (same sense), so theta_k = q_k + offset_k holds for
every q: the conversion is exact, whatever the angles between the axes. Only axes within
``parallel_tol`` of parallel (default 1e-9 rad: round-off) are made exactly parallel. The one price
of exactness: two axes a small angle eps from parallel have their unique common normal far away
(about distance / eps along the axes), so d_k and d_{k+1} are huge and of opposite sign; the report
(``Conversion.text``) says so, how far snapping alpha would move the tool, and what a larger
``parallel_tol`` would cost instead.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Sequence

import numpy as np

from ..errors import RobotError
from ..method.structure import DEFAULT_ANGLE_TOL, Tolerance, axis_relations, default_tolerance
from .model import Joint, Robot, normalize_name

if TYPE_CHECKING:
    from .urdf import Chain

# rad: axes closer than this to parallel are converted as parallel (the plan's default angle
# tolerance: the URDF stays the exact model the solver refines its answers on)
DEFAULT_PARALLEL_TOL = DEFAULT_ANGLE_TOL
CHECK_CONFIGURATIONS = 1000  # random configurations of the FK checks in the report
NEAR_IDEAL = 0.1  # rad: a pair this close to 0, 90° or 180° is reported as "near"


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """u × v of two 3-vectors (np.cross costs twenty times more for one pair)."""
    return np.array([u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]])


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _perp_axis(z: np.ndarray, frame: np.ndarray) -> np.ndarray:
    """The frame's x axis made perpendicular to z (its y axis when x is within 30° of z)."""
    for col in (0, 1):
        v = frame[:3, col] - (frame[:3, col] @ z) * z
        if np.linalg.norm(v) > 0.5:
            return _unit(v)
    raise AssertionError("unreachable: x and y of a frame cannot both be within 30 degrees of z")


def _frame(x: np.ndarray, z: np.ndarray, origin: np.ndarray) -> np.ndarray:
    f = np.eye(4)
    f[:3, 0], f[:3, 1], f[:3, 2], f[:3, 3] = x, _cross(z, x), z, origin
    return f


def _clean_length(x: float) -> float:
    """Round-off dust off a length: 1e-17 -> 0, 0.08915900000000001 -> 0.089159 (15 significant digits)."""
    return 0.0 if abs(x) < 1e-15 else float(f"{x:.15g}") + 0.0


def _clean_angle(x: float) -> float:
    """An angle within 1e-14 rad of a multiple of 90° becomes it exactly (-0 becomes 0)."""
    k = round(x / (math.pi / 2))
    ideal = math.radians(90 * k)
    return ideal + 0.0 if abs(x - ideal) <= 1e-14 else x


@dataclass(frozen=True)
class Pair:
    """Axes k and k+1 (1-based k) of the URDF at q = 0, and how the conversion treated them."""

    k: int
    joints: tuple[str, str]
    angle: float  # rad in [0, pi]: between the axis directions
    ideal: float  # the nearest of 0, pi/2, pi
    distance: float  # shortest distance between the two axis lines, m
    made_parallel: bool  # within parallel_tol of parallel but not exactly: converted as parallel

    @property
    def deviation(self) -> float:
        return abs(self.angle - self.ideal)

    @property
    def relation(self) -> str:
        name = {0.0: "parallel", math.pi: "antiparallel"}.get(self.ideal, "perpendicular")
        if self.ideal == math.pi / 2:
            name += ", intersecting" if self.distance <= 1e-9 else ", skew"
        return name


@dataclass(frozen=True)
class Conversion:
    """A converted chain: the robot, the axis pairs, and the measured FK agreement."""

    chain: Chain
    robot: Robot
    pairs: tuple[Pair, ...]
    parallel_tol: float
    fk_position_error: float  # m, max over CHECK_CONFIGURATIONS random configurations
    fk_rotation_error: float  # max |R_dh - R_urdf| entry

    def text(self) -> str:
        return report_text(self)


def _closest(p1: np.ndarray, u1: np.ndarray, p2: np.ndarray, u2: np.ndarray) -> tuple[float, float]:
    """Parameters (t, s) of the closest points p1 + t u1 and p2 + s u2 of two non-parallel lines."""
    n = _cross(u1, u2)
    nn = float(n @ n)
    w = p2 - p1
    return float(_cross(w, u2) @ n) / nn, float(_cross(w, u1) @ n) / nn


def _z_to(axis: np.ndarray) -> np.ndarray:
    """A 4x4 rotation taking z to the unit vector ``axis``: the shortest turn, or for an axis in
    the lower half-space a half turn about x followed by the shortest turn from -z (so that the
    formula never divides by a small 1 + cos)."""
    if axis[2] < 0:
        return _z_to(-axis) @ np.diag([1.0, -1.0, -1.0, 1.0])
    v = _cross((0.0, 0.0, 1.0), axis)
    k = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    r = np.eye(4)
    r[:3, :3] = np.eye(3) + k + (k @ k) / (1.0 + float(axis[2]))
    return r


def exact_frames(chain: Chain, base: np.ndarray, tool: np.ndarray) -> list[np.ndarray]:
    """The URDF chain as exact kinematics (``Robot.frames``): F_0 ... F_n with
    base · F_0 · J_1(q_1) · F_1 ··· J_n(q_n) · F_n · tool the URDF's own forward kinematics.

    Each joint's frame is its URDF joint frame turned so that z is the joint's axis; F_k runs from
    there through the fixed origins to the next joint's frame."""
    out = []
    acc = np.linalg.inv(base)
    for j in chain.joints:
        acc = acc @ j.origin
        if j.movable:
            r = _z_to(np.asarray(j.axis, dtype=float))
            out.append(acc @ r)
            acc = r.T.copy()
    out.append(acc @ np.linalg.inv(tool))
    return out


def _dh_row(m: np.ndarray) -> tuple[float, float, float, float]:
    """(offset, d, a, alpha) of a relative transform Rotz(offset) Transz(d) Transx(a) Rotx(alpha)."""
    theta = math.atan2(m[1, 0], m[0, 0])
    alpha = math.atan2(m[2, 1], m[2, 2])
    a = m[0, 3] * math.cos(theta) + m[1, 3] * math.sin(theta)
    return theta, float(m[2, 3]), float(a), alpha


def fk_errors(chain: Chain, robot: Robot, n: int = CHECK_CONFIGURATIONS, seed: int = 0) -> tuple[float, float]:
    """Max position (m) and rotation-entry differences of the two FKs on n random configurations in [-pi, pi]."""
    q = np.random.default_rng(seed).uniform(-math.pi, math.pi, (n, chain.dof))
    q[0] = 0.0
    a, b = chain.fk(q), robot.fk(q)
    return (float(np.abs(a[:, :3, 3] - b[:, :3, 3]).max()), float(np.abs(a[:, :3, :3] - b[:, :3, :3]).max()))


def convert(chain: Chain, parallel_tol: float = DEFAULT_PARALLEL_TOL, name: str | None = None,
            check: bool = True) -> Conversion:
    """The chain as an equivalent standard-DH robot (see the module's docstring for the frames);
    ``check``: measure the table's FK against the chain's (``Conversion.fk_position_error``; 0
    without)."""
    if not (math.isfinite(parallel_tol) and parallel_tol >= 0):
        raise RobotError(f"the parallel tolerance must be a finite number >= 0, got {parallel_tol}")
    # Axis lines at q = 0 in the base link's frame.
    t = np.eye(4)
    points, axes, limits, speeds = [], [], [], []
    for j in chain.joints:
        t = t @ j.origin
        if j.movable:
            points.append(t[:3, 3].copy())
            axes.append(t[:3, :3] @ j.axis)
            limits.append(j.limits)
            speeds.append(j.velocity)
    tip = t
    n = len(axes)
    names = [j.name for j in chain.movable]

    pairs = []
    for k in range(n - 1):
        u, v = axes[k], axes[k + 1]
        angle = math.atan2(float(np.linalg.norm(_cross(u, v))), float(u @ v))
        ideal = min((0.0, math.pi / 2, math.pi), key=lambda x: abs(angle - x))
        w = points[k + 1] - points[k]
        c = _cross(u, v)
        if np.linalg.norm(c) > 1e-12:
            dist = abs(float(w @ _unit(c)))
        else:
            dist = float(np.linalg.norm(w - (w @ u) * u))
        pairs.append(Pair(k + 1, (names[k], names[k + 1]), angle, ideal, dist,
                          made_parallel=1e-12 < min(angle, math.pi - angle) <= parallel_tol))

    frames = []
    z = axes[0]
    o = points[0] + float((-points[0]) @ z) * z  # foot of the base origin on axis 1
    x = _perp_axis(z, np.eye(4))
    frames.append(_frame(x, z, o))
    for k in range(n - 1):
        z_prev, o_prev, x_prev = z, o, x
        p, u = points[k + 1], axes[k + 1]
        # Axis k is the DH one (o_prev, z_prev): after a pair made parallel, not quite the URDF's.
        # Whether a pair is made parallel is the URDF's own pair's angle (as the report gives it):
        # in a run of nearly parallel axes the DH axis may drift from the URDF's by more.
        cos = float(z_prev @ u)
        if min(pairs[k].angle, math.pi - pairs[k].angle) <= parallel_tol:
            z = z_prev if cos > 0 else -z_prev
            o = p + float((o_prev - p) @ z) * z  # the normal through the previous origin: d_k = 0
            gap = o - o_prev
            gap = gap - float(gap @ z) * z
            if np.linalg.norm(gap) > 1e-12:
                x = _unit(gap)
                x = x if x @ x_prev >= 0 else -x
            else:  # the same line: any normal; keep x (offset 0)
                x = x_prev
        else:
            z = u
            _, sk = _closest(o_prev, z_prev, p, z)
            x = _unit(_cross(z_prev, z))
            x = x if x @ x_prev >= 0 else -x
            o = p + sk * z
        frames.append(_frame(x, z, o))
    # Frame n: on axis n, x from the tip link.
    o = o + float((tip[:3, 3] - o) @ z) * z
    x = _perp_axis(z, tip)
    frames.append(_frame(x, z, o))

    rows = []
    for k in range(n):
        m = np.linalg.inv(frames[k]) @ frames[k + 1]
        offset, d, a, alpha = _dh_row(m)
        rows.append(Joint(d=_clean_length(d), a=_clean_length(a), alpha=_clean_angle(alpha),
                          offset=_clean_angle(offset), limits=limits[k], vmax=speeds[k], name=names[k]))
    base = frames[0].copy()
    tool = np.linalg.inv(frames[n]) @ tip
    for f in (base, tool):
        f[:3, 3] = [_clean_length(v) for v in f[:3, 3]]
        f[:3, :3] = np.where(np.abs(f[:3, :3]) < 1e-15, 0.0, f[:3, :3])
        f[3] = (0.0, 0.0, 0.0, 1.0)
    desc = f"from {Path(chain.source).name}: {chain.base_link} -> {chain.tip_link} ({', '.join(names)})"
    try:
        robot_name = normalize_name(name if name is not None else chain.robot_name)
    except RobotError:
        robot_name = "urdf_robot"
    if name is None:
        from .robotfile import builtin_names

        if robot_name in builtin_names():
            # the solver's C functions and files are named after the robot: a URDF UR5 and the
            # built-in UR5 can then be linked into one program
            robot_name += "_urdf"
    # the DH table is the structure the closed form is planned on; the URDF's origins and axes
    # stay the exact model (Robot.fk), which the solver refines its answers on
    robot = Robot(robot_name, rows, description=desc, base=base, tool=tool, exact=exact_frames(chain, base, tool))
    pos, rot = fk_errors(chain, robot.nominal) if check else (0.0, 0.0)
    return Conversion(chain, robot, tuple(pairs), parallel_tol, pos, rot)


# -- the report ---------------------------------------------------------------------------------
def _g(x: float, digits: int = 2) -> str:
    s = f"{x:.{digits}g}"
    return "0" if s in ("0", "-0") else s


def snapped(robot: Robot, ks: Sequence[int]) -> Robot:
    """The robot with alpha_k (1-based) of the given rows snapped to the nearest of 0, ±90°, 180°."""
    joints = list(robot.joints)
    for k in ks:
        j = joints[k - 1]
        ideal = round(j.alpha / (math.pi / 2)) * (math.pi / 2)
        joints[k - 1] = dataclasses.replace(j, alpha=ideal)
    return robot.replace(joints=joints)


def snap_error(robot: Robot, ks: Sequence[int], n: int = 200, seed: int = 1) -> float:
    """How far (m) the tool moves, at most over n random configurations, when alpha_k of rows ``ks`` is snapped."""
    q = np.random.default_rng(seed).uniform(-math.pi, math.pi, (n, robot.dof))
    a, b = robot.nominal.fk(q), snapped(robot.nominal, ks).fk(q)
    return float(np.linalg.norm(a[:, :3, 3] - b[:, :3, 3], axis=1).max())


def _tol_up(v: float, below: float | None = None) -> float:
    """A short tolerance >= v: v rounded up to one significant digit (3.7e-06 -> 4e-06), or to more
    digits if needed to stay clear of ``below`` (under the midpoint of v and below)."""
    for digits in range(1, 8):
        step = 10.0 ** (math.floor(math.log10(v)) - digits + 1)
        r = float(f"{math.ceil(v / step) * step:.{digits}g}")
        r = r if r >= v else r + step
        if below is None or r < v + (below - v) / 2:
            return r
    return v


def report_text(c: Conversion) -> str:
    """The report ``ikgen dh`` prints: the chain, the FK check, the axis pairs and --angle-tol advice."""
    chain = c.chain
    fixed = len(chain.joints) - chain.dof
    out = [f"URDF {chain.source}: {chain.base_link} -> {chain.tip_link}, {chain.dof} revolute joint"
           f"{'s' * (chain.dof != 1)}" + (f" ({fixed} fixed joint{'s' * (fixed != 1)} folded into the neighbours)"
                                          if fixed else "")]
    out.append("joints: " + ", ".join(f"{k} {j.name}" + (" (continuous)" if j.type == "continuous" else "")
                                      for k, j in enumerate(chain.movable, start=1)))
    why = ""
    if c.fk_position_error > 1e-9:
        made = [f"{p.k}-{p.k + 1}" for p in c.pairs if p.made_parallel]
        why = (f": not exact, pair{'s' * (len(made) != 1)} {', '.join(made)} made parallel (--parallel-tol "
               f"{c.parallel_tol:g}); the solver is planned on the table and refines its answers on the URDF"
               if made else ": round-off of the far common normals below")
    out.append(f"FK check: the DH table and the URDF agree to {_g(c.fk_position_error)} m and "
               f"{_g(c.fk_rotation_error)} in the rotation ({CHECK_CONFIGURATIONS} random configurations){why}")
    if not c.pairs:
        return "\n".join(out)
    out += ["", "consecutive axes at q = 0 (deviation: from the nearest of 0°, 90°, 180°):"]
    rows = [["pair", "joints", "angle [deg]", "relation", "deviation [rad]", "distance [m]"]]
    for p in c.pairs:
        rows.append([f"{p.k}-{p.k + 1}", f"{p.joints[0]}, {p.joints[1]}", f"{math.degrees(p.angle):.6g}",
                     p.relation + (" (made parallel)" if p.made_parallel else ""), _g(p.deviation),
                     _g(p.distance if p.distance >= 1e-15 else 0.0, 6)])
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    out += ["  " + "  ".join(cell.ljust(w) for cell, w in zip(r, widths)).rstrip() for r in rows]
    out += [""] + _tolerance_advice(c)
    return "\n".join(out)


def _tolerance_advice(c: Conversion) -> list[str]:
    robot = c.robot
    # The classifier reads alpha_k: its deviation from the ideal is the pair's (exactly, up to round-off).
    devs = {p.k: abs(math.remainder(robot.joints[p.k - 1].alpha, math.pi / 2)) for p in c.pairs}
    default = default_tolerance(robot)
    off = sorted((v, k) for k, v in devs.items() if v > default.angle)
    out = [f"axes with the default --angle-tol {default.angle:g}: {axis_relations(robot, default)}"]
    if not off:
        out.append("every pair is parallel or perpendicular within the default tolerance: no --angle-tol needed")
    near = [(v, k) for v, k in off if v <= NEAR_IDEAL]
    far = [(v, k) for v, k in off if v > NEAR_IDEAL]
    levels = sorted({v for v, _ in near})
    for i, v in enumerate(levels):
        ks = sorted(k for w, k in near if w <= v)
        nxt = levels[i + 1] if i + 1 < len(levels) else (far[0][0] if far else None)
        tol = _tol_up(v, nxt)
        err = snap_error(robot, ks)
        span = f"any value from {_g(v, 3)} to below {_g(nxt, 3)}" if nxt is not None else f"any value >= {_g(v, 3)}"
        out.append(f"--angle-tol {_g(tol, 3)} ({span}): pair{'s' * (len(ks) != 1)} "
                   f"{', '.join(f'{k}-{k + 1}' for k in ks)} count{'s' * (len(ks) == 1)} as ideal: "
                   f"{axis_relations(robot, Tolerance(angle=tol))}")
        out.append(f"    (the classifier snaps their alpha: the solver's robot then puts the tool up to {_g(err)} m "
                   "from where this one does)")
    for v, k in far:
        out.append(f"pair {k}-{k + 1} is {_g(v)} rad ({math.degrees(v):.3g}°) from parallel or perpendicular: "
                   "no sensible tolerance makes it ideal")
    # Nearly parallel axes: the exact common normal is far away, and snapping alpha does not help.
    for p in c.pairs:
        if p.made_parallel or p.ideal == math.pi / 2 or not (default.angle < p.deviation <= NEAR_IDEAL):
            continue
        along = abs(robot.joints[p.k - 1].d)
        alt_tol = _tol_up(p.deviation)
        alt = convert(c.chain, max(c.parallel_tol, alt_tol), robot.name)
        out.append(f"note: axes {p.k} and {p.k + 1} are {_g(p.deviation)} rad from parallel: their exact common normal "
                   f"lies {_g(along, 3)} m along axis {p.k} (the table's d reach {_g(max(abs(robot.d)), 3)} m), so "
                   f"snapping alpha{p.k} moves the tool a lot. Converting them as parallel instead (ikgen dh "
                   f"--parallel-tol {_g(alt_tol, 3)}) costs {_g(alt.fk_position_error)} m of FK agreement with the URDF")
    return out
