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


def _run_end(cl: "Classifier", s: int) -> int:
    """The last joint m of the run of axes parallel to axis s+1 (0-based): z_{s+1} ∥ ... ∥ z_m."""
    m = s + 1
    while m < cl.n - 1 and cl.sh[m].parallel:
        m += 1
    return m


def isolation_failures(cl: "Classifier", s: int) -> list[str]:
    """The lengths that keep 3.2.1 from isolating joint s (0-based) from the translation: a_g and
    the rows after it that must be 0 (``Problem321.classify``); [] where it isolates it."""
    last = cl.n - 1
    m = _run_end(cl, s)
    if m >= last:
        return []
    g = m + 1
    bad = [f"a{g + 1}"] if g < last and not cl.sh[g].a_zero else []
    return bad + [f"a{k + 1}/d{k + 1}" for k in zero_rows(cl, g + 1, last)]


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
        m = _run_end(cl, s)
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
            bad = isolation_failures(cl, s)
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
        hint = lw.hint([(s0, 1)])
        if sp.expand(K0) == 0:  # the wrist point can sit on axis s0+1, where θ is free
            reach = _free_reach(lw, s0)
            if reach is not None:

                rr = lw.assign(f"frr{s0 + 1}", A**2 + B**2)
                hint = _nearest_reaching(lw, f"{s0 + 1}", reach, hint, rr <= sp.Float((lw.tol.reach * lw.scale) ** 2))
        lw.cs[s0] = lw.solve2(f"{s0 + 1}", A, B, -K0, f"θ{s0 + 1} by 3.2.1: A cos θ + B sin θ = C", hint)
        lw.theta[s0] = lw.angle[lw.cs[s0][0]]


# Newton steps (each at most FREE_STEP rad) a free θ takes towards the later planar step's reach
FREE_ITERATIONS = 8
FREE_STEP = 0.5


def _free_reach(lw: "Lowerer", s0: int):
    """Where θ_{s0+1} is free (the wrist point on its axis) and the rest of the plan is the
    rotation of three sub-chains (3.3.1) and a planar two-link step (3.4.2): the planar step's
    target and reach as functions of θ = (c, s) for each wrist branch, ([((qx, qy), lo, hi) for sg =
    +1, -1], sin Φ2) with c, s the symbols ``_cfr``, ``_sfr`` and sin Φ2 the symbol ``_sqfr`` in q
    (lo ≤ |q|² ≤ hi the two links' reach); None for any other plan."""
    import sympy as sp

    from ...robot.symbolic import dh_inv
    from .planar import reach_band
    from .rotation import _left

    steps = lw.plan.steps
    i = next(k for k, st in enumerate(steps) if st.problem == "3.2.1" and st.data.start == s0)
    rest = steps[i + 1:]
    if [st.problem for st in rest] != ["3.3.1", "3.4.2"] or rest[0].data.start != s0 + 1:
        return None
    c, s = sp.Symbol("_cfr"), sp.Symbol("_sfr")
    d, a, al = lw.rows[s0]
    T1 = sp.expand(dh_inv(c, s, lw.row_d(s0), a, al) * lw.T)
    saved = (lw.chains, getattr(lw, "p_base", None), getattr(lw, "E", None))
    lw.chains = [list(ch) for ch in rest[0].data.chains]
    try:
        E = [lw.chain_end(ch)[0] for ch in lw.chains]
        R = sp.Matrix(T1[:3, :3]) * E[-1].T
        s1, s2 = int(sp.sign(E[0][2, 1])), int(sp.sign(E[1][2, 1]))
        sq = sp.Symbol("_sqfr")  # sin Φ2 ≥ 0, a symbol: its expression is the last item
        lw.subchain_frames(T1)
        chain = list(rest[1].data.chain)
        last = [(k, len(ch) - 1) for k, ch in enumerate(lw.chains)]
        out = []
        for sg in (1, -1):
            cs1 = (sg * s2 * R[0, 2] / sq, sg * s2 * R[1, 2] / sq)
            cs2 = (-s1 * s2 * R[2, 2], sg * sq)
            x3, y3 = _left(cs1, cs2, E, R)
            n3 = sp.sqrt(x3**2 + y3**2)
            with lw.assuming({last[0]: cs1, last[1]: cs2, last[2]: (x3 / n3, y3 / n3)}):
                band = reach_band(lw, chain)
            if band is None:
                return None
            qx, qy, lo, hi = band
            out.append(((qx, qy), lo, hi))
        return out, sp.sqrt(sp.expand(R[0, 2] ** 2 + R[1, 2] ** 2))
    finally:
        lw.chains, lw.p_base, lw.E = saved


