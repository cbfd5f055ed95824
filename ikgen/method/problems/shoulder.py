"""Basic problem S.1 (beyond the paper): a shoulder of two intersecting axes and an elbow, the three
leading joints from the translation of the wrist point.

The arms it is for: the KUKA iiwa and the Franka Panda with one joint locked (their shoulder's
axes meet in a point; read from tool to base, so do the Panda's and the iiwa's last two), and any
arm whose first two axes meet and whose wrist point moves with three joints only. 3.2.1 needs the
wrist point's component along axis s+2 to be constant, which such an elbow breaks; Pieper's
decoupling still holds, by a distance instead of a component:

* axes s and s+1 meet at a point S (a_s = 0), the origin of frame s;
* the wrist point W is fixed in the frame after joint s+2 (a_{s+3} = 0, then a = d = 0 up to the
  decoupled last joint: only d_{s+3}, along joint s+3's own axis, may remain).

In frame s, S is the origin and W = Rotz(θ_{s+1}) · v(θ_{s+2}), so

1. |W − S|² depends on θ_{s+2} alone, A cos θ + B sin θ + K (Equation 16 once more): the elbow,
   two branches;
2. W's component along axis s+1 in frame s, (A_s⁻¹ W)_z, depends on θ_{s+2} alone: Equation 14
   for θ_s, as 3.2.1 solves it, two branches;
3. W's other two components in frame s are Rotz(θ_{s+1}) turning v's: θ_{s+1} from their
   direction, one branch (free where W is on axis s+1).

Four positions of the wrist point, and the rotation's steps finish the wrist.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..plan import Step, StepData
from ..structure import PERP
from .base import TranslationProblem, j1, zero_rows

if TYPE_CHECKING:
    from ...codegen.lower import Lowerer
    from ..classify import Classifier


@dataclass(frozen=True)
class S1Data(StepData):
    start: int  # the robot is reduced to joints start..n-1 (0-based)
    part: str  # "elbow": θ_{start+3}; "axial": θ_{start+1}; "turn": θ_{start+2}


def _fixed_wrist(cl: "Classifier", s: int) -> bool:
    """The wrist point is fixed in the frame after joint s+3 (1-based): a_{s+3} = 0, then zeros."""
    last = cl.n - 1
    g = s + 3
    return g <= last and (g == last or cl.sh[g].a_zero) and not zero_rows(cl, g + 1, last)


class ShoulderElbow(TranslationProblem):
    id = "S.1"
    Data = S1Data
    # Near the stretched elbow with the wrist point near axis s+1 (the arm's self-motion, where
    # the three angles are one family), the steps lose digits, and a merged double root of the
    # elbow moves the wrist point by the roots' spread (4e-8 m measured on the iiwa, q4 = 1e-7):
    # the FK check drops such a candidate
    needs_verify = True
    # ... only there: each step flags where it loses digits (``Lowerer.check_where``), and the
    # usual pose, away from those places, is solved without the check
    checks_where_flagged = True

    def applies(self, cl: "Classifier", s: int) -> bool:
        """Where 3.2.1 would refuse (registered before it): z_s ⊥ z_{s+1} meeting in a point, a
        wrist point that three joints move, every one of them turning."""
        from .p321 import isolation_failures

        return (len(cl.chains) > 3 and s + 3 < cl.n and cl.sh[s].relation == PERP and cl.sh[s].a_zero
                and not (cl.slides & set(range(s, cl.n))) and _fixed_wrist(cl, s)
                and bool(isolation_failures(cl, s)))

    def classify(self, cl: "Classifier", s: int) -> int:
        facts = (f"alpha{s + 1} = ±90° and a{s + 1} = 0 (z{s + 1} and z{s + 2} meet in a point)",
                 f"the wrist point fixed after joint {s + 3}" + (f" (a{s + 4} = 0" if s + 3 < cl.n - 1 else "")
                 + (f", a = d = 0 for joints {s + 5}..{cl.n - 1})" if s + 4 < cl.n - 1 else
                    (")" if s + 3 < cl.n - 1 else "")))
        cl.steps.append(Step(self.id, 1, j1([s + 2]), 2, facts=facts,
                             note=f"θ{s + 3} from the distance of the wrist point to the shoulder point",
                             data=S1Data(s, "elbow")))
        cl.steps.append(Step(self.id, 1, j1([s]), 2, note=f"θ{s + 1} from the translation along axis {s + 2}",
                             data=S1Data(s, "axial")))
        cl.steps.append(Step(self.id, 1, j1([s + 1]), 1, note=f"θ{s + 2} from the direction about axis {s + 2}",
                             data=S1Data(s, "turn")))
        return s + 3

    def lower(self, lw: "Lowerer", step: Step) -> None:
        import sympy as sp

        from ...codegen.lower import LoweringError, lin_cs, reduce_trig
        from ...robot.symbolic import dh_inv

        s0, W, part = step.data.start, lw.W, step.data.part
        d, a, al = lw.rows[s0]
        if part == "elbow":
            # S = (0, 0, d_s) in the reduced base frame; W − S in frame s is the chain's point
            K, unknowns = lw.chain_point(s0 + 1, lw.n - 1)
            pairs = [(unknowns[i], unknowns[i + 1]) for i in range(0, len(unknowns), 2)]
            c, s = sp.Symbol(f"_c{s0 + 2}"), sp.Symbol(f"_s{s0 + 2}")
            dist = reduce_trig(sum(x**2 for x in K), pairs)
            A, B, K0 = lin_cs(dist, c, s, f"S.1 at joint {s0 + 3}")
            if (A.free_symbols | B.free_symbols | K0.free_symbols) & set(unknowns):
                raise LoweringError(f"S.1 at joint {s0 + 3}: the distance to the shoulder depends on another joint: "
                                    f"{dist}")
            r2 = lw.assign(f"sd{s0 + 3}", W[0] ** 2 + W[1] ** 2 + (W[2] - sp.Float(d) if d else W[2]) ** 2,
                           "the wrist point's squared distance to the shoulder point")
            lw.cs[s0 + 2] = lw.solve2(f"{s0 + 3}", A, B, r2 - K0,
                                      f"θ{s0 + 3} by S.1: A cos θ + B sin θ = C, the distance", lw.hint([(s0 + 2, 1)]))
            _flag(lw, f"{s0 + 3}", "near the stretched (or folded) elbow")
            lw.theta[s0 + 2] = lw.angle[lw.cs[s0 + 2][0]]
        elif part == "axial":  # as 3.2.1: (A_s⁻¹ W)_z = K, K now known
            K, unknowns = lw.chain_point(s0 + 1, lw.n - 1)
            if K[2].free_symbols & set(unknowns):
                raise LoweringError(f"S.1 at joint {s0 + 1}: the wrist point moves along axis {s0 + 2}: {K[2]}")
            c, s = sp.Symbol("_c"), sp.Symbol("_s")
            A, B, K0 = lin_cs((dh_inv(c, s, d, a, al) * W)[2] - K[2], c, s, f"S.1 at joint {s0 + 1}")
            lw.cs[s0] = lw.solve2(f"{s0 + 1}", A, B, -K0, f"θ{s0 + 1} by S.1: A cos θ + B sin θ = C",
                                  lw.hint([(s0, 1)]))
            _flag(lw, f"{s0 + 1}", "near a double root")
            lw.theta[s0] = lw.angle[lw.cs[s0][0]]
        else:  # the turn about axis s+1: W's x, y in frame s are Rotz(θ) v
            K, unknowns = lw.chain_point(s0 + 1, lw.n - 1)
            c, s = unknowns[0], unknowns[1]
            A0, B0, C0 = lin_cs(K[0], c, s, f"S.1 at joint {s0 + 2}")
            A1, B1, C1 = lin_cs(K[1], c, s, f"S.1 at joint {s0 + 2}")
            if (sp.expand(A1 + B0) != 0 or sp.expand(B1 - A0) != 0 or sp.expand(C0) != 0 or sp.expand(C1) != 0
                    or set(unknowns[2:]) & (A0.free_symbols | B0.free_symbols)):
                raise LoweringError(f"S.1 at joint {s0 + 2}: the wrist point does not turn about axis {s0 + 2}: {K}")
            from ...codegen.ir import Select

            n = f"{s0 + 2}"
            u = dh_inv(*lw.cs[s0], d, a, al) * W
            ux = lw.assign(f"tu{n}x", u[0], f"θ{n} by S.1: the wrist point's direction about axis {n}")
            uy = lw.assign(f"tu{n}y", u[1])
            vx, vy = lw.assign(f"tv{n}x", A0), lw.assign(f"tv{n}y", -B0)
            # u = Rotz(θ) v in the plane normal to the axis: (c, s) · |v|² = (u · v, v × u). Over |v|
            # (|u| long, as short as the wrist point is near the axis), so that the test for a free
            # angle compares a length with the size: θ is free where the wrist point is on the axis
            rv = lw.assign(f"tr{n}", sp.sqrt(vx**2 + vy**2))
            rvs = sp.Symbol(f"trs{n}")
            lw.nodes.append(Select(rvs, rv > sp.Float(lw.tol.unit * lw.scale), rv, sp.Integer(1), usual=True))
            chk = sp.Symbol(f"chk{n}")
            lw.nodes.append(Select(chk, rv <= sp.Float(NEAR * lw.scale), sp.Integer(1), sp.Integer(0),
                                   "the wrist point near the axis: checked by FK", usual=False))
            lw.check_where.append(chk)
            lw.cs[s0 + 1] = lw.unit(n, (ux * vx + uy * vy) / rvs, (uy * vx - ux * vy) / rvs, lw.hint([(s0 + 1, 1)]),
                                    scale=lw.scale)
            lw.theta[s0 + 1] = lw.angle[lw.cs[s0 + 1][0]]


# where the steps lose digits: an equation's two roots within about NEAR rad (sin β ≤ NEAR), or the
# wrist point within NEAR of the robot's size from the shoulder's second axis (measured on the
# iiwa: 6e-8 m off at β = 2e-7 without the check, 3e-12 m at 1e-4)
NEAR = 1e-3


def _flag(lw: "Lowerer", name: str, why: str) -> None:
    """Flag solve2's equation ``name`` where its two roots are within NEAR: checked by FK there."""
    import sympy as sp

    from ...codegen.ir import Select

    r = lw.roots[name]
    chk = sp.Symbol(f"chk{name}")
    lw.nodes.append(Select(chk, r.d <= sp.Float(NEAR) * r.rho, sp.Integer(1), sp.Integer(0),
                           f"{why}: checked by FK", usual=False))
    lw.check_where.append(chk)


S1 = ShoulderElbow()
