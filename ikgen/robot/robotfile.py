"""Robot files: a standard-DH table in TOML or JSON (same keys), and the built-in robots.

A robot file looks like this (TOML; JSON uses the same keys, with ``joints`` a list of objects)::

    name = "ur5"
    description = "Universal Robots UR5"
    convention = "standard"      # standard DH, the paper's Equation 1
    length_unit = "m"            # "m" or "mm": d, a and base/tool xyz
    angle_unit = "deg"           # "deg" or "rad": alpha, offset, limits and base/tool rpy

    [[joints]]                   # one table per joint, base first
    name = "shoulder_pan"        # optional: the joint's name (plots and reports use it)
    type = "revolute"            # optional, default "revolute"
    d = 0.089159
    a = 0.0
    alpha = 90
    offset = 0                   # optional, default 0: theta = q + offset
                                 # (prismatic: theta = 90 is its fixed angle, d + q its length)
    limits = [-360, 360]         # optional [lower, upper]
    vmax = 180                   # optional: largest speed, angle unit/s (length unit/s for prismatic)
    amax = 360                   # optional: largest acceleration, per s² (ikgen track checks both)

    [tool]                       # optional, and so is [base]
    xyz = [0, 0, 0.1]            # optional, default [0, 0, 0]
    rpy = [0, 0, 0]              # optional; R = Rz(yaw)·Ry(pitch)·Rx(roll), as in URDF

    [calibration]                # optional: the real arm's deviations, one number per joint
    delta_theta = [0.0001, 0, 0, 0, 0, 0]   # angle unit; each array optional, default zeros
    delta_d = [0, 0, 0, 0, 0, 0]            # length unit
    delta_a = [0, 0.0004, 0, 0, 0, 0]       # length unit
    delta_alpha = [0, 0, 0.0002, 0, 0, 0]   # angle unit

With a calibration, the real row k is (theta_k + delta_theta_k, d_k + delta_d_k, a_k + delta_a_k,
alpha_k + delta_alpha_k): the loaded robot's ``fk`` is that calibrated one and its ``joints`` the
nominal table the closed form is planned on.

Every problem with a file raises one ``RobotError`` whose message names the file, the joint
(1-based) and the field. Built-in robots are TOML files in ``ikgen/robot/robots/``, loaded by name.
"""

from __future__ import annotations

import functools
import json
import math
import os
import tomllib
from decimal import Decimal
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from . import urdf
from ..errors import RobotError
from ..fields import Where, check_fields, choice, kind, number, numbers, string
from .model import JOINT_TYPES, Calibration, Joint, Robot, normalize_name, transform, xyz_rpy

CONVENTIONS = ("standard",)
LENGTH_UNITS = {"m": Decimal(1), "mm": Decimal("0.001")}
ANGLE_UNITS = ("deg", "rad")

_TOP_FIELDS = ("name", "description", "convention", "length_unit", "angle_unit", "joints", "base", "tool",
               "calibration")
_TOP_REQUIRED = ("name", "convention", "length_unit", "angle_unit", "joints")
_JOINT_FIELDS = ("name", "type", "d", "a", "alpha", "offset", "theta", "limits", "vmax", "amax")
_JOINT_REQUIRED = ("d", "a", "alpha")
_FRAME_FIELDS = ("xyz", "rpy")


def _to_metres(x: float, unit: str) -> float:
    if unit == "m":
        return x
    # Scale the shortest decimal text, so that 89.159 mm gives exactly the float of 0.089159 m.
    return float(Decimal(repr(x)) * LENGTH_UNITS[unit])


def _to_radians(x: float, unit: str) -> float:
    return math.radians(x) if unit == "deg" else x


def _frame(v: Any, name: str, lu: str, au: str, where: Where) -> np.ndarray:
    w = where.at(table=name)
    if not isinstance(v, dict):
        raise where.error(f"must be a table with xyz and rpy, got {where.got(v)}", name)
    check_fields(v, _FRAME_FIELDS, w)
    xyz = [_to_metres(x, lu) for x in numbers(v.get("xyz", [0, 0, 0]), 3, "xyz", w)]
    rpy = [_to_radians(x, au) for x in numbers(v.get("rpy", [0, 0, 0]), 3, "rpy", w)]
    return transform(xyz, rpy)


def _calibration(v: Any, n: int, lu: str, au: str, where: Where) -> Calibration:
    w = where.at(table="calibration")
    if not isinstance(v, dict):
        raise where.error(f"must be a table of delta arrays, got {where.got(v)}", "calibration")
    check_fields(v, Calibration.FIELDS, w)
    deltas = {}
    for f in Calibration.FIELDS:
        if f in v:
            xs = numbers(v[f], n, f, w)
            deltas[f] = [_to_radians(x, au) if f in ("delta_theta", "delta_alpha") else _to_metres(x, lu) for x in xs]
    return Calibration(n, **deltas)


