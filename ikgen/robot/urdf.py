"""Reading a robot from a URDF: the chain between two links, converted to an exact standard-DH table.

The URDF is read with the standard library's XML parser. A joint's child link sits at
``origin · Rot(axis, q)`` in its parent link (``origin`` from the joint's ``<origin xyz rpy>``,
``R = Rz(yaw) Ry(pitch) Rx(roll)``); fixed joints contribute their origin only. That product along
the chain is the URDF's own forward kinematics (``Chain.fk``), computed without any DH.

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

import difflib
import math
import os
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np

from ..errors import RobotError
from .model import Joint, Robot, normalize_name, transform
from ..method.structure import Tolerance, axis_relations

DEFAULT_PARALLEL_TOL = 1e-9  # rad: axes closer than this to parallel are converted as parallel
CHECK_CONFIGURATIONS = 1000  # random configurations of the FK checks in the report
NEAR_IDEAL = 0.1  # rad: a pair this close to 0, 90° or 180° is reported as "near"

MOVABLE = ("revolute", "continuous")
_REFUSED = {
    "prismatic": "prismatic joints are not supported yet (ikgen handles revolute joints only for now; "
                 "prismatic joints are planned in a separate issue)",
    "planar": "a planar joint moves in 3 degrees of freedom (two translations and a rotation); ikgen "
              "handles serial chains of revolute joints",
    "floating": "a floating joint moves in 6 degrees of freedom; ikgen handles serial chains of revolute "
                "joints (choose a base link below the floating joint)",
}
JOINT_TYPES = MOVABLE + ("fixed",) + tuple(_REFUSED)


# -- the URDF's own model ---------------------------------------------------------------------
@dataclass(frozen=True)
class UrdfJoint:
    """One URDF joint as the file gives it (origin as a 4x4 transform, axis normalised)."""

    name: str
    type: str
    parent: str
    child: str
    origin: np.ndarray = field(repr=False)
    axis: np.ndarray = field(repr=False)
    limits: tuple[float, float] | None = None

    @property
    def movable(self) -> bool:
        return self.type in MOVABLE


def _rot_axis(axis: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Rotations by angles q (N,) about a unit axis: (N, 3, 3), Rodrigues' formula."""
    x, y, z = axis
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    s, c = np.sin(q)[:, None, None], np.cos(q)[:, None, None]
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


@dataclass(frozen=True)
class Chain:
    """The joints from ``base_link`` down to ``tip_link`` (fixed ones included), base first."""

    source: str
    robot_name: str
    base_link: str
    tip_link: str
    joints: tuple[UrdfJoint, ...]

    @property
    def movable(self) -> tuple[UrdfJoint, ...]:
        return tuple(j for j in self.joints if j.movable)

    @property
    def dof(self) -> int:
        return len(self.movable)

    def fk(self, q: Sequence[float] | np.ndarray) -> np.ndarray:
        """The URDF's forward kinematics: the tip link in the base link, q (dof,) -> (4, 4) or (N, dof) -> (N, 4, 4)."""
        q = np.asarray(q, dtype=float)
        single = q.ndim == 1
        qb = np.atleast_2d(q)
        if qb.ndim != 2 or qb.shape[1] != self.dof:
            raise ValueError(f"q must have shape ({self.dof},) or (N, {self.dof}), got {q.shape}")
        t = np.broadcast_to(np.eye(4), (qb.shape[0], 4, 4)).copy()
        k = 0
        for j in self.joints:
            t = t @ j.origin
            if j.movable:
                r = np.broadcast_to(np.eye(4), t.shape).copy()
                r[:, :3, :3] = _rot_axis(j.axis, qb[:, k])
                t = t @ r
                k += 1
        return t[0] if single else t


# -- parsing ------------------------------------------------------------------------------------
def _numbers(text: str | None, n: int, default: tuple[float, ...], what: str, source: str) -> tuple[float, ...]:
    if text is None:
        return default
    parts = text.split()
    try:
        vals = tuple(float(p) for p in parts)
    except ValueError:
        vals = ()
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise RobotError(f"{source}: {what}: expected {n} finite numbers, got {text!r}")
    return vals


def _number(text: str | None, what: str, source: str) -> float | None:
    if text is None:
        return None
    return _numbers(text, 1, (), what, source)[0]


