"""Basic problems 3.3.1 and 3.3.2: the sub-chain sums from the rotation (type 2)."""

from __future__ import annotations

from dataclasses import dataclass

from ..plan import StepData
from .base import RotationProblem


@dataclass(frozen=True)
class RotationData(StepData):
    start: int  # the robot is reduced to joints start..n-1 (0-based)
    chains: tuple[tuple[int, ...], ...]  # its sub-chains (runs of parallel axes), 0-based joints


class Rotation(RotationProblem):
    Data = RotationData

    def __init__(self, id: str) -> None:
        self.id = id


P331 = Rotation("3.3.1")
P332 = Rotation("3.3.2")
