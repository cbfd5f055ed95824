"""The kinematics calibration file of a Universal Robots arm, as the ROS driver's calibration tool
writes it (``ur_calibration``'s ``my_robot_calibration.yaml``; ur_description's
``default_kinematics.yaml`` has the same form)::

    kinematics:
      shoulder:  {x: 0, y: 0, z: 0.1625, roll: 0, pitch: 0, yaw: 0}
      upper_arm: {x: 0, y: 0, z: 0, roll: 1.570796327, pitch: 0, yaw: 0}
      forearm:   ...
      wrist_1:   ...
      wrist_2:   ...
      wrist_3:   ...
      hash: calib_12788084448423163542

Each segment is the origin of one joint in the frame of the link before it (metres; roll, pitch,
yaw in radians, R = Rz(yaw) Ry(pitch) Rx(roll)), every joint turning about its own z: the
shoulder in the robot's base frame (the controller's Base, ur_description's
``base_link_inertia``), the upper arm (shoulder lift joint) in the shoulder link, and so on to
the wrist 3 joint. The tool flange is then the wrist 3 link turned by (0, -pi/2, -pi/2) and
``tool0`` the flange turned by (pi/2, 0, pi/2), which together are the wrist 3 link itself: the
frame of the last row of the UR DH table. In DH terms the segments are, for k = 1 ... 6,
Transx(a_{k-1}) Rotx(alpha_{k-1}) Transz(d_k) Rotz(theta offset_k) of the calibrated table, the
calibration the controller stores turned into joint origins (the last row's a and alpha, 0 on
every UR arm, have no place in it: the flange follows the wrist 3 joint).

``exact_frames(path, robot)`` reads such a file as the exact kinematics of ``robot`` (a UR DH
table such as the built-in ``ur5e``), between the same base frame and tool point.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from ..errors import RobotError
from .model import Robot, transform

SEGMENTS = ("shoulder", "upper_arm", "forearm", "wrist_1", "wrist_2", "wrist_3")
FIELDS = ("x", "y", "z", "roll", "pitch", "yaw")
# wrist_3 link -> flange -> tool0 (ur_description's fixed joints)
FLANGE = transform((0, 0, 0), (0.0, -math.pi / 2, -math.pi / 2))
TOOL0 = transform((0, 0, 0), (math.pi / 2, 0.0, math.pi / 2))


def _number(x, where: str) -> float:
    """A finite number; YAML 1.1 (PyYAML) reads 1e-05 (no dot) as text, which YAML 1.2 writers
    (the driver's yaml-cpp) write for small values: text that is a number is taken as one."""
    if isinstance(x, str):
        try:
            x = float(x)
        except ValueError:
            pass
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
        raise RobotError(f"{where}: must be a finite number, got {x!r}")
    return float(x)


# A calibration file is a few hundred bytes; one far larger is not one (and is not parsed).
MAX_BYTES = 1 << 20


def _load_yaml(text: str):
    """YAML's safe subset, without anchors and aliases: a calibration file has none, and an alias
    bomb (a few lines that expand to gigabytes) must not get through."""
    import yaml

    class Loader(yaml.SafeLoader):
        def compose_node(self, parent, index):
            if self.check_event(yaml.AliasEvent) or getattr(self.peek_event(), "anchor", None):
                raise yaml.YAMLError("anchors and aliases (& and *) are not used in a calibration file")
            return super().compose_node(parent, index)

    return yaml.load(text, Loader=Loader)  # noqa: S506  (a SafeLoader)


def read(path: "str | os.PathLike[str]") -> tuple[list[np.ndarray], str]:
    """The six joint origins (4x4) of the file, base first, and its hash ("" when it has none).
    A missing segment or field, or a value that is not a finite number, is a RobotError naming
    the file and the field."""
    import yaml

    source = os.fspath(path)
    try:
        size = Path(source).stat().st_size
        if size > MAX_BYTES:
            raise RobotError(f"{source}: {size} bytes: too large for a calibration file (at most {MAX_BYTES})")
        text = Path(source).read_text(encoding="utf-8")
    except OSError as e:
        raise RobotError(f"{source}: cannot read ({e.strerror or e})") from None
    except UnicodeDecodeError as e:
        raise RobotError(f"{source}: not UTF-8 text ({e})") from None
    try:
        data = _load_yaml(text)
    except (yaml.YAMLError, RecursionError) as e:
        raise RobotError(f"{source}: not valid YAML: {' '.join(str(e).split())}") from None
    kin = data.get("kinematics") if isinstance(data, dict) else None
    if not isinstance(kin, dict):
        raise RobotError(f"{source}: no 'kinematics' table: a UR calibration file has kinematics: with the "
                         f"segments {', '.join(SEGMENTS)}")
    unknown = sorted(set(kin) - set(SEGMENTS) - {"hash"})
    if unknown:
        raise RobotError(f"{source}: kinematics.{unknown[0]}: unknown segment; the segments are "
                         f"{', '.join(SEGMENTS)} (and hash)")
    origins = []
    for seg in SEGMENTS:
        v = kin.get(seg)
        if not isinstance(v, dict):
            raise RobotError(f"{source}: kinematics.{seg}: missing, or not a table of {', '.join(FIELDS)}")
        nums = []
        for f in FIELDS:
            nums.append(_number(v.get(f), f"{source}: kinematics.{seg}.{f}"))
        extra = sorted(set(v) - set(FIELDS))
        if extra:
            raise RobotError(f"{source}: kinematics.{seg}.{extra[0]}: unknown field; the fields are "
                             f"{', '.join(FIELDS)}")
        origins.append(transform(nums[:3], nums[3:]))
    return origins, str(kin.get("hash", ""))


def exact_frames(path: "str | os.PathLike[str]", robot: Robot) -> tuple[list[np.ndarray], str]:
    """The file as ``robot``'s exact kinematics (``Robot.frames``: F_0 ... F_6, ``robot``'s base
    and tool kept), and its hash. ``robot`` must have six revolute joints."""
    if robot.dof != 6 or any(j.prismatic for j in robot.joints):
        raise RobotError(f"{os.fspath(path)}: a UR calibration has six revolute joints; {robot.name} has "
                         f"{robot.dof} joints{' (some prismatic)' if any(j.prismatic for j in robot.joints) else ''}")
    origins, digest = read(path)
    frames = [np.linalg.inv(robot.base) @ origins[0]]
    for k in range(1, 6):
        frames.append(origins[k])
    frames.append(FLANGE @ TOOL0 @ np.linalg.inv(robot.tool))
    return frames, digest