class Urdf:
    """The link tree of a URDF file: every link and joint by name, checked for structure only."""

    def __init__(self, root: ET.Element, source: str) -> None:
        self.source = source
        if root.tag != "robot":
            raise RobotError(f"{source}: not a URDF: the top element is <{root.tag}>, not <robot>")
        self.name = root.get("name") or Path(source).stem
        self.links: list[str] = []
        for el in root.findall("link"):
            name = el.get("name")
            if not name:
                raise RobotError(f"{source}: a <link> has no name")
            if name in self.links:
                raise RobotError(f"{source}: link '{name}' is defined twice")
            self.links.append(name)
        self.elements: dict[str, ET.Element] = {}
        self.parent_joint: dict[str, str] = {}  # child link -> joint name
        self.children: dict[str, list[str]] = {name: [] for name in self.links}  # link -> joint names
        for el in root.findall("joint"):
            name = el.get("name")
            if not name:
                raise RobotError(f"{source}: a <joint> has no name")
            if name in self.elements:
                raise RobotError(f"{source}: joint '{name}' is defined twice")
            self.elements[name] = el
            ends = {}
            for end in ("parent", "child"):
                e = el.find(end)
                link = e.get("link") if e is not None else None
                if not link:
                    raise RobotError(f"{source}: joint '{name}': missing <{end} link=\"...\"/>")
                if link not in self.children:
                    raise RobotError(f"{source}: joint '{name}': {end} link '{link}' is not a <link> of the file"
                                     + self._hint(link))
                ends[end] = link
            if ends["child"] in self.parent_joint:
                raise RobotError(f"{source}: link '{ends['child']}' is the child of two joints "
                                 f"('{self.parent_joint[ends['child']]}' and '{name}'): a URDF is a tree, not a graph")
            self.parent_joint[ends["child"]] = name
            self.children[ends["parent"]].append(name)
        if not self.links:
            raise RobotError(f"{source}: no <link> elements")

    def _hint(self, link: str) -> str:
        close = difflib.get_close_matches(link, self.links, n=1)
        return f"; did you mean '{close[0]}'?" if close else ""

    def _joint_ends(self, name: str) -> tuple[str, str]:
        el = self.elements[name]
        return el.find("parent").get("link"), el.find("child").get("link")

    def _check_link(self, link: str, role: str) -> None:
        if link not in self.children:
            raise RobotError(f"{self.source}: {role} link '{link}' is not a link of the file{self._hint(link)}")

    def roots(self) -> list[str]:
        return [name for name in self.links if name not in self.parent_joint]

    def path_up(self, link: str) -> list[str]:
        """The joint names from the root down to ``link``."""
        out, seen = [], {link}
        while link in self.parent_joint:
            joint = self.parent_joint[link]
            out.append(joint)
            link = self._joint_ends(joint)[0]
            if link in seen:
                raise RobotError(f"{self.source}: the joints form a loop through link '{link}': a URDF is a tree")
            seen.add(link)
        return out[::-1]

    def leaves_below(self, link: str) -> list[str]:
        out, stack = [], [link]
        while stack:
            cur = stack.pop()
            kids = [self._joint_ends(j)[1] for j in self.children[cur]]
            if not kids:
                out.append(cur)
            stack.extend(reversed(kids))
        return out

    def default_base(self) -> str:
        roots = self.roots()
        if len(roots) != 1:
            if not roots:
                raise RobotError(f"{self.source}: no root link (every link is a joint's child): the joints form a loop")
            raise RobotError(f"{self.source}: {len(roots)} root links ({', '.join(roots)}): "
                             "a URDF is one tree; give the base link")
        return roots[0]

    def default_tip(self, base: str) -> str:
        leaves = self.leaves_below(base)
        if len(leaves) == 1:
            return leaves[0]
        desc = ", ".join(f"{leaf} ({self._dof_between(base, leaf)} joints)" for leaf in leaves)
        raise RobotError(f"{self.source}: the tree below '{base}' branches, so the tip link must be given "
                         f"(--tip LINK, or tip_link=); its leaves, with the movable joints to each: {desc}")

    def _dof_between(self, base: str, tip: str) -> int:
        names = self.path_up(tip)
        up = self.path_up(base)
        return sum(self.elements[j].get("type") in MOVABLE for j in names[len(up):])

    def chain(self, base_link: str | None = None, tip_link: str | None = None) -> Chain:
        """The chain from ``base_link`` (default: the root link) down to ``tip_link`` (default: the
        single leaf below the base; an error listing the leaves when there are several)."""
        if base_link is not None:
            self._check_link(base_link, "base")
        if tip_link is not None:
            self._check_link(tip_link, "tip")
        base = base_link if base_link is not None else self.default_base()
        # A loop anywhere above the base or the tip shows up here.
        self.path_up(base)
        tip = tip_link if tip_link is not None else self.default_tip(base)
        down = self.path_up(tip)
        chain_names: list[str] = []
        link = tip
        for joint in reversed(down):
            if link == base:
                break
            chain_names.append(joint)
            link = self._joint_ends(joint)[0]
        if link != base:
            if tip == base:
                raise RobotError(f"{self.source}: base and tip are the same link '{base}'")
            raise RobotError(f"{self.source}: tip link '{tip}' is not below base link '{base}' (the path from the "
                             f"root to '{tip}' does not pass through '{base}'; its links: "
                             f"{' -> '.join([self._joint_ends(down[0])[0]] + [self._joint_ends(j)[1] for j in down]) if down else tip})")
        if tip == base:
            raise RobotError(f"{self.source}: base and tip are the same link '{base}'")
        joints = tuple(self._joint(name) for name in reversed(chain_names))
        if not any(j.movable for j in joints):
            raise RobotError(f"{self.source}: no revolute or continuous joint between '{base}' and '{tip}'")
        return Chain(self.source, self.name, base, tip, joints)

    def _joint(self, name: str) -> UrdfJoint:
        el = self.elements[name]
        src = self.source
        where = f"joint '{name}'"
        jtype = el.get("type")
        if jtype is None:
            raise RobotError(f"{src}: {where}: missing attribute 'type'")
        if jtype in _REFUSED:
            raise RobotError(f"{src}: {where} is {jtype}: {_REFUSED[jtype]}")
        if jtype not in JOINT_TYPES:
            raise RobotError(f"{src}: {where}: unknown joint type {jtype!r} (URDF types: {', '.join(JOINT_TYPES)})")
        mimic = el.find("mimic")
        if mimic is not None and jtype in MOVABLE:
            raise RobotError(f"{src}: {where} mimics joint '{mimic.get('joint')}': mimic joints are not supported "
                             "(every joint of the chain must move independently; make it fixed, or end the chain "
                             "before it)")
        parent, child = self._joint_ends(name)
        o = el.find("origin")
        xyz = _numbers(o.get("xyz") if o is not None else None, 3, (0.0, 0.0, 0.0), f"{where}: <origin> 'xyz'", src)
        rpy = _numbers(o.get("rpy") if o is not None else None, 3, (0.0, 0.0, 0.0), f"{where}: <origin> 'rpy'", src)
        a = el.find("axis")
        axis = np.array(_numbers(a.get("xyz") if a is not None else None, 3, (1.0, 0.0, 0.0),
                                 f"{where}: <axis> 'xyz'", src))  # URDF's default axis is x
        limits = None
        if jtype in MOVABLE:
            norm = float(np.linalg.norm(axis))
            if norm < 1e-9:
                raise RobotError(f"{src}: {where}: <axis> 'xyz' is the zero vector")
            axis = axis / norm
            lim = el.find("limit")
            if jtype == "revolute" and lim is not None and (lim.get("lower") is not None or lim.get("upper") is not None):
                lo = _number(lim.get("lower"), f"{where}: <limit> 'lower'", src)
                hi = _number(lim.get("upper"), f"{where}: <limit> 'upper'", src)
                lo, hi = (0.0 if lo is None else lo), (0.0 if hi is None else hi)  # URDF's defaults
                if lo > hi:
                    raise RobotError(f"{src}: {where}: <limit> lower {lo:g} > upper {hi:g}")
                limits = (lo, hi)
        return UrdfJoint(name, jtype, parent, child, transform(xyz, rpy), axis, limits)


