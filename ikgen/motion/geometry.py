"""The geometry of Cartesian paths, parameterised by arc length: lines, circular arcs, parametric
curves, and the tool's orientation along them.

A path is a position ``p(s)`` for arc length ``s`` in ``[0, length]`` (metres) and a rotation
``R(s)``: held fixed, or turned by slerp from one orientation to another in proportion to ``s``.

* ``Line(p0, p1)`` and ``Arc(start, center, axis, angle)`` (or ``Arc.through(start, via, end)``)
  have exact arc lengths.
* ``Curve("x(t)", "y(t)", "z(t)", (t0, t1))`` reads three expressions in ``t`` (``parse_expression``:
  numbers, ``t``, ``pi``, ``e``, the ``FUNCTIONS`` and ``+ - * / ** ^ ( ) ,``, bounded in size and
  never run as code), differentiates them with sympy, and re-parameterises by arc length
  numerically: the length ``L(t) = ∫ |p'(t)| dt`` by adaptive 16-point Gauss–Legendre panels (each
  panel halved until its two halves agree with the whole to ``tol`` = 1e-12 m, spread over the
  range; at most ``MAX_PANELS``, fewer for long expressions), and for each ``s`` the ``t`` with
  ``L(t) = s`` by Newton's method inside the panel, safeguarded by bisection, iterated to
  round-off. The estimated error of the total length is ``Curve.length_error`` (an error if above
  1e-9 m), and the position at arc length s is off from the exact one by no more than that.

Path files, which describe these placed at a start pose, are read by ``ikgen.motion.paths``.
"""

from __future__ import annotations

import math

import numpy as np
import sympy as sp

from ..errors import MotionError
# parse_expression and FUNCTIONS stay importable from here, where path code has always found them
from .expressions import _T, FUNCTIONS, _short, numeric, parse_expression  # noqa: F401

ACCURACY = 1e-9        # metres: the largest arc-length error a curve may have
CURVE_TOL = 1e-12      # metres: the adaptive quadrature's target for the whole curve
START_TOL = 1e-6       # metres / radians: how far a path's start may be from the start pose

MAX_PANELS = 2**16  # arc length quadrature panels of a curve (some 900 wiggles of a sine over the t range)
MAX_WORK = 2**28    # ... and expression nodes evaluated at points by the quadrature (about a second)

_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)


# -- rotations ---------------------------------------------------------------------------------
def quat_from_rot(r) -> np.ndarray:
    """Unit quaternions (w, x, y, z) of rotation matrices (..., 3, 3), with w >= 0."""
    r = np.asarray(r, dtype=float)
    m00, m11, m22 = r[..., 0, 0], r[..., 1, 1], r[..., 2, 2]
    q = np.stack([1 + m00 + m11 + m22, 1 + m00 - m11 - m22, 1 - m00 + m11 - m22, 1 - m00 - m11 + m22], -1)
    k = np.argmax(q, axis=-1)  # Shepperd: build from the largest of 4w², 4x², 4y², 4z²
    out = np.empty(r.shape[:-2] + (4,))
    d21, d02, d10 = r[..., 2, 1] - r[..., 1, 2], r[..., 0, 2] - r[..., 2, 0], r[..., 1, 0] - r[..., 0, 1]
    s01, s02, s12 = r[..., 0, 1] + r[..., 1, 0], r[..., 0, 2] + r[..., 2, 0], r[..., 1, 2] + r[..., 2, 1]
    cands = [  # 4w·(w, x, y, z), 4x·(...), 4y·(...), 4z·(...)
        np.stack([q[..., 0], d21, d02, d10], -1),
        np.stack([d21, q[..., 1], s01, s02], -1),
        np.stack([d02, s01, q[..., 2], s12], -1),
        np.stack([d10, s02, s12, q[..., 3]], -1),
    ]
    for i in range(4):
        sel = k == i
        out[sel] = cands[i][sel]
    out /= np.linalg.norm(out, axis=-1, keepdims=True)
    return np.where(out[..., :1] < 0, -out, out)


