"""Speed laws for a move of length S: the 7-segment and the 15-segment S-curve (the paper's Section 5.4).

Both laws start and stop at rest (zero velocity and acceleration), are symmetric (the stop is
the start played backwards), and keep velocity <= v_max, |acceleration| <= a_max and
|jerk| <= j_max. Durations come from closed formulas; ``s(t)``, its velocity, acceleration and
jerk are evaluated in closed form at any time.

The acceleration phase is a positive jerk pulse (acceleration up to its peak), a stretch of
constant acceleration, and a negative pulse (acceleration back to 0); then the cruise, then the
acceleration phase mirrored. A jerk pulse of peak jerk ``jp`` is::

    rise   jp · sin(π/2 · t/τ)       for τ           (s15; τ = 0 in s7)
    hold   jp                        for m
    fall   jp · cos(π/2 · t/τ)       for τ           (s15)

which is the paper's Equation 47 with the errata's falling branch, ``h_n`` scaled by the jerk
limit, ``τ = 1/n`` seconds (``n`` in 1/s sets how fast the jerk rises). Its area, the peak
acceleration it builds, is ``jp · (m + 4τ/π)``. With τ = 0 the pulse is square and the law is the
usual 7-segment S-curve, so one construction gives both:

* 7 segments: jerk +J, 0, −J (acceleration phase), cruise, −J, 0, +J;
* 15 segments: each of the four jerk pulses is rise, hold, fall (3 segments), plus the two
  constant-acceleration stretches and the cruise.

With every limit reached the move lasts ``S/v + v/a + a/j + (2 − 4/π)/n`` (``n → ∞``: 7 segments).

Shorter moves, or limits that leave no room, drop segments (the cases, in order of growing S):

1. ``S <= π²·a1³/(2J²)``, ``a1 = min(4Jτ/π, a_max)`` (s15 only): no room for a jerk plateau.
   Each pulse is a half sine of full height J but shorter rise ``r = π·a_p/(4J) < τ`` (as the
   7-segment curve shortens its square pulses), no constant acceleration, no cruise:
   ``a_p = cbrt(2J²S/π²)``, ``v_p = π·a_p²/(2J)``. Also whenever ``a_max < 4·j_max·τ/π``.
2. ``S <= 2·a_max·T_p(a_max)²``: a jerk plateau but no constant acceleration: the pulse length
   ``u`` solves ``u³ − cτ·u² − S/(2J) = 0`` (``c = 2 − 4/π``; one real root, Cardano),
   ``a_p = J(u − cτ)``, ``v_p = a_p·u``. For s7 (τ = 0): ``u = cbrt(S/(2J))``.
3. ``S < D(v_max)``: a_max reached, no cruise: ``v_p² / a_max + T_p·v_p − S = 0``.
4. otherwise: every limit reached, cruise at v_max for ``(S − v_max·T_acc)/v_max``.

Here ``D(v) = v · T_acc(v)`` is the length of a move that accelerates to v and straight back, and
``T_acc(v) = T_p(a_p) + v / a_p`` the time to accelerate to v with peak acceleration a_p and
pulse length ``T_p(a) = a/J + cτ`` (``πa/(2J)`` for a half sine). A low ``v_max`` can keep
a_max out of reach even with a cruise (case 4): ``a_p`` then follows from v_max the same way.
The jerk always reaches j_max; the duration grows continuously with S.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import MotionError

C15 = 2.0 - 4.0 / math.pi  # the pulse lasts a/j + C15·τ: it is C15·τ longer than a square one
LAWS = ("s15", "s7")

# segment kinds: constant jerk, sine rise, cosine fall
_CONST, _RISE, _FALL = 0, 1, 2


@dataclass(frozen=True)
class Segment:
    """One piece of the first half of a law: ``kind`` "const", "rise" or "fall", the jerk's
    (peak) value ``jerk``, start time ``t0`` and ``duration``, and the state at its start."""

    kind: str
    jerk: float
    t0: float
    duration: float
    s0: float
    v0: float
    a0: float


def _checked(name: str, x) -> float:
    try:
        v = float(x)
    except (TypeError, ValueError):
        raise MotionError(f"{name} must be a number, got {x!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise MotionError(f"{name} must be a finite number > 0, got {x!r}")
    return v


class SCurve:
    """An S-curve speed law for a move of length ``S`` (any unit, e.g. metres of arc length).

    ``kind`` is "s7" (piecewise-constant jerk) or "s15" (sinusoidal jerk rise and fall, rise
    time ``1/n`` seconds). Attributes: ``duration`` (s), ``v_peak``, ``a_peak``, ``j_peak`` (the
    largest speed, acceleration and jerk reached), ``tau`` (the nominal jerk rise time 1/n, 0
    for s7), ``rise`` (the rise time used: ``tau`` or, in case 1, shorter), ``hold`` (``m``: the
    jerk plateau), ``t_pulse``, ``t_const_acc``, ``t_cruise``, ``segments`` (the
    first half; the second half is its mirror image), ``case`` (1–4, see the module text).
    """

    def __init__(self, kind: str, S: float, v_max: float, a_max: float, j_max: float, n: float = 1.0) -> None:
        if kind not in LAWS:
            raise MotionError(f"unknown speed law {kind!r} (known: {', '.join(LAWS)})")
        self.kind = kind
        self.S = _checked("the move length S", S)
        self.v_max = _checked("v_max", v_max)
        self.a_max = _checked("a_max", a_max)
        self.j_max = _checked("j_max", j_max)
        self.n = _checked("n", n) if kind == "s15" else math.inf
        self.tau = 1.0 / self.n if kind == "s15" else 0.0
        self._plan()
        self._build_segments()

    # -- the closed-form plan -------------------------------------------------------------------
    def _pulse(self, a: float) -> tuple[float, float, float]:
        """(pulse length T_p, hold m, rise time) of the jerk pulse that builds acceleration a."""
        tau, J = self.tau, self.j_max
        if a <= 4.0 * J * tau / math.pi:  # no room for a plateau: a shorter half sine of full height
            r = math.pi * a / (4.0 * J)
            return 2.0 * r, 0.0, r
        return a / J + C15 * tau, a / J - 4.0 * tau / math.pi, tau

    def _peak_acc(self, v: float) -> float:
        """The peak acceleration of the quickest acceleration phase from rest to v."""
        A, J, tau = self.a_max, self.j_max, self.tau
        if v >= A * self._pulse(A)[0]:
            return A
        a1 = min(4.0 * J * tau / math.pi, A)
        if v <= math.pi * a1 * a1 / (2.0 * J):  # half-sine pulses: v = a·T_p = π a² / (2J)
            return math.sqrt(2.0 * v * J / math.pi)
        # a·(a/J + cτ) = v, a quadratic in a; the stable root
        b = C15 * tau * J
        return 2.0 * v * J / (b + math.sqrt(b * b + 4.0 * v * J))

    def _t_acc(self, v: float) -> float:
        a = self._peak_acc(v)
        return self._pulse(a)[0] + v / a

    def _plan(self) -> None:
        S, V, A, J, tau = self.S, self.v_max, self.a_max, self.j_max, self.tau
        if S >= V * self._t_acc(V):
            self.case = 4
            v = V
        else:
            a1 = min(4.0 * J * tau / math.pi, A)
            tpA = self._pulse(A)[0]
            if S <= math.pi ** 2 * a1 ** 3 / (2.0 * J * J):
                # half-sine pulses, S = v · 2T_p = π² a³ / (2J²)
                self.case = 1
                a = np.cbrt(2.0 * J * J * S / math.pi ** 2)
                v = math.pi * a * a / (2.0 * J)
            elif S <= 2.0 * A * tpA * tpA:
                self.case = 2
                # a pulse with a plateau, no constant acceleration: S = 2 a T_p², T_p = a/J + cτ.
                # u = T_p solves u³ − cτ u² − S/(2J) = 0; Cardano's one real root, written
                # without cancellation: u = cτ/3 + cbrt(h + k + r) + cbrt(h² / (h + k + r)).
                ct = C15 * tau
                h, k = ct ** 3 / 27.0, S / (4.0 * J)
                r = math.sqrt(k * k + 2.0 * h * k)
                w = h + k + r
                u = ct / 3.0 + np.cbrt(w) + (np.cbrt(h * h / w) if h > 0 else 0.0)
                u -= (u ** 3 - ct * u * u - S / (2.0 * J)) / (3.0 * u * u - 2.0 * ct * u)  # polish
                v = J * (u - ct) * u
            else:
                # a_max reached, no cruise: v² / a_max + T_p v − S = 0
                self.case = 3
                v = 2.0 * S / (tpA + math.sqrt(tpA * tpA + 4.0 * S / A))
        v = float(min(v, V))
        a = float(min(self._peak_acc(v), A))
        tp, m, rise = self._pulse(a)
        self.v_peak, self.a_peak, self.j_peak = v, a, self.j_max
        self.t_pulse, self.hold, self.rise = float(tp), float(max(m, 0.0)), float(rise)
        # exact zeros where a case has no such segment (not round-off slivers of 1e-17 s)
        self.t_const_acc = max(v / a - tp, 0.0) if a == A else 0.0
        self.t_acc = 2.0 * tp + self.t_const_acc
        self.t_cruise = max((S - v * self.t_acc) / v, 0.0) if self.case == 4 else 0.0
        self.duration = 2.0 * self.t_acc + self.t_cruise

    def _build_segments(self) -> None:
        rise, jp, m = self.rise, self.j_peak, self.hold
        pieces = []
        for sign in (1.0, -1.0):
            pieces += [(_RISE, sign * jp, rise), (_CONST, sign * jp, m), (_FALL, sign * jp, rise)]
            if sign > 0:
                pieces.append((_CONST, 0.0, self.t_const_acc))
        pieces.append((_CONST, 0.0, self.t_cruise / 2.0))
        segs = []
        t = s = v = a = 0.0
        for kind, j, d in pieces:
            if d <= 0.0:
                continue
            segs.append((kind, j, t, d, s, v, a))
            s, v, a, _ = _eval(kind, j, d, s, v, a, self.rise)
            t += d
        self._segs = segs
        self._half = self.duration / 2.0
        self.segments = tuple(Segment(("const", "rise", "fall")[k], j, t0, d, s0, v0, a0)
                              for k, j, t0, d, s0, v0, a0 in segs)
        self.segment_count = 2 * len(segs) - (1 if self.t_cruise > 0 else 0)

    # -- evaluation -------------------------------------------------------------------------------
    def sample(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(s, velocity, acceleration, jerk) at the times ``t`` (scalar or array, seconds).

        Before 0 the law rests at s = 0 and after the end at s = S (all derivatives 0); at the
        two ends themselves the jerk is its value inside the move."""
        t = np.asarray(t, dtype=float)
        T, half = self.duration, self._half
        mirror = t > half
        tf = np.clip(np.where(mirror, T - t, t), 0.0, half)
        s = np.zeros_like(tf)
        v = np.zeros_like(tf)
        a = np.zeros_like(tf)
        j = np.zeros_like(tf)
        starts = np.array([seg[2] for seg in self._segs])
        idx = np.clip(np.searchsorted(starts, tf, side="right") - 1, 0, len(self._segs) - 1)
        for i, (kind, jj, t0, _d, s0, v0, a0) in enumerate(self._segs):
            sel = idx == i
            if np.any(sel):
                s[sel], v[sel], a[sel], j[sel] = _eval(kind, jj, tf[sel] - t0, s0, v0, a0, self.rise)
        s = np.where(mirror, self.S - s, s)
        a = np.where(mirror, -a, a)
        outside = (t < 0.0) | (t > T)
        if np.any(outside):
            s = np.where(t > T, self.S, np.where(t < 0.0, 0.0, s))
            v, a, j = (np.where(outside, 0.0, x) for x in (v, a, j))
        return s, v, a, j

    def times(self, dt: float) -> np.ndarray:
        """The sample times 0, dt, 2·dt, ... up to the first one at or after the end."""
        dt = _checked("dt", dt)
        k = math.ceil(self.duration / dt)
        return np.arange(k + 1) * dt

    def describe(self) -> str:
        """One line: the law, its duration and what it reaches."""
        reached = [name for name, ok in (("v_max", self.v_peak >= self.v_max * (1 - 1e-12)),
                                         ("a_max", self.a_peak >= self.a_max * (1 - 1e-12)),
                                         ("j_max", self.j_peak >= self.j_max * (1 - 1e-12))) if ok]
        return (f"{self.kind}: {self.segment_count} segments, T = {self.duration:.6g} s, peak velocity "
                f"{self.v_peak:.6g}, acceleration {self.a_peak:.6g}, jerk {self.j_peak:.6g} "
                f"({'reaches ' + ', '.join(reached) if reached else 'reaches no limit'})")

    def __repr__(self) -> str:
        return f"<SCurve {self.describe()}>"


