"""Basic problems 3.3.1 and 3.3.2: the sub-chain sums from the rotation (type 2).

Once the robot reduced to its unsolved joints has three sub-chains or fewer (runs of parallel
axes, perpendicular to each other), its rotation is R = Π_k Rotz(Φ_k) E_k (Equations 11, 29,
31): three sums by 3.3.1 (Equation 30, two branches), two or one by 3.3.2 (Equation 32).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..plan import Step, StepData
from .base import RotationProblem, j1

if TYPE_CHECKING:
    from ..classify import Classifier


@dataclass(frozen=True)
class RotationData(StepData):
    start: int  # the robot is reduced to joints start..n-1 (0-based)
    chains: tuple[tuple[int, ...], ...]  # its sub-chains (runs of parallel axes), 0-based joints


class Rotation(RotationProblem):
    """The rotation of ``len(notes)`` possible sub-chain counts (the keys of ``notes``)."""

    Data = RotationData

    def __init__(self, id: str, notes: dict[int, str], branches: int) -> None:
        self.id = id
        self.notes = notes  # sub-chain count -> the step's note
        self.branches = branches

    def applies(self, cl: "Classifier", s: int) -> bool:
        return len(cl.chains) in self.notes

    def classify(self, cl: "Classifier", s: int) -> None:
        """Never refuses: any one to three sub-chains have their sums in closed form (the slides
        inside them are P.3's to check)."""
        chains = cl.chains
        facts = []
        for c in chains[:-1]:
            facts.append(f"alpha{c[-1] + 1} = ±90° (z{c[-1] + 1} ⊥ z{c[-1] + 2})")
        for c in chains:
            if len(c) > 1:
                facts.append("z" + " ∥ z".join(str(k + 1) for k in c))
        turning = [[k for k in c if not cl.prismatic(k)] for c in chains]
        solved = tuple(c[0] for c in turning if len(c) == 1)
        cl.steps.append(
            Step(self.id, 2, j1(solved), self.branches,
                 sums=tuple(j1(c) for c in turning if len(c) > 1), facts=tuple(facts), note=self.notes[len(chains)],
                 data=RotationData(s, tuple(tuple(c) for c in chains)))
        )

    def lower(self, lw, step) -> None:
        lw.chains = [list(c) for c in step.data.chains]
        lw.rotation(lw.T)
        lw.setup_subchains(lw.T)


P331 = Rotation("3.3.1", {3: "three mutually perpendicular sub-chains"}, 2)
P332 = Rotation("3.3.2", {2: "two perpendicular sub-chains", 1: "a single sub-chain (first formula of Equation 32)"}, 1)
