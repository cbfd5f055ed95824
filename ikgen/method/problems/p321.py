"""Basic problem 3.2.1 (also 3.2.3): one leading joint from the translation of the wrist point."""

from __future__ import annotations

from dataclasses import dataclass

from ..plan import StepData
from .base import TranslationProblem


@dataclass(frozen=True)
class P321Data(StepData):
    start: int  # the robot is reduced to joints start..n-1 (0-based); the step solves θ_{start+1}


class Problem321(TranslationProblem):
    id = "3.2.1"
    Data = P321Data


P321 = Problem321()
