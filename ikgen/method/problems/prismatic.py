"""Prismatic joints, beyond the paper: P.1 (leading slides), P.2 (a turning joint and a
perpendicular slide, polar), P.3 (a slide along a sub-chain's axis, last).

A prismatic joint's unknown is its length d + q at a fixed θ; where the paper's problems would
see one, their rules refuse it (``base.no_slide``), and these three take the cases that stay in
closed form: linear (P.1, P.3) or a quadratic (P.2).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ...errors import NoClosedForm
from ..plan import Step, StepData
from ..structure import PERP
from .base import SubChainProblem, TranslationProblem, j1

if TYPE_CHECKING:
    from ...codegen.lower import Lowerer
    from ..classify import Classifier


@dataclass(frozen=True)
class P1Data(StepData):
    start: int  # the first slide (0-based)
    count: int  # how many slides in a row


@dataclass(frozen=True)
class P2Data(StepData):
    start: int  # the turning joint (0-based); start+1 slides


@dataclass(frozen=True)
class P3Data(StepData):
    chain: tuple[int, ...]  # the sub-chain the slide is in (0-based joints)
    proj: None  # no projection (the field keeps the JSON alike for every type-3 step)
    slide: int  # the sliding joint (0-based)


def _point_end(x: "Classifier | Lowerer") -> int:
    """Rows that move the point the translation steps solve for: the wrist point O_{n-1}
    when the last joint turns (Section 2.3), the tool point itself when it slides (a
    sliding last joint cannot be decoupled: its length is unknown)."""
    return x.n - 1 if not x.robot.joints[x.n - 1].prismatic else x.n


def _point(lw: "Lowerer"):
    """That point in the lowering: the wrist point, or the tool point when the last joint slides."""
    return lw.T[:3, 3] if lw.prism(lw.n - 1) else lw.W[:3, :]


class SlidesFirst(TranslationProblem):
    id = "P.1"
    Data = P1Data

    def applies(self, cl: "Classifier", s: int) -> bool:
        return cl.prismatic(s)  # whatever the sub-chains: no joint before it turns

    def classify(self, cl: "Classifier", s: int) -> int:
        """Basic problem P.1 (beyond the paper): leading prismatic joints s..s+j-1, whose axes are
        fixed in the base, move the point linearly: point = c + Σ q_k u_k with constant u_k.

        Why: no joint before them turns, so their directions u_k are constants, and the rest of
        the chain must not move the point: the first turning joint r needs a_r = 0 (its d-term
        lies along its own axis, fixed in the base), and every later row up to the point needs
        a = d = 0 (a spherical wrist). Then q = (UᵀU)⁻¹Uᵀ(point − c), one solution. More than
        three such joints would be redundant.
        """
        j = s
        while j < cl.n and cl.prismatic(j):
            j += 1
        count = j - s
        if count > 3:
            raise cl.fail(f"joints {s + 1}-{j} are {count} prismatic joints in a row: only three "
                          f"translations exist, so the robot is redundant", range(s, cl.n))
        end = _point_end(cl)
        bad = []
        if j < end:
            if j < end - 1 and not cl.sh[j].a_zero:
                bad.append(f"a{j + 1}")
            for k in range(j + 1, end - 1 if end == cl.n - 1 else end):
                if cl.prismatic(k):
                    bad.append(f"joint {k + 1} (prismatic)")
                elif not (cl.sh[k].a_zero and cl.sh[k].d_zero):
                    bad.append(f"a{k + 1}/d{k + 1}")
            if end == cl.n and j < cl.n:
                bad.append(f"joint {cl.n} turns the tool point (a sliding last joint after turning ones)")
        if bad:
            raise cl.fail(
                f"the prismatic joint{'s' if count > 1 else ''} {', '.join(str(k + 1) for k in range(s, j))} "
                f"cannot be solved from the translation alone: {', '.join(bad)} must be 0 so that the "
                f"turning joints after them do not move the {'wrist' if end == cl.n - 1 else 'tool'} point",
                range(s, cl.n))
        facts = [f"joints {s + 1}..{j} prismatic, no turning joint before them"]
        if j < cl.n:
            facts.append(f"a{j + 1} = 0 and a = d = 0 up to the wrist point")
        cl.steps.append(Step(self.id, 1, j1(range(s, j)), 1, facts=tuple(facts),
                             note="leading prismatic joints, linear in the translation",
                             data=P1Data(s, count)))
        return j

    def lower(self, lw: "Lowerer", step: Step) -> None:
        """P.1: leading slides s0..s0+count-1 along axes fixed in the base: point = c + U q,
        solved by least squares q = (UᵀU)⁻¹Uᵀ(point − c) (exact for three independent axes)."""
        import sympy as sp

        from ...codegen.lower import LoweringError

        s0, count, point = step.data.start, step.data.count, _point(lw)
        P, unknowns = lw.chain_point(s0, _point_end(lw))
        qs = [sp.Symbol(f"_q{k}") for k in range(s0, s0 + count)]
        extra = P.free_symbols & (set(unknowns) - set(qs))
        if extra:
            raise LoweringError(f"P.1 at joint {s0 + 1}: the point depends on turning joints: {P.T}")
        c = P.subs({q: 0 for q in qs})
        U = np.array([[float(sp.diff(P[i], q)) for q in qs] for i in range(3)])
        if any(sp.diff(P[i], q, 2) != 0 for i in range(3) for q in qs):
            raise LoweringError(f"P.1 at joint {s0 + 1}: the point is not linear in the slides")
        if np.linalg.matrix_rank(U, tol=1e-9) < count:
            raise NoClosedForm(f"the prismatic joints {s0 + 1}..{s0 + count} slide along dependent axes, so "
                               f"their lengths cannot be told apart (the robot is degenerate)",
                               joints=tuple(range(s0 + 1, s0 + count + 1)))
        G = np.linalg.solve(U.T @ U, U.T)
        lw.comment(f"joints {s0 + 1}..{s0 + count} by P.1: q = (UᵀU)⁻¹Uᵀ(point − c)")
        r = [lw.assign(f"dp{i + 1}_{s0 + 1}", sp.expand(point[i] - c[i])) for i in range(3)]
        for m, k in enumerate(range(s0, s0 + count)):
            expr = sum(sp.Float(G[m, i]) * r[i] for i in range(3) if abs(G[m, i]) > 1e-15)
            lw.qv[k] = lw.assign(f"q{k + 1}", expr)


class Polar(TranslationProblem):
    id = "P.2"
    Data = P2Data

    def applies(self, cl: "Classifier", s: int) -> bool:
        return len(cl.chains) > 3 and cl.sh[s].relation == PERP and cl.prismatic(s + 1)

    def classify(self, cl: "Classifier", s: int) -> int:
        """Basic problem P.2 (beyond the paper): z_s ⊥ z_{s+1} with joint s+1 prismatic (the
        Stanford arm's shoulder): θ_s and the length q_{s+1} are the polar coordinates of the
        wrist point in the plane normal to axis s.

        Why: in the frame after joint s the point is v0 + q·e_z (the slide is along axis s+1,
        the rest fixed): the next turning joint needs a = 0 and later rows a = d = 0, as in
        3.2.1. Turning by θ_s about axis s keeps the point's distance from axis s, so
        |u_xy + q w_xy| = |W_xy| is a quadratic in q (two roots), and θ_s is the angle between
        the two vectors. Along axis s the point is fixed (a consistency the earlier steps meet).
        """
        end = _point_end(cl)
        bad = []
        g = s + 2
        if g < end - 1 and not cl.sh[g].a_zero:
            bad.append(f"a{g + 1}")
        for k in range(g + 1, end - 1 if end == cl.n - 1 else end):
            if cl.prismatic(k) or not (cl.sh[k].a_zero and cl.sh[k].d_zero):
                bad.append(f"a{k + 1}/d{k + 1}")
        if any(cl.prismatic(k) for k in range(g, cl.n)) and end == cl.n:
            bad.append("a sliding last joint")
        if bad:
            raise cl.fail(
                f"joints {s + 1} (turning) and {s + 2} (sliding) cannot be isolated from the translation: "
                f"{', '.join(bad)} must be 0", range(s, cl.n))
        facts = (f"alpha{s + 1} = ±90° (z{s + 1} ⊥ z{s + 2})", f"joint {s + 2} prismatic along z{s + 2}")
        cl.steps.append(Step(self.id, 1, j1([s, s + 1]), 2, facts=facts,
                             note="polar coordinates of the wrist point: a quadratic in the slide",
                             data=P2Data(s)))
        return s + 2

    def lower(self, lw: "Lowerer", step: Step) -> None:
        """P.2: joint s0 turns, joint s0+1 slides along the perpendicular axis. With
        F(q) = a e_x + Rotx(α)(A_{s0+1}(q) Y), point − d e_z = Rotz(θ) F(q): the quadratic
        |F_xy(q)| = |point_xy| gives q (two roots), the angle from F_xy to point_xy gives θ."""
        import sympy as sp

        from ...codegen.ir import Reject
        from ...codegen.lower import LoweringError
        from ...robot.symbolic import dh, num, rotx

        s0, point = step.data.start, _point(lw)
        Y, unknowns = lw.chain_point(s0 + 2, _point_end(lw))
        if Y.free_symbols & set(unknowns):
            raise LoweringError(f"P.2 at joint {s0 + 1}: the point depends on later joints: {Y.T}")
        d0, a0, al0 = lw.rows[s0]
        _, a1, al1 = lw.rows[s0 + 1]
        q = sp.Symbol(f"_q{s0 + 1}")
        v = dh(*lw.cs[s0 + 1], num(lw.rows[s0 + 1][0]) + q, a1, al1) * sp.Matrix([Y[0], Y[1], Y[2], 1])
        F = sp.Matrix([num(a0), 0, 0]) + rotx(al0) * v[:3, :]
        F = F.applyfunc(sp.expand)
        u = [F[i].subs(q, 0) for i in range(2)]
        w = [sp.diff(F[i], q) for i in range(2)]
        if any(sp.diff(F[i], q, 2) != 0 for i in range(3)) or sp.diff(F[2], q) != 0:
            raise LoweringError(f"P.2 at joint {s0 + 1}: unexpected form {F.T}")
        A = sp.expand(w[0] ** 2 + w[1] ** 2)
        if A == 0:
            raise NoClosedForm(f"joint {s0 + 2} slides along axis {s0 + 1}, so it cannot be told apart from "
                               f"joint {s0 + 1} (the robot is degenerate)", joints=(s0 + 1, s0 + 2))
        name = f"{s0 + 2}"
        lw.comment(f"θ{s0 + 1}, d{s0 + 2} by P.2: |F_xy(q)| = |point_xy|, a quadratic in q")
        R2 = lw.assign(f"R2_{name}", point[0] ** 2 + point[1] ** 2)
        B = 2 * (u[0] * w[0] + u[1] * w[1])
        C = u[0] ** 2 + u[1] ** 2 - R2
        disc = lw.assign(f"disc{name}", sp.expand(B**2 - 4 * A * C))
        eps = sp.Float(lw.tol.reach * lw.scale**2)
        lw.nodes.append(Reject(disc < -eps * 4 * A, "out of reach"))
        sq = lw.assign(f"sq{name}", sp.sqrt(sp.Max(disc, 0, evaluate=False)))
        sg = lw.branch(f"the two roots of the slide {s0 + 2}")
        lw.nodes.append(Reject(sp.And(sg < 0, sq <= sp.Float(lw.tol.dup) * sp.sqrt(A) * sp.Float(lw.scale)),
                               "a single root"))
        qv = lw.assign(f"q{s0 + 2}", (-B + sg * sq) / (2 * A))
        lw.qv[s0 + 1] = qv
        fx = lw.assign(f"fx{name}", u[0] + qv * w[0])
        fy = lw.assign(f"fy{name}", u[1] + qv * w[1])
        # |F_xy| = |point_xy| at a root, so this vector is |point_xy|² long: the angle is free only
        # where the point itself is within UNIT_EPS × the size of the axis (a threshold on the
        # square, UNIT_EPS × size², left θ free 1e-6 × the size from it, where the pose still fixes it)
        cs = lw.unit(f"{s0 + 1}", fx * point[0] + fy * point[1], fx * point[1] - fy * point[0],
                     lw.hint([(s0, 1)]), f"θ{s0 + 1}: the angle from F_xy to the point",
                     scale=lw.scale**2, eps=lw.tol.unit**2)
        lw.cs[s0] = cs
        lw.theta[s0] = lw.angle[cs[0]]


class SlideLast(SubChainProblem):
    id = "P.3"
    Data = P3Data

    def check_chains(self, cl: "Classifier", chains: list[list[int]]) -> None:
        """Prismatic joints inside the sub-chains of a rotation step: each slides along its
        chain's axis, so it changes only the position's component along that axis and is found
        last, linearly (P.3). Covered: one such joint, with a = 0, in a chain that ends with a
        turning joint."""
        if not cl.slides:
            return
        slides = [k for c in chains for k in c if cl.prismatic(k)]
        where = "the rotation step"
        for c in chains:
            if all(cl.prismatic(k) for k in c):
                raise cl.fail(f"{where}: sub-chain {c[0] + 1}..{c[-1] + 1} has no turning joint, so it is a fixed "
                              f"rotation between the others, which no basic problem covers", c)
            if cl.prismatic(c[-1]):
                raise cl.fail(f"{where}: joint {c[-1] + 1} slides at the end of its sub-chain (not covered)", c)
        if len(slides) > 1:
            raise cl.fail(f"{where}: joints {', '.join(str(k + 1) for k in slides)} are prismatic; one sliding "
                          f"joint among turning ones is covered, not several", slides)
        for k in slides:
            if not cl.sh[k].a_zero:
                raise cl.fail(f"{where}: prismatic joint {k + 1} has a{k + 1} ≠ 0 (not covered)", [k])

    def finish(self, cl: "Classifier", chains: list[list[int]]) -> None:
        if not cl.slides:
            return
        for k in (k for c in chains for k in c if cl.prismatic(k)):
            chain = next(c for c in chains if k in c)
            cl.steps.append(Step(self.id, 3, j1([k]), 1, facts=(f"joint {k + 1} prismatic along z{k + 1}",),
                                 note=f"linear, along axis {chain[0] + 1} once the rest is known",
                                 data=P3Data(tuple(chain), None, k)))

    def lower(self, lw: "Lowerer", step: Step) -> None:
        """P.3: the slide of joint j along chain k's axis: with every other term known, the
        position's component along that axis is linear in q."""
        import sympy as sp

        from ...codegen.lower import LoweringError

        k, j = lw.chains.index(list(step.data.chain)), step.data.slide
        q, unknown = lw.position_in(k)
        if unknown:
            raise LoweringError(f"P.3 at joint {j + 1}: other unknowns remain")
        qs = sp.Symbol(f"_q{j}")
        e = sp.expand(q[2])
        coef = e.coeff(qs, 1)
        rest = e.subs(qs, 0)
        if coef == 0 or (coef.free_symbols | rest.free_symbols) & {qs} or sp.expand(e - coef * qs - rest) != 0:
            raise LoweringError(f"P.3 at joint {j + 1}: the axial component is not linear in the slide: {e}")
        lw.comment(f"d{j + 1} by P.3: along axis {lw.chains[k][0] + 1}")
        lw.qv[j] = lw.assign(f"q{j + 1}", sp.expand(-rest / coef))


P1 = SlidesFirst()
P2 = Polar()
P3 = SlideLast()
