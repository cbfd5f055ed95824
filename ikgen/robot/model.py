"""The robot model: an immutable standard-DH table with base and tool transforms, and the
robot's exact kinematics when they differ from the table.

Convention (the paper's Equation 1, standard DH):

    A_k = Rotz(theta_k) · Transz(d_k) · Transx(a_k) · Rotx(alpha_k),   theta_k = q_k + offset_k

and the pose of the tool in the world is ``base · A_1 ··· A_n · tool``.

A real arm is seldom exactly its DH table: a calibration (``Calibration``: per-joint deltas on
theta, d, a and alpha, the form robot controllers store) or a URDF's joint origins and axes
give its *exact* kinematics, a chain of fixed transforms with each joint turning about (or
sliding along) its own z axis:

    pose = base · F_0 · J_1(q_1) · F_1 ··· J_n(q_n) · F_n · tool

(``Robot.frames``). ``Robot.fk`` is the exact model; the DH table is the nominal structure the
closed form is planned on. Internally every length is in metres and every angle in radians.
"""

from __future__ import annotations

import keyword
import math
import re
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from ..errors import RobotError

JOINT_TYPES = ("revolute", "prismatic")

# C keywords (C99 and the common C11 additions) that may not be used as a solver prefix.
_C_KEYWORDS = frozenset(
    "auto break case char const continue default do double else enum extern float for goto if "
    "inline int long register restrict return short signed sizeof static struct switch typedef "
    "union unsigned void volatile while _Bool _Complex _Imaginary _Alignas _Alignof _Atomic "
    "_Generic _Noreturn _Static_assert _Thread_local".split()
)


def normalize_name(name: str) -> str:
    """Turn a robot name into a valid C (and Python) identifier: ``"KUKA KR6"`` -> ``kuka_kr6``.

    Raises ``RobotError`` when nothing identifier-like is left.
    """
    s = re.sub(r"[^0-9a-zA-Z]+", "_", name.strip()).strip("_").lower()
    if not s:
        raise RobotError(f"robot name {name!r} has no letters or digits")
    if s[0].isdigit():
        s = "robot_" + s
    if s in _C_KEYWORDS or keyword.iskeyword(s):
        s = s + "_robot"
    return s


