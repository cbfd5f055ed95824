"""Basic problems 3.4.3-3.4.6: one joint of a sub-chain from the position projected on the
axis of another sub-chain (type 3).

Along the axis of sub-chain x, x's own a-terms vanish (they lie in the plane normal to it), so
with the other chains' sums known the projected position holds a single unknown angle, the
first partial sum of the chain solved: Equation 16, two branches.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..plan import Step, StepData
from .base import SubChainProblem, Type3Entry, j1, need_a

if TYPE_CHECKING:
    from ...codegen.lower import Lowerer
    from ..classify import Classifier


@dataclass(frozen=True)
class ProjectedData(StepData):
    chain: tuple[int, ...]  # the sub-chain solved (0-based joints, as in the rotation step)
    proj: tuple[int, ...]  # the sub-chain on whose axis the position is projected


class Projected(SubChainProblem):
    Data = ProjectedData

    def __init__(self, id: str, table: dict[tuple[int, int, int], tuple[int, int]], needs_verify: bool = False
                 ) -> None:
        self.id = id
        self.table = table
        self.needs_verify = needs_verify

    def classify(self, cl: "Classifier", entry: Type3Entry, chains: list[list[int]],
                 full: list[list[int]]) -> None:
        self._slides_clear(cl, entry, chains, full)
        c = cl.turning(chains[entry.solve])
        x = cl.turning(chains[entry.proj])
        need_a(cl, c[0], f"θ{c[0] + 1}")
        cl.steps.append(Step(self.id, 3, j1(c[:2]), 2, note=f"translation along axis {x[0] + 1}",
                             data=ProjectedData(tuple(chains[entry.solve]), tuple(chains[entry.proj]))))

    @staticmethod
    def _slides_clear(cl: "Classifier", entry: Type3Entry, chains: list[list[int]], full: list[list[int]]) -> None:
        """The projection onto a chain's axis must not see an unknown slide: one along that very
        axis, or along an axis two sub-chains away (not perpendicular to it)."""
        if not cl.slides:
            return
        slides = [k for c in full for k in c if cl.prismatic(k)]  # all unknown until P.3, which comes last
        target = chains[entry.proj]
        ti = full.index(target)
        for k in slides:
            ci = next(i for i, c in enumerate(full) if k in c)
            if ci == ti or abs(ci - ti) == 2:
                raise cl.fail(f"the sub-chain step projects the position onto axis {target[0] + 1}, where the "
                              f"unknown slide of prismatic joint {k + 1} does not vanish (not covered)", [k])

    def lower(self, lw: "Lowerer", step: Step) -> None:
        """Chain k's first partial sum from the position along chain x's axis, in x's base frame,
        where x's own unknown a-terms vanish: A cos φ + B sin φ = C (Equation 16)."""
        import sympy as sp

        from ...codegen.lower import LoweringError, lin_cs
        from .rotation import free_sum_before_projected

        free_sum_before_projected(lw, step)
        chain = list(step.data.chain)
        k = lw.chains.index(chain)
        name = lw.cname(chain, 0)
        x = lw.chains.index(list(step.data.proj))
        q, unknown = lw.position_in(x)
        c, s = sp.Symbol(f"_c{k}_0"), sp.Symbol(f"_s{k}_0")
        lhs = q[2]
        rhs = 0
        for kk, t, v in unknown:
            if kk == x:
                if sp.expand(v[2]) != 0:
                    raise LoweringError(f"{step.problem}: chain {x + 1}'s own terms do not vanish along its axis")
                continue
            if (kk, t) != (k, 0):
                raise LoweringError(f"{step.problem}: unexpected unknown term of chain {kk + 1}")
            rhs = rhs + v[2]
        if any(str(v).startswith("_q") for v in (lhs.free_symbols | sp.sympify(rhs).free_symbols)):
            raise LoweringError(f"{step.problem}: an unknown slide enters the projected equation")
        A, B, K0 = lin_cs(rhs, c, s, step.problem)
        if A == 0 and B == 0:
            raise LoweringError(f"{step.problem}: the projected equation does not involve θ{chain[0] + 1}")
        lw.comment(f"θ{chain[0] + 1} by {step.problem}: translation along axis {lw.chains[x][0] + 1}")
        lhs_s = lw.assign(f"h{name}", lhs - K0)
        label = f"θ{chain[0] + 1}"
        later = _later_planar(lw, k)
        hint = lw.hint([(chain[0], 1)])
        if later is not None:
            K, U, W, lo, hi = later
            # needed only where the equation is weak, its slope √(ρ² − C²) small: the angle is
            # free (ρ = 0) or loosely fixed (near the singular set, or near a double root)
            rr = lw.assign(f"lrr{name}", A**2 + B**2)
            loose = sp.Abs(rr - lhs_s**2) <= sp.Float((lw.tol.loose * lw.scale) ** 2)  # (|C| > ρ: out of reach)
            names = [f"p{v}{name}" for v in ("Kx", "Ky", "Ux", "Uy", "Wx", "Wy")]
            KUW = [sp.Symbol(v) for v in names]
            with lw.block(loose, dict.fromkeys(KUW, sp.Integer(0)),
                          "where the equation is weak: the planar step's target as K + c U + s W in this angle"):
                for v, e in zip(KUW, (*K, *U, *W)):
                    lw.set_output(v, e)
            K, U, W = sp.Matrix(KUW[:2]), sp.Matrix(KUW[2:4]), sp.Matrix(KUW[4:])
            # |q|² = A + B c + C s where U and W are a turn of 90° apart, as on the singular set
            free = rr <= sp.Float((lw.tol.reach * lw.scale) ** 2)
            hint = lw.nearest_in_band(name, K.dot(K) + (U.dot(U) + W.dot(W)) / 2, 2 * K.dot(U), 2 * K.dot(W), lo,
                                      hi, hint, f"singular: {label} nearest its hint among the values the planar "
                                      "step can reach", when=free)
        cs = lw.solve2(name, A, B, lhs_s, f"A cos φ + B sin φ = C for φ = {lw.sumtext(chain, 0)}", hint)
        if later is not None:
            # near the singular set, or near a double root, the equation fixes the angle only to
            # round-off / its slope √(ρ² − C²) (curvature ρ): let the planar step reach if a turn
            # that moves the equation by at most the near-singular turn (``Tolerances.near_singular``
            # times the size: there the pose fixes the angle only to round-off / ρ) does it
            c, s = cs
            q = K + c * U + s * W
            r = lw.roots[name]
            r.turned = True
            _, cs = lw.nudge_into(name, cs, q.dot(q), 2 * q.dot(c * W - s * U), lo, hi, r.d, r.rho,
                                  lw.tol.near_singular * lw.scale,
                                  f"near the singular set: {label} into the planar step's reach if the pose allows it",
                                  when=loose)
        lw.phi[(k, 0)] = cs
        lw.finish_chain(k)


