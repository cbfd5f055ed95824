"""Path files: a Cartesian path for the tool in TOML, checked, then placed at a start pose.

``load_path(file)`` reads a path file (TOML, see the README's "Motion planning" section) into a
``PathSpec``; ``spec.build(start_pose)`` places it at the start pose and gives a ``CartesianPath``.
The path geometry itself (``Line``, ``Arc``, ``Curve``, ``Fixed``, ``Slerp``, ``CartesianPath``,
the rotation helpers) lives in ``ikgen.motion.geometry`` and is importable from here too.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path as _FsPath
from typing import Any

import numpy as np

from ..errors import MotionError
from ..fields import Where, check_fields, choice, number, numbers, require
from ..robot.model import transform
from .geometry import (ACCURACY, CURVE_TOL, FUNCTIONS, START_TOL, Arc, CartesianPath, Curve, Fixed, Line, Slerp,
                       _rotation, parse_expression, quat_from_rot, rot_from_quat, rotation_angle)

__all__ = ["ACCURACY", "CURVE_TOL", "FRAMES", "FUNCTIONS", "PATH_TYPES", "START_TOL", "Arc", "CartesianPath", "Curve",
           "Fixed", "Line", "PathSpec", "Slerp", "load_path", "parse_expression", "parse_path", "quat_from_rot",
           "rot_from_quat", "rotation_angle"]

PATH_TYPES = ("line", "arc", "curve")
FRAMES = ("start", "world")
_COMMON = ("type", "frame", "length_unit", "angle_unit", "orientation", "description")
_FIELDS = {
    "line": ("end",),
    "arc": ("center", "axis", "angle", "via", "end"),
    "curve": ("x", "y", "z", "t"),
}
_ORIENT_FIELDS = ("mode", "rpy")


def _where(source: str) -> Where:
    return Where(source, MotionError, terse=True)


def _xyz(v: Any, field: str, where: Where) -> np.ndarray:
    return np.array(numbers(v, 3, field, where))


@dataclass(frozen=True)
class PathSpec:
    """A path file's contents, checked, in metres and radians, not yet placed at a start pose."""

    type: str
    frame: str
    data: dict
    orientation: str
    end_rpy: tuple[float, float, float] | None
    source: str

    def build(self, start_pose) -> CartesianPath:
        """The path placed at ``start_pose`` (4x4, the tool's pose at the start configuration)."""
        start_pose = np.asarray(start_pose, dtype=float)
        p_start = start_pose[:3, 3].copy()
        r_start = _rotation(start_pose[:3, :3], "the start pose's rotation")
        origin = p_start if self.frame == "start" else np.zeros(3)
        d, src = self.data, _where(self.source)
        if self.type == "line":
            geom = Line(p_start, origin + d["end"])
        elif self.type == "arc":
            if "via" in d:
                geom = Arc.through(p_start, origin + d["via"], origin + d["end"])
            else:
                geom = Arc(p_start, origin + d["center"], d["axis"], d["angle"])
        else:
            geom = Curve(d["x"], d["y"], d["z"], d["t"], offset=origin, scale=d["scale"])
            miss = float(np.linalg.norm(geom.at(geom.t0) - p_start))
            if miss > START_TOL:
                where = ("the start pose's position (x, y, z must be 0 at the first t)" if self.frame == "start"
                         else f"the start pose's position {np.round(p_start, 6).tolist()}")
                raise src.error(f"the curve starts {miss:.3g} m away from {where}")
        if self.orientation == "fixed":
            orient = Fixed(r_start)
        else:
            orient = Slerp(r_start, transform((0, 0, 0), self.end_rpy)[:3, :3])
        return CartesianPath(geom, orient)


