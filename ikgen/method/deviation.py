"""How far a robot's exact kinematics are from the nominal structure its plan is made on.

The plan is made on the DH table with its angles and lengths snapped within the tolerance
(``structure.snapped_rows``); the robot's exact kinematics (``Robot.fk``: the table itself, a
calibration or a URDF's origins and axes) may differ from that. The difference is measured as
geometry, not parameter by parameter: the largest distance between the tool points, and the
largest angle between the tool rotations, of the two models over a sample of configurations. A
solver whose models differ by more than round-off refines each closed-form branch on the exact
kinematics (``ikgen.codegen``: Newton steps on the exact forward kinematics).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..robot.model import Joint, Robot
from .structure import Tolerance, default_tolerance, shapes, snapped_rows

SAMPLES = 256  # random configurations (seeded) the deviation is measured on
# Below this (rad, and times max(1 m, the robot's size) in metres), the two models agree to
# round-off: the closed form's answers are the exact model's and are not refined.
ROUND_OFF = 1e-13
# Beyond this (rad, and times the robot's size), the nominal structure is too far from the arm
# for its closed-form branches to be starting points of Newton's method: refused.
LIMIT = 0.05


@dataclass(frozen=True)
class Deviation:
    """The exact model against the nominal structure: over ``samples`` configurations, and axis
    pair by axis pair (consecutive joint axes at q = 0: the angle between them, and their
    distance near the arm, each against the nominal structure's)."""

    position: float  # m: the largest distance between the two models' tool points
    rotation: float  # rad: the largest angle between their tool rotations
    samples: int
    size: float  # m: the robot's size (``Robot.scale``), which the thresholds scale with
    axis_angle: float = 0.0  # rad: the largest change of the angle between consecutive axes
    axis_distance: float = 0.0  # m: the largest change of the distance between consecutive axes

    @property
    def refined(self) -> bool:
        """Whether the solver refines its answers on the exact kinematics (beyond round-off)."""
        return self.position > ROUND_OFF * max(1.0, self.size) or self.rotation > ROUND_OFF

    @property
    def too_far(self) -> bool:
        return self.position > LIMIT * self.size or self.rotation > LIMIT

    def text(self) -> str:
        """One sentence for ``ikgen classify`` and the generated files' headers."""
        head = (f"the exact kinematics are within {self.position:.2g} m and {self.rotation:.2g} rad of the "
                f"nominal structure over {self.samples} random configurations (consecutive axes: angles "
                f"within {self.axis_angle:.2g} rad, distances within {self.axis_distance:.2g} m)")
        if self.refined:
            return head + ": every closed-form solution is refined on them (Newton steps)"
        return head + ": round-off, the closed form is exact"

    def to_dict(self) -> dict:
        return {"position": self.position, "rotation": self.rotation, "samples": self.samples, "size": self.size,
                "axis_angle": self.axis_angle, "axis_distance": self.axis_distance, "refined": self.refined}

    @staticmethod
    def from_dict(d: dict) -> "Deviation":
        return Deviation(float(d["position"]), float(d["rotation"]), int(d["samples"]), float(d["size"]),
                         float(d.get("axis_angle", 0.0)), float(d.get("axis_distance", 0.0)))


def nominal(robot: Robot, tol: Tolerance | None = None) -> Robot:
    """The nominal structure: the DH table with the rows the plan reads (alpha snapped to 0,
    ±90° or 180°, near-zero lengths 0), and no exact model."""
    rows = snapped_rows(robot, tol)
    joints = [Joint(d, a, al, j.offset, j.type, j.limits) for j, (d, a, al) in zip(robot.joints, rows)]
    return robot.nominal.replace(joints=joints)


def _is_nominal(robot: Robot, tol: Tolerance) -> bool:
    """The exact model is the nominal structure itself: no exact model apart from the table,
    and snapping changes no row (alpha up to whole turns)."""
    if robot.has_exact:
        return False
    for j, (d, a, al) in zip(robot.joints, snapped_rows(robot, tol, shapes(robot, tol))):
        if d != j.d or a != j.a or (al != j.alpha and math.remainder(al - j.alpha, 2 * math.pi) != 0.0):
            return False
    return True


def sample(robot: Robot, n: int = SAMPLES, seed: int = 0) -> np.ndarray:
    """n random configurations (n, dof): inside each joint's limits, else any angle in [-π, π]
    (a slide without limits: within the robot's size)."""
    rng = np.random.default_rng(seed)
    cols = []
    for j in robot.joints:
        lo, hi = j.limits if j.limits else ((-robot.scale, robot.scale) if j.prismatic else (-math.pi, math.pi))
        cols.append(rng.uniform(lo, hi, n))
    return np.stack(cols, axis=1)


# consecutive axes closer than this to parallel (rad) have their distance measured near the arm
# (from a point of one to the other line), where the common normal of two nearly parallel axes
# runs far along them
NEAR_PARALLEL = 1e-2


def axis_pairs(robot: Robot) -> list[tuple[float, float]]:
    """(angle, distance) of each pair of consecutive joint axes at q = 0 (``Robot.frames``): the
    angle between their directions, and the distance between the lines (nearly parallel ones:
    of each line's point in its frame from the other line, the larger)."""
    fr = robot.frames()
    t = robot.base @ fr[0]
    lines = []
    for k in range(robot.dof):
        lines.append((t[:3, 3].copy(), t[:3, 2].copy()))
        t = t @ fr[k + 1]
    out = []
    for (p, u), (r, v) in zip(lines, lines[1:]):
        c = np.cross(u, v)
        angle = math.atan2(float(np.linalg.norm(c)), float(u @ v))
        w = r - p
        if min(angle, math.pi - angle) > NEAR_PARALLEL:
            dist = abs(float(w @ c)) / float(np.linalg.norm(c))
        else:
            dist = max(float(np.linalg.norm(np.cross(w, u))), float(np.linalg.norm(np.cross(w, v))))
        out.append((angle, dist))
    return out


def deviation(robot: Robot, tol: Tolerance | None = None) -> Deviation | None:
    """How far ``robot.fk`` is from the nominal structure's (``nominal``); None when the two are
    the same model."""
    tol = tol or default_tolerance(robot)
    if _is_nominal(robot, tol):
        return None
    q = sample(robot)
    nom = nominal(robot, tol)
    a, b = robot.fk(q), nom.fk(q)
    pos = float(np.linalg.norm(a[:, :3, 3] - b[:, :3, 3], axis=1).max())
    # the angle of R_a R_bᵀ, from its trace (clipped: round-off may leave it beyond [-1, 3])
    tr = np.einsum("nij,nij->n", a[:, :3, :3], b[:, :3, :3])
    rot = float(np.arccos(np.clip((tr - 1.0) / 2.0, -1.0, 1.0)).max())
    # arccos loses accuracy near 0: below 1e-7 rad take the skew part's norm
    if rot < 1e-7:
        s = np.einsum("nik,njk->nij", a[:, :3, :3], b[:, :3, :3])
        rot = float(np.linalg.norm(np.stack([s[:, 2, 1] - s[:, 1, 2], s[:, 0, 2] - s[:, 2, 0],
                                             s[:, 1, 0] - s[:, 0, 1]], axis=1), axis=1).max() / 2.0)
    pairs = list(zip(axis_pairs(robot), axis_pairs(nom)))
    angle = max((abs(a - b) for (a, _), (b, _) in pairs), default=0.0)
    dist = max((abs(a - b) for (_, a), (_, b) in pairs), default=0.0)
    return Deviation(pos, rot, len(q), robot.scale, angle, dist)
