"""Basic problems 3.4.3-3.4.6: one joint of a sub-chain from the position projected on the
axis of another sub-chain (type 3)."""

from __future__ import annotations

from dataclasses import dataclass

from ..plan import StepData
from .base import SubChainProblem


@dataclass(frozen=True)
class ProjectedData(StepData):
    chain: tuple[int, ...]  # the sub-chain solved (0-based joints, as in the rotation step)
    proj: tuple[int, ...]  # the sub-chain on whose axis the position is projected


class Projected(SubChainProblem):
    Data = ProjectedData

    def __init__(self, id: str) -> None:
        self.id = id


P343 = Projected("3.4.3")
P344 = Projected("3.4.4")
P345 = Projected("3.4.5")
P346 = Projected("3.4.6")
