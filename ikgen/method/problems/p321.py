"""Basic problem 3.2.1 (also 3.2.3): one leading joint from the translation of the wrist point."""

from __future__ import annotations

from dataclasses import dataclass

from typing import TYPE_CHECKING

from ..plan import StepData
from ..structure import PERP
from .base import TranslationProblem

if TYPE_CHECKING:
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
        return cl.p321(s, cl.n - 1)

    def lower(self, lw, step) -> None:
        lw.p321(step.data.start, lw.W)


P321 = Problem321()