def _later_planar(lw: "Lowerer", k: int):
    """A planar two-link step (3.4.2) on another sub-chain that follows, as a function of this
    step's angle φ = (c, s): its target q = K + c U + s W and reach lo ≤ |q|² ≤ hi, as (K, U, W, lo,
    hi). None for any other plan."""
    import sympy as sp

    from ...codegen.lower import LoweringError, lin_cs
    from .planar import reach_band

    later = [st for st in lw.plan.steps if st.problem == "3.4.2" and list(st.data.chain) != lw.chains[k]
             and (lw.chains.index(list(st.data.chain)), 0) not in lw.phi]
    if not later:
        return None
    c, s = sp.Symbol("_cfree"), sp.Symbol("_sfree")
    with lw.assuming({(k, 0): (c, s)}):
        band = reach_band(lw, list(later[0].data.chain))
    if band is None:
        return None
    qx, qy, lo, hi = band
    try:
        (ux, wx, kx), (uy, wy, ky) = lin_cs(qx, c, s, "q_x"), lin_cs(qy, c, s, "q_y")
    except LoweringError:
        return None
    if any(x.name.startswith("_") for e in (ux, wx, kx, uy, wy, ky) for x in e.free_symbols):
        return None
    return (kx, ky), (ux, uy), (wx, wy), lo, hi


# remaining unknowns -> (sub-chain solved, sub-chain projected on)
P343 = Projected("3.4.3", {(1, 1, 0): (1, 0), (2, 1, 0): (1, 0)})
P344 = Projected("3.4.4", {(1, 2, 0): (0, 1)})
# the coefficients vanish at run time in singular poses, where the angle is a guess
P345 = Projected("3.4.5", {(1, 0, 1): (2, 0), (2, 0, 1): (2, 0)}, needs_verify=True)
P346 = Projected("3.4.6", {(1, 0, 2): (0, 2)}, needs_verify=True)
