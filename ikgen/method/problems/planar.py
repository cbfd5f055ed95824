"""Basic problems 3.4.1 and 3.4.2: a sub-chain's joints in its own plane (type 3).

When every other sub-chain is known, the position left for sub-chain k, in its own base frame,
is Σ_t a_t e(φ_t) in the plane normal to its axis (Equation 33): one unknown partial sum
(3.4.1, Equation 34) or two (3.4.2, the law of cosines, Equation 35, then Equation 14).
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
class PlanarData(StepData):
    chain: tuple[int, ...]  # the sub-chain solved (0-based joints, as in the rotation step)
    proj: None = None  # planar: no projection (the field keeps the JSON alike for every type-3 step)


class Planar(SubChainProblem):
    Data = PlanarData

    def __init__(self, id: str, key: tuple[int, int, int], branches: int, note: str) -> None:
        self.id = id
        self.table = {key: (0, None)}  # the first sub-chain, in its own plane
        self.branches = branches
        self.note = note

    def classify(self, cl: "Classifier", entry: Type3Entry, chains: list[list[int]],
                 full: list[list[int]]) -> None:
        """Each unknown joint's a-term must be nonzero: it is what moves the point in the plane."""
        r = entry.key[entry.solve]  # unknown partial sums; with the known sum, r + 1 joints
        c = cl.turning(chains[entry.solve])
        for k in c[:r]:
            need_a(cl, k, f"θ{k + 1}")
        cl.steps.append(Step(self.id, 3, j1(c[:r + 1]), self.branches, note=self.note,
                             data=PlanarData(tuple(chains[entry.solve]))))

    def lower(self, lw: "Lowerer", step: Step) -> None:
        """Chain k's unknown a-terms in its own plane: q_xy = Σ a_t e(φ_t), every other chain known;
        one unknown partial sum is the direction of q (Equation 34), two the law of cosines
        (Equation 35) and what is left (Equation 14)."""
        import sympy as sp

        from ...codegen.ir import Wrap
        from ...codegen.lower import LoweringError
        from ...robot.symbolic import num
        from .rotation import free_sum_into_reach

        chain = list(step.data.chain)
        k = lw.chains.index(chain)
        if step.problem == "3.4.2":
            free_sum_into_reach(lw, k)
        q, unknown = lw.position_in(k)
        ts = sorted(t for kk, t, _ in unknown if kk == k)
        if any(kk != k for kk, _, _ in unknown):
            raise LoweringError(f"{step.problem}: other sub-chains still have unknowns")
        name = lw.cname(chain, 0)
        lw.comment(f"{', '.join(f'θ{j + 1}' for j in chain)} by {step.problem}: planar in the frame of axis {chain[0] + 1}")
        qx = lw.assign(f"qx{name}", q[0])
        qy = lw.assign(f"qy{name}", q[1])
        a1 = lw.rows[chain[ts[0]]][1]
        if len(ts) == 1:
            sgn = 1 if a1 > 0 else -1
            cs = lw.unit(lw.cname(chain, ts[0]), sgn * qx, sgn * qy, "reject",
                         f"{lw.sumtext(chain, ts[0])} (Equation 34)", scale=lw.scale)
            lw.phi[(k, ts[0])] = cs
        elif len(ts) == 2:
            a2 = lw.rows[chain[ts[1]]][1]
            A1, A2 = num(a1), num(a2)

            def law(x, y):
                return (x**2 + y**2 + A1**2 - A2**2) / (2 * A1)

            C = law(qx, qy)
            lo, hi = two_link_reach(a1, a2)
            # the two roots φ1 = φ0 ± β put the elbow at height h = |a1| sin β on either side of
            # q, the second link at ±ψ with |a2| sin ψ = h (ψ ≈ β |a1/a2|): from φ0 the joints
            # move by β, ψ or β ± ψ, at most β (1 + |a1/a2|); between the two roots, by at least
            # 2β max(1, |a1/a2|), which is more than that
            spread = 1.0 + abs(float(a1) / float(a2))
            sgn = 1 if a2 > 0 else -1
            n1, n2 = lw.cname(chain, ts[0]), lw.cname(chain, ts[1])

            # For a root φ1 = atan2(B, A) ± β of Equation 35 (cc the clamped C, d = √(ρ² − cc²)),
            # the second link turns by δ = φ2 − φ1 with A2 cos δ = cc − A1 and A2 sin δ = ∓d
            # (q = A1 e(φ1) + A2 e(φ2)): the same angle for both roots but its sign, one atan2
            # for the pair where Equation 14 takes one per root.
            def relative(r):
                lw.finish_turns()
                return lw.assign(f"a{n2}r", sp.atan2(-sgn * r.d, sgn * (r.cc - A1)),
                                 "the second link's turn from the first at the first root (at the other, minus it)")

            def outside(cond, equation):
                return lw.turn_earlier_into(n1, (qx, qy), lo, hi, "out of reach near a double root of an "
                                            "earlier equation: its angle turned into this step's reach if the "
                                            "pose allows it", cond, equation, law)

            cs1 = lw.solve2(n1, qx, qy, C, f"{lw.sumtext(chain, ts[0])}: law of cosines (Equation 35)",
                            lw.hint_chain(k, ts[0]), spread=spread, before_loop=relative, outside=outside)
            lw.phi[(k, ts[0])] = cs1
            r = lw.roots[n1]
            qx, qy = r.ab  # (turned into reach where an earlier angle turned)
            c2, s2, a2s = sp.Symbol(f"c{n2}"), sp.Symbol(f"s{n2}"), sp.Symbol(f"a{n2}")
            cr, sr = (r.cc - A1) / A2, -r.sg * r.d / A2
            # a free or a double root: its angle is no exact root's, Equation 14 takes it from q
            with lw.block(r.odd, {c2: cs1[0] * cr - cs1[1] * sr, s2: cs1[1] * cr + cs1[0] * sr,
                                a2s: Wrap(lw.angle[cs1[0]] + r.sg * r.before)},
                          "a free or double root: Equation 14"):
                vx = sgn * (qx - A1 * cs1[0])
                vy = sgn * (qy - A1 * cs1[1])
                c14, s14 = lw.unit(f"{n2}e", vx, vy, lw.hint_chain(k, ts[1]),
                                   f"{lw.sumtext(chain, ts[1])} (Equation 14)", scale=lw.scale)
                lw.set_output(c2, c14)
                lw.set_output(s2, s14)
                lw.set_output(a2s, lw.angle[c14])
            lw.angle[c2] = a2s
            lw.phi[(k, ts[1])] = (c2, s2)
        else:
            raise LoweringError(f"{step.problem}: {len(ts)} unknowns in one plane")
        lw.finish_chain(k)