_PREFIX = re.compile(rb"[<\s/]([A-Za-z_][\w.-]*):[A-Za-z_][\w.-]*")


def _declare_prefixes(data: bytes) -> bytes:
    """Declare the namespace prefixes a file uses but never declares (``drake:acceleration="2.5"``,
    which Drake's and other tools' URDFs carry), on its top element, so that it parses."""
    used = {m.group(1) for m in _PREFIX.finditer(data)} - {b"xmlns", b"xml"}
    declared = set(re.findall(rb"xmlns:([A-Za-z_][\w.-]*)\s*=", data))
    extra = b"".join(b' xmlns:%s="urn:undeclared:%s"' % (p, p) for p in sorted(used - declared))
    m = re.search(rb"<(?![?!])[A-Za-z_][\w.:-]*", data)
    return data if m is None or not extra else data[: m.end()] + extra + data[m.end():]


def parse(data: bytes | str, source: str = "<urdf>") -> Urdf:
    """Parse URDF text; any problem is a RobotError naming ``source``."""
    raw = data.encode("utf-8") if isinstance(data, str) else data
    try:
        root = ET.fromstring(raw)
    except ET.ParseError as e:
        if "unbound prefix" not in str(e):
            raise RobotError(f"{source}: not valid XML: {e}") from None
        try:
            root = ET.fromstring(_declare_prefixes(raw))
        except ET.ParseError:
            raise RobotError(f"{source}: not valid XML: {e}") from None
    return Urdf(root, source)


