"""Lowering: turn a Plan into a straight-line program (IR) with the robot's numbers folded in.

Every equation is derived from the forward kinematics of the (reduced) robot with sympy,
never transcribed from the paper: a step's coefficients (the D, L of Equation 14, the A, B, C
of Equation 16) are read off the expanded FK, and the lowering checks that the FK really has
the form the classifier promised (for instance, that the wrist point's component along an
axis does not depend on the later joints). A mismatch is a ``LoweringError``, never wrong code.

Each basic problem's equations are its own ``lower(lw, step)`` (``ikgen.method.problems``);
this module is the driver (``Lowerer.lower``: the wrist point, the target reduced by the solved
leading joints before each type-1 and type-2 step, each step by ``PROBLEMS[step.problem]``,
the final FK check, the ``Program``) and the machinery the problems share: ``assign``,
``unit``, ``solve2``, ``branch``, ``hint``, ``stage_target``, ``chain_point`` and the
sub-chain positions of Equation 33 (``position_in``, ``finish_chain``, ...).

Unknown angles are carried as (cos, sin) pairs, so the program is polynomial arithmetic, a few
square roots, and one atan2 per joint at the very end.

The IR is a flat list of nodes; a ``Branch`` opens a loop over sg = +1, -1 that lasts to the end
of the program, ``Reject`` abandons the current branch (or returns, outside any branch).
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
import sympy as sp

from ..method.classify import Plan
from ..method.problems import PROBLEMS
from ..errors import IkgenError
from . import precision
from .precision import DOUBLE_TOLERANCES, REALS, Real
from .ir import Assign, Branch, Comment, EndGuard, Guard, Program, Reject, Select, Store, Update, Wrap
from ..robot.model import Robot
from ..robot.symbolic import dh as _dh, dh_inv as _dh_inv, exact_matrix, exact_trig as _exact_trig, num as _num
from ..robot.symbolic import rigid_inverse, rotx as _rotx_exact, rotz as _rotz
from ..method.structure import ANTIPARALLEL, shapes, snapped_rows

# An equation A cos + B sin = C is out of reach when |C| exceeds sqrt(A²+B²) by more than
# REACH_EPS times the robot's size: round-off at the workspace boundary is clamped, a pose a
# hair further out gives no solution on that branch.
REACH_EPS = DOUBLE_TOLERANCES.reach
# (cos, sin) pairs are normalised from vectors; a vector shorter than this (relative) has no
# direction, and the angle is taken as 0 (a singular configuration).
UNIT_EPS = DOUBLE_TOLERANCES.unit
# A wrist (3.3.1) whose middle angle has |sin| below this is singular: the first sub-chain sum keeps
# its hint value and the last takes the rest, so a path through the singularity stays continuous.
# The rotation is then off by up to about 2·|sin Φ2|: this must stay well below the 1e-9 rad a
# solution is allowed (Φ1 from a vector this short is still good to ~1e-6 rad, which costs nothing).
SING_EPS = DOUBLE_TOLERANCES.sing
# The two roots of Equation 16 closer than about 2·DUP_EPS rad are one (a double root). Round-off
# alone puts √(ρ²−C²) at about √ε·ρ ≈ 1.5e-8·ρ (up to several times that) at a workspace edge,
# so the threshold must sit above it.
DUP_EPS = DOUBLE_TOLERANCES.dup
# Two configurations are one when every joint agrees within DUP_SAME rad. A step that knows how
# far its roots θ0 ± β move the other joints (``solve2``'s spread s: the largest joint distance
# from the configuration at θ0 to either root's, per radian of β) merges them by that: merged,
# the one configuration is within DUP_SAME of both; kept, the two differ by more than DUP_SAME.
DUP_SAME = DOUBLE_TOLERANCES.dup_same
# Round-off in ρ² − C² where the root is exactly double, relative to the robot's size times ρ.
# q (and with it ρ = |q| and C) is computed from the pose through the whole chain, so its error is
# absolute: up to about K·ε·size, K counting the roundings of the FK that made the pose and of the
# reduction to q (a few in each of the dof transforms' products, each way: K = 256, about four
# times the worst measured, 65 on the UR10). ρ − C is then off by up to K·ε·size whatever ρ is, and
# ρ² − C² = (ρ − C)(ρ + C) by 2ρ·K·ε·size: roots below that are one. Merged, the one root is the
# exact double root of a pose within K·ε·size of the given one.
DUP_NOISE = DOUBLE_TOLERANCES.dup_noise
# Residuals allowed by the final FK check (position relative to robot size, rotation entries).
VERIFY_EPS = DOUBLE_TOLERANCES.verify


class LoweringError(IkgenError):
    """The forward kinematics does not have the form the plan's step relies on."""


def lin_cs(expr, c, s, what: str):
    """Split expr = A c + B s + K (checking it has that form) and return (A, B, K)."""
    e = sp.expand(expr)
    # coeff, not Poly: Poly would turn every coefficient into a float once one number is
    A, B = e.coeff(c, 1), e.coeff(s, 1)
    K = e.subs({c: 0, s: 0})
    if (A.free_symbols | B.free_symbols) & {c, s} or sp.expand(e - A * c - B * s - K) != 0:
        raise LoweringError(f"{what}: expected an equation linear in cos and sin, got {e}")
    return A, B, K


NUDGE_MAX = DOUBLE_TOLERANCES.nudge_max  # radians: the largest turn ``Lowerer.nudge_into`` takes
# A loosely fixed angle is turned into a later step's reach (``into_band``, ``nudge_into``) only where
# what fixes it is weaker than this (sin Φ2, or the slope of an equation, over the robot's size):
# elsewhere round-off moves the angle by at most about 1e-15 / LOOSE = 1e-11 rad, which the later
# step's own slack (1e-10 × the robot's size) absorbs.
LOOSE = DOUBLE_TOLERANCES.loose
# ``turn_earlier_into`` turns an earlier angle only as far as moves no angle solved since, nor the
# later step's target (over the robot's size), by more than this: the turn is applied to first
# order, and what it leaves out, of the order of this squared, stays far below round-off's reach.
TURN_MAX = DOUBLE_TOLERANCES.turn_max
# A band edge beyond the circle of an angle by less than this (relative to R²) is taken as on it.
BAND_ROUNDOFF = DOUBLE_TOLERANCES.band_roundoff
_SOLUTIONS = sp.Symbol("n")  # the generated code's count of solutions stored so far