def rot_from_quat(q) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of quaternions (..., 4) ordered (w, x, y, z)."""
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def rotation_angle(r1, r2) -> np.ndarray:
    """The angle (radians) of the rotation between rotation matrices r1 and r2 (batched)."""
    d = np.asarray(r1).swapaxes(-1, -2) @ np.asarray(r2)
    # atan2 of |axis part| and the trace part: accurate at small angles, unlike acos of the trace
    v = np.stack([d[..., 2, 1] - d[..., 1, 2], d[..., 0, 2] - d[..., 2, 0], d[..., 1, 0] - d[..., 0, 1]], -1)
    return np.arctan2(np.linalg.norm(v, axis=-1), np.trace(d, axis1=-2, axis2=-1) - 1.0)


class Fixed:
    """The orientation held at ``R`` (3x3) all along the path."""

    def __init__(self, r) -> None:
        self.r0 = self.r1 = _rotation(r, "the orientation")

    def rotation(self, u) -> np.ndarray:
        u = np.asarray(u, dtype=float)
        return np.broadcast_to(self.r0, u.shape + (3, 3)).copy()

    def describe(self) -> str:
        return "orientation fixed"


class Slerp:
    """The orientation turned from ``r0`` to ``r1`` about one axis, in proportion to the fraction
    ``u`` in [0, 1] of the path (spherical linear interpolation of unit quaternions, the shorter way)."""

    def __init__(self, r0, r1) -> None:
        self.r0, self.r1 = _rotation(r0, "the start orientation"), _rotation(r1, "the end orientation")
        q0, q1 = quat_from_rot(self.r0), quat_from_rot(self.r1)
        if np.dot(q0, q1) < 0:
            q1 = -q1
        self.q0, self.q1 = q0, q1
        # the quaternions are half the rotation angle apart: |q1 - q0| = 2 sin(angle/4)
        self.angle = float(4.0 * math.atan2(np.linalg.norm(q1 - q0), np.linalg.norm(q1 + q0)))

    def rotation(self, u) -> np.ndarray:
        u = np.asarray(u, dtype=float)[..., None]
        th = self.angle / 2.0  # the angle between the quaternions
        if th < 1e-12:
            q = (1 - u) * self.q0 + u * self.q1
        else:
            q = (np.sin((1 - u) * th) * self.q0 + np.sin(u * th) * self.q1) / math.sin(th)
        return rot_from_quat(q)

    def describe(self) -> str:
        return f"orientation slerped through {math.degrees(self.angle):.6g} deg"


def _rotation(r, what: str) -> np.ndarray:
    r = np.asarray(r, dtype=float)
    if r.shape == (4, 4):
        r = r[:3, :3]
    if r.shape != (3, 3) or not np.all(np.isfinite(r)):
        raise MotionError(f"{what} must be a 3x3 rotation matrix, got shape {r.shape}")
    if not np.allclose(r.T @ r, np.eye(3), atol=1e-9) or np.linalg.det(r) < 0:
        raise MotionError(f"{what} is not a rotation matrix (not orthonormal, or a reflection)")
    return r.copy()


# -- geometry ----------------------------------------------------------------------------------
def _vec(v, what: str) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise MotionError(f"{what} must be 3 finite numbers, got {v!r}")
    return a


class Line:
    """The straight line from ``p0`` to ``p1`` (metres)."""

    kind = "line"

    def __init__(self, p0, p1) -> None:
        self.p0, self.p1 = _vec(p0, "the line's start"), _vec(p1, "the line's end")
        self.length = float(np.linalg.norm(self.p1 - self.p0))
        if self.length <= 1e-12:
            raise MotionError("the line has zero length: its end is its start")
        self._dir = (self.p1 - self.p0) / self.length

    def point(self, s) -> np.ndarray:
        s = np.asarray(s, dtype=float)[..., None]
        return np.where(s >= self.length, self.p1, self.p0 + s * self._dir)

    def describe(self) -> str:
        return f"line of {self.length:.9g} m"


class Arc:
    """The start point turned by ``angle`` (radians, right-handed about ``axis``; negative the other
    way, beyond 2π more than one turn) about the axis line through ``center`` with direction
    ``axis``: a circle around the start's foot on that line."""

    kind = "arc"

    def __init__(self, start, center, axis, angle: float) -> None:
        p0, c, ax = _vec(start, "the arc's start"), _vec(center, "the arc's centre"), _vec(axis, "the arc's axis")
        if np.linalg.norm(ax) <= 1e-12:
            raise MotionError("the arc's axis must not be the zero vector")
        if not math.isfinite(angle) or angle == 0:
            raise MotionError(f"the arc's angle must be a finite nonzero number, got {angle!r}")
        self.axis = ax / np.linalg.norm(ax)
        self.center = c + np.dot(p0 - c, self.axis) * self.axis  # the circle's centre
        self.u = p0 - self.center
        self.radius = float(np.linalg.norm(self.u))
        if self.radius <= 1e-9:
            raise MotionError("the arc's start lies on its axis: the radius is zero")
        self.v = np.cross(self.axis, self.u)
        self.angle = float(angle)
        self.length = self.radius * abs(self.angle)
        self.p0 = p0

    @classmethod
    def through(cls, start, via, end) -> "Arc":
        """The arc from ``start`` through ``via`` to ``end`` (less than one turn)."""
        p0, p1, p2 = _vec(start, "the arc's start"), _vec(via, "the arc's via point"), _vec(end, "the arc's end")
        a, b = p1 - p0, p2 - p0
        n = np.cross(a, b)
        scale = max(np.linalg.norm(a), np.linalg.norm(b), 1e-300)
        if np.linalg.norm(n) <= 1e-9 * scale * scale:
            raise MotionError("the arc's start, via and end points are collinear (or coincide): no circle")
        # circumcentre of the triangle p0, p1, p2
        c = p0 + (np.dot(a, a) * np.cross(b, n) + np.dot(b, b) * np.cross(n, a)) / (2.0 * np.dot(n, n))
        axis = n / np.linalg.norm(n)
        u = p0 - c
        w = np.cross(axis, u)

        def ang(p):
            d = p - c
            return math.atan2(np.dot(d, w), np.dot(d, u)) % (2 * math.pi)

        return cls(p0, c, axis, ang(p2))

    def point(self, s) -> np.ndarray:
        s = np.asarray(s, dtype=float)[..., None]
        phi = math.copysign(1.0, self.angle) * s / self.radius
        return self.center + np.cos(phi) * self.u + np.sin(phi) * self.v

    def describe(self) -> str:
        return (f"arc of radius {self.radius:.9g} m through {math.degrees(self.angle):.9g} deg, "
                f"{self.length:.9g} m")