def read(path: "str | os.PathLike[str]") -> Urdf:
    """Read and parse a URDF file."""
    text = os.fspath(path)
    if text.lower().endswith(".xacro"):
        raise RobotError(f"{text}: a xacro file: expand it to a URDF first (xacro {Path(text).name} > robot.urdf)")
    if text.lower().endswith((".toml", ".json")):
        raise RobotError(f"{text}: a DH robot file, not a URDF (ikgen show prints its table)")
    try:
        data = Path(text).read_bytes()
    except FileNotFoundError:
        raise RobotError(f"{text}: file not found") from None
    except OSError as e:
        raise RobotError(f"{text}: cannot read ({e.strerror or e})") from None
    return parse(data, text)


# -- the conversion ---------------------------------------------------------------------------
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
    f[:3, 0], f[:3, 1], f[:3, 2], f[:3, 3] = x, np.cross(z, x), z, origin
    return f


def _angle(u: np.ndarray, v: np.ndarray, about: np.ndarray) -> float:
    """The signed angle from u to v about ``about`` (all unit, u and v perpendicular to it)."""
    return math.atan2(float(np.cross(u, v) @ about), float(u @ v))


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
    n = np.cross(u1, u2)
    nn = float(n @ n)
    w = p2 - p1
    return float(np.cross(w, u2) @ n) / nn, float(np.cross(w, u1) @ n) / nn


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


def convert(chain: Chain, parallel_tol: float = DEFAULT_PARALLEL_TOL, name: str | None = None) -> Conversion:
    """The chain as an equivalent standard-DH robot (see the module's docstring for the frames)."""
    if not (math.isfinite(parallel_tol) and parallel_tol >= 0):
        raise RobotError(f"the parallel tolerance must be a finite number >= 0, got {parallel_tol}")
    # Axis lines at q = 0 in the base link's frame.
    t = np.eye(4)
    points, axes, limits = [], [], []
    for j in chain.joints:
        t = t @ j.origin
        if j.movable:
            points.append(t[:3, 3].copy())
            axes.append(t[:3, :3] @ j.axis)
            limits.append(j.limits)
    tip = t
    n = len(axes)
    names = [j.name for j in chain.movable]

    pairs = []
    for k in range(n - 1):
        u, v = axes[k], axes[k + 1]
        angle = math.atan2(float(np.linalg.norm(np.cross(u, v))), float(u @ v))
        ideal = min((0.0, math.pi / 2, math.pi), key=lambda x: abs(angle - x))
        w = points[k + 1] - points[k]
        c = np.cross(u, v)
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
        cos = float(z_prev @ u)
        if math.atan2(float(np.linalg.norm(np.cross(z_prev, u))), abs(cos)) <= parallel_tol:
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
            x = _unit(np.cross(z_prev, z))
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
                          offset=_clean_angle(offset), limits=limits[k]))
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
    robot = Robot(robot_name, rows, description=desc, base=base, tool=tool)
    pos, rot = fk_errors(chain, robot)
    return Conversion(chain, robot, tuple(pairs), parallel_tol, pos, rot)


def load(path: "str | os.PathLike[str]", base_link: str | None = None, tip_link: str | None = None,
         parallel_tol: float = DEFAULT_PARALLEL_TOL) -> Robot:
    """The DH robot of a URDF file's chain from ``base_link`` to ``tip_link``."""
    return convert(read(path).chain(base_link, tip_link), parallel_tol).robot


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
        joints[k - 1] = Joint(j.d, j.a, ideal, j.offset, j.type, j.limits)
    return robot.replace(joints=joints)


def snap_error(robot: Robot, ks: Sequence[int], n: int = 200, seed: int = 1) -> float:
    """How far (m) the tool moves, at most over n random configurations, when alpha_k of rows ``ks`` is snapped."""
    q = np.random.default_rng(seed).uniform(-math.pi, math.pi, (n, robot.dof))
    a, b = robot.fk(q), snapped(robot, ks).fk(q)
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
               f"{c.parallel_tol:g})" if made else ": round-off of the far common normals below")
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
    default = Tolerance()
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
