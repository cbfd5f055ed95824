"""Basic problem 3.2.2: two or three leading joints from the translation of the wrist point."""

from __future__ import annotations

from dataclasses import dataclass

from typing import TYPE_CHECKING

from ..plan import StepData
from ..structure import PERP
from .base import TranslationProblem

if TYPE_CHECKING:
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
        return cl.p322(s, cl.n - 1)

    def lower(self, lw, step) -> None:
        if step.data.part == "axial":
            lw.p322_axial(step.data.start, lw.W)
        else:
            lw.p322_planar(step.data.start, lw.W)


P322 = Problem322()
