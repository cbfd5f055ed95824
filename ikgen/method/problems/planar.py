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
        c = [k for k in chains[entry.solve] if not cl.prismatic(k)]
        for k in c[:r]:
            need_a(cl, k, f"θ{k + 1}")
        cl.steps.append(Step(self.id, 3, j1(c[:r + 1]), self.branches, note=self.note,
                             data=PlanarData(tuple(chains[entry.solve]))))

    def lower(self, lw, step) -> None:
        lw.type3_step(step)


P341 = Planar("3.4.1", (1, 0, 0), 1, "planar, one joint")
P342 = Planar("3.4.2", (2, 0, 0), 2, "planar two-link, law of cosines")
