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
from .structure import Tolerance, shapes, snapped_rows

SAMPLES = 256  # random configurations (seeded) the deviation is measured on
# Below this (rad, and times max(1 m, the robot's size) in metres), the two models agree to
# round-off: the closed form's answers are the exact model's and are not refined.
ROUND_OFF = 1e-13
# Beyond this (rad, and times the robot's size), the nominal structure is too far from the arm
# for its closed-form branches to be starting points of Newton's method: refused.
LIMIT = 0.05


@dataclass(frozen=True)
class Deviation:
    """The exact model against the nominal structure over ``samples`` configurations."""

    position: float  # m: the largest distance between the two models' tool points
    rotation: float  # rad: the largest angle between their tool rotations
    samples: int
    size: float  # m: the robot's size (``Robot.scale``), which the thresholds scale with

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
                f"nominal structure over {self.samples} random configurations")
        if self.refined:
            return head + ": every closed-form solution is refined on them (Newton steps)"
        return head + ": round-off, the closed form is exact"

    def to_dict(self) -> dict:
        return {"position": self.position, "rotation": self.rotation, "samples": self.samples, "size": self.size,
                "refined": self.refined}

    @staticmethod
    def from_dict(d: dict) -> "Deviation":
        return Deviation(float(d["position"]), float(d["rotation"]), int(d["samples"]), float(d["size"]))


def nominal(robot: Robot, tol: Tolerance = Tolerance()) -> Robot:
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


def deviation(robot: Robot, tol: Tolerance = Tolerance()) -> Deviation | None:
    """How far ``robot.fk`` is from the nominal structure's (``nominal``); None when the two are
    the same model."""
    if _is_nominal(robot, tol):
        return None
    q = sample(robot)
    a, b = robot.fk(q), nominal(robot, tol).fk(q)
    pos = float(np.linalg.norm(a[:, :3, 3] - b[:, :3, 3], axis=1).max())
    # the angle of R_a R_bᵀ, from its trace (clipped: round-off may leave it beyond [-1, 3])
    tr = np.einsum("nij,nij->n", a[:, :3, :3], b[:, :3, :3])
    rot = float(np.arccos(np.clip((tr - 1.0) / 2.0, -1.0, 1.0)).max())
    # arccos loses accuracy near 0: below 1e-7 rad take the skew part's norm
    if rot < 1e-7:
        s = np.einsum("nik,njk->nij", a[:, :3, :3], b[:, :3, :3])
        rot = float(np.linalg.norm(np.stack([s[:, 2, 1] - s[:, 1, 2], s[:, 0, 2] - s[:, 2, 0],
                                             s[:, 1, 0] - s[:, 0, 1]], axis=1), axis=1).max() / 2.0)
    return Deviation(pos, rot, len(q), robot.scale)