def _rot_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Rotation Rz(yaw) · Ry(pitch) · Rx(roll): fixed-axis x-y-z roll-pitch-yaw (as in URDF)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def transform(xyz: Sequence[float] = (0.0, 0.0, 0.0), rpy: Sequence[float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    """A 4x4 homogeneous transform from a translation and roll-pitch-yaw angles (radians)."""
    t = np.eye(4)
    t[:3, :3] = _rot_rpy(*rpy)
    t[:3, 3] = xyz
    return t


def xyz_rpy(t: np.ndarray) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Inverse of ``transform``: the translation and roll-pitch-yaw (radians) of a rigid 4x4 transform.

    Pitch is taken in [-pi/2, pi/2]. At pitch = ±pi/2 (gimbal lock) only roll ∓ yaw is defined;
    yaw is then reported as 0. Raises ``RobotError`` if ``t`` is not a rigid transform.
    """
    t = np.asarray(t, dtype=float)
    if t.shape != (4, 4):
        raise RobotError(f"a transform must be 4x4, got shape {t.shape}")
    r = t[:3, :3]
    if (not np.allclose(r.T @ r, np.eye(3), atol=1e-9) or np.linalg.det(r) < 0
            or not np.allclose(t[3], (0.0, 0.0, 0.0, 1.0), atol=0.0)):
        raise RobotError("not a rigid transform (rotation part not orthonormal, or last row not 0 0 0 1)")
    cp = math.hypot(r[0, 0], r[1, 0])
    pitch = math.atan2(-r[2, 0], cp)
    if cp > 1e-12:
        roll = math.atan2(r[2, 1], r[2, 2])
        yaw = math.atan2(r[1, 0], r[0, 0])
    else:
        # With yaw = 0: R[0,1] = sin(pitch)·sin(roll), R[1,1] = cos(roll).
        roll = math.atan2(-r[2, 0] * r[0, 1], r[1, 1])
        yaw = 0.0
    xyz = (float(t[0, 3]), float(t[1, 3]), float(t[2, 3]))
    return xyz, (roll, pitch, yaw)


def _freeze(m: np.ndarray | None) -> tuple[tuple[float, ...], ...]:
    m = np.eye(4) if m is None else np.asarray(m, dtype=float)
    if m.shape != (4, 4):
        raise RobotError(f"a base or tool transform must be 4x4, got shape {m.shape}")
    return tuple(tuple(float(x) for x in row) for row in m)


@dataclass(frozen=True)
class Joint:
    """One row of the standard DH table (metres, radians).

    A revolute joint turns: theta = q + offset, d fixed. A prismatic joint slides along its
    axis: d + q is its length and theta = offset is fixed (the robot file's ``theta``); its
    limits are lengths.
    """

    d: float
    a: float
    alpha: float
    offset: float = 0.0
    type: str = "revolute"
    limits: tuple[float, float] | None = None
    # the joint's largest speed and acceleration (rad/s, rad/s²; m/s, m/s² for a slide), where
    # known: ``ikgen track`` flags the samples above them
    vmax: float | None = None
    amax: float | None = None
    name: str | None = None  # the joint's name where the robot file or URDF gives one (plots, reports)

    def __post_init__(self) -> None:
        for f in ("d", "a", "alpha", "offset"):
            v = getattr(self, f)
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
                raise RobotError(f"joint field {f!r} must be a finite number, got {v!r}")
            object.__setattr__(self, f, float(v))
        if self.type not in JOINT_TYPES:
            raise RobotError(f"joint field 'type' must be one of {', '.join(JOINT_TYPES)}, got {self.type!r}")
        if self.limits is not None:
            lo, hi = (float(x) for x in self.limits)
            if not (math.isfinite(lo) and math.isfinite(hi)):
                raise RobotError(f"joint field 'limits' must be finite, got {self.limits!r}")
            if lo > hi:
                raise RobotError(f"joint field 'limits' has lower {lo} > upper {hi}")
            object.__setattr__(self, "limits", (lo, hi))
        if self.name is not None and not isinstance(self.name, str):
            raise RobotError(f"joint field 'name' must be a string, got {self.name!r}")
        for f in ("vmax", "amax"):
            v = getattr(self, f)
            if v is not None:
                if not isinstance(v, (int, float)) or isinstance(v, bool) or not (math.isfinite(v) and v > 0):
                    raise RobotError(f"joint field {f!r} must be a finite number > 0, got {v!r}")
                object.__setattr__(self, f, float(v))

    @property
    def prismatic(self) -> bool:
        return self.type == "prismatic"

    def theta_d(self, q):
        """(theta, d) of this row for joint value(s) q (arrays broadcast)."""
        q = np.asarray(q, dtype=float)
        if self.prismatic:
            return np.full(q.shape, self.offset), self.d + q
        return q + self.offset, np.full(q.shape, self.d)


@dataclass(frozen=True)
class Calibration:
    """Per-joint deltas on the DH table (metres, radians): the real row k is
    (theta_k + delta_theta[k], d_k + delta_d[k], a_k + delta_a[k], alpha_k + delta_alpha[k])."""

    delta_theta: tuple[float, ...]
    delta_d: tuple[float, ...]
    delta_a: tuple[float, ...]
    delta_alpha: tuple[float, ...]

    FIELDS = ("delta_theta", "delta_d", "delta_a", "delta_alpha")

    def __init__(self, dof: int, **deltas: Sequence[float]) -> None:
        for f in self.FIELDS:
            v = tuple(float(x) for x in deltas.pop(f, (0.0,) * dof))
            if len(v) != dof:
                raise RobotError(f"calibration field {f!r} must hold {dof} numbers (one per joint), got {len(v)}")
            if not all(math.isfinite(x) for x in v):
                raise RobotError(f"calibration field {f!r} must hold finite numbers")
            object.__setattr__(self, f, v)
        if deltas:
            raise RobotError(f"unknown calibration field {sorted(deltas)[0]!r}: the fields are {', '.join(self.FIELDS)}")

    @property
    def dof(self) -> int:
        return len(self.delta_theta)

    def is_zero(self) -> bool:
        return not any(x for f in self.FIELDS for x in getattr(self, f))


@dataclass(frozen=True)
class Robot:
    """An immutable serial robot: a standard-DH table plus fixed base and tool transforms.

    ``base`` is the pose of the DH base frame in the world; ``tool`` is the tool point in the
    last DH frame. Both default to the identity.

    The exact kinematics, when they are not the table's: ``calibration`` (deltas on the table's
    rows) or ``exact`` (the n + 1 fixed transforms F_0 ... F_n of the module's docstring, base and
    tool excluded), not both. ``fk`` is then the exact model and ``nominal`` the table alone.
    """

    name: str
    joints: tuple[Joint, ...]
    description: str = ""
    base_: tuple[tuple[float, ...], ...] = field(default=None, repr=False)  # type: ignore[assignment]
    tool_: tuple[tuple[float, ...], ...] = field(default=None, repr=False)  # type: ignore[assignment]
    calibration: Calibration | None = None
    exact_: tuple[tuple[tuple[float, ...], ...], ...] | None = field(default=None, repr=False)

    def __init__(
        self,
        name: str,
        joints: Sequence[Joint],
        description: str = "",
        base: np.ndarray | None = None,
        tool: np.ndarray | None = None,
        calibration: Calibration | None = None,
        exact: Sequence[np.ndarray] | None = None,
    ) -> None:
        object.__setattr__(self, "name", normalize_name(name))
        js = tuple(joints)
        if not js:
            raise RobotError("a robot needs at least one joint")
        if not all(isinstance(j, Joint) for j in js):
            raise RobotError("joints must be ikgen.Joint rows")
        object.__setattr__(self, "joints", js)
        object.__setattr__(self, "description", str(description))
        object.__setattr__(self, "base_", _freeze(base))
        object.__setattr__(self, "tool_", _freeze(tool))
        if calibration is not None and exact is not None:
            raise RobotError("a robot's exact kinematics come from a calibration or from exact frames, not both")
        if calibration is not None:
            if not isinstance(calibration, Calibration):
                raise RobotError("calibration must be an ikgen Calibration")
            if calibration.dof != len(js):
                raise RobotError(f"the calibration has {calibration.dof} joints, the robot {len(js)}")
            if calibration.is_zero():
                calibration = None
        object.__setattr__(self, "calibration", calibration)
        frames = None
        if exact is not None:
            frames = tuple(_freeze(m) for m in exact)
            if len(frames) != len(js) + 1:
                raise RobotError(f"exact kinematics need {len(js) + 1} fixed transforms (F_0 ... F_n), got {len(frames)}")
            if not all(math.isfinite(x) for m in frames for row in m for x in row):
                raise RobotError("the exact kinematics' transforms must be finite")
        object.__setattr__(self, "exact_", frames)

    # -- views -------------------------------------------------------------------------------
    @property
    def dof(self) -> int:
        return len(self.joints)

    @property
    def base(self) -> np.ndarray:
        return np.array(self.base_)

    @property
    def tool(self) -> np.ndarray:
        return np.array(self.tool_)

    @property
    def d(self) -> np.ndarray:
        return np.array([j.d for j in self.joints])

    @property
    def a(self) -> np.ndarray:
        return np.array([j.a for j in self.joints])

    @property
    def alpha(self) -> np.ndarray:
        return np.array([j.alpha for j in self.joints])

    @property
    def offset(self) -> np.ndarray:
        return np.array([j.offset for j in self.joints])

    @property
    def scale(self) -> float:
        """A characteristic length (the sum of |a| and |d|), for relative tolerances."""
        return float(sum(abs(j.a) + abs(j.d) for j in self.joints)) or 1.0

    def reach(self, slide: float | None = None) -> float:
        """An upper bound on the tool point's distance from the world origin over every
        configuration: the triangle inequality over the base, each row's a and d, and the tool,
        a slide counting ``slide`` when given, else its largest |limit| (inf without limits)."""
        r = float(np.linalg.norm(self.base[:3, 3])) + float(np.linalg.norm(self.tool[:3, 3]))
        for j in self.joints:
            r += abs(j.a) + abs(j.d)
            if j.prismatic:
                r += slide if slide is not None else max(map(abs, j.limits)) if j.limits else math.inf
        return r

    def replace(self, **changes) -> "Robot":
        """A copy with some of name, joints, description, base, tool, calibration, exact changed."""
        kw = dict(name=self.name, joints=self.joints, description=self.description, base=self.base, tool=self.tool,
                  calibration=self.calibration, exact=self.exact_)
        kw.update(changes)
        return Robot(**kw)

    # -- the exact kinematics ----------------------------------------------------------------
    @property
    def has_exact(self) -> bool:
        """Whether the robot's exact kinematics are given apart from its DH table (a calibration
        or exact frames); ``fk`` is then theirs."""
        return self.calibration is not None or self.exact_ is not None

    @property
    def nominal(self) -> "Robot":
        """The DH table alone, as the robot's kinematics: the nominal structure."""
        return self.replace(calibration=None, exact=None) if self.has_exact else self

    def frames(self) -> list[np.ndarray]:
        """The fixed transforms F_0 ... F_n of the exact kinematics (module docstring), base and
        tool excluded: from the exact frames, the calibrated rows, or else the DH table."""
        if self.exact_ is not None:
            return [np.array(m) for m in self.exact_]
        c = self.calibration
        out = [np.eye(4)]
        for k, j in enumerate(self.joints):
            if c is None:
                out.append(dh_matrix(j.offset, j.d, j.a, j.alpha))  # Rotz Transz Transx Rotx
            else:
                out.append(dh_matrix(j.offset + c.delta_theta[k], j.d + c.delta_d[k], j.a + c.delta_a[k],
                                     j.alpha + c.delta_alpha[k]))
        return out

    # -- forward kinematics ------------------------------------------------------------------
    def fk(self, q: Sequence[float] | np.ndarray) -> np.ndarray:
        """Pose of the tool in the world: q (dof,) -> (4, 4); q (N, dof) -> (N, 4, 4). Radians."""
        qb, single = configurations(q, self.dof, f"{self.name}: ")
        t = np.broadcast_to(self.base, (qb.shape[0], 4, 4)).copy()
        if self.has_exact:
            fr = self.frames()
            t = t @ fr[0]
            for k, j in enumerate(self.joints):
                t = t @ joint_motion(j.prismatic, qb[:, k]) @ fr[k + 1]
        else:
            for k, j in enumerate(self.joints):
                t = t @ dh_matrix(*j.theta_d(qb[:, k]), j.a, j.alpha)
        t = t @ self.tool
        return t[0] if single else t

    def fk_sym(self, q=None):
        """The DH-frame chain as sympy matrices, numbers folded in, base and tool excluded.

        Returns ``(q_symbols, [A_1, ..., A_n])`` where ``A_k`` is the 4x4 sympy matrix of row k.
        """
        import sympy as sp

        from .symbolic import dh_matrix_sym, num

        qs = sp.symbols(f"q1:{self.dof + 1}") if q is None else tuple(q)
        mats = []
        for k, j in enumerate(self.joints):
            if j.prismatic:
                mats.append(dh_matrix_sym(j.offset, qs[k] + num(j.d), j.a, j.alpha))
            else:
                mats.append(dh_matrix_sym(qs[k] + sp.Float(j.offset) if j.offset else qs[k], j.d, j.a, j.alpha))
        return qs, mats


def configurations(q, dof: int, who: str = "") -> tuple[np.ndarray, bool]:
    """q as an (N, dof) float array, and whether it was one configuration (dof,); a
    ValueError (prefixed by ``who``) for any other shape."""
    q = np.asarray(q, dtype=float)
    qb = np.atleast_2d(q)
    if qb.ndim != 2 or qb.shape[1] != dof:
        raise ValueError(f"{who}q must have shape ({dof},) or (N, {dof}), got {q.shape}")
    return qb, q.ndim == 1


def joint_motion(prismatic: bool, q) -> np.ndarray:
    """J(q): a turn by q about z (revolute), or a slide by q along z (prismatic); (N,) -> (N, 4, 4)."""
    q = np.asarray(q, dtype=float)
    if prismatic:
        m = np.broadcast_to(np.eye(4), q.shape + (4, 4)).copy()
        m[..., 2, 3] = q
        return m
    return dh_matrix(q, 0.0, 0.0, 0.0)


def dh_matrix(theta, d, a: float, alpha: float) -> np.ndarray:
    """Equation 1 for an array of theta (and d, broadcast): (N,) -> (N, 4, 4); scalars give (4, 4)."""
    th = np.asarray(theta, dtype=float)
    ct, st = np.cos(th), np.sin(th)
    ca, sa = math.cos(alpha), math.sin(alpha)
    m = np.zeros(th.shape + (4, 4))
    m[..., 0, 0] = ct
    m[..., 0, 1] = -st * ca
    m[..., 0, 2] = st * sa
    m[..., 0, 3] = a * ct
    m[..., 1, 0] = st
    m[..., 1, 1] = ct * ca
    m[..., 1, 2] = -ct * sa
    m[..., 1, 3] = a * st
    m[..., 2, 1] = sa
    m[..., 2, 2] = ca
    m[..., 2, 3] = d
    m[..., 3, 3] = 1.0
    return m
