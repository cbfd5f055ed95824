"""Reading a robot from a URDF: the chain between two links, converted to an exact standard-DH table.

The URDF is read with the standard library's XML parser. A joint's child link sits at
``origin · Rot(axis, q)`` in its parent link (``origin`` from the joint's ``<origin xyz rpy>``,
``R = Rz(yaw) Ry(pitch) Rx(roll)``); fixed joints contribute their origin only. That product along
the chain is the URDF's own forward kinematics (``Chain.fk``), computed without any DH.

``read``/``parse`` give the file's link tree (``Urdf``), ``Urdf.chain`` the joints between two
links; ``convert`` (from ``ikgen.robot.urdf_dh``, which describes the DH frames it places) turns a
chain into a ``Robot`` and a report, and ``load`` does all three.
"""

from __future__ import annotations

import difflib
import math
import os
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator, Sequence

import numpy as np

from ..errors import RobotError
from .model import Robot, configurations, transform
from .urdf_dh import (CHECK_CONFIGURATIONS, DEFAULT_PARALLEL_TOL, NEAR_IDEAL, Conversion, Pair, convert, fk_errors,
                      report_text, snap_error, snapped)

__all__ = ["CHECK_CONFIGURATIONS", "DEFAULT_PARALLEL_TOL", "JOINT_TYPES", "MOVABLE", "NEAR_IDEAL", "Chain",
           "Conversion", "Pair", "Urdf", "UrdfJoint", "convert", "fk_errors", "load", "parse", "read", "report_text",
           "snap_error", "snapped"]

MOVABLE = ("revolute", "continuous")
_REFUSED = {
    "prismatic": "prismatic joints are not supported yet by the URDF converter, which handles revolute "
                 "joints only (robot files take them: write the robot as a DH robot file with "
                 "type = \"prismatic\" joints)",
    "planar": "a planar joint moves in 3 degrees of freedom (two translations and a rotation); the URDF "
              "converter handles serial chains of revolute joints",
    "floating": "a floating joint moves in 6 degrees of freedom; the URDF converter handles serial chains of "
                "revolute joints (choose a base link below the floating joint)",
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
    velocity: float | None = None  # <limit velocity>, rad/s (m/s for a prismatic joint)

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
        qb, single = configurations(q, self.dof)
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


def _named(root: ET.Element, tag: str, source: str) -> Iterator[tuple[str, ET.Element]]:
    """The ``<tag>`` elements below the root with their names, each checked as it comes: named, and once."""
    seen = set()
    for el in root.findall(tag):
        name = el.get("name")
        if not name:
            raise RobotError(f"{source}: a <{tag}> has no name")
        if name in seen:
            raise RobotError(f"{source}: {tag} '{name}' is defined twice")
        seen.add(name)
        yield name, el


class Urdf:
    """The link tree of a URDF file: every link and joint by name, checked for structure only."""

    def __init__(self, root: ET.Element, source: str) -> None:
        self.source = source
        if root.tag != "robot":
            raise RobotError(f"{source}: not a URDF: the top element is <{root.tag}>, not <robot>")
        self.name = root.get("name") or Path(source).stem
        self.links: list[str] = [name for name, _ in _named(root, "link", source)]
        self.elements: dict[str, ET.Element] = {}
        self.parent_joint: dict[str, str] = {}  # child link -> joint name
        self.children: dict[str, list[str]] = {name: [] for name in self.links}  # link -> joint names
        for name, el in _named(root, "joint", source):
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
        velocity = None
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
            if lim is not None and lim.get("velocity") is not None:
                velocity = _number(lim.get("velocity"), f"{where}: <limit> 'velocity'", src)
                if not velocity > 0:  # (0 is common for "not given")
                    velocity = None
        return UrdfJoint(name, jtype, parent, child, transform(xyz, rpy), axis, limits, velocity)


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


def load(path: "str | os.PathLike[str]", base_link: str | None = None, tip_link: str | None = None,
         parallel_tol: float = DEFAULT_PARALLEL_TOL) -> Robot:
    """The DH robot of a URDF file's chain from ``base_link`` to ``tip_link``."""
    return convert(read(path).chain(base_link, tip_link), parallel_tol).robot