class Curve:
    """The curve ``(x(t), y(t), z(t)) + offset`` for t in ``t_range``, by arc length.

    ``x``, ``y``, ``z``: strings (or numbers) parsed by ``parse_expression``, or sympy expressions
    in the symbol ``t``; values in metres times ``scale`` (0.001 for a file in mm)."""

    kind = "curve"

    def __init__(self, x, y, z, t_range, offset=(0.0, 0.0, 0.0), scale: float = 1.0, tol: float = CURVE_TOL,
                 names=("x", "y", "z")) -> None:
        exprs, texts = [], []
        for e, nm in zip((x, y, z), names):
            if isinstance(e, sp.Expr):
                other = {s for s in e.free_symbols if s.name == "t" and s != _T}
                if other:
                    with sp.evaluate(False):
                        e = e.xreplace({s: _T for s in other})
                if e.free_symbols - {_T}:
                    raise MotionError(f"{nm}: unknown symbols {e.free_symbols - {_T}}")
                texts.append(_short(str(e)))
            else:
                texts.append(_short(str(e).strip()))
                e = parse_expression(e, nm)
            exprs.append(e)
        self.exprs, self.texts = tuple(exprs), tuple(texts)
        try:
            t0, t1 = (float(v) for v in t_range)
        except (TypeError, ValueError):
            raise MotionError(f"t: must be two numbers [t0, t1], got {t_range!r}") from None
        if not (math.isfinite(t0) and math.isfinite(t1) and t0 < t1):
            raise MotionError(f"t: must be two finite numbers with t0 < t1, got {t_range!r}")
        self.t0, self.t1 = t0, t1
        self.offset = _vec(offset, "the curve's offset")
        self.scale = float(scale)
        self._fns = [numeric(e) for e in exprs]
        grid = np.linspace(t0, t1, 1025)
        for nm, text, f in zip(names, self.texts, self._fns):
            for what, vals in zip(("", "the derivative of "), f(grid)):
                bad = ~np.isfinite(vals)
                if np.any(bad):
                    raise MotionError(f"{nm}: {what}{text} is not a finite real number at t = "
                                      f"{grid[np.argmax(bad)]:.6g} (t in [{t0:g}, {t1:g}])")
        # the work of one speed evaluation, in expression nodes: the panel budget's unit
        cost = 64 * sum(1 + 3 * f.size for f in self._fns)
        self._integrate(tol, max(128, min(MAX_PANELS, MAX_WORK // cost)))

    # position and speed in the parameter t
    def at(self, t) -> np.ndarray:
        """Positions (..., 3) at parameter values t."""
        return self.offset + self.scale * np.stack([f(t)[0] for f in self._fns], -1)

    def speed(self, t) -> np.ndarray:
        """|dp/dt| at parameter values t (metres per unit of t)."""
        d = np.stack([f(t)[1] for f in self._fns], -1)
        return self.scale * np.linalg.norm(d, axis=-1)

    def _quad(self, a, b) -> np.ndarray:
        a, b = np.asarray(a, float), np.asarray(b, float)
        half, mid = (b - a) / 2.0, (b + a) / 2.0
        x = mid[..., None] + half[..., None] * _GL_X
        return half * (self.speed(x) @ _GL_W)

    def _integrate(self, tol: float, max_panels: int) -> None:
        t0, t1 = self.t0, self.t1
        width = t1 - t0
        todo = np.linspace(t0, t1, 65)
        lo, hi = todo[:-1], todo[1:]
        done_lo, done_val, err, n_done = [], [], 0.0, 0
        with np.errstate(all="ignore"):  # an overflow is an infinite speed: an error below, not a warning
            whole = self._quad(lo, hi)
        for _level in range(60):
            mid = (lo + hi) / 2.0
            with np.errstate(all="ignore"):
                left, right = self._quad(lo, mid), self._quad(mid, hi)
                diff = np.abs(left + right - whole)
            bad_val = ~np.isfinite(whole) | ~np.isfinite(left) | ~np.isfinite(right)
            if np.any(bad_val):
                raise MotionError(f"the curve's speed is not finite near t = {lo[np.argmax(bad_val)]:.6g}")
            ok = (diff <= tol * (hi - lo) / width) | ((hi - lo) <= 1e-13 * width)
            err += float(np.sum(diff[ok]))
            done_lo += [lo[ok], mid[ok]]
            done_val += [left[ok], right[ok]]
            if np.all(ok):
                break
            n_done += 2 * int(np.sum(ok))
            if n_done + 2 * int(np.sum(~ok)) > max_panels:  # bounds the time and memory of a wild curve
                raise MotionError(f"the curve's arc length needs more than {max_panels} panels: its speed |dp/dt| "
                                  "varies too fast over the t range" + (" for expressions this long" * (
                                      max_panels < MAX_PANELS)))
            lo, hi = np.concatenate([lo[~ok], mid[~ok]]), np.concatenate([mid[~ok], hi[~ok]])
            whole = np.concatenate([left[~ok], right[~ok]])  # the halves are the next level's wholes
        else:
            raise MotionError("the curve's arc length does not converge (is its speed finite everywhere?)")
        los, vals = np.concatenate(done_lo), np.concatenate(done_val)
        order = np.argsort(los)
        self._tb = np.append(los[order], t1)
        self._cum = np.concatenate([[0.0], np.cumsum(vals[order])])
        self.length = float(self._cum[-1])
        self.length_error = err
        if not (self.length > 1e-12):
            raise MotionError("the curve has zero length (it does not move over its t range)")
        if err > ACCURACY:
            raise MotionError(f"the curve's arc length is only accurate to {err:.2g} m (need {ACCURACY:g} m): "
                              "its speed |dp/dt| is too rough")

    def param(self, s) -> np.ndarray:
        """The parameter t at arc length s (array), L(t) = s to round-off."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        shape = s.shape
        s = s.ravel()
        k = np.clip(np.searchsorted(self._cum, s, side="right") - 1, 0, len(self._tb) - 2)
        lo, hi = self._tb[k].copy(), self._tb[k + 1].copy()
        base = self._cum[k]
        span = self._cum[k + 1] - base
        frac = np.where(span > 0, (s - base) / np.where(span > 0, span, 1.0), 0.0)
        t = lo + frac * (hi - lo)
        active = np.ones(s.size, dtype=bool)
        for _ in range(100):
            idx = np.nonzero(active)[0]
            if idx.size == 0:
                break
            ti = t[idx]
            f = base[idx] + self._quad(self._tb[k[idx]], ti) - s[idx]
            sp_ = self.speed(ti)
            lo_i, hi_i = lo[idx], hi[idx]
            lo_i = np.where(f < 0, ti, lo_i)
            hi_i = np.where(f > 0, ti, hi_i)
            with np.errstate(all="ignore"):
                tn = ti - f / sp_
            bisect = ~np.isfinite(tn) | (tn <= lo_i) | (tn >= hi_i)
            tn = np.where(bisect, (lo_i + hi_i) / 2.0, tn)
            lo[idx], hi[idx] = lo_i, hi_i
            done = (np.abs(f) <= 4e-16 * self.length) | (tn == ti) | ~(hi_i > lo_i)
            t[idx] = np.where(done, ti, tn)
            active[idx] = ~done
        t = np.where(s >= self.length, self.t1, np.where(s <= 0, self.t0, t))
        return t.reshape(shape)

    def point(self, s) -> np.ndarray:
        return self.at(self.param(s))

    def describe(self) -> str:
        return (f"curve ({', '.join(self.texts)}), t in [{self.t0:g}, {self.t1:g}], "
                f"{self.length:.9g} m (±{max(self.length_error, 1e-16):.1g} m)")


# -- a path --------------------------------------------------------------------------------------
class CartesianPath:
    """A geometry (``Line``, ``Arc``, ``Curve``) and an orientation (``Fixed``, ``Slerp``), by arc length."""

    def __init__(self, geometry, orientation) -> None:
        self.geometry, self.orientation = geometry, orientation
        self.length = geometry.length

    def position(self, s) -> np.ndarray:
        return self.geometry.point(s)

    def rotation(self, s) -> np.ndarray:
        return self.orientation.rotation(np.clip(np.asarray(s, dtype=float) / self.length, 0.0, 1.0))

    def poses(self, s) -> np.ndarray:
        """The tool poses (..., 4, 4) at arc lengths s (metres)."""
        s = np.asarray(s, dtype=float)
        out = np.zeros(s.shape + (4, 4))
        out[..., :3, :3] = self.rotation(s)
        out[..., :3, 3] = self.position(s)
        out[..., 3, 3] = 1.0
        return out

    def describe(self) -> str:
        return f"{self.geometry.describe()}, {self.orientation.describe()}"