def reach_band(lw: "Lowerer", chain: list[int]):
    """The planar two-link step (3.4.2) of ``chain`` as a condition on its target: (qx, qy, lo,
    hi), q the point the step will read (``position_in``, with the sums ``lw.phi`` holds now) and
    lo ≤ qx² + qy² ≤ hi the two links' reach, (|a1| − |a2|)² to (|a1| + |a2|)². None when the
    chain's unknowns are not two a-terms of its own (the step would not be this one)."""
    from ...robot.symbolic import num

    k = lw.chains.index(chain)
    q, unknown = lw.position_in(k)
    ts = sorted(t for kk, t, _ in unknown if kk == k)
    if len(ts) != 2 or any(kk != k for kk, _, _ in unknown):
        return None
    return (q[0], q[1], *two_link_reach(*(num(lw.rows[chain[t]][1]) for t in ts)))


def two_link_reach(a1, a2) -> tuple[float, float]:
    """The squared distances a two-link chain of lengths |a1|, |a2| reaches: (|a1| − |a2|)², (|a1| + |a2|)²."""
    a1, a2 = abs(float(a1)), abs(float(a2))
    return (a1 - a2) ** 2, (a1 + a2) ** 2


P341 = Planar("3.4.1", (1, 0, 0), 1, "planar, one joint")
P342 = Planar("3.4.2", (2, 0, 0), 2, "planar two-link, law of cosines")
