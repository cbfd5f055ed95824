"""Basic problems 3.3.1 and 3.3.2: the sub-chain sums from the rotation (type 2).

Once the robot reduced to its unsolved joints has three sub-chains or fewer (runs of parallel
axes, perpendicular to each other), its rotation is R = Π_k Rotz(Φ_k) E_k (Equations 11, 29,
31): three sums by 3.3.1 (Equation 30, two branches), two or one by 3.3.2 (Equation 32).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..plan import Step, StepData
from .base import RotationProblem, j1

if TYPE_CHECKING:
    from ...codegen.lower import Lowerer
    from ..classify import Classifier


@dataclass(frozen=True)
class RotationData(StepData):
    start: int  # the robot is reduced to joints start..n-1 (0-based)
    chains: tuple[tuple[int, ...], ...]  # its sub-chains (runs of parallel axes), 0-based joints


class Rotation(RotationProblem):
    """The rotation of ``len(notes)`` possible sub-chain counts (the keys of ``notes``)."""

    Data = RotationData

    def __init__(self, id: str, notes: dict[int, str], branches: int) -> None:
        self.id = id
        self.notes = notes  # sub-chain count -> the step's note
        self.branches = branches

    def applies(self, cl: "Classifier", s: int) -> bool:
        return len(cl.chains) in self.notes

    def classify(self, cl: "Classifier", s: int) -> None:
        """Never refuses: any one to three sub-chains have their sums in closed form (the slides
        inside them are P.3's to check)."""
        chains = cl.chains
        facts = []
        for c in chains[:-1]:
            facts.append(f"alpha{c[-1] + 1} = ±90° (z{c[-1] + 1} ⊥ z{c[-1] + 2})")
        for c in chains:
            if len(c) > 1:
                facts.append("z" + " ∥ z".join(str(k + 1) for k in c))
        turning = [cl.turning(c) for c in chains]
        solved = tuple(c[0] for c in turning if len(c) == 1)
        cl.steps.append(
            Step(self.id, 2, j1(solved), self.branches,
                 sums=tuple(j1(c) for c in turning if len(c) > 1), facts=tuple(facts), note=self.notes[len(chains)],
                 data=RotationData(s, tuple(tuple(c) for c in chains)))
        )

    def lower(self, lw: "Lowerer", step: Step) -> None:
        """R = Π_k Rotz(Φ_k) E_k (Equations 11, 29, 31): the chain sums Φ_k from the target's
        rotation; then the sub-chains' positions for the type-3 steps (Equation 33)."""
        import sympy as sp

        from ...codegen.ir import Reject
        from ...robot.symbolic import rotz

        T = lw.T
        lw.chains = [list(c) for c in step.data.chains]
        chains = lw.chains
        nc = len(chains)
        E = [lw.chain_end(c)[0] for c in chains]
        R = sp.Matrix(T[:3, :3]) * E[-1].T
        lw.comment(f"rotation step ({step.problem}): R = Π Rotz(Φk) Rotx(αk)")
        Rn = [[lw.assign(f"m{i + 1}{j + 1}", sp.expand(R[i, j])) for j in range(3)] for i in range(3)]
        Rm = sp.Matrix(Rn)
        names = [f"{lw.cname(c)}" for c in chains]
        if nc == 1:
            cs = lw.unit(names[0], Rm[0, 0], Rm[1, 0], lw.hint_chain(0), "Φ1 from R = Rotz(Φ1)")
            _set_sum(lw, 0, cs)
        elif nc == 2:
            s1 = int(sp.sign(E[0][2, 1]))
            # third column of Rotz(Φ1) X1 Rotz(Φ2) is (s1 sinΦ1, -s1 cosΦ1, 0)
            cs1 = lw.unit(names[0], -s1 * Rm[1, 2], s1 * Rm[0, 2], "reject", "Φ1 from the third column")
            _set_sum(lw, 0, cs1)
            M = (rotz(*cs1) * E[0]).T * Rm
            cs2 = lw.unit(names[1], sp.expand(M[0, 0]), sp.expand(M[1, 0]), lw.hint_chain(1), "Φ2 = what is left")
            _set_sum(lw, 1, cs2)
        else:
            s1 = int(sp.sign(E[0][2, 1]))
            s2 = int(sp.sign(E[1][2, 1]))
            # Rotz(a) X1 Rotz(b) X2 Rotz(c): third column (s2 sb ca, s2 sb sa, -s1 s2 cb)
            cb = lw.assign(f"c{names[1]}", -s1 * s2 * Rm[2, 2], "Φ2 from the third column (Equation 30)")
            sq = lw.assign(f"sq{names[1]}", sp.sqrt(Rm[0, 2] ** 2 + Rm[1, 2] ** 2))
            # The solution with sin Φ2 >= 0 first; the other is (Φ1 + π, −Φ2, Φ3 + π), the same
            # rotation, so its angles need no atan2 of their own.
            ap2 = lw.assign(f"a{names[1]}p", sp.atan2(sq, cb))
            free = _free_sum(lw, step, names[0], (cb, sq), T, Rm)
            what = "keeps its hint value" if free is None else "is the value above"
            cs1 = lw.unit(f"{names[0]}p", s2 * Rm[0, 2], s2 * Rm[1, 2], free or lw.hint_chain(0),
                          f"Φ1 (singular when sin Φ2 = 0: Φ1 {what}, Φ3 takes the rest)", eps=lw.tol.sing, norm=sq)
            # (not from R's third row, which Rotz(Φ1) leaves alone: near sin Φ2 = 0 its entries are
            # small and their round-off would cost up to 1e-16 / sin Φ2 rad in Φ3)
            cs3 = lw.unit(f"{names[2]}p", *_left(cs1, (cb, sq), E, Rm), lw.hint_chain(2), "Φ3 = what is left")
            axial = _axial(lw, E, Rm, T) if free is None else None
            sg = lw.branch("the two wrist solutions (sin Φ2 >= 0, and its mirror)")
            if axial is None:
                lw.nodes.append(Reject(sp.And(sg < 0, sq <= sp.Float(lw.tol.sing)), "singular wrist: one solution"))
            sb = lw.assign(f"s{names[1]}", sg * sq)
            lw.angle[cb] = lw.assign(f"a{names[1]}", sg * ap2)
            m1, m3 = _mirror(lw, names[0], cs1, sg), _mirror(lw, names[2], cs3, sg)
            if free is not None:
                m1, m3 = _into_band(lw, step, names, (m1, m3), (cb, sb), sq, E, Rm, T)
            if axial is not None:
                m1, m3 = _onto_axial(lw, names, axial, (m1, m3), (cb, sb), sq, sg, E, Rm)
            _set_sum(lw, 0, m1)
            _set_sum(lw, 1, (cb, sb))
            _set_sum(lw, 2, m3)
            if free is None and axial is None:  # Φ1 keeps its hint: a later step may choose it
                lw.wrist = SingularWrist(names, sq, cb, sb, E, Rm)
        lw.setup_subchains(T)


@dataclass
class SingularWrist:
    """A 3.3.1 rotation whose Φ1 keeps its hint where sin Φ2 = 0 (no closed-form band at the
    rotation step): what ``free_sum_into_reach`` needs to choose it later."""

    names: list
    sq: object  # sin Φ2 ≥ 0
    cb: object  # cos Φ2
    sb: object  # this branch's sin Φ2
    E: list
    Rm: object


def free_sum_into_reach(lw: "Lowerer", k: int) -> None:
    """At a planar two-link step (3.4.2) on chain k, after projected steps (3.4.3-3.4.6) solved
    other chains' angles: where the wrist is singular (sin Φ2 = 0, Φ1 free, Φ3 what the rotation
    leaves of it) and the rotation step could not yet choose Φ1, choose it now, nearest its hint
    among the values for which this step reaches. It can when the angles solved in between do not
    depend on Φ1 there (their equations, at sin Φ2 = 0, do not involve it) and the step's target
    is q = K + c U + s W in Φ1 = (c, s): the reach is then a band of one cosine (``_band``'s first
    case, ``Lowerer.nearest_in_band``). Φ1 and Φ3 are replaced in ``lw.phi``; nothing is emitted for
    any other plan."""
    import sympy as sp

    from ...codegen.ir import Select
    from ...codegen.lower import LoweringError, lin_cs, reduce_trig

    w = getattr(lw, "wrist", None)
    if w is None or len(lw.chains) != 3:
        return
    c, s = sp.Symbol("_cfs"), sp.Symbol("_sfs")
    last = [(i, len(ch) - 1) for i, ch in enumerate(lw.chains)]
    singular = _singular_sums(lw, (c, s), w.cb, w.Rm)
    pairs, signs = ((c, s),), (w.cb,)
    # the angles solved since the rotation: each by a projected equation that must not involve Φ1
    for st in lw.plan.steps:
        if st.problem not in ("3.4.3", "3.4.4", "3.4.5", "3.4.6"):
            continue
        kk, x = lw.chains.index(list(st.data.chain)), lw.chains.index(list(st.data.proj))
        if (kk, 0) not in lw.phi:
            continue
        cq, sq_ = sp.Symbol("_cpq"), sp.Symbol("_spq")
        with lw.assuming({**singular, (kk, 0): (cq, sq_)}):
            q, _ = lw.position_in(x)
        try:
            A, B, K0 = lin_cs(q[2], cq, sq_, "projected")
        except LoweringError:
            return
        if any(reduce_trig(e, pairs, signs).has(c, s) for e in (A, B, K0)):
            return
    band = _singular_band(lw, lw.chains[k], w.cb, w.Rm)
    if band is None:
        return
    m1 = lw.phi[last[0]]
    when = w.sq <= sp.Float(lw.tol.sing)
    c1, s1 = lw.nearest_in_band(f"{w.names[0]}s", *band, m1,
                                "singular wrist: Φ1 nearest its hint among the values this step can reach",
                                when=when)
    a1 = sp.Symbol(f"a{w.names[0]}s")
    lw.nodes.append(Select(a1, when, sp.atan2(s1, c1), lw.angle[m1[0]]))
    lw.angle[c1] = a1
    m3 = _what_is_left(lw, f"{w.names[2]}s", when, (c1, s1), lw.phi[last[2]], (w.cb, w.sb), w.E, w.Rm)
    _set_sum(lw, 0, (c1, s1))
    _set_sum(lw, 2, m3)
    lw.wrist = None


# The search for a free Φ1 that a projected equation and a later planar step both depend on:
# values evenly around the circle from the hint; where one reaches, halvings that move it
# towards the hint; where none does, a golden-section search of the miss around the best one.
# The values of Φ1 that reach can be an arc of 0.002 rad (measured: 0.2 to 59 % of the circle);
# fourteen golden steps narrow the search from two spacings to 0.0013 rad.
FREE_SAMPLES = 8
FREE_HALVINGS = 3
FREE_GOLDEN = 14


def free_sum_before_projected(lw: "Lowerer", proj: Step) -> None:
    """Before a projected step (3.4.3-3.4.6) solves the first sub-chain's first joint from an
    equation that involves Φ1 at sin Φ2 = 0, with the planar step (3.4.2) on another sub-chain
    (z1 ∥ z2 ⊥ z3 ∥ z4 ∥ z5 ⊥ z6: 3.3.1, 3.4.4, 3.4.2), where the wrist is singular: both that
    equation's roots and the planar step's target are functions of Φ1, and the values where both
    exist are no band of one cosine. Φ1 is the first of FREE_SAMPLES values, in order of distance
    from its hint, where the equation has a root whose planar step reaches, moved towards the
    hint by FREE_HALVINGS bisections with the value before it (the hint itself where it reaches);
    where none reaches, the first value that does in a golden-section search (FREE_GOLDEN steps)
    for the least miss between the neighbours of the sample that missed least; kept at its hint
    where that finds none. Φ3 is what the rotation leaves of Φ1. Nothing is emitted for other
    plans; the search runs only at sin Φ2 = 0."""
    import math

    import sympy as sp

    from ...codegen.ir import Select
    from ...codegen.lower import LoweringError, lin_cs, reduce_trig
    from .planar import reach_band

    w = getattr(lw, "wrist", None)
    chains = lw.chains
    if w is None or len(chains) != 3 or list(proj.data.chain) != chains[0] or len(chains[0]) != 2:
        return
    planar = [st for st in lw.plan.steps if st.problem == "3.4.2" and list(st.data.chain) != chains[0]]
    if not planar:
        return
    k = chains.index(list(planar[0].data.chain))
    x = chains.index(list(proj.data.proj))
    c, s = sp.Symbol("_cfs"), sp.Symbol("_sfs")
    c0, s0 = sp.Symbol("_c0_0"), sp.Symbol("_s0_0")  # θ1 unknown, as position_in names it
    singular = _singular_sums(lw, (c, s), w.cb, w.Rm)
    pairs, signs = ((c, s),), (w.cb,)
    # the projected equation A cos θ1 + B sin θ1 = C as its step derives it, in Φ1 = (c, s)
    with lw.assuming(singular):
        q, unknown = lw.position_in(x)
    if any((kk, t) != (0, 0) and not (kk == x and sp.expand(v[2]) == 0) for kk, t, v in unknown):
        return
    rhs = sum((v[2] for kk, t, v in unknown if (kk, t) == (0, 0)), sp.Integer(0))
    try:
        A, B, K0 = (reduce_trig(e, pairs, signs) for e in lin_cs(rhs, c0, s0, "projected"))
    except LoweringError:
        return
    C = reduce_trig(q[2] - K0, pairs, signs)
    if not any(e.has(c, s) for e in (A, B, C)):
        return  # free_sum_into_reach chooses Φ1 at the planar step
    with lw.assuming({**singular, (0, 0): (c0, s0)}):
        band = reach_band(lw, chains[k])
    if band is None:
        return
    qx, qy, lo, hi = band
    if any(v.name.startswith("_") and v not in (c, s, c0, s0)
           for e in (A, B, C, qx, qy) for v in sp.sympify(e).free_symbols):
        return
    name = f"{w.names[0]}q"
    slack = lw.tol.reach * lw.scale * (hi**0.5 - lo**0.5) / 2
    tiny = sp.Float((lw.tol.reach * lw.scale) ** 4)
    when = w.sq <= sp.Float(lw.tol.sing)
    m1 = lw.phi[(0, len(chains[0]) - 1)]
    xo, yo, moved = sp.Symbol(f"c{name}"), sp.Symbol(f"s{name}"), sp.Symbol(f"m{name}")
    with lw.block(when, {xo: m1[0], yo: m1[1], moved: sp.Integer(0)},
                  "singular wrist: Φ1 where θ1 has a root whose planar step reaches, near its hint"):
        # each a polynomial in (c, s, c0, s0), its coefficients once: a value of Φ1 then costs a few flops
        A, B, C, qx, qy = (_in_coefficients(lw, f"k{name}{v}", e, (c, s, c0, s0))
                           for v, e in zip("ABCxy", (A, B, C, qx, qy)))

        def reaches(tag: str, cs):
            """Where Φ1 = cs: whether θ1's equation has a root whose planar step reaches, and by how
            much it misses (a length², 0 where it reaches)."""
            sub = {c: cs[0], s: cs[1]}
            a, b, h = (lw.assign(f"{v}{name}{tag}", e.xreplace(sub)) for v, e in (("A", A), ("B", B), ("C", C)))
            rr = lw.assign(f"r{name}{tag}", a**2 + b**2)
            disc = lw.assign(f"D{name}{tag}", rr - h**2)
            d = lw.assign(f"d{name}{tag}", sp.sqrt(sp.Max(disc, 0, evaluate=False)))
            inv = lw.assign(f"i{name}{tag}", 1 / sp.Max(rr, tiny, evaluate=False))
            ok, miss = [], []
            for b_, sg in ((0, 1), (1, -1)):
                ct = lw.assign(f"t{name}{tag}{b_}c", (a * h - sg * b * d) * inv)
                st = lw.assign(f"t{name}{tag}{b_}s", (b * h + sg * a * d) * inv)
                tsub = {**sub, c0: ct, s0: st}
                px = lw.assign(f"x{name}{tag}{b_}", qx.xreplace(tsub))
                py = lw.assign(f"y{name}{tag}{b_}", qy.xreplace(tsub))
                f = lw.assign(f"f{name}{tag}{b_}", px**2 + py**2)
                ok.append(sp.And(f >= sp.Float(lo - slack), f <= sp.Float(hi + slack)))
                miss.append(sp.Max(sp.Float(lo) - f, f - sp.Float(hi), 0, evaluate=False))
            v = lw.assign(f"v{name}{tag}", sp.Max(-disc, 0, evaluate=False) + sp.Min(*miss, evaluate=False))
            return sp.And(disc >= 0, rr > tiny, sp.Or(*ok)), v

        def turned(tag: str, cs, t: float):
            ct, st = sp.Float(math.cos(t)), sp.Float(math.sin(t))
            return (lw.assign(f"c{name}{tag}", cs[0] * ct - cs[1] * st),
                    lw.assign(f"s{name}{tag}", cs[1] * ct + cs[0] * st))

        def pick(name_, cond, new, old):
            return tuple(lw.assign(f"{v}{name_}", sp.Piecewise((n, cond), (o, True)))
                         for v, n, o in zip("csv", new, old))

        # samples at offsets 0, +δ, -δ, +2δ, ... from the hint
        step = 2 * math.pi / FREE_SAMPLES
        offsets = [0] + [sg * j for j in range(1, FREE_SAMPLES // 2 + 1) for sg in (1, -1)][:FREE_SAMPLES - 1]
        pts, oks = {}, []
        best = (m1[0], m1[1], sp.Float(math.inf))
        for i, j in enumerate(offsets):
            pts[j] = turned(f"_{i}", m1, step * j)
            ok, v = reaches(f"_{i}", pts[j])
            oks.append((j, ok))
            best = pick(f"{name}b{i}", v < best[2], (*pts[j], v), best)
        # the nearest sample that reaches (inside) and the one before it (outside)
        found = sp.Symbol(f"g{name}")
        last = (m1[0], m1[1], m1[0], m1[1], sp.Integer(0))
        for j, ok in reversed(oks):
            before = pts[j - 1 if j > 0 else j + 1 if j < 0 else 0]
            last = tuple(sp.Piecewise((n, ok), (o, True)) for n, o in zip((*pts[j], *before, sp.Integer(1)), last))
        ci, si, co, so, found = (lw.assign(f"{v}{name}", e) for v, e in zip(("cin", "sin", "cout", "sout", "g"), last))
        for h in range(FREE_HALVINGS):
            mx, my = ci + co, si + so
            r = lw.assign(f"n{name}{h}", 1 / sp.sqrt(sp.Max(mx**2 + my**2, tiny, evaluate=False)))
            cm, sm = lw.assign(f"c{name}m{h}", mx * r), lw.assign(f"s{name}m{h}", my * r)
            ok, _ = reaches(f"m{h}", (cm, sm))
            ci, si, co, so = (lw.assign(f"{v}{name}{h}", sp.Piecewise((n, ok), (o, True)))
                              for v, n, o in (("ci", cm, ci), ("si", sm, si), ("co", co, cm), ("so", so, sm)))
        hx, hy, hm = sp.Symbol(f"hc{name}"), sp.Symbol(f"hs{name}"), sp.Symbol(f"hm{name}")
        # none reaches: the values that reach lie in an arc narrower than the samples' spacing,
        # around a minimum of the miss; golden-section search for it between the best sample's
        # neighbours, taking the first value that reaches
        with lw.block(sp.Eq(found, 0), {hx: ci, hy: si, hm: found},
                      "no sample reaches: a golden-section search around the best one"):
            g = (math.sqrt(5) - 1) / 2
            L = 2 * step
            lo_end = turned("ga", best[:2], -step)
            x1, x2 = turned("g1", lo_end, (1 - g) * L), turned("g2", lo_end, g * L)
            (ok1, v1), (ok2, v2) = reaches("g1", x1), reaches("g2", x2)
            hit = pick(f"{name}h", ok2, (*x2, sp.Integer(1)), (m1[0], m1[1], sp.Integer(0)))
            hit = pick(f"{name}h0", ok1, (*x1, sp.Integer(1)), hit)
            for it in range(FREE_GOLDEN):
                L *= g
                left = lw.assign(f"l{name}{it}", sp.Piecewise((1, v1 < v2), (0, True)))
                a_ = turned(f"ga{it}", lo_end, (1 - g) * L)
                b_ = turned(f"gb{it}", x1, g * L)
                p = pick(f"{name}p{it}", sp.Eq(left, 1), a_, b_)
                okp, vp = reaches(f"p{it}", p)
                hit = pick(f"{name}h{it + 1}", sp.And(okp, sp.Eq(hit[2], 0)), (*p, sp.Integer(1)), hit)
                # the bracket's left end and its two probes, as the comparison left them
                lo_end, (*x1, v1), (*x2, v2) = (pick(f"{name}e{it}", sp.Eq(left, 1), lo_end, x1),
                                                pick(f"{name}u{it}", sp.Eq(left, 1), (*p, vp), (*x2, v2)),
                                                pick(f"{name}w{it}", sp.Eq(left, 1), (*x1, v1), (*p, vp)))
            lw.set_output(hm, hit[2])
            lw.set_output(hx, hit[0])
            lw.set_output(hy, hit[1])
        lw.set_output(moved, hm)
        lw.set_output(xo, hx)
        lw.set_output(yo, hy)
    a1 = sp.Symbol(f"a{name}")
    lw.nodes.append(Select(a1, sp.Eq(moved, 1), sp.atan2(yo, xo), lw.angle[m1[0]]))
    lw.angle[xo] = a1
    m3 = _what_is_left(lw, f"{w.names[2]}q", sp.Eq(moved, 1), (xo, yo), lw.phi[(2, len(chains[2]) - 1)],
                       (w.cb, w.sb), w.E, w.Rm)
    _set_sum(lw, 0, (xo, yo))
    _set_sum(lw, 2, m3)
    lw.wrist = None


def _in_coefficients(lw: "Lowerer", name: str, expr, gens):
    """``expr`` as a polynomial in ``gens`` whose coefficients are assigned once (``name``0, 1, ...)."""
    import sympy as sp

    poly = sp.Poly(sp.expand(expr), *gens)
    return sum((lw.assign(f"{name}{i}", coeff) * sp.Mul(*(g**p for g, p in zip(gens, powers)))
                for i, (powers, coeff) in enumerate(poly.terms())), sp.Integer(0))


def _axial(lw: "Lowerer", E, Rm, T):
    """For a planar two-link step (3.4.2) on the middle sub-chain after a first sub-chain of one
    turning joint (arms of five joints: the youBot, SO-100): the component of that step's target
    along its own axis, which must vanish, as g(c, s, cb, sb) of Φ1 = (c, s) and Φ2 = (cb, sb), with
    Φ3 what the rotation leaves. The rotation fixes Φ1 only through sin Φ2, so at Φ2 = 0 or π (not a
    singular configuration of such an arm) the position must fix it: g = 0 is then A cos Φ1 + B sin
    Φ1 = C, two roots. (g, (c, s), (cb, sb)) with symbols for the pairs, or None for any other plan."""
    import sympy as sp

    chains = lw.chains
    if len(chains[0]) != 1 or lw.prism(chains[0][0]):
        return None
    if not any(st.problem == "3.4.2" and list(st.data.chain) == chains[1] for st in lw.plan.steps):
        return None
    c, s, cb, sb = (sp.Symbol(f"_{v}") for v in ("cax", "sax", "cbax", "sbax"))
    last = [(k, len(ch) - 1) for k, ch in enumerate(chains)]
    lw.subchain_frames(T)
    with lw.assuming({last[0]: (c, s), last[1]: (cb, sb), last[2]: _left((c, s), (cb, sb), E, Rm)}):
        q, unknown = lw.position_in(1)
    if any(k != 1 or sp.expand(v[2]) != 0 for k, _, v in unknown):
        return None
    g = sp.expand(q[2])
    if not (g.has(c) or g.has(s)):
        return None
    return g, (c, s), (cb, sb)


def _onto_axial(lw: "Lowerer", names, axial, sums, cs2, sq, sg, E, Rm):
    """This branch's Φ1 and Φ3 where the rotation fixes Φ1 only loosely (``_axial``): at Φ2 = 0 or
    π, the root of g = 0 that the branch's sign picks (both branches run there); near it (sin Φ2
    below LOOSE), Φ1 turned by one Newton step onto g = 0 when that turns the rotation by at most
    ``lw.tol.near_singular`` rad (there the pose fixes Φ1 only to about round-off / sin Φ2). Φ3 is then what the rotation leaves."""
    import sympy as sp

    from ...codegen.ir import Select
    from ...codegen.lower import lin_cs, reduce_trig

    g, (c, s), (cb_, sb_) = axial
    (c1, s1), (c3, s3) = sums
    cb, sb = cs2
    n = names[0]
    sing = sq <= sp.Float(lw.tol.sing)
    # at Φ2 = 0 or π: sin Φ2 = 0 and cos Φ2 = ±1
    A, B, K = lin_cs(reduce_trig(g.subs(sb_, 0), pairs=((c, s),), signs=(cb_,)), c, s, "the axial equation")
    cr, sr, root = sp.Symbol(f"c{n}r"), sp.Symbol(f"s{n}r"), sp.Symbol(f"g{n}")
    with lw.block(sing, {cr: c1, sr: s1, root: sp.Integer(0)},
                  "at sin Φ2 = 0: Φ1 from the position, A cos Φ1 + B sin Φ1 = C"):
        A, B, K = (lw.assign(f"g{v}{n}", e.subs(cb_, cb)) for v, e in zip("ABK", (A, B, K)))
        rr = lw.assign(f"grr{n}", A**2 + B**2)
        w = lw.assign(f"gw{n}", sp.sqrt(sp.Max(rr - K**2, 0, evaluate=False)))
        has = rr > sp.Float(lw.tol.unit_sq * lw.scale**2)
        x, y = lw.assign(f"gx{n}", (-A * K - sg * B * w) / rr), lw.assign(f"gy{n}", (-B * K + sg * A * w) / rr)
        lw.set_output(cr, x, has, c1)
        lw.set_output(sr, y, has, s1)
        lw.set_output(root, sp.Integer(1), has, sp.Integer(0))
    ar = sp.Symbol(f"a{n}r")
    lw.nodes.append(Select(ar, sp.Eq(root, 1), sp.atan2(sr, cr), lw.angle[c1]))
    lw.angle[cr] = ar
    # near it: one Newton step on g(Φ1) = 0, with g′ = −s ∂g/∂c + c ∂g/∂s
    gn = g.subs({cb_: cb, sb_: sb})
    f = gn.subs({c: cr, s: sr})
    df = (-sr * sp.diff(gn, c) + cr * sp.diff(gn, s)).subs({c: cr, s: sr})
    moved, (c1n, s1n) = lw.nudge_into(n, (cr, sr), f, df, 0.0, 0.0, sq, 0, lw.tol.near_singular,
                                      "near sin Φ2 = 0: Φ1 onto the position's own equation if the pose allows it",
                                      when=sp.And(~sing, sq <= sp.Float(lw.tol.loose)))
    changed = sp.Or(sp.Eq(root, 1), sp.Eq(moved, 1))
    return (c1n, s1n), _what_is_left(lw, names[2], changed, (c1n, s1n), (c3, s3), cs2, E, Rm)



def _into_band(lw: "Lowerer", step: Step, names, sums, cs2, sq, E, Rm, T):
    """This branch's Φ1 and Φ3, with Φ1 turned into the values the planar step can reach when it
    is outside them by no more than the pose fixes it: near the singular wrist (sin Φ2 small, not
    zero) the rotation fixes Φ1 only to about round-off / sin Φ2, and a planar step at the edge of
    its reach (the elbow stretched or folded) can fall just outside. Φ1 moves to the nearest
    value in the band when that turns the solution's rotation by at most ``lw.tol.near_singular``
    (|sin δ| sin Φ2, δ the turn of Φ1), and Φ3 is what is left again; otherwise nothing moves and
    the step's own reach check decides. Regular poses pay for the band's test only."""
    import sympy as sp


    (c, s), (c3, s3) = sums
    band = _band(lw, step, cs2, T, Rm)
    if band is None:
        return sums
    A, B, C, lo, hi = band
    moved, (c1, s1) = lw.into_band(names[0], (c, s), A, B, C, lo, hi, sq, lw.tol.near_singular,
                                   "near the singular wrist: Φ1 into the planar step's reach if the pose allows it",
                                   when=sq <= sp.Float(lw.tol.loose))
    return (c1, s1), _what_is_left(lw, names[2], sp.Eq(moved, 1), (c1, s1), (c3, s3), cs2, E, Rm)


def _what_is_left(lw: "Lowerer", name: str, moved, cs1, cs3, cs2, E, Rm):
    """Φ3 = what the rotation leaves once Φ1 = cs1 moved (where ``moved`` holds; cs3 elsewhere)."""
    import sympy as sp

    from ...codegen.ir import Select

    x3, y3 = _left(cs1, cs2, E, Rm)
    c3, s3 = cs3
    c3n, s3n = sp.Symbol(f"c{name}n"), sp.Symbol(f"s{name}n")
    with lw.block(moved, {c3n: c3, s3n: s3}, "Φ3 = what is left, from the new Φ1"):
        x, y = lw.assign(f"u{name}nx", x3), lw.assign(f"u{name}ny", y3)
        r = lw.assign(f"u{name}nr", 1 / sp.sqrt(x**2 + y**2))
        lw.set_output(c3n, x * r)
        lw.set_output(s3n, y * r)
    a3 = sp.Symbol(f"a{name}n")
    lw.nodes.append(Select(a3, moved, sp.atan2(s3n, c3n), lw.angle[c3]))
    lw.angle[c3n] = a3
    return c3n, s3n


def _band(lw: "Lowerer", step: Step, cs2, T, Rm, singular: bool = False):
    """The planar two-link step (3.4.2) that follows, as a band of Φ1: (A, B, C, lo, hi) with the
    step solvable exactly when lo ≤ A + B cos Φ1 + C sin Φ1 ≤ hi, for Φ2 = cs2.

    On the first sub-chain, the step's target q is the position less the later sub-chains'
    d-terms, which turn with Φ1: with Φ1 a symbol pair (c, s), q = K + c U + s W with W = U turned
    by 90°, so |q|² = A + B c + C s (A = |K|² + |U|², B = 2 K·U, C = 2 K·W), derived from the very
    expressions the planar step will read, and the two links' reach is a band of it.

    With ``singular`` (sin Φ2 = 0, where Φ1 is free), also the step on the last sub-chain when the
    first sub-chain's first joint is solved in between by projection (3.4.3-3.4.6) and is free
    there too: Φ3 is then what the rotation leaves of Φ1, q = K(Φ1) + c1 U + s1 W in that joint's
    angle, |U| = a fixed, so some value of it reaches when |K| is within a of the reach's annulus:
    a band of |K(Φ1)|², which has the first case's form. None for any other plan."""
    import sympy as sp

    from ...codegen.lower import circle_form, reduce_trig
    from .planar import reach_band

    planar = [st for st in lw.plan.steps if st.problem == "3.4.2"]
    if not planar:
        return None
    pchain = list(planar[0].data.chain)
    c, s = sp.Symbol("_cfree"), sp.Symbol("_sfree")
    lw.subchain_frames(T)
    last = [(k, len(ch) - 1) for k, ch in enumerate(lw.chains)]
    first = lw.chains[0]
    if pchain == first:
        # Φ3 as free symbols: the band must not depend on it
        with lw.assuming({last[0]: (c, s), last[1]: cs2, last[2]: (sp.Symbol("_cfree3"), sp.Symbol("_sfree3"))}):
            band = reach_band(lw, first)
        if band is None:
            return None
        qx, qy, lo, hi = band
        form = circle_form(qx, qy, c, s, "q")
        free3 = {sp.Symbol("_cfree3"), sp.Symbol("_sfree3")}
        if singular and (form is None or any(free3 & sp.sympify(e).free_symbols for p in form for e in p)):
            # the last sub-chain's a-term turns with Φ3; at sin Φ2 = 0, Φ3 is what the rotation
            # leaves of Φ1 (Φ1 ± Φ3 fixed), and that term then does not turn with Φ1 at all
            return _singular_band(lw, first, cs2[0], Rm)
        if form is None:
            return None
        K, U, W = form
    elif singular and pchain == lw.chains[-1] and len(first) == 2 and any(
            st.problem in ("3.4.3", "3.4.4", "3.4.5", "3.4.6") and list(st.data.chain) == first
            for st in lw.plan.steps):
        cb = cs2[0]
        c1, s1 = sp.Symbol("_cfree1"), sp.Symbol("_sfree1")
        with lw.assuming({(0, 0): (c1, s1), **_singular_sums(lw, (c, s), cb, Rm)}):
            band = reach_band(lw, pchain)
        if band is None:
            return None
        qx, qy, lo, hi = band
        pairs, signs = ((c, s), (c1, s1)), (cb,)
        form = circle_form(qx, qy, c1, s1, "q", pairs, signs)
        if form is None:
            return None
        K1, U1, _ = form
        a2 = reduce_trig(U1[0] ** 2 + U1[1] ** 2, pairs, signs)
        if not a2.is_number:
            return None
        a = float(sp.sqrt(a2))
        form = circle_form(reduce_trig(K1[0], pairs, signs), reduce_trig(K1[1], pairs, signs), c, s, "K",
                           pairs, signs)
        if form is None:
            return None
        K, U, W = form
        rlo, rhi = lo ** 0.5, hi ** 0.5
        lo, hi = max(0.0, rlo - a, a - rhi) ** 2, (rhi + a) ** 2
    else:
        return None
    return _band_parts((K, U, W), lo, hi)


def _band_parts(form, lo: float, hi: float):
    """A target q = K + c U + s W (``circle_form``) as the band lo ≤ A + B c + C s ≤ hi: (A, B, C,
    lo, hi) with |q|² = |K|² + |U|² + 2 c K·U + 2 s K·W, or None where q depends on a placeholder
    (a symbol starting with _: something not known at run time)."""
    import sympy as sp

    K, U, W = (sp.Matrix(v) for v in form)
    if any(x.name.startswith("_") for e in (*U, *W, *K) for x in e.free_symbols):
        return None
    return sp.expand(K.dot(K) + U.dot(U)), sp.expand(2 * K.dot(U)), sp.expand(2 * K.dot(W)), lo, hi


def _singular_sums(lw: "Lowerer", cs, cb, Rm) -> dict:
    """The chain sums at sin Φ2 = 0 for Φ1 = cs (symbols): Φ2 = (cb, 0) and Φ3 what the rotation
    leaves of Φ1, for ``Lowerer.assuming``."""
    last = [(k, len(ch) - 1) for k, ch in enumerate(lw.chains)]
    return {last[0]: cs, last[1]: (cb, 0), last[2]: _left(cs, (cb, 0), lw.E, Rm)}


def _singular_band(lw: "Lowerer", chain: list[int], cb, Rm):
    """The planar two-link step on ``chain`` at sin Φ2 = 0 as a band of the free Φ1 (``_band_parts``),
    with everything solved so far in ``lw.phi``; None where its target is no circle in Φ1."""
    import sympy as sp

    from ...codegen.lower import circle_form, reduce_trig
    from .planar import reach_band

    c, s = sp.Symbol("_cfree"), sp.Symbol("_sfree")
    with lw.assuming(_singular_sums(lw, (c, s), cb, Rm)):
        band = reach_band(lw, chain)
    if band is None:
        return None
    qx, qy, lo, hi = band
    pairs, signs = ((c, s),), (cb,)
    form = circle_form(reduce_trig(qx, pairs, signs), reduce_trig(qy, pairs, signs), c, s, "q", pairs, signs)
    return None if form is None else _band_parts(form, lo, hi)


def _free_sum(lw: "Lowerer", step: Step, name: str, cs2, T, Rm):
    """Φ1's value where the wrist is singular, when a planar two-link step (3.4.2) on the first
    sub-chain follows: the value nearest its hint for which that step has a solution (``_band``
    with Φ2 = cs2, its sin Φ2 ≥ 0 branch, the only one where the wrist is singular;
    ``Lowerer.nearest_in_band``). None for any other plan (Φ1 then keeps its hint)."""
    import sympy as sp


    band = _band(lw, step, cs2, T, Rm, singular=True)
    if band is None:
        return None
    A, B, C, lo, hi = band
    return lw.nearest_in_band(name, A, B, C, lo, hi, lw.hint_chain(0),
                              "singular wrist: Φ1 nearest its hint among the values the planar step can reach",
                              when=cs2[1] <= sp.Float(lw.tol.sing))


def _left(cs1, cs2, E, Rm):
    """(cos, sin) of Φ3, unnormalised: what R = Rotz(Φ1) X1 Rotz(Φ2) X2 Rotz(Φ3) leaves once Φ1 = cs1
    and Φ2 = cs2 (pairs of symbols or expressions)."""
    import sympy as sp

    from ...robot.symbolic import rotz

    M = (rotz(*cs1) * E[0] * rotz(*cs2) * E[1]).T * Rm
    return sp.expand(M[0, 0]), sp.expand(M[1, 0])


def _mirror(lw: "Lowerer", name: str, cs, sg):
    """(cos, sin) and angle of φ on the sg = +1 branch, of φ + π on the other."""
    import sympy as sp

    from ...codegen.ir import HalfTurn, Select

    c = lw.assign(f"c{name}", sg * cs[0])
    s = lw.assign(f"s{name}", sg * cs[1])
    ap = lw.angle[cs[0]]
    af, a = lw.assign(f"a{name}f", HalfTurn(ap)), sp.Symbol(f"a{name}")
    lw.nodes.append(Select(a, sg > 0, ap, af))
    lw.angle[c] = a
    return c, s


def _set_sum(lw: "Lowerer", k: int, cs) -> None:
    """Chain k's whole sum is cs; a one-joint chain's sum is its joint's angle."""
    chain = lw.chains[k]
    lw.phi[(k, len(chain) - 1)] = cs
    if len(chain) == 1:
        lw.cs[chain[0]] = cs
        lw.theta[chain[0]] = lw.angle[cs[0]]


P331 = Rotation("3.3.1", {3: "three mutually perpendicular sub-chains"}, 2)
P332 = Rotation("3.3.2", {2: "two perpendicular sub-chains", 1: "a single sub-chain (first formula of Equation 32)"}, 1)
