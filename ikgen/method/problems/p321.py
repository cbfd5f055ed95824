"""Basic problem 3.2.1 (also 3.2.3): one leading joint from the translation of the wrist point."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..plan import Step, StepData
from ..structure import PERP
from .base import TranslationProblem, j1, no_slide, turning_last, zero_rows

if TYPE_CHECKING:
    from ...codegen.lower import Lowerer
    from ..classify import Classifier


@dataclass(frozen=True)
class P321Data(StepData):
    start: int  # the robot is reduced to joints start..n-1 (0-based); the step solves θ_{start+1}


class Problem321(TranslationProblem):
    id = "3.2.1"
    Data = P321Data

    def applies(self, cl: "Classifier", s: int) -> bool:
        return len(cl.chains) > 3 and cl.sh[s].relation == PERP

    def classify(self, cl: "Classifier", s: int) -> int:
        """Basic problem 3.2.1 (also 3.2.3): z_s ⊥ z_{s+1} ∥ ... ∥ z_m ⊥ z_g^a, then a = d = 0.

        Why: in the frame after joint s, the component of the wrist point along axis s+1 must not
        depend on the later joints. Joints s+1..m are parallel to axis s+1, so their a-terms lie
        in the plane normal to it and their d-terms add constants. Joint g = m+1 has its axis
        perpendicular to axis s+1, so its d-term lies in that plane; its a-term would swing out of
        it with theta_g, hence a_g = 0. Any later row (before the decoupled last) would move the
        point out of the plane, hence a = d = 0 there. Then
        n_s (px sin θ_s − py cos θ_s) = Σ ±d, Equation 14 with two branches.
        """
        sh = cl.sh
        last = cl.n - 1  # decoupled: its row never matters for the wrist point O_{n-1}
        m = s + 1
        while m < last and sh[m].parallel:
            m += 1
        no_slide(cl, range(s + 1, m + 1), f"joint {s + 1} by 3.2.1",
                 "it would slide the wrist point along the axis the equation projects on")
        no_slide(cl, range(m + 2, last), f"joint {s + 1} by 3.2.1", "it would move the wrist point")
        turning_last(cl, f"joint {s + 1} by 3.2.1")
        facts = [f"alpha{s + 1} = ±90° (z{s + 1} ⊥ z{s + 2})"]
        if m > s + 1:
            facts.append(f"z{s + 2} ∥ ... ∥ z{m + 1}")
        if m < last:
            g = m + 1
            facts.append(f"alpha{m + 1} = ±90° (z{m + 1} ⊥ z{g + 1})")
            bad = []
            if g < last and not sh[g].a_zero:
                bad.append(f"a{g + 1}")
            bad += [f"a{k + 1}/d{k + 1}" for k in zero_rows(cl, g + 1, last)]
            if bad:
                raise cl.fail(
                    f"joint {s + 1} cannot be isolated from the translation: {', '.join(bad)} must be 0 "
                    f"(they move the wrist point along axis {s + 2} as the later joints turn)",
                    range(s, cl.n),
                )
            if g < last:
                facts.append(f"a{g + 1} = 0")
            if g + 1 < last:
                facts.append(f"a = d = 0 for joints {g + 2}..{last}")
        dsum = "+".join(f"d{k + 1}" for k in range(s + 1, m + 1)) or "0"
        cl.steps.append(
            Step(self.id, 1, j1([s]), 2, facts=tuple(facts), note=f"D = {dsum}", data=P321Data(s))
        )
        return s + 1

    def lower(self, lw: "Lowerer", step: Step) -> None:
        """The wrist point's component along axis s0+2, in the frame after joint s0+1, is a
        constant K: (A_{s0}^{-1} W)_z = K, linear in cos θ, sin θ (Equation 14)."""
        import sympy as sp

        from ...codegen.lower import LoweringError, lin_cs
        from ...robot.symbolic import dh_inv

        s0, W = step.data.start, lw.W
        K, unknowns = lw.chain_point(s0 + 1, lw.n - 1)
        if K[2].free_symbols & set(unknowns):
            raise LoweringError(f"3.2.1 at joint {s0 + 1}: the wrist point moves along axis {s0 + 2}: {K[2]}")
        c, s = sp.Symbol("_c"), sp.Symbol("_s")
        d, a, al = lw.rows[s0]
        lhs = (dh_inv(c, s, d, a, al) * W)[2]
        A, B, K0 = lin_cs(lhs - K[2], c, s, f"3.2.1 at joint {s0 + 1}")
        lw.cs[s0] = lw.solve2(f"{s0 + 1}", A, B, -K0, f"θ{s0 + 1} by 3.2.1: A cos θ + B sin θ = C",
                              lw.hint([(s0, 1)]))
        lw.theta[s0] = lw.angle[lw.cs[s0][0]]


P321 = Problem321()