def _joint(v: Any, k: int, lu: str, au: str, where: Where) -> Joint:
    w = where.at(joint=k)
    if not isinstance(v, dict):
        raise w.error(f"must be a table with d, a, alpha, got {w.got(v)}")
    check_fields(v, _JOINT_FIELDS, w, _JOINT_REQUIRED)
    jtype = choice(v.get("type", "revolute"), JOINT_TYPES, "type", w, "joint type")
    d = _to_metres(number(v["d"], "d", w), lu)
    a = _to_metres(number(v["a"], "a", w), lu)
    alpha = _to_radians(number(v["alpha"], "alpha", w), au)
    # a revolute joint turns (theta = q + offset); a prismatic one slides (d + q) at a fixed theta
    sliding = jtype == "prismatic"
    if sliding and "offset" in v:
        raise w.error("a prismatic joint has no offset: its fixed angle is 'theta' and d + q is its length",
                      "offset")
    if not sliding and "theta" in v:
        raise w.error("'theta' is the fixed angle of a prismatic joint; a revolute joint's is 'offset'", "theta")
    key = "theta" if sliding else "offset"
    offset = _to_radians(number(v.get(key, 0), key, w), au)
    limits = None
    if "limits" in v:
        lo, hi = numbers(v["limits"], 2, "limits", w)
        if lo > hi:
            raise w.error(f"lower {lo:g} > upper {hi:g} (write [lower, upper])", "limits")
        # a prismatic joint's limits are lengths
        limits = (_to_metres(lo, lu), _to_metres(hi, lu)) if sliding else (_to_radians(lo, au), _to_radians(hi, au))
    rates = {}
    for f in ("vmax", "amax"):
        if f in v:
            x = number(v[f], f, w)
            if not x > 0:
                raise w.error(f"must be > 0, got {x:g}", f)
            rates[f] = _to_metres(x, lu) if sliding else _to_radians(x, au)
    try:
        return Joint(d=d, a=a, alpha=alpha, offset=offset, type=jtype, limits=limits, **rates,
                     name=string(v["name"], "name", w) if "name" in v else None)
    except RobotError as e:  # a check of Joint's own that the file checks above did not catch
        raise w.error(str(e)) from None


def from_dict(data: Any, source: str = "<robot>") -> Robot:
    """Build a Robot from the parsed content of a robot file (a dict with the file's keys).

    ``source`` names the file in error messages.
    """
    where = Where(source)
    if not isinstance(data, dict):
        raise where.error(f"must hold a table (JSON object) of robot fields, got {kind(data)}")
    check_fields(data, _TOP_FIELDS, where, _TOP_REQUIRED)
    name = string(data["name"], "name", where)
    try:
        normalize_name(name)
    except RobotError as e:
        raise where.error(str(e), "name") from None
    description = string(data.get("description", ""), "description", where)
    choice(data["convention"], CONVENTIONS, "convention", where, "convention")
    lu = choice(data["length_unit"], tuple(LENGTH_UNITS), "length_unit", where, "length unit")
    au = choice(data["angle_unit"], ANGLE_UNITS, "angle_unit", where, "angle unit")
    rows = data["joints"]
    if not isinstance(rows, list):
        raise where.error(f"must be an array of joint tables ([[joints]]), got {kind(rows)}", "joints")
    if not rows:
        raise where.error("no joints: a robot needs at least one [[joints]] table", "joints")
    joints = [_joint(v, k, lu, au, where) for k, v in enumerate(rows, start=1)]
    frames = {f: _frame(data[f], f, lu, au, where) for f in ("base", "tool") if f in data}
    if "calibration" in data:
        frames["calibration"] = _calibration(data["calibration"], len(joints), lu, au, where)
    return Robot(name, joints, description=description, **frames)


# -- reading files -----------------------------------------------------------------------------
def _reject_duplicates(source: str):
    def hook(pairs):
        out = {}
        for k, v in pairs:
            if k in out:  # JSON itself would keep the last silently; TOML refuses, so do we
                raise Where(source).error("appears twice", k)
            out[k] = v
        return out

    return hook


