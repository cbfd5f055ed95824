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
        cs = lw.solve2(name, A, B, lhs_s, f"A cos φ + B sin φ = C for φ = {lw.sumtext(chain, 0)}",
                       lw.hint([(chain[0], 1)]))
        lw.phi[(k, 0)] = cs
        lw.finish_chain(k)


# remaining unknowns -> (sub-chain solved, sub-chain projected on)
P343 = Projected("3.4.3", {(1, 1, 0): (1, 0), (2, 1, 0): (1, 0)})
P344 = Projected("3.4.4", {(1, 2, 0): (0, 1)})
# the coefficients vanish at run time in singular poses, where the angle is a guess
P345 = Projected("3.4.5", {(1, 0, 1): (2, 0), (2, 0, 1): (2, 0)}, needs_verify=True)
P346 = Projected("3.4.6", {(1, 0, 2): (0, 2)}, needs_verify=True)
