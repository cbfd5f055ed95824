"""Prismatic joints, beyond the paper: P.1 (leading slides), P.2 (a turning joint and a
perpendicular slide, polar), P.3 (a slide along a sub-chain's axis, last)."""

from __future__ import annotations

from dataclasses import dataclass

from typing import TYPE_CHECKING

from ..plan import Step, StepData
from ..structure import PERP
from .base import SubChainProblem, TranslationProblem, j1

if TYPE_CHECKING:
    from ..classify import Classifier


@dataclass(frozen=True)
class P1Data(StepData):
    start: int  # the first slide (0-based)
    count: int  # how many slides in a row


@dataclass(frozen=True)
class P2Data(StepData):
    start: int  # the turning joint (0-based); start+1 slides


@dataclass(frozen=True)
class P3Data(StepData):
    chain: tuple[int, ...]  # the sub-chain the slide is in (0-based joints)
    proj: None  # no projection (the field keeps the JSON alike for every type-3 step)
    slide: int  # the sliding joint (0-based)


class SlidesFirst(TranslationProblem):
    id = "P.1"
    Data = P1Data

    def applies(self, cl: "Classifier", s: int) -> bool:
        return cl.prismatic(s)  # whatever the sub-chains: no joint before it turns

    def classify(self, cl: "Classifier", s: int) -> int:
        return cl.pP1(s)

    def lower(self, lw, step) -> None:
        point = lw.T[:3, 3] if lw.prism(lw.n - 1) else lw.W[:3, :]
        lw.pP1(step.data.start, step.data.count, point)


class Polar(TranslationProblem):
    id = "P.2"
    Data = P2Data

    def applies(self, cl: "Classifier", s: int) -> bool:
        return len(cl.chains) > 3 and cl.sh[s].relation == PERP and cl.prismatic(s + 1)

    def classify(self, cl: "Classifier", s: int) -> int:
        return cl.pP2(s, cl.n - 1)

    def lower(self, lw, step) -> None:
        point = lw.T[:3, 3] if lw.prism(lw.n - 1) else lw.W[:3, :]
        lw.pP2(step.data.start, point)


class SlideLast(SubChainProblem):
    id = "P.3"
    Data = P3Data

    def check_chains(self, cl: "Classifier", chains: list[list[int]]) -> None:
        cl._check_slides(chains)

    def finish(self, cl: "Classifier", chains: list[list[int]]) -> None:
        for k in (k for c in chains for k in c if cl.prismatic(k)):
            chain = next(c for c in chains if k in c)
            cl.steps.append(Step("P.3", 3, j1([k]), 1, facts=(f"joint {k + 1} prismatic along z{k + 1}",),
                                 note=f"linear, along axis {chain[0] + 1} once the rest is known",
                                 data=P3Data(tuple(chain), None, k)))

    def lower(self, lw, step) -> None:
        lw.type3_step(step)


P1 = SlidesFirst()
P2 = Polar()
P3 = SlideLast()
