"""Basic problem 3.2.2: two or three leading joints from the translation of the wrist point."""

from __future__ import annotations

from dataclasses import dataclass

from ..plan import StepData
from .base import TranslationProblem


@dataclass(frozen=True)
class P322Data(StepData):
    start: int  # the robot is reduced to joints start..n-1 (0-based)
    part: str  # "axial": θ_{start+3} along the common axis; "planar": θ_{start+1}, θ_{start+2}


class Problem322(TranslationProblem):
    id = "3.2.2"
    Data = P322Data


P322 = Problem322()