def reduce_trig(expr, pairs=(), signs=()):
    """``expr`` expanded with c² + s² = 1 for each (c, s) in ``pairs`` (s² turned into 1 − c²) and
    x² = 1 for each x in ``signs`` (a cosine known to be ±1)."""
    e = sp.expand(expr)
    for c, s in pairs:
        e = sp.expand(e.replace(lambda x, s=s: x.is_Pow and x.base == s and x.exp.is_Integer and x.exp > 1,
                                lambda x, c=c, s=s: s ** (x.exp % 2) * (1 - c**2) ** (x.exp // 2)))
    for x in signs:
        e = sp.expand(e.replace(lambda y, x=x: y.is_Pow and y.base == x and y.exp.is_Integer and y.exp > 1,
                                lambda y, x=x: x ** (y.exp % 2)))
    return e


def circle_form(qx, qy, c, s, what: str, pairs=(), signs=()):
    """q = K + c U + s W with W = U turned by 90° (after ``reduce_trig``), so that
    |q|² = |K|² + |U|² + 2 c K·U + 2 s K·W: (K, U, W) as pairs, or None if q has another form."""
    try:
        (ux, wx, kx), (uy, wy, ky) = lin_cs(qx, c, s, what), lin_cs(qy, c, s, what)
    except LoweringError:
        return None
    red = lambda e: reduce_trig(e, pairs, signs)  # noqa: E731
    if red(ux * ux + uy * uy - wx * wx - wy * wy) != 0 or red(ux * wx + uy * wy) != 0:
        return None
    return (kx, ky), (ux, uy), (wx, wy)


@dataclass
class Roots:
    """What ``solve2`` worked out for one equation, for the steps that build on its roots: the
    clamped C (``cc``), the discriminant √(ρ² − cc²) (``d``), ρ, the free-angle and double-root
    flags (1.0 or 0.0 at run time), the loop's sign (``sg``: 0 for θ0, ±1 for θ0 ± β) and what
    the caller's ``before_loop`` returned."""

    cc: sp.Symbol
    d: sp.Symbol
    rho: sp.Symbol
    deg: sp.Symbol
    one: sp.Symbol
    sg: sp.Symbol | None = None
    before: object = None
    cs: tuple | None = None  # the root's (cos, sin)
    ab: tuple | None = None  # the equation's A and B as solved (after ``outside`` turned them)
    turned: bool = False  # a later step's reach already turns it (``nudge_into``)

    @property
    def odd(self) -> sp.Basic:
        """Where the angle is free or the root double: no exact root of two, no formula of one."""
        return sp.Or(sp.Eq(self.deg, 1), sp.Eq(self.one, 1))


class Lowerer:
    """The lowering's state and its shared machinery; each step's equations are its problem's
    ``lower(lw, step)`` (``ikgen.method.problems``)."""

    def __init__(self, robot: Robot, plan: Plan, verify: bool | None, real: Real = REALS["double"]) -> None:
        self.robot = robot
        self.real = real  # the floating-point type computed in (ikgen.codegen.precision)
        self.tol = real.tol
        self.plan = plan
        self.sh = shapes(robot, plan.tolerance)
        self.n = robot.dof
        self.nodes: list = []
        self._guarded: list[bool] = []  # the blocks open (``block``): a guard or none
        self.roots: dict[str, Roots] = {}  # solve2's equations, by name
        self.scale = robot.scale
        self.nbranch = 0
        # how far past |C| = ρ an equation is still taken as at the edge of its reach: round-off;
        # for a solver refined on the exact kinematics, also twice their deviation from the
        # nominal structure, whose reach they may exceed by that much (the edge's root is then
        # the refinement's start)
        dev = plan.deviation
        self.reach_slack = self.tol.reach * self.scale + (2.0 * dev.position if plan.refined else 0.0)
        self.cs: dict[int, tuple[sp.Expr, sp.Expr]] = {}  # 0-based joint -> (cos, sin) of theta
        # the robot's rows as the classifier reads them: alpha snapped, a, d within the length
        # tolerance of 0 set to 0
        self.rows = snapped_rows(robot, plan.tolerance, self.sh)
        # a prismatic joint's theta is fixed: its (cos, sin) are known from the start; its
        # length d + q is known once q (in self.qv) is
        self.qv: dict[int, sp.Expr] = {}
        for k, j in enumerate(robot.joints):
            if j.prismatic:
                self.cs[k] = _exact_trig(j.offset)
        # a solver refined on the exact kinematics checks its answers on them, after refining:
        # the nominal structure's check would refuse the exact model's poses. In single precision
        # every solver checks: a step that loses digits near a singular configuration (a short
        # link's direction, a clamp at the reach) costs there 1e-3 of the size, not 1e-12
        self.verify = False if plan.refined else (
            verify if verify is not None else (real.name != "double" or self._needs_verify()))
        # cos and sin of the hint configuration's theta_k (the caller's current configuration)
        self.hints = [(sp.Symbol(f"hc{k + 1}"), sp.Symbol(f"hs{k + 1}")) for k in range(self.n)]
        self.angle: dict[sp.Symbol, sp.Symbol] = {}  # cos symbol of a solved pair -> its atan2 angle
        self.theta: dict[int, sp.Expr] = {}  # 0-based joint -> theta as a sum of solved angles
        # the rotation step's sub-chains (0-based joints), and their partial sums solved so far:
        # (chain, t) -> (cos, sin) of σ_0 θ_0 + ... + σ_t θ_t
        self.chains: list[list[int]] = []
        self.phi: dict[tuple[int, int], tuple[sp.Expr, sp.Expr]] = {}
        self.wrist = None  # a singular wrist whose Φ1 a later step may choose (rotation.SingularWrist)
        # earlier angles turned by a later step (``turn_earlier_into``): (moved, turn, joint ->
        # its derivative), applied to the joints solved before it at the end
        self.turns: list[tuple[sp.Symbol, sp.Symbol, dict[int, sp.Symbol]]] = []
        # flags (1 or 0) a problem sets where its angles lose digits (``Problem.checks_where_flagged``):
        # where every reason for the FK check is such a problem's, the check runs only where a flag is
        # 1, and the usual pose's program, whose flags are 0, has none
        self.check_where: list[sp.Symbol] = []

    def _needs_verify(self) -> bool:
        # With fewer than six joints the pose over-determines the angles: only poses on the
        # reachable set have solutions, which the last check decides. Some problems (3.4.5,
        # 3.4.6) have a coefficient that vanishes at run time in singular poses, where the angle
        # is a guess: their ``needs_verify``.
        return self.n < 6 or bool(self._verifying_problems())

    def _verifying_problems(self) -> list:
        """The plan's problems that need the FK check (``Problem.needs_verify``)."""
        return [p for p in (PROBLEMS.get(st.problem) for st in self.plan.steps) if getattr(p, "needs_verify", False)]

    def _check_only_where_flagged(self) -> bool:
        """Whether the FK check is needed only where ``check_where`` flags a place: every reason for
        it is a problem that flags where it loses digits (not fewer than six joints, not single
        precision, which check everywhere)."""
        return (bool(self.check_where) and self.n >= 6 and self.real.name == "double"
                and all(getattr(p, "checks_where_flagged", False) for p in self._verifying_problems()))

    # -- emission helpers --------------------------------------------------------------------
    def assign(self, name: str, expr, comment: str = "") -> sp.Symbol:
        sym = sp.Symbol(name)
        self.nodes.append(Assign(sym, expr, comment))
        return sym

    @contextmanager
    def block(self, when, outputs: dict, comment: str = ""):
        """Nodes emitted inside run only where ``when`` holds (a ``Guard``; always if ``when`` is
        None); ``outputs`` maps what they may set (``set_output``) to its value elsewhere."""
        self._guarded.append(when is not None)
        if when is not None:
            self.nodes.append(Guard(when, list(outputs), list(outputs.values()), comment))
        try:
            yield
        finally:
            self._guarded.pop()
            if when is not None:
                self.nodes.append(EndGuard())

    def set_output(self, var: sp.Symbol, expr, cond=None, other=None) -> None:
        """Give one of the open ``block``'s outputs its value (``expr``, or with ``cond``, ``expr``
        where it holds and ``other`` elsewhere)."""
        if cond is not None:
            tmp = sp.Symbol(f"{var}v")
            self.nodes.append(Select(tmp, cond, expr, other))
            expr = tmp
        self.nodes.append(Update(var, expr) if self._guarded and self._guarded[-1] else Assign(var, expr))

    def hint(self, terms: list[tuple[int, int]]) -> tuple[sp.Expr, sp.Expr]:
        """(cos, sin) of Σ σ θ_k over the hint configuration (the caller's current one): the
        value an undetermined angle keeps in a singular configuration."""
        c, s = sp.Integer(1), sp.Integer(0)
        for k, sg in terms:
            hc, hs = self.cs[k] if self.prism(k) else self.hints[k]  # a slide's theta is fixed
            c, s = c * hc - s * sg * hs, s * hc + c * sg * hs
        return sp.expand(c), sp.expand(s)

    def unit(self, name: str, x, y, on_zero, comment: str = "", scale: float = 1.0, eps: float | None = None,
             norm=None) -> tuple[sp.Symbol, sp.Symbol]:
        """(cos, sin) of the direction of (x, y); a vector shorter than eps·scale has none:
        on_zero = 'reject' abandons the branch; a (cos, sin) pair (from ``hint``) is the value
        the angle keeps (a singular configuration). The angle itself is atan2 of the raw vector
        (no normalisation needed); the normalised pair is computed only where something uses it.
        ``norm``: the vector's length where the caller has it already (a pair, not a reject)."""
        eps = self.tol.unit if eps is None else eps
        x = self.assign(f"u{name}x", x, comment)
        y = self.assign(f"u{name}y", y)
        if norm is not None:
            xs, ys, nn = sp.Symbol(f"u{name}xs"), sp.Symbol(f"u{name}ys"), sp.Symbol(f"u{name}n")
            has = norm > sp.Float(eps * scale)
            self.nodes.append(Select(xs, has, x, on_zero[0], "singular: the angle keeps its hint value", usual=True))
            self.nodes.append(Select(ys, has, y, on_zero[1], usual=True))
            self.nodes.append(Select(nn, has, norm, sp.sqrt(xs**2 + ys**2), usual=True))
            return self._pair(name, xs, ys, 1 / nn)
        n2 = self.assign(f"u{name}n2", x**2 + y**2)
        tiny2 = sp.Float((eps * scale) ** 2)
        if on_zero == "reject":
            self.nodes.append(Reject(n2 <= tiny2, "no direction"))
            xs, ys = x, y
            nn = self.assign(f"u{name}n", sp.sqrt(n2))
        else:
            xs, ys = sp.Symbol(f"u{name}xs"), sp.Symbol(f"u{name}ys")
            self.nodes.append(Select(xs, n2 > tiny2, x, on_zero[0], "singular: the angle keeps its hint value",
                                     usual=True))
            self.nodes.append(Select(ys, n2 > tiny2, y, on_zero[1], usual=True))
            nn = self.assign(f"u{name}n", sp.sqrt(xs**2 + ys**2))
        return self._pair(name, xs, ys, 1 / nn)

    def _pair(self, name: str, xs, ys, inv) -> tuple[sp.Symbol, sp.Symbol]:
        """(cos, sin) = (xs, ys)·inv, with the angle atan2(ys, xs) registered for the output."""
        a = self.assign(f"a{name}", sp.atan2(ys, xs))
        c = self.assign(f"c{name}", xs * inv)
        s = self.assign(f"s{name}", ys * inv)
        self.angle[c] = a
        return c, s

    def comment(self, text: str) -> None:
        self.nodes.append(Comment(text))

    def branch(self, comment: str, count: bool = False, trips=None, sign_of=None
               ) -> sp.Symbol | tuple[sp.Symbol, sp.Symbol]:
        """Open a loop over sg = +1, -1, or with ``trips`` (an expression) a loop of that many turns
        whose sign is ``sign_of(index)``; with ``count``, also (sg, the solution count before it)."""
        self.nbranch += 1
        sg = sp.Symbol(f"sg{self.nbranch}")
        nb = f"nb{self.nbranch}" if count else ""
        index = sp.Symbol(f"k{self.nbranch}")
        self.nodes.append(Branch(sg, comment, nb, trips, str(index) if trips is not None else "",
                                 sign_of(index) if trips is not None else None))
        return (sg, sp.Symbol(nb)) if count else sg

    def solve2(self, name: str, A, B, C, comment: str, hint, spread: float | None = None, before_loop=None,
               outside=None) -> tuple[sp.Symbol, sp.Symbol]:
        """Equation 16, A cos θ + B sin θ = C, two branches; returns (cos θ, sin θ).

        Its parts are kept in ``roots[name]`` (``Roots``); ``before_loop(roots)``, if given, emits
        what the caller needs once for both roots, before their loop. ``outside(cond, (A, B, C, ρ²,
        ρ))``, if given, may emit a block for where the equation is out of reach (cond) that brings
        it in: it returns their new values (the block's outputs), or None.
        Solved without atan2: (cos, sin) = (A·C ∓ B·√(ρ²−C²), B·C ± A·√(ρ²−C²)) / ρ² with
        ρ² = A² + B², C clamped to [−ρ, ρ] so round-off at the workspace edge is not lost.
        Where ρ = 0 the angle is undetermined (a singular configuration): it keeps its hint value.
        A double root (√(ρ²−C²) below DUP_EPS·ρ) opens one branch, not two equal ones. The roots
        are θ0 ± β with sin β = √(ρ²−C²)/ρ; when the caller knows the spread s (the merged
        configuration, at θ0, is up to s·β from either root's in its largest joint, and the two
        roots' differ by at least s·β), they are one below sin β = DUP_SAME/s (never below
        DUP_EPS): a merged configuration is then within DUP_SAME of both, two kept ones differ by
        more. They are one too while ρ² − C² is within round-off, DUP_NOISE·size·ρ.
        """
        self.nodes.append(Comment(comment))
        A = self.assign(f"A{name}", A)
        B = self.assign(f"B{name}", B)
        C = self.assign(f"C{name}", C)
        rho2 = self.assign(f"rr{name}", A**2 + B**2)
        rho = self.assign(f"rho{name}", sp.sqrt(rho2))
        eps = sp.Float(self.reach_slack)
        if outside is not None:
            turned = outside(sp.Abs(C) > rho + eps, (A, B, C, rho2, rho))
            if turned is not None:
                A, B, C, rho2, rho = turned
        self.nodes.append(Reject(sp.Abs(C) > rho + eps, "out of reach"))
        deg = sp.Symbol(f"deg{name}")
        self.nodes.append(Select(deg, rho > eps, sp.Integer(0), sp.Integer(1), "a free angle where ρ = 0", usual=True))
        cc = self.assign(f"Cc{name}", sp.Min(sp.Max(C, -rho, evaluate=False), rho, evaluate=False))
        disc = self.assign(f"sq{name}", sp.sqrt(sp.Max(rho2 - cc**2, 0, evaluate=False)))
        # a double root: round-off of order √ε·ρ in the discriminant would split it in two
        one = sp.Symbol(f"one{name}")
        dup = self.tol.dup if spread is None else max(self.tol.dup, self.tol.dup_same / spread)
        double = disc <= sp.Float(dup) * rho
        if spread is not None:
            # and within round-off: A, B, C carry errors of order ε times the robot's size (not
            # ρ), which put ρ² − C² at up to DUP_NOISE·size·ρ where the root is exactly double
            double = sp.Or(double, rho2 - cc**2 <= sp.Float(self.tol.dup_noise * self.scale) * rho)
        self.nodes.append(Select(one, double, sp.Integer(1), sp.Integer(0), "a double root", usual=False))
        # sg = 0 is the root θ0 where the two meet, sg = ±1 the roots θ0 ± β. The loop turns once
        # for a free angle (sg = 0, its hint), twice for two roots (sg = +1, -1), three times for a
        # double one (sg = 0, +1, -1): that is one configuration, θ0, and θ0 ± β only if θ0 gave no
        # solution (a root merged by round-off can be off the pose's own by up to β, which puts a
        # later step at the edge of its reach, an elbow stretched, just outside it on one side)
        roots = self.roots[name] = Roots(cc, disc, rho, deg, one, ab=(A, B))
        if before_loop is not None:  # what the caller works out once for both roots
            roots.before = before_loop(roots)
        inv = sp.Symbol(f"i{name}")  # (the same for every root: once, before their loop)
        self.nodes.append(Select(inv, sp.Eq(deg, 0), 1 / rho2, sp.Integer(1)))
        side = self.tol.dup_noise * self.scale
        if self.plan.refined:
            # A refined solver's double root is where the nominal structure's two roots meet; the
            # exact kinematics' two may lie on either side of it, up to about √(slack/ρ) rad away
            # (the reach the deviation adds): both sides are starting points, θ0 none, so that
            # Newton's method meets each exact root from its own side.
            trips = self.assign(f"nt{name}", 1 + (1 - deg))
            sg = self.branch(f"the roots of {name}", trips=trips,
                             sign_of=lambda k: sp.Piecewise((1 - 2 * k, sp.Eq(trips, 2)), (0, True)))
            side = self.reach_slack
        else:
            trips = self.assign(f"nt{name}", 1 + (1 - deg) * (1 + one))
            sg, before = self.branch(f"the roots of {name}", count=True, trips=trips,
                                     sign_of=lambda k: sp.Piecewise((1 - 2 * k, sp.Eq(trips, 2)), (0, sp.Eq(k, 0)),
                                                                    (1, sp.Eq(k, 1)), (-1, True)))
            self.nodes.append(Reject(sp.And(sp.Eq(one, 1), sp.Ne(sg, 0), _SOLUTIONS > before),
                                     "θ0 gave a solution"))
        roots.sg = sg
        # the sides of a merged root are θ0 ± β with sin β at least what round-off alone could hide,
        # √(DUP_NOISE·size·ρ)/ρ: any angle that close to θ0 solves the equation to DUP_NOISE·size/2,
        # and where θ0 leaves a later step just out of its reach one side brings it in
        cw, dw = sp.Symbol(f"cw{name}"), sp.Symbol(f"dw{name}")
        with self.block(sp.And(sp.Eq(one, 1), sp.Ne(sg, 0)), {cw: cc, dw: disc}):
            d = self.assign(f"dwm{name}", sp.Max(disc, sp.sqrt(sp.Float(side) * rho), evaluate=False))
            rw = self.assign(f"rw{name}", sp.sqrt(sp.Max(rho2 - d**2, 0, evaluate=False)))
            self.set_output(dw, d)
            self.set_output(cw, rw, cc >= 0, -rw)
        xs, ys = sp.Symbol(f"x{name}"), sp.Symbol(f"y{name}")
        self.nodes.append(Select(xs, sp.Eq(deg, 0), A * cw - sg * B * dw, hint[0]))
        self.nodes.append(Select(ys, sp.Eq(deg, 0), B * cw + sg * A * dw, hint[1]))
        roots.cs = self._pair(name, xs, ys, inv)
        return roots.cs

    def nearest_in_band(self, name: str, A, B, C, lo: float, hi: float, hint, comment: str = "", when=None
                        ) -> tuple[sp.Expr, sp.Expr]:
        """The angle φ nearest the hint with lo ≤ A + B cos φ + C sin φ ≤ hi, as (cos φ, sin φ).

        With B cos φ + C sin φ = R cos(φ − φ0), R = √(B² + C²), the band is an interval of
        cos(φ − φ0): the hint's R cos(φh − φ0) = B hc + C hs is clamped into [lo − A, hi − A],
        R sin(φ − φ0) keeps the sign of the hint's (B hs − C hc) and the magnitude that makes the
        pair length R, and the pair turned back by φ0 is R² (cos φ, sin φ). No atan2, one square
        root. The hint itself comes back, exactly, when it is inside the band (or when R = 0: then
        φ moves nothing and no choice is better). With ``when``, worked out only where it holds
        (a ``Guard``; the hint elsewhere)."""
        hc, hs = self.assign(f"bhc{name}", hint[0]), self.assign(f"bhs{name}", hint[1])
        x, y = sp.Symbol(f"bx{name}"), sp.Symbol(f"by{name}")
        with self.block(when, {x: hc, y: hs}, comment if when is not None else ""):
            B, C, u, v, uc, rr, ws = self._band_point("b", name, (hc, hs), A, B, C, lo, hi,
                                                      comment if when is None else "", lazy=False)
            keep = sp.Or(sp.Eq(uc, u), rr <= sp.Float((self.tol.unit * self.scale**2) ** 2))
            self.nodes.append(Comment("the hint when it is in the band"))
            self.set_output(x, hc, keep, (B * uc - C * ws) / rr)
            self.set_output(y, hs, keep, (C * uc + B * ws) / rr)
        return x, y

    def into_band(self, name: str, cs, A, B, C, lo: float, hi: float, weight, limit: float, comment: str = "",
                  curvature=0, when=None):
        """An angle φ = cs moved to the nearest value with lo ≤ A + B cos φ + C sin φ ≤ hi when it is
        outside by a turn δ with |sin δ|·weight + sin²δ·curvature/2 ≤ limit (how far the turn moves
        what fixed φ: where the pose fixes φ only that well); returns (moved, (cos, sin)), moved =
        1 where φ turned, the angle registered for the output.

        With (u, v) = R (cos, sin) of φ less the band's centre (``nearest_in_band``), the nearest
        value is (uc, ±w) and sin δ = (w u − uc v) / R². With ``when``, all of it is worked out only
        where that holds (a ``Guard``: a pose elsewhere pays one test)."""
        c, s = cs
        c1, s1, moved = (sp.Symbol(f"{v}{name}n") for v in ("c", "s", "m"))
        with self.block(when, {c1: c, s1: s, moved: sp.Integer(0)}, comment):
            B, C, u, v, uc, rr, ws = self._band_point("n", name, (c, s), A, B, C, lo, hi,
                                                      comment if when is None else "", lazy=True)
            keep = sp.Symbol(f"nk{name}")
            x = ws * u - uc * v  # R² sin δ
            turn = sp.Abs(x) * weight + (curvature * x**2 / (2 * rr) if curvature else 0)
            # (a turn of more than 90° is never a small one, whatever its sine)
            self.nodes.append(Select(keep, sp.Or(sp.Eq(uc, u), u * uc + v * ws <= 0, turn >= sp.Float(limit) * rr),
                                     sp.Integer(1), sp.Integer(0), "it stays unless the pose lets it into the band"))
            self._turned(name, cs, keep, ((B * uc - C * ws) / rr, (C * uc + B * ws) / rr), (c1, s1, moved))
        return moved, self._turned_angle(name, cs, (c1, s1), moved)

    def nudge_into(self, name: str, cs, f, df, lo: float, hi: float, weight, curvature, limit: float,
                   comment: str = "", when=None):
        """An angle φ = cs turned by one Newton step δ = (clamp(f) − f) / f′ when f(φ) (its value and
        derivative ``f``, ``df``, expressions in cs) is outside [lo, hi] and the turn moves what
        fixed φ by |δ|·weight + δ²·curvature/2 ≤ limit (where the pose fixes φ only that well), and
        by at most NUDGE_MAX: returns (moved, (cos, sin)), the angle registered for the output.
        With ``when``, all of it is worked out only where that holds (a ``Guard``)."""
        c, s = cs
        c1, s1, moved = (sp.Symbol(f"{v}{name}n") for v in ("c", "s", "m"))
        with self.block(when, {c1: c, s1: s, moved: sp.Integer(0)}, comment):
            fv = self.assign(f"nf{name}", f, comment if when is None else "")
            fc = self.assign(f"nfc{name}", sp.Min(sp.Max(fv, sp.Float(lo), evaluate=False), sp.Float(hi),
                                                  evaluate=False))
            dfv = sp.Symbol(f"ndf{name}")
            self.nodes.append(Select(dfv, sp.Eq(fc, fv), sp.Integer(0), df))
            d = sp.Symbol(f"nd{name}")
            self.nodes.append(Select(d, sp.Eq(dfv, 0), sp.Integer(0), (fc - fv) / dfv, "the turn that brings it inside"))
            keep = sp.Symbol(f"nk{name}")
            # (one Newton step is only good for a small turn: a larger one, where f′ is nearly 0, is not taken)
            self.nodes.append(Select(keep, sp.Or(sp.Eq(d, 0), sp.Abs(d) > sp.Float(self.tol.nudge_max),
                                                 sp.Abs(d) * weight + curvature * d**2 / 2 > sp.Float(limit)),
                                     sp.Integer(1), sp.Integer(0), "it stays unless the pose lets it in"))
            self._turned(name, cs, keep, (c * sp.cos(d) - s * sp.sin(d), s * sp.cos(d) + c * sp.sin(d)),
                         (c1, s1, moved))
        return moved, self._turned_angle(name, cs, (c1, s1), moved)

    def turn_earlier_into(self, name: str, q, lo: float, hi: float, comment: str, outside, equation, c_of):
        """Where a later two-link step's equation (``solve2``'s ``equation`` = (A, B, C, ρ², ρ), its
        target q = (qx, qy) = (A, B), lo ≤ |q|² ≤ hi its reach, C = ``c_of(qx, qy)``) is out of reach
        (``outside``): q brought in by turning the angle of an earlier ``solve2`` equation where
        that equation fixes it only loosely (near a double root: its slope d = √(ρ₀² − C₀²) below
        LOOSE × the robot's size), when the pose lets it. One Newton step δ on |q|², taken only if
        it moves the earlier equation by |δ|·d + δ²·ρ₀/2 ≤ ``tol.near_singular`` × the size, the
        angle by at most half the way to its other root (|δ| ≤ β/2, sin β = d/ρ₀: a root outside
        the reach is never moved onto the one inside it) and no angle solved since, nor q, by more
        than TURN_MAX (over the size). The angles solved in between follow to first order
        (``tangent.Tangent``): the sums not yet split into joints at once, the joints already
        solved once the step is in reach (``finish_turns``). Returns the equation's new parts (the
        block's outputs), or None where no earlier angle moves q."""
        from .tangent import NotSmooth, Tangent

        qx, qy = q
        for rname, r in reversed(list(self.roots.items())):
            if r.cs is None or r.turned or r.sg is None:
                continue
            c, s = r.cs
            tg = Tangent(self.nodes, {c: -s, s: c, self.angle[c]: sp.Integer(1)}, rname)
            if not (tg.depends(qx) or tg.depends(qy)):
                continue
            joints = [j for j, th in sorted(self.theta.items()) if tg.depends(th)]
            # the sums of chains not split into joints yet, which the later steps read
            done = {k for k, ch in enumerate(self.chains) if all(j in self.theta for j in ch)}
            sums = [(key, cs) for key, cs in self.phi.items()
                    if key[0] not in done and cs[0] in self.angle and tg.depends(cs[0])]
            for _, cs in sums:
                tg.depends(cs[1]), tg.depends(self.angle[cs[0]])
            break
        else:
            return None
        # (where a guarded block on the way ran, its outputs do not follow their defaults)
        when = sp.And(outside, sp.Eq(r.deg, 0), r.d <= sp.Float(self.tol.loose * self.scale), *[sp.Not(g) for g in tg.guards])
        parts = tuple(sp.Symbol(f"t{v}{name}") for v in ("A", "B", "C", "rr", "rho"))
        moved, turn = sp.Symbol(f"tm{name}"), sp.Symbol(f"td{name}")
        dj = {j: sp.Symbol(f"tdq{j + 1}_{name}") for j in joints}
        new = {key: tuple(sp.Symbol(f"{v}{name}_{key[0]}{key[1]}") for v in ("tc", "ts", "ta")) for key, _ in sums}
        outputs = {**dict(zip(parts, equation)), moved: sp.Integer(0), turn: sp.Integer(0),
                   **dict.fromkeys(dj.values(), sp.Integer(0))}
        for key, cs in sums:
            outputs.update(zip(new[key], (cs[0], cs[1], self.angle[cs[0]])))
        nodes = len(self.nodes)
        try:
            with self.block(when, outputs, comment):
                f = equation[3]  # |q|² = A² + B²
                dqx, dqy = tg.of(self, qx), tg.of(self, qy)
                df = self.assign(f"tdf{name}", 2 * (qx * dqx + qy * dqy))
                fc = self.assign(f"tfc{name}", sp.Min(sp.Max(f, sp.Float(lo), evaluate=False), sp.Float(hi),
                                                      evaluate=False))
                d = sp.Symbol(f"tn{name}")
                self.nodes.append(Select(d, sp.Eq(df, 0), sp.Integer(0), (fc - f) / df,
                                         "the turn that brings it inside"))
                dth = {j: tg.of(self, self.theta[j]) for j in joints}
                dsum = {key: tg.of(self, self.angle[cs[0]]) for key, cs in sums}
                moves = [sp.Abs(e) for e in (*dth.values(), *dsum.values())]
                moves.append(sp.sqrt(dqx**2 + dqy**2) / sp.Float(self.scale))
                take = sp.Symbol(f"tk{name}")
                # (written so that a NaN turn is not taken)
                self.nodes.append(Select(take, sp.And(
                    sp.Ne(d, 0), sp.Abs(d) * r.rho <= r.d / 2,
                    sp.Abs(d) * r.d + r.rho * d**2 / 2 <= sp.Float(self.tol.near_singular * self.scale),
                    sp.Abs(d) * sp.Max(*moves, evaluate=False) <= sp.Float(self.tol.turn_max)),
                    sp.Integer(1), sp.Integer(0), "it stays unless the pose lets it in"))
                dt = self.assign(f"tt{name}", take * d)
                self.set_output(moved, take)
                self.set_output(turn, dt)
                qx1 = self.assign(f"tqx{name}", qx + dqx * dt)
                qy1 = self.assign(f"tqy{name}", qy + dqy * dt)
                rr1 = self.assign(f"tqq{name}", qx1**2 + qy1**2)
                for v, e in zip(parts, (qx1, qy1, c_of(qx1, qy1), rr1, sp.sqrt(rr1))):
                    self.set_output(v, e)
                for j in joints:
                    self.set_output(dj[j], dth[j])
                for key, cs in sums:
                    c1, s1, a1 = new[key]
                    da = dsum[key] * dt
                    self.set_output(c1, cs[0] - cs[1] * da)
                    self.set_output(s1, cs[1] + cs[0] * da)
                    self.set_output(a1, Wrap(self.angle[cs[0]] + da))
        except NotSmooth:
            del self.nodes[nodes:]
            return None
        for key, _ in sums:
            c1, s1, a1 = new[key]
            self.phi[key] = (c1, s1)
            self.angle[c1] = a1
        self.turns.append((moved, turn, dj))
        return parts

    def finish_turns(self) -> None:
        """The joints solved before a ``turn_earlier_into`` turned, to first order (the step that
        turned calls it once its target is known to be in reach)."""
        turns, self.turns = self.turns, []
        for moved, turn, dj in turns:
            out = {}
            for j, d in dj.items():
                out[j] = (sp.Symbol(f"{d}_q"), sp.Symbol(f"{d}_c"), sp.Symbol(f"{d}_s"))
            defaults = {}
            for j, (th, c, s) in out.items():
                defaults.update({th: self.theta[j], c: self.cs[j][0], s: self.cs[j][1]})
            with self.block(sp.Eq(moved, 1), defaults, "the joints solved before the turn, turned with it"):
                for j, (th, c, s) in out.items():
                    dq = dj[j] * turn
                    self.set_output(th, Wrap(self.theta[j] + dq))
                    self.set_output(c, self.cs[j][0] - self.cs[j][1] * dq)
                    self.set_output(s, self.cs[j][1] + self.cs[j][0] * dq)
            for j, (th, c, s) in out.items():
                self.theta[j] = th
                self.cs[j] = (c, s)

    def _band_point(self, p: str, name: str, cs, A, B, C, lo: float, hi: float, comment: str, lazy: bool):
        """The band lo ≤ A + B cos φ + C sin φ ≤ hi seen from φ = cs (``nearest_in_band``): returns
        (B, C, u, v, uc, R², ±w), with (u, v) = R (cos, sin) of φ less the band's centre, uc the
        clamped u (into the band, and into [−R, R] where the band lies beyond: then the value
        nearest it) and (uc, ±w) the band's nearest value (w of the sign of v). With ``lazy``, w
        is worked out only where u is outside the band (0 inside)."""
        c, s = cs
        A = self.assign(f"{p}A{name}", A, comment)
        B = self.assign(f"{p}B{name}", B)
        C = self.assign(f"{p}C{name}", C)
        u = self.assign(f"{p}u{name}", B * c + C * s)
        v = self.assign(f"{p}v{name}", B * s - C * c)
        ub = self.assign(f"{p}ub{name}", sp.Min(sp.Max(u, sp.Float(lo) - A, evaluate=False), sp.Float(hi) - A,
                                                evaluate=False))
        rr = self.assign(f"{p}rr{name}", B**2 + C**2)
        # where the band lies beyond the circle (no φ reaches it), its nearest point on the circle;
        # a band that touches the circle within round-off keeps its edge (the pair is then longer
        # than 1 by that round-off, and the later step reaches where the pose is at its edge)
        uc = sp.Symbol(f"{p}uc{name}")
        self.nodes.append(Select(uc, ub**2 > rr * sp.Float(1 + self.tol.band_roundoff),
                                 sp.Piecewise((sp.sqrt(rr), ub > 0), (-sp.sqrt(rr), True)), ub))
        root = sp.sqrt(sp.Max(rr - uc**2, 0, evaluate=False))
        if lazy:
            w = sp.Symbol(f"{p}w{name}")
            self.nodes.append(Select(w, sp.Eq(uc, u), sp.Integer(0), root))
        else:
            w = self.assign(f"{p}w{name}", root)
        ws = sp.Symbol(f"{p}ws{name}")
        self.nodes.append(Select(ws, v >= 0, w, -w))
        return B, C, u, v, uc, rr, ws

    def _turned(self, name: str, cs, keep, turned, outputs) -> None:
        """Inside a turn's block: the outputs (cos, sin, moved) of φ = cs, ``turned`` where keep = 0."""
        c, s = cs
        cn, sn = sp.Symbol(f"c{name}t"), sp.Symbol(f"s{name}t")
        self.nodes.append(Select(cn, sp.Eq(keep, 1), c, turned[0]))
        self.nodes.append(Select(sn, sp.Eq(keep, 1), s, turned[1]))
        c1, s1, moved = outputs
        self.set_output(c1, cn)
        self.set_output(s1, sn)
        self.set_output(moved, 1 - keep)

    def _turned_angle(self, name: str, cs, cs1, moved):
        """The turned angle after its block, its atan2 only where it moved; returns cs1, registered."""
        a1 = sp.Symbol(f"a{name}n")
        self.nodes.append(Select(a1, sp.Eq(moved, 1), sp.atan2(cs1[1], cs1[0]), self.angle[cs[0]]))
        self.angle[cs1[0]] = a1
        return cs1

    # -- the target at each stage --------------------------------------------------------------
    def prism(self, k: int) -> bool:
        return self.robot.joints[k].prismatic

    def row_d(self, k: int, unknown: list | None = None):
        """Row k's d: a number, or d + q for a prismatic joint (q a fresh symbol, appended to
        ``unknown``, while it is not solved)."""
        d = self.rows[k][0]
        if not self.prism(k):
            return d
        if k in self.qv:
            return _num(d) + self.qv[k]
        q = sp.Symbol(f"_q{k}")
        if unknown is not None:
            unknown.append(q)
        return _num(d) + q

    def stage_target(self, T: sp.Matrix, W: sp.Matrix, joints: list[int], stage: int):
        """Reduce the target and wrist point by solved leading joints (Equation 20)."""
        M = sp.eye(4)
        for k in joints:
            _, a, al = self.rows[k]
            M = _dh_inv(*self.cs[k], self.row_d(k), a, al) * M
        Tn = sp.expand(M * T)
        Wn = sp.expand(M * W)
        names = [[f"r{i + 1}{j + 1}_{stage}" for j in range(3)] + [f"p{'xyz'[i]}_{stage}"] for i in range(3)]
        T2 = sp.eye(4)
        for i in range(3):
            for j in range(4):
                T2[i, j] = self.assign(names[i][j], Tn[i, j])
        W2 = sp.Matrix([self.assign(f"w{'xyz'[i]}_{stage}", Wn[i]) for i in range(3)] + [1])
        return T2, W2

    def chain_point(self, first: int, last: int):
        """Origin of frame `last` (after row last-1) in frame `first`, with unknown joints as
        fresh symbols; returns (point, unknown symbols)."""
        M = sp.eye(4)
        unknowns = []
        for k in range(first, last):
            _, a, al = self.rows[k]
            if k in self.cs:
                c, s = self.cs[k]
            else:
                c, s = sp.Symbol(f"_c{k}"), sp.Symbol(f"_s{k}")
                unknowns += [c, s]
            M = M * _dh(c, s, self.row_d(k, unknowns), a, al)
        return sp.expand(M[:3, 3]), unknowns

    # -- the driver ------------------------------------------------------------------------------
    def lower(self) -> Program:
        names = ("r11", "r12", "r13", "px", "r21", "r22", "r23", "py", "r31", "r32", "r33", "pz")
        T = sp.Matrix([[sp.Symbol(n) for n in names[4 * i:4 * i + 4]] for i in range(3)] + [[0, 0, 0, 1]])
        base, tool = sp.Matrix(self.robot.base), sp.Matrix(self.robot.tool)
        if np.array_equal(self.robot.base, np.eye(4)) and np.array_equal(self.robot.tool, np.eye(4)):
            inputs = [sp.Symbol(n) for n in names]
        else:
            # the pose is of the tool in the world; the solver works on base⁻¹ · pose · tool⁻¹
            inputs = [sp.Symbol(f"P{i + 1}{j + 1}") for i in range(3) for j in range(4)]
            P = sp.Matrix([inputs[4 * i:4 * i + 4] for i in range(3)] + [[0, 0, 0, 1]])
            Tdh = rigid_inverse(exact_matrix(base)) * P * rigid_inverse(exact_matrix(tool))
            self.nodes.append(Comment("the target in the DH base frame: base⁻¹ · pose · tool⁻¹"))
            for i in range(3):
                for j in range(4):
                    self.assign(names[4 * i + j], sp.expand(Tdh[i, j]))
        d, a, al = self.rows[-1]
        ca, sa = _exact_trig(al)
        # Section 2.3: the wrist point O_{n-1} = p - a_n x_n - d_n (sin α_n y_n + cos α_n z_n)
        wexpr = T[:3, 3] - _num(a) * T[:3, 0] - _num(d) * (sa * T[:3, 1] + ca * T[:3, 2])
        W = sp.Matrix([self.assign(f"w{'xyz'[i]}", sp.expand(wexpr[i]), "wrist point" if i == 0 else "")
                       for i in range(3)] + [1])
        # the target and the wrist point in the base frame of the robot reduced to its unsolved
        # joints, which the problems read (stage_target reduces them by solved leading joints)
        self.T, self.W = T, W
        start = 0
        for step in self.plan.steps:
            problem = PROBLEMS.get(step.problem)
            if problem is None:
                raise LoweringError(f"the plan's step {step.problem!r} is no basic problem ikgen knows")
            if step.type in (1, 2):  # steps on leading joints: first reduce by the solved ones (Equation 20)
                s0 = step.data.start
                if s0 != start:
                    self.T, self.W = self.stage_target(self.T, self.W, list(range(start, s0)), s0)
                    start = s0
            problem.lower(self, step)
        for k in range(self.n):
            if k not in self.cs or (self.prism(k) and k not in self.qv):
                raise LoweringError(f"the plan leaves joint {k + 1} unsolved")
        self.finish_turns()
        if self.verify:
            self.emit_verify(inputs)
        values = []
        for k, j in enumerate(self.robot.joints):
            if j.prismatic:  # a length: never wrapped
                values.append(self.qv[k])
                continue
            th = self.theta[k]
            o = math.remainder(j.offset, 2 * math.pi)
            # one angle straight from atan2 is already in [-π, π]; sums, differences and offsets wrap
            values.append(th if (th.is_Symbol and o == 0) else Wrap(th - sp.Float(o) if o else th))
        self.nodes.append(Store(values))
        return Program(self.robot, self.plan, inputs, self.nodes, self.verify, self.rows, self.tol.dup,
                       [self.cs[k] for k in range(self.n)], hints=self.hints, real=self.real.name)

    # -- sub-chains: the rotation step (type 2) and the sub-chain steps (type 3) share these -------
    def chain_end(self, chain: list[int]):
        """Rotx at the end of a sub-chain, with the anti-parallel flips inside it folded in."""
        flips = sum(1 for k in chain[:-1] if self.sh[k].relation == ANTIPARALLEL)
        al = self.rows[chain[-1]][2] + flips * math.pi
        return _rotx_exact(al), math.remainder(al, 2 * math.pi)

    def chain_signs(self, chain: list[int]) -> list[int]:
        """σ_t: the sign with which joint t of the chain enters the chain's angle sum."""
        out, sg = [], 1
        for k in chain:
            out.append(sg)
            if self.sh[k].relation == ANTIPARALLEL:
                sg = -sg
        return out

    def cname(self, chain: list[int], t: int | None = None) -> str:
        ks = chain if t is None else chain[: t + 1]
        return "".join(str(k + 1) for k in ks)

    def hint_chain(self, k: int, t: int | None = None):
        """Hint (cos, sin) of chain k's partial sum up to joint t (its whole sum by default)."""
        chain = self.chains[k]
        t = len(chain) - 1 if t is None else t
        return self.hint(list(zip(chain[: t + 1], self.chain_signs(chain)[: t + 1])))

    # -- the sub-chains' positions (Equation 33) --------------------------------------------------
    def setup_subchains(self, T) -> None:
        """Positions of the sub-chains (Equation 33): p = Σ_k B_k (Σ_t a_t e(φ_kt) + D_k e_z)."""
        self.subchain_frames(T)
        for k in range(len(self.chains)):  # chains the rotation already fixed (a slide aside)
            self.finish_chain(k)

    def subchain_frames(self, T) -> None:
        """The target's position and the sub-chains' end rotations, for ``position_in``."""
        self.p_base = sp.Matrix(T[:3, 3])
        self.E = [self.chain_end(c)[0] for c in self.chains]

    @contextmanager
    def assuming(self, sums: dict):
        """``position_in`` and the rest as if the partial sums ``sums`` ((chain, t) -> (cos, sin),
        symbols or expressions) were known: a later step's target as a function of them."""
        saved = dict(self.phi)
        self.phi.update(sums)
        try:
            yield
        finally:
            self.phi = saved

    def rel(self, x: int, y: int) -> sp.Matrix:
        """Rotation taking chain y's base-frame coordinates to chain x's."""
        if x == y:
            return sp.eye(3)
        if x < y:
            M = sp.eye(3)
            for i in range(x, y):
                M = M * _rotz(*self.phi[(i, len(self.chains[i]) - 1)]) * self.E[i]
            return M
        return self.rel(y, x).T

    def chain_terms(self, k: int) -> list[tuple[int, sp.Matrix]]:
        """Each term of chain k's position in its own base frame: (t, vector) with t = -1 for
        the known d-sum, else the a-term of joint t."""
        chain = self.chains[k]
        sig = self.chain_signs(chain)
        # the d-terms lie along the chain's axis; a slide's is d + q (q a symbol until P.3)
        dsum = sum(sg * (self.row_d(j) if self.prism(j) else _num(self.rows[j][0])) for sg, j in zip(sig, chain))
        terms: list[tuple[int, sp.Matrix]] = [(-1, sp.Matrix([0, 0, dsum]))]
        for t, j in enumerate(chain):
            a = self.rows[j][1]
            if a == 0 and self.sh[j].a_zero:
                continue
            if (k, t) in self.phi:
                c, s = self.phi[(k, t)]
            else:
                c, s = sp.Symbol(f"_c{k}_{t}"), sp.Symbol(f"_s{k}_{t}")
            terms.append((t, sp.Matrix([_num(a) * c, _num(a) * s, 0])))
        return terms

    def position_in(self, x: int):
        """p - (everything known) in chain x's base frame, and the unknown terms in that frame."""
        known = self.rel(x, 0) * self.p_base
        unknown = []
        for k in range(len(self.chains)):
            R = self.rel(x, k)
            for t, v in self.chain_terms(k):
                if t >= 0 and (k, t) not in self.phi:
                    unknown.append((k, t, R * v))
                else:
                    known = known - R * v
        return sp.Matrix([sp.expand(e) for e in known]), unknown

    def sumtext(self, chain: list[int], t: int) -> str:
        sig = self.chain_signs(chain)
        out = ""
        for i in range(t + 1):
            out += ("" if i == 0 else (" + " if sig[i] > 0 else " - ")) + f"θ{chain[i] + 1}"
        return out

    def finish_chain(self, k: int) -> None:
        """Once all partial sums of chain k are known, recover each joint: θ_t = σ_t (φ_t - φ_{t-1})."""
        chain = self.chains[k]
        sig = self.chain_signs(chain)
        # a slide's partial sum is the one before it turned by its fixed theta
        prev_cs, prev_a = (sp.Integer(1), sp.Integer(0)), sp.Integer(0)
        for t, j in enumerate(chain):
            if (k, t) in self.phi:
                prev_cs, prev_a = self.phi[(k, t)], self.angle.get(self.phi[(k, t)][0])
            elif self.prism(j) and prev_a is not None:
                th = sig[t] * self.robot.joints[j].offset
                ct, st = _exact_trig(th)
                c = sp.expand(prev_cs[0] * ct - prev_cs[1] * st)
                s_ = sp.expand(prev_cs[1] * ct + prev_cs[0] * st)
                self.phi[(k, t)] = (c, s_)
                self.angle[c] = prev_a + sp.Float(th) if th else prev_a
                prev_cs, prev_a = (c, s_), self.angle[c]
            else:
                prev_a = None
        if not all((k, t) in self.phi for t in range(len(chain))):
            return
        prev = (sp.Integer(1), sp.Integer(0))
        for t, j in enumerate(chain):
            cf, sf = self.phi[(k, t)]
            if self.prism(j):  # its theta is fixed; its length comes from P.3
                prev = (cf, sf)
                continue
            if t == 0:  # the first joint of a chain enters its sum with sign +1
                self.cs[j] = (cf, sf)
                self.theta[j] = self.angle[cf]
            else:
                c = self.assign(f"c{j + 1}", cf * prev[0] + sf * prev[1])
                s = self.assign(f"s{j + 1}", sig[t] * (sf * prev[0] - cf * prev[1]))
                self.cs[j] = (c, s)
                self.theta[j] = sig[t] * (self.angle[cf] - self.angle.get(prev[0], sp.Integer(0)))
            prev = (cf, sf)

    # -- the final check ---------------------------------------------------------------------------
    def emit_verify(self, inputs) -> None:
        """FK of the candidate against the target: rejects poses off the reachable set."""
        self.nodes.append(Comment("check: the candidate's FK must reproduce the pose"))
        M = sp.eye(4)
        for k in range(self.n):
            _, a, al = self.rows[k]
            M = M * _dh(*self.cs[k], self.row_d(k), a, al)
            if k < self.n - 1:  # one frame at a time: a product of n matrices, not its expansion
                M = sp.Matrix(4, 4, lambda i, j: self.assign(f"f{k + 1}_{i + 1}{j + 1}", sp.expand(M[i, j]))
                              if i < 3 else M[i, j])
        names = ("r11", "r12", "r13", "px", "r21", "r22", "r23", "py", "r31", "r32", "r33", "pz")
        T = [[sp.Symbol(n) for n in names[4 * i:4 * i + 4]] for i in range(3)]
        dr = [sp.expand(M[i, j]) - T[i][j] for i in range(3) for j in range(3)]
        dp = [sp.expand(M[i, 3]) - T[i][3] for i in range(3)]
        er = self.assign("err_r", sum(e**2 for e in dr))
        ep = self.assign("err_p", sum(e**2 for e in dp))
        cond = sp.Or(er > sp.Float(self.tol.verify**2), ep > sp.Float((self.tol.verify * self.scale) ** 2))
        if self._check_only_where_flagged():
            cond = sp.And(sp.Or(*[sp.Eq(f, 1) for f in self.check_where]), cond)
        self.nodes.append(Reject(cond, "not on the reachable set"))


def lower(robot: Robot, plan: Plan, verify: bool | None = None, real: str = "double") -> Program:
    """The straight-line program solving ``robot`` by ``plan`` (see the module docstring), with
    the tolerances of the floating-point type ``real`` it computes in (double or float;
    ``ikgen.codegen.precision``)."""
    return Lowerer(robot, plan, verify, precision.real(real)).lower()
