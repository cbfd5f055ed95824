"""Prismatic joints, beyond the paper: P.1 (leading slides), P.2 (a turning joint and a
perpendicular slide, polar), P.3 (a slide along a sub-chain's axis, last)."""

from __future__ import annotations

from dataclasses import dataclass

from ..plan import StepData
from .base import SubChainProblem, TranslationProblem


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


class Polar(TranslationProblem):
    id = "P.2"
    Data = P2Data


class SlideLast(SubChainProblem):
    id = "P.3"
    Data = P3Data


P1 = SlidesFirst()
P2 = Polar()
P3 = SlideLast()
