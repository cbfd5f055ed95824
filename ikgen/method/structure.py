"""Structural facts of a DH table: which adjacent axes are parallel or perpendicular, which
lengths vanish. This is all the classifier reads; no equations, no sympy.

Angles within ``angle_tol`` of 0, ±π/2 or π, and lengths within ``length_tol`` of zero, count
as exactly those values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..robot.model import Robot

# The plan is made on the table snapped within these; the exact kinematics always give the answer
# (``ikgen.method.deviation``). Calibrated arms deviate from their nominal tables by up to about
# 1e-3 rad and 1 mm (UR controllers' stored calibrations, URDFs' rounding is far below), and from
# that far Newton's method on the exact kinematics converges from the nominal branches in a few
# steps (the error squares with each).
DEFAULT_ANGLE_TOL = 1e-3  # rad
DEFAULT_LENGTH_TOL = 1e-3  # m, or DEFAULT_LENGTH_FRACTION of the robot's size if that is less
DEFAULT_LENGTH_FRACTION = 1e-2  # (a 0.1 mm arm's lengths are no round-off of zero)

PARALLEL = "parallel"  # alpha = 0: next axis points the same way
ANTIPARALLEL = "antiparallel"  # alpha = pi: next axis parallel, opposite direction
PERP = "perp"  # alpha = ±pi/2
OTHER = "other"  # anything else: outside the method


@dataclass(frozen=True)
class Tolerance:
    """How close to 0, ±π/2, π an alpha (rad), and to 0 a length (m), must be to count as it."""

    angle: float = DEFAULT_ANGLE_TOL
    length: float = DEFAULT_LENGTH_TOL


@dataclass(frozen=True)
class RowShape:
    """The structure of one DH row, with alpha snapped to its ideal value."""

    relation: str  # PARALLEL, ANTIPARALLEL, PERP or OTHER (between axis k and axis k+1)
    sign: int  # n_k = sign(alpha) for PERP (+1/-1); +1 for PARALLEL, -1 for ANTIPARALLEL; 0 for OTHER
    a_zero: bool
    d_zero: bool
    alpha: float  # the snapped alpha (the raw one for OTHER)

    @property
    def parallel(self) -> bool:
        """Axis k and k+1 are parallel (alpha = 0 or pi)."""
        return self.relation in (PARALLEL, ANTIPARALLEL)


def default_tolerance(robot: Robot) -> Tolerance:
    """The default tolerances for ``robot``: 1e-3 rad, and 1 mm or 1 % of its size (``Robot.scale``),
    whichever is less."""
    return Tolerance(DEFAULT_ANGLE_TOL, min(DEFAULT_LENGTH_TOL, DEFAULT_LENGTH_FRACTION * robot.scale))


def row_shape(alpha: float, a: float, d: float, tol: Tolerance = Tolerance()) -> RowShape:
    """Snap one row's alpha to 0, ±π/2, π (within tol) and flag zero lengths."""
    wrapped = math.remainder(alpha, 2 * math.pi)  # in [-pi, pi]
    ideal = {0.0: (PARALLEL, 1), math.pi / 2: (PERP, 1), -math.pi / 2: (PERP, -1), math.pi: (ANTIPARALLEL, -1),
             -math.pi: (ANTIPARALLEL, -1)}
    rel, sign, snapped = OTHER, 0, alpha
    for value, (r, s) in ideal.items():
        if abs(wrapped - value) <= tol.angle:
            rel, sign, snapped = r, s, (math.pi if r == ANTIPARALLEL else value)
            break
    return RowShape(rel, sign, abs(a) <= tol.length, abs(d) <= tol.length, snapped)


def shapes(robot: Robot, tol: Tolerance | None = None) -> list[RowShape]:
    """The RowShape of every row of the robot, base first (``tol``: default ``default_tolerance``)."""
    tol = tol or default_tolerance(robot)
    return [row_shape(j.alpha, j.a, j.d, tol) for j in robot.joints]


def snapped_rows(robot: Robot, tol: Tolerance | None = None, sh: list[RowShape] | None = None
                 ) -> list[tuple[float, float, float]]:
    """The DH rows ``(d, a, alpha)`` as the method reads them: alpha snapped to 0, ±π/2 or π
    (within the angle tolerance; any other alpha as it is) and a, d within the length tolerance
    of 0 set to 0. The classifier's rank check and the lowering both work on these rows, so that
    the structural zeros a plan relies on hold exactly in the equations. ``sh``: the robot's
    ``shapes`` when already at hand."""
    tol = tol or default_tolerance(robot)
    sh = shapes(robot, tol) if sh is None else sh
    return [(0.0 if s.d_zero else j.d, 0.0 if s.a_zero else j.a, s.alpha) for j, s in zip(robot.joints, sh)]


_SUP = {"a": "\u1d43", "d": "\u1d48"}


def axis_relations(robot: Robot, tol: Tolerance | None = None, marks: bool = True) -> str:
    """The axis relations the way the paper writes them, e.g. ``z1 ⊥ z2 ∥ z3 ∥ z4 ⊥ z5ᵃ ⊥ z6``.

    ``z_k`` is the axis of joint k; the symbol between z_k and z_{k+1} comes from alpha_k
    (∥ for 0, ∥⁻ for π, i.e. anti-parallel, ⊥ for ±π/2, ∠ for anything else). With ``marks``, a
    superscript ᵃ says a_k = 0 and ᵃᵈ says a_k = d_k = 0 (the paper's z_k^a and z_k^{a,d}); the
    last joint is not marked because the method never restricts it.
    """
    sh = shapes(robot, tol)
    out = []
    n = len(sh)
    for k, s in enumerate(sh):
        sup = ""
        sliding = robot.joints[k].prismatic
        if marks and k < n - 1 and s.a_zero:
            sup = _SUP["a"] + (_SUP["d"] if s.d_zero and not sliding else "")
        if marks and sliding:  # ᴾ: the joint slides along z_k (its d is the unknown)
            sup += "\u1d3e"
        out.append(f"z{k + 1}{sup}")
        if k < n - 1:
            out.append({PARALLEL: "\u2225", ANTIPARALLEL: "\u2225\u207b", PERP: "\u22a5"}.get(s.relation, "\u2220"))
    return " ".join(out)
