"""Basic problems 3.4.1 and 3.4.2: a sub-chain's joints in its own plane (type 3)."""

from __future__ import annotations

from dataclasses import dataclass

from ..plan import StepData
from .base import SubChainProblem


@dataclass(frozen=True)
class PlanarData(StepData):
    chain: tuple[int, ...]  # the sub-chain solved (0-based joints, as in the rotation step)
    proj: None = None  # planar: no projection (the field keeps the JSON alike for every type-3 step)


class Planar(SubChainProblem):
    Data = PlanarData

    def __init__(self, id: str) -> None:
        self.id = id


P341 = Planar("3.4.1")
P342 = Planar("3.4.2")
