"""The DH matrices of Equation 1 as sympy matrices, with the robot's numbers folded in exactly:
an alpha (or a fixed theta) at a multiple of pi/2 gives exact 0 and ±1, so they fold away. The
lowering derives every equation from these, and the generated forward kinematics uses the same.
"""

from __future__ import annotations

import math

import sympy as sp


def exact_trig(angle: float) -> tuple[sp.Expr, sp.Expr]:
    """cos and sin of ``angle`` as exact sympy numbers when it is a multiple of pi/2."""
    k = angle / (math.pi / 2)
    if abs(k - round(k)) < 1e-12:
        c, s = [(1, 0), (0, 1), (-1, 0), (0, -1)][int(round(k)) % 4]
        return sp.Integer(c), sp.Integer(s)
    return sp.Float(math.cos(angle)), sp.Float(math.sin(angle))


def num(x: float) -> sp.Expr:
    """A length as a sympy number: exact 0, else a Float."""
    return sp.Integer(0) if x == 0 else sp.Float(x)


def rotz(c, s) -> sp.Matrix:
    """Rotz from its cos and sin."""
    return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def rotx(alpha: float) -> sp.Matrix:
    """Rotx(alpha), exact at multiples of pi/2."""
    ca, sa = exact_trig(alpha)
    return sp.Matrix([[1, 0, 0], [0, ca, -sa], [0, sa, ca]])


def dh(c, s, d, a: float, alpha: float) -> sp.Matrix:
    """Equation 1 with theta given by its (cos, sin); d may be an expression (a sliding joint)."""
    ca, sa = exact_trig(alpha)
    a_ = num(a)
    d_ = d if isinstance(d, sp.Basic) else num(d)
    return sp.Matrix([[c, -s * ca, s * sa, a_ * c], [s, c * ca, -c * sa, a_ * s], [0, sa, ca, d_], [0, 0, 0, 1]])


def rigid_inverse(m: sp.Matrix) -> sp.Matrix:
    """The inverse of a rigid transform: (R, p) -> (Rᵀ, -Rᵀp)."""
    r = m[:3, :3].T
    out = sp.eye(4)
    out[:3, :3] = r
    out[:3, 3] = -r * m[:3, 3]
    return out


def dh_inv(c, s, d, a: float, alpha: float) -> sp.Matrix:
    """The inverse of ``dh``."""
    return rigid_inverse(dh(c, s, d, a, alpha))


def exact_matrix(m) -> sp.Matrix:
    """A numeric matrix for sympy, with entries 0 and ±1 exact (so they fold away)."""
    rows = [[float(x) for x in row] for row in (m.tolist() if hasattr(m, "tolist") else m)]
    return sp.Matrix([[sp.Integer(int(x)) if x in (0.0, 1.0, -1.0) else sp.Float(x) for x in row] for row in rows])


def dh_matrix_sym(theta, d, a: float, alpha: float) -> sp.Matrix:
    """Equation 1 as a sympy matrix; theta and d may be numbers or sympy expressions (a numeric
    theta at a multiple of pi/2 gives exact entries)."""
    if isinstance(theta, (int, float)):
        ct, st = exact_trig(float(theta))
    else:
        ct, st = sp.cos(theta), sp.sin(theta)
    return dh(ct, st, d, a, alpha)