def parse_path(doc: dict, source: str = "<path>") -> PathSpec:
    """Check a path file's table (as read from TOML) and return its ``PathSpec``."""
    src = _where(source)
    if not isinstance(doc, dict):
        raise src.error("a path file is a table of fields")
    if "type" not in doc:
        raise src.error(f"missing (required): one of {', '.join(map(repr, PATH_TYPES))}", "type")
    kind = choice(doc["type"], PATH_TYPES, "type", src)
    context = f" for type = {kind!r}"
    check_fields(doc, _COMMON + _FIELDS[kind], src, context=context)
    frame = choice(doc.get("frame", "start"), FRAMES, "frame", src)
    lu = choice(doc.get("length_unit", "m"), ("m", "mm"), "length_unit", src)
    au = choice(doc.get("angle_unit", "deg"), ("deg", "rad"), "angle_unit", src)
    scale = 1.0 if lu == "m" else 0.001
    ang = (lambda x: math.radians(x)) if au == "deg" else (lambda x: x)
    if "description" in doc and not isinstance(doc["description"], str):
        raise src.error("must be a string", "description")

    def need(*names):
        require(doc, names, src, context)

    data: dict[str, Any] = {}
    if kind == "line":
        need("end")
        data["end"] = scale * _xyz(doc["end"], "end", src)
    elif kind == "arc":
        if "via" in doc or ("end" in doc and "center" not in doc):
            bad = [k for k in ("center", "axis", "angle") if k in doc]
            if bad:
                raise src.error("give either center, axis and angle, or via and end, not both", bad[0])
            need("via", "end")
            data["via"] = scale * _xyz(doc["via"], "via", src)
            data["end"] = scale * _xyz(doc["end"], "end", src)
        else:
            if "end" in doc:
                raise src.error("give either center, axis and angle, or via and end, not both", "end")
            need("center", "axis", "angle")
            data["center"] = scale * _xyz(doc["center"], "center", src)
            data["axis"] = _xyz(doc["axis"], "axis", src)
            if np.linalg.norm(data["axis"]) == 0:
                raise src.error("must not be the zero vector", "axis")
            data["angle"] = ang(number(doc["angle"], "angle", src))
            if data["angle"] == 0:
                raise src.error("must not be 0", "angle")
    else:
        need("x", "y", "z", "t")
        for nm in ("x", "y", "z"):
            try:
                data[nm] = parse_expression(doc[nm], nm)
            except MotionError as e:
                raise src.error(str(e).split(": ", 1)[1], nm) from None
        tr = doc["t"]
        if not isinstance(tr, list) or len(tr) != 2:
            raise src.error(f"must be [t0, t1], got {tr!r}", "t")
        t0, t1 = (number(v, "t", src) for v in tr)
        if not t0 < t1:
            raise src.error(f"needs t0 < t1, got {tr!r}", "t")
        data["t"] = (t0, t1)
        data["scale"] = scale
    o = doc.get("orientation", {})
    if not isinstance(o, dict):
        raise src.error("must be a table ([orientation])", "orientation")
    check_fields(o, _ORIENT_FIELDS, src, context=" in [orientation]")
    mode = choice(o.get("mode", "fixed"), ("fixed", "slerp"), "mode", src)
    end_rpy = None
    if mode == "slerp":
        if "rpy" not in o:
            raise src.error("[orientation] mode = 'slerp' needs rpy, the orientation at the end", "rpy")
        end_rpy = tuple(ang(x) for x in _xyz(o["rpy"], "rpy", src))
    elif "rpy" in o:
        raise src.error("only with mode = 'slerp' (a fixed orientation is the start pose's)", "rpy")
    spec = PathSpec(kind, frame, data, mode, end_rpy, source)
    if kind == "curve":
        try:  # check the expressions and the arc length now, before any robot is involved
            Curve(data["x"], data["y"], data["z"], data["t"], scale=scale)
        except MotionError as e:
            raise src.error(str(e)) from None
    return spec


def load_path(file) -> PathSpec:
    """Read and check a path file (TOML)."""
    p = _FsPath(file)
    try:
        text = p.read_bytes().decode("utf-8")
    except OSError as e:
        raise MotionError(f"{file}: cannot read the path file: {e.strerror}") from None
    except UnicodeDecodeError:
        raise MotionError(f"{file}: not a UTF-8 text file") from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise MotionError(f"{file}: not valid TOML: {e}") from None
    return parse_path(doc, str(file))