def _nearest_reaching(lw: "Lowerer", name: str, reach, hint, when):
    """A free θ (where ``when`` holds) taken where the later planar step reaches: from the hint,
    up to FREE_ITERATIONS Newton steps on |q|² (``_free_reach``) towards its reach for each wrist
    branch, and of the values that reach, the nearest the hint; the hint where none does. Bounded,
    straight-line code: the reach as a function of θ is no interval of one cosine here (the wrist's
    Φ1 is the direction of a vector that turns with θ)."""
    import sympy as sp

    from ...codegen.ir import Select

    cf, sf, sq = sp.Symbol("_cfr"), sp.Symbol("_sfr"), sp.Symbol("_sqfr")
    reach, sq_of = reach
    dsq = sp.diff(sq_of, cf) * (-sf) + sp.diff(sq_of, sf) * cf
    hc, hs = lw.assign(f"fhc{name}", hint[0]), lw.assign(f"fhs{name}", hint[1])
    x, y = sp.Symbol(f"fx{name}"), sp.Symbol(f"fy{name}")
    with lw.block(when, {x: hc, y: hs}, "free: θ where the planar step reaches, nearest its hint"):
        best = None
        for b, (q, lo, hi) in enumerate(reach):
            dq = [sp.diff(e, cf) * (-sf) + sp.diff(e, sf) * cf + sp.diff(e, sq) * dsq.xreplace({sq_of: sq}) for e in q]
            c, s = hc, hs
            for it in range(FREE_ITERATIONS):
                sub = {cf: c, sf: s}
                # (kept off 0: where the wrist is singular as well, no step is taken)
                sub[sq] = lw.assign(f"fq{name}_{b}{it}", sp.Max(sq_of.xreplace(sub), sp.Float(lw.tol.sq_floor), evaluate=False))
                qv = [lw.assign(f"fq{name}_{b}{it}{'xy'[i]}", e.xreplace(sub)) for i, e in enumerate(q)]
                fv = lw.assign(f"ff{name}_{b}{it}", qv[0] ** 2 + qv[1] ** 2)
                dv = lw.assign(f"fd{name}_{b}{it}", 2 * sum(v * e.xreplace(sub) for v, e in zip(qv, dq)))
                fc = sp.Min(sp.Max(fv, sp.Float(lo), evaluate=False), sp.Float(hi), evaluate=False)
                step = sp.Symbol(f"fn{name}_{b}{it}")
                lw.nodes.append(Select(step, sp.Or(sp.Eq(fc, fv), sp.Eq(dv, 0)), sp.Integer(0),
                                       sp.Min(sp.Max((fc - fv) / dv, -FREE_STEP, evaluate=False), FREE_STEP,
                                              evaluate=False)))
                c, s = (lw.assign(f"fc{name}_{b}{it}", c * sp.cos(step) - s * sp.sin(step)),
                        lw.assign(f"fs{name}_{b}{it}", s * sp.cos(step) + c * sp.sin(step)))
            sub = {cf: c, sf: s}
            sub[sq] = lw.assign(f"fq{name}_{b}", sp.Max(sq_of.xreplace(sub), sp.Float(lw.tol.sq_floor), evaluate=False))
            fv = lw.assign(f"ff{name}_{b}", sum(e.xreplace(sub) ** 2 for e in q))
            # (within what the planar step's own slack takes: REACH_EPS × the size on its C, which
            # |q|² moves by 1/(2 |a1|) or more)
            slack = lw.tol.reach * lw.scale * (hi**0.5 - lo**0.5) / 2
            ok = sp.And(fv >= sp.Float(lo - slack), fv <= sp.Float(hi + slack))
            near = lw.assign(f"fk{name}_{b}", c * hc + s * hs)  # cos of the distance from the hint
            if best is None:
                best = (ok, c, s, near)
                continue
            ok0, c0, s0, near0 = best
            take = sp.Symbol(f"ft{name}")
            lw.nodes.append(Select(take, sp.And(ok, sp.Or(sp.Not(ok0), near > near0)), sp.Integer(1), sp.Integer(0)))
            for v, e1, e0, h in ((x, c, c0, hc), (y, s, s0, hs)):  # (the hint where neither reaches)
                keep = sp.Symbol(f"{v}o")
                lw.nodes.append(Select(keep, ok0, e0, h))
                lw.set_output(v, sp.Piecewise((e1, sp.Eq(take, 1)), (keep, True)))
    return x, y


P321 = Problem321()
