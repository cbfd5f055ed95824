"""Basic problem 3.2.2: two or three leading joints from the translation of the wrist point."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from ...errors import NoClosedForm
from ..plan import Step, StepData
from ..structure import ANTIPARALLEL, PERP
from .base import TranslationProblem, j1, no_slide, turning_last, zero_rows

if TYPE_CHECKING:
    from ...codegen.lower import Lowerer
    from ..classify import Classifier


@dataclass(frozen=True)
class P322Data(StepData):
    start: int  # the robot is reduced to joints start..n-1 (0-based)
    part: str  # "axial": θ_{start+3} along the common axis; "planar": θ_{start+1}, θ_{start+2}


class Problem322(TranslationProblem):
    id = "3.2.2"
    Data = P322Data

    def applies(self, cl: "Classifier", s: int) -> bool:
        return len(cl.chains) > 3 and cl.sh[s].parallel and cl.sh[s + 1].relation == PERP

    def classify(self, cl: "Classifier", s: int) -> int:
        """Basic problem 3.2.2: z_s ∥ z_{s+1} ⊥ z_{s+2}, then a_{s+3} = 0, then a = d = 0.

        Why: along the common axis of joints s and s+1 the wrist point moves only with joint s+2
        (its a-term, and the d-term of joint s+3 when axis s+3 is perpendicular to axis s+2), which
        gives A cos θ + B sin θ = C (Equation 16) for θ_{s+2}: Equations 24-26. An a-term of joint
        s+3 or any later a/d would bring more joints in, hence the zeros. With θ_{s+2} known the
        rest is planar, a two-link problem in joints s and s+1: the law of cosines for θ_s
        (Equation 16 again) and Equation 14 for θ_s + θ_{s+1}. a_s = 0 would make axes s and s+1
        coincide, and their angles could not be told apart.
        """
        sh = cl.sh
        last = cl.n - 1  # decoupled: its row never matters for the wrist point O_{n-1}
        no_slide(cl, range(s, last), f"joints {s + 1}-{s + 3} by 3.2.2", "3.2.2 covers turning joints only")
        turning_last(cl, f"joints {s + 1}-{s + 3} by 3.2.2")
        facts = [f"alpha{s + 1} = {'0' if sh[s].sign > 0 else '180°'} (z{s + 1} ∥ z{s + 2})",
                 f"alpha{s + 2} = ±90° (z{s + 2} ⊥ z{s + 3})"]
        if sh[s].a_zero:
            raise cl.fail(
                f"axes {s + 1} and {s + 2} are parallel with a{s + 1} = 0: they coincide, so only the sum of "
                f"their angles is determined (the robot is degenerate)",
                range(s, cl.n),
            )
        bad = []
        if s + 3 < last and not sh[s + 3].a_zero:
            bad.append(f"a{s + 4}")
        bad += [f"a{k + 1}/d{k + 1}" for k in zero_rows(cl, s + 4, last)]
        if bad:
            raise cl.fail(
                f"joints {s + 1}-{s + 3} cannot be isolated from the translation: {', '.join(bad)} must be 0",
                range(s, cl.n),
            )
        if s + 3 < last:
            facts.append(f"a{s + 4} = 0")
        if s + 4 < last:
            facts.append(f"a = d = 0 for joints {s + 5}..{last}")
        # Does θ_{s+2} move the wrist point? Through a_{s+2}, or through d_{s+3} when axis s+3
        # is perpendicular to axis s+2 (and joint s+3 is not the decoupled last one).
        third = s + 2 < last and (
            not sh[s + 2].a_zero or (s + 3 < last and not sh[s + 3].d_zero and sh[s + 2].relation == PERP)
        )
        if third:
            cl.steps.append(
                Step(self.id, 1, j1([s + 2]), 2, facts=tuple(facts),
                     note=f"θ{s + 3} from the translation along axis {s + 1}", data=P322Data(s, "axial"))
            )
        cl.steps.append(
            Step(self.id, 1, j1([s, s + 1]), 2, facts=tuple(facts) if not third else (),
                 note="planar two-link, law of cosines", data=P322Data(s, "planar"))
        )
        return s + 3 if third else s + 2

    def lower(self, lw: "Lowerer", step: Step) -> None:
        (_axial if step.data.part == "axial" else _planar)(lw, step.data.start, lw.W)


def _axial(lw: "Lowerer", s0: int, W) -> None:
    """3.2.2, first part: along the common axis of joints s0+1, s0+2 only θ_{s0+3} moves the
    wrist point: W_z = (A_{s0} ... A_{n-1} O)_z, linear in cos, sin of θ_{s0+3} (Eq. 24-26)."""
    import sympy as sp

    from ...codegen.lower import LoweringError, lin_cs

    P, unknowns = lw.chain_point(s0, lw.n - 1)
    k3 = s0 + 2
    c3, s3 = sp.Symbol(f"_c{k3}"), sp.Symbol(f"_s{k3}")
    others = set(unknowns) - {c3, s3}
    if P[2].free_symbols & others:
        raise LoweringError(f"3.2.2 at joint {s0 + 1}: the axial equation involves other joints: {P[2]}")
    A, B, K0 = lin_cs(W[2] - P[2], c3, s3, f"3.2.2 at joint {s0 + 1}")
    # W_z - (A c + B s + K) = 0 with the signs of lin_cs: -(A c + B s) = K0 - W_z ...
    lw.cs[k3] = lw.solve2(f"{k3 + 1}", -A, -B, K0, f"θ{k3 + 1} by 3.2.2 (translation along axis {s0 + 1})",
                          lw.hint([(k3, 1)]))
    lw.theta[k3] = lw.angle[lw.cs[k3][0]]


def _planar(lw: "Lowerer", s0: int, W) -> None:
    """3.2.2, second part: W = d e_z + a_{s0} e(θ_{s0}) + Rotz(ψ) U, ψ = θ_{s0} ± θ_{s0+1},
    where U (known once θ_{s0+2} is) is what joint s0+1 carries. The law of cosines gives
    θ_{s0} (Equation 16), then Equation 14 gives ψ."""
    import sympy as sp

    from ...codegen.ir import Wrap
    from ...codegen.lower import LoweringError
    from ...robot.symbolic import num, rotx

    d0, a0, al0 = lw.rows[s0]
    d1, a1, al1 = lw.rows[s0 + 1]
    Y, unknowns = lw.chain_point(s0 + 2, lw.n - 1)
    if set(unknowns) & Y.free_symbols:
        raise LoweringError(f"3.2.2 at joint {s0 + 1}: the wrist point depends on unsolved joints: {Y}")
    inner = rotx(al0) * (sp.Matrix([num(a1), 0, num(d1)]) + rotx(al1) * Y)
    U = [sp.expand(inner[0]), sp.expand(inner[1])]
    if U[0] == 0 and U[1] == 0:
        raise NoClosedForm(
            f"the wrist point lies on axis {s0 + 2} whatever the later joints do, so θ{s0 + 2} "
            f"cannot be determined (the robot is degenerate)", joints=(s0 + 1, s0 + 2))
    sigma = -1 if lw.sh[s0].relation == ANTIPARALLEL else 1
    name = f"{s0 + 1}"
    ux = lw.assign(f"ux{name}", U[0], f"θ{s0 + 1}, θ{s0 + 2} by 3.2.2: planar two-link")
    uy = lw.assign(f"uy{name}", U[1])
    a_ = num(a0)
    C = (W[0] ** 2 + W[1] ** 2 + a_**2 - ux**2 - uy**2) / (2 * a_)
    # the second link's length |U|, when it is fixed: then the two roots' configurations are as far
    # apart as in the planar two-link (3.4.2), spread 1 + |a / |U||, and a double root is merged the same way
    u2 = sp.expand(U[0] ** 2 + U[1] ** 2)
    spread = 1.0 + abs(float(a_)) / float(sp.sqrt(u2)) if u2.is_number and u2 > 0 else None

    # For a root θ = atan2(W_y, W_x) ± β (cc the clamped C, d = √(ρ² − cc²)), v = W − a e(θ) has
    # v·e(θ) = cc − a and e(θ) × v = ∓d: it turns from the first link by δ = atan2(∓d, cc − a),
    # the same angle for both roots but its sign, and ψ = θ + δ − angle(U) with no atan2 per
    # root; Equation 14 (U onto v) is kept for a free angle and a double root.
    def relative(r):
        out = (lw.assign(f"a{name}r", sp.atan2(-r.d, r.cc - a_), "the second link's turn from the first at the "
                         "first root (at the other, minus it)"),
               lw.assign(f"a{name}u", sp.atan2(uy, ux)))
        if spread is not None:  # |U| fixed: (cc − a, ∓d) is |U| long to round-off
            return out + (1 / (ux**2 + uy**2),)
        # |U| turns with an earlier joint and can be short (the wrist point near axis s0+2, where
        # θ_{s0+2} is loosely fixed): (cc − a, ∓d) then differs from |U| in length by far more
        # than round-off, and the pair is normalised by both lengths instead
        return out + (lw.assign(f"i{name}u", 1 / sp.sqrt((ux**2 + uy**2) * ((r.cc - a_) ** 2 + r.d**2))),)

    c0, s0_ = lw.solve2(name, W[0], W[1], C, f"θ{s0 + 1}: law of cosines", lw.hint([(s0, 1)]), spread=spread,
                        before_loop=relative)
    r = lw.roots[name]
    turn, angle_u, inv = r.before
    cr, sr = r.cc - a_, -r.sg * r.d
    c1, s1, th1 = sp.Symbol(f"c{s0 + 2}"), sp.Symbol(f"s{s0 + 2}"), sp.Symbol(f"a{s0 + 2}")
    with lw.block(r.odd, {c1: (cr * ux + sr * uy) * inv, s1: sigma * (sr * ux - cr * uy) * inv,
                        th1: Wrap(sigma * (r.sg * turn - angle_u))}, "a free or double root: Equation 14"):
        vx = lw.assign(f"vx{name}", W[0] - a_ * c0)
        vy = lw.assign(f"vy{name}", W[1] - a_ * s0_)
        cpsi, spsi = lw.unit(f"{s0 + 1}{s0 + 2}", ux * vx + uy * vy, ux * vy - uy * vx,
                             lw.hint([(s0, 1), (s0 + 1, sigma)]),
                             f"ψ = θ{s0 + 1} {'+' if sigma > 0 else '-'} θ{s0 + 2} (Equation 14)",
                             scale=lw.scale**2)
        lw.set_output(c1, cpsi * c0 + spsi * s0_)
        lw.set_output(s1, sigma * (spsi * c0 - cpsi * s0_))
        lw.set_output(th1, Wrap(sigma * (lw.angle[cpsi] - lw.angle[c0])))
    lw.cs[s0] = (c0, s0_)
    lw.cs[s0 + 1] = (c1, s1)
    lw.theta[s0] = lw.angle[c0]
    lw.theta[s0 + 1] = th1


P322 = Problem322()