def _eval(kind, j, t, s0, v0, a0, tau):
    """State after time t (scalar or array) inside one segment that starts at (s0, v0, a0)."""
    if kind == _CONST:
        jerk = j + 0.0 * t
        a = a0 + j * t
        v = v0 + a0 * t + j * t * t / 2.0
        s = s0 + v0 * t + a0 * t * t / 2.0 + j * t ** 3 / 6.0
        return s, v, a, jerk
    w = math.pi / (2.0 * tau)
    wt = w * np.asarray(t, dtype=float)
    base_v = v0 + a0 * t
    base_s = s0 + v0 * t + a0 * t * t / 2.0
    if kind == _RISE:  # jerk j·sin(w t)
        jerk = j * np.sin(wt)
        a = a0 + j * (1.0 - np.cos(wt)) / w
        v = base_v + j * (t / w - np.sin(wt) / w ** 2)
        s = base_s + j * (t * t / (2.0 * w) - (1.0 - np.cos(wt)) / w ** 3)
        return s, v, a, jerk
    # _FALL: jerk j·cos(w t)
    jerk = j * np.cos(wt)
    a = a0 + j * np.sin(wt) / w
    v = base_v + j * (1.0 - np.cos(wt)) / w ** 2
    s = base_s + j * (t / w ** 2 - np.sin(wt) / w ** 3)
    return s, v, a, jerk


def s7(S: float, v_max: float, a_max: float, j_max: float) -> SCurve:
    """The 7-segment S-curve (piecewise-constant jerk)."""
    return SCurve("s7", S, v_max, a_max, j_max)


def s15(S: float, v_max: float, a_max: float, j_max: float, n: float = 1.0) -> SCurve:
    """The 15-segment S-curve (sine jerk rise and fall over 1/n seconds, Equation 47 as corrected)."""
    return SCurve("s15", S, v_max, a_max, j_max, n)


def law(kind: str, S: float, v_max: float, a_max: float, j_max: float, n: float = 1.0) -> SCurve:
    """``s7(...)`` or ``s15(...)`` by name."""
    return SCurve(kind, S, v_max, a_max, j_max, n)