def parse(data: bytes, source: str, fmt: str) -> dict:
    """Parse robot-file bytes as ``fmt`` ("toml" or "json"); any failure is a RobotError."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise RobotError(f"{source}: not UTF-8 text ({e})") from None
    if fmt == "json":
        try:
            return json.loads(text, object_pairs_hook=_reject_duplicates(source))
        except json.JSONDecodeError as e:
            raise RobotError(f"{source}: not valid JSON: {e}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise RobotError(f"{source}: not valid TOML: {e}") from None


def _format_of(path: str, data: bytes) -> str:
    if path.lower().endswith(".json"):
        return "json"
    if path.lower().endswith(".toml"):
        return "toml"
    return "json" if data.lstrip()[:1] == b"{" else "toml"


def _builtin_dir():
    return resources.files("ikgen.robot") / "robots"


@functools.cache
def builtin_names() -> tuple[str, ...]:
    """Names of the built-in robots, sorted."""
    return tuple(sorted(p.name[: -len(".toml")] for p in _builtin_dir().iterdir() if p.name.endswith(".toml")))


def builtin_robots() -> list[Robot]:
    """Every built-in robot, sorted by name."""
    return [load(n) for n in builtin_names()]


def _starts_with_xml(path: Path) -> bool:
    try:
        with path.open("rb") as f:
            return f.read(256).lstrip()[:1] == b"<"
    except OSError:
        return False


def _looks_like_name(x: str) -> bool:
    return not any(c in x for c in "/\\") and not x.lower().endswith((".toml", ".json", ".urdf", ".xacro"))


def _is_urdf(path: str) -> bool:
    return path.lower().endswith((".urdf", ".xacro"))


def load(x: "str | os.PathLike[str] | Robot", base_link: str | None = None, tip_link: str | None = None,
         calibration: "str | os.PathLike[str] | None" = None) -> Robot:
    """A Robot from a robot-file path (TOML or JSON), a built-in robot's name (``"ur5"``) or a URDF.

    An existing file wins over a built-in of the same name. A Robot passes through unchanged.
    A ``.urdf`` file (or a file whose text starts with ``<``) is converted to a DH table
    (``ikgen.urdf``) and keeps the URDF as its exact kinematics: the chain from ``base_link``
    (default: the root link) to ``tip_link`` (default: the single leaf below the base, if the
    tree below it does not branch). ``calibration``: a UR arm's kinematics calibration file
    (``ikgen.robot.ur_calibration``), the exact kinematics of the robot loaded, which is then its
    nominal table.
    """
    robot = _load(x, base_link, tip_link)
    if calibration is None:
        return robot
    from . import ur_calibration

    if robot.has_exact:
        raise RobotError(f"{os.fspath(calibration)}: {robot.name} already has exact kinematics (a calibration "
                         f"or a URDF): a calibration file applies to a nominal DH table")
    frames, digest = ur_calibration.exact_frames(calibration, robot)
    note = f"calibration {digest or Path(os.fspath(calibration)).name}"
    return robot.replace(exact=frames, description=f"{robot.description}, {note}" if robot.description else note)


def _load(x: "str | os.PathLike[str] | Robot", base_link: str | None, tip_link: str | None) -> Robot:
    links = base_link is not None or tip_link is not None
    if isinstance(x, Robot):
        if links:
            raise RobotError(f"{x.name}: base and tip links apply to URDF files only")
        return x
    if not isinstance(x, (str, os.PathLike)):
        raise RobotError(f"a robot is a file path or a built-in name, got {type(x).__name__}")
    text = os.fspath(x)
    path = Path(text)
    if _is_urdf(text) or (path.is_file() and _starts_with_xml(path)):
        return urdf.load(text, base_link, tip_link)
    if links:
        raise RobotError(f"{text}: base and tip links apply to URDF files only, not to DH robot files or built-ins")
    if path.is_file():
        try:
            data = path.read_bytes()
        except OSError as e:
            raise RobotError(f"{text}: cannot read ({e.strerror or e})") from None
        return from_dict(parse(data, text, _format_of(text, data)), text)
    if _looks_like_name(text):
        try:
            key = normalize_name(text)
        except RobotError:
            key = ""
        if key in builtin_names():
            source = f"built-in robot {key} (ikgen/robot/robots/{key}.toml)"
            return from_dict(parse((_builtin_dir() / f"{key}.toml").read_bytes(), source, "toml"), source)
    if path.exists():
        raise RobotError(f"{text}: not a file (a directory?)")
    if _looks_like_name(text):
        import difflib

        close = difflib.get_close_matches(text.lower(), builtin_names(), n=1, cutoff=0.6)
        hint = f"; did you mean '{close[0]}'?" if close else " (see 'ikgen robots')"
        raise RobotError(f"{text}: no such file, and no built-in robot of that name{hint}")
    raise RobotError(f"{text}: file not found")


# -- writing files -----------------------------------------------------------------------------
def _deg_exact(x: float) -> float | None:
    """The shortest decimal degree value that loads back as exactly x radians, if any."""
    deg = math.degrees(x)
    for digits in range(18):
        d = round(deg, digits)
        if math.radians(d) == x:
            return d
    return None


def _clean(x: float) -> int | float:
    """Integral values as ints, so files read ``alpha = 90`` rather than ``90.0``."""
    return int(x) if x.is_integer() and abs(x) < 2**53 else x


def to_dict(robot: Robot) -> dict:
    """The robot as robot-file content (metres; degrees when every angle survives exactly, else radians)."""
    frames = {}
    for name, m in (("base", robot.base), ("tool", robot.tool)):
        if not np.array_equal(m, np.eye(4)):
            frames[name] = xyz_rpy(m)
    angles = [v for j in robot.joints for v in (j.alpha, j.offset, *((j.limits or ()) if not j.prismatic else ()),
                                                *((x for x in (j.vmax, j.amax) if x is not None) if not j.prismatic
                                                  else ()))]
    angles += [v for _, rpy in frames.values() for v in rpy]
    unit = "deg" if all(_deg_exact(v) is not None for v in angles) else "rad"

    def ang(x: float) -> int | float:
        return _clean(_deg_exact(x) if unit == "deg" else x)

    out: dict[str, Any] = {
        "name": robot.name,
        "description": robot.description,
        "convention": "standard",
        "length_unit": "m",
        "angle_unit": unit,
        "joints": [],
    }
    for j in robot.joints:
        row: dict[str, Any] = {"name": j.name} if j.name is not None else {}
        row |= {"type": j.type, "d": _clean(j.d), "a": _clean(j.a), "alpha": ang(j.alpha),
                ("theta" if j.prismatic else "offset"): ang(j.offset)}
        if j.limits is not None:
            row["limits"] = ([_clean(j.limits[0]), _clean(j.limits[1])] if j.prismatic
                             else [ang(j.limits[0]), ang(j.limits[1])])
        for f in ("vmax", "amax"):
            if getattr(j, f) is not None:
                row[f] = _clean(getattr(j, f)) if j.prismatic else ang(getattr(j, f))
        out["joints"].append(row)
    for name, (xyz, rpy) in frames.items():
        out[name] = {"xyz": [_clean(v) for v in xyz], "rpy": [ang(v) for v in rpy]}
    c = robot.calibration
    if c is not None:
        out["calibration"] = {f: [ang(x) if f in ("delta_theta", "delta_alpha") else _clean(x) for x in getattr(c, f)]
                              for f in Calibration.FIELDS if any(getattr(c, f))}
    return out


def _toml_value(v: Any) -> str:
    if isinstance(v, str):
        # JSON string escapes are valid TOML basic-string escapes; TOML also forbids a raw DEL.
        return json.dumps(v, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return repr(v)  # int, or float: Python's repr is a valid TOML float and round-trips exactly


def to_toml(robot: Robot) -> str:
    """The robot as the text of a TOML robot file; ``load`` of it gives back an equal robot."""
    data = to_dict(robot)
    lines = [f"{k} = {_toml_value(data[k])}" for k in ("name", "description", "convention", "length_unit",
                                                        "angle_unit")]
    for row in data["joints"]:
        lines += ["", "[[joints]]"] + [f"{k} = {_toml_value(v)}" for k, v in row.items()]
    for name in ("base", "tool", "calibration"):
        if name in data:
            lines += ["", f"[{name}]"] + [f"{k} = {_toml_value(v)}" for k, v in data[name].items()]
    return "\n".join(lines) + "\n"


def writable_name(path: "str | os.PathLike[str]") -> str:
    """``path`` as text if a robot file can be written there (it ends in .toml or .json), else a
    RobotError: a file named .yaml or .urdf would not hold what its name says."""
    text = os.fspath(path)
    if not text.lower().endswith((".json", ".toml")):
        raise RobotError(f"{text}: a robot file is written as .toml or .json (name it so)")
    return text


def dump(robot: Robot, path: "str | os.PathLike[str]") -> None:
    """Write the robot to a robot file: JSON if the path ends in .json, TOML if in .toml; any
    other name is a RobotError (a file named .yaml or .urdf would not hold what it says)."""
    text = writable_name(path)
    if text.lower().endswith(".json"):
        content = json.dumps(to_dict(robot), indent=2, ensure_ascii=False) + "\n"
    else:
        content = to_toml(robot)
    Path(text).write_text(content, encoding="utf-8")
