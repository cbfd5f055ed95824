"""What every basic problem provides, and the helpers their rules share.

A problem is an object in the registry (``ikgen.method.problems.PROBLEMS``) with

* ``id`` (``"3.2.1"``), ``type`` (1 translation, 2 rotation, 3 sub-chains) and ``Data``, the
  frozen dataclass of its steps' ``Step.data``;
* its rule, which reads the classifier's state (``ikgen.method.classify.Classifier``): when the
  problem applies, and, when its structural conditions fail, a ``NoClosedForm`` whose reason
  says in words which ones;
* ``lower(lw, step)``: the step's equations, derived from the reduced robot's forward
  kinematics, emitted through the lowering's shared machinery (``ikgen.codegen.lower.Lowerer``).

How classify asks a problem depends on its type:

* type 1 (``TranslationProblem``): ``applies(cl, s)`` for the robot reduced to joints s..n-1
  (0-based), tried in registry order, the first that applies is taken; ``classify(cl, s)``
  appends its steps and returns the new first unsolved joint.
* type 2 (``RotationProblem``): the same, once the rotation has three unknowns or fewer.
* type 3 (``SubChainProblem``): ``table`` maps the remaining unknowns of the sub-chains
  ([s1, s2, s3], a tuple) to which chain the problem solves and which one it projects on;
  ``classify(cl, entry, chains, full)`` checks and appends the step. A type-3 problem with no
  table (P.3) instead checks the sub-chains before the rotation step (``check_chains``) and
  adds its steps after the others (``finish``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Iterable

from ..plan import StepData

if TYPE_CHECKING:
    from ...codegen.lower import Lowerer
    from ..classify import Classifier
    from ..plan import Step


def j1(ks: Iterable[int]) -> tuple[int, ...]:
    """0-based joint indices to the 1-based numbers users see."""
    return tuple(k + 1 for k in ks)


def need_a(cl: "Classifier", k: int, why: str) -> None:
    """Joint k's angle must move the tool within its sub-chain: a_k ≠ 0."""
    if cl.sh[k].a_zero:
        raise cl.fail(
            f"a{k + 1} = 0: joint {k + 1}'s angle does not move the tool within its sub-chain, so "
            f"{why} cannot be determined (the robot is degenerate)",
            [k],
        )


def no_slide(cl: "Classifier", ks, what: str, why: str) -> None:
    """None of joints ``ks`` may slide (``what`` the step, ``why`` a slide would break it)."""
    bad = [k for k in ks if cl.prismatic(k)] if cl.slides else []
    if bad:
        raise cl.fail(f"{what}: joint {bad[0] + 1} is prismatic, and {why}", range(min(ks), cl.n))


def turning_last(cl: "Classifier", what: str) -> None:
    """The step needs the wrist point: the last joint must turn (Section 2.3)."""
    if cl.prismatic(cl.n - 1):
        raise cl.fail(f"{what} needs the wrist point (Section 2.3), but the last joint slides, so "
                      f"its length is unknown and the last link cannot be decoupled", range(cl.n))


def zero_rows(cl: "Classifier", first: int, last: int) -> list[int]:
    """Rows first..last-1 whose a or d is nonzero (they would move the wrist point)."""
    return [k for k in range(first, last) if not (cl.sh[k].a_zero and cl.sh[k].d_zero)]


class Problem:
    """A basic problem: its id, type, step data class, rule and lowering."""

    id: str = ""
    type: int = 0
    Data: type[StepData] = StepData
    # the lowering may take an angle from its hint where a coefficient vanishes at run time
    # (a singular pose): the generated solver must then check the candidate by its FK
    needs_verify: bool = False

    def lower(self, lw: "Lowerer", step: "Step") -> None:
        raise NotImplementedError(f"{self.id}: no lowering")

    def __repr__(self) -> str:
        return f"<basic problem {self.id}>"


class TranslationProblem(Problem):
    """Type 1: leading joints from the translation of the wrist point (or of the tool point)."""

    type: int = 1

    def applies(self, cl: "Classifier", s: int) -> bool:
        raise NotImplementedError

    def classify(self, cl: "Classifier", s: int) -> int:
        raise NotImplementedError


class RotationProblem(Problem):
    """Type 2: the sub-chain sums from the rotation."""

    type: int = 2

    def applies(self, cl: "Classifier", s: int) -> bool:
        raise NotImplementedError

    def classify(self, cl: "Classifier", s: int) -> None:
        raise NotImplementedError


@dataclass(frozen=True)
class Type3Entry:
    """One row of the type-3 table: remaining unknowns ``key`` -> ``problem``, solving sub-chain
    ``solve`` (0, 1, 2: first, second, third), projecting the position on the axis of sub-chain
    ``proj`` (None: planar, in the solved chain's own plane)."""

    key: tuple[int, int, int]
    problem: "SubChainProblem"
    solve: int
    proj: int | None


class SubChainProblem(Problem):
    """Type 3: the joints of a sub-chain whose sum the rotation step fixed."""

    type: int = 3
    # remaining unknowns [s1, s2, s3] -> (sub-chain solved, sub-chain projected on or None)
    table: dict[tuple[int, int, int], tuple[int, int | None]] = {}

    def classify(self, cl: "Classifier", entry: Type3Entry, chains: list[list[int]],
                 full: list[list[int]]) -> None:
        raise NotImplementedError

    def check_chains(self, cl: "Classifier", chains: list[list[int]]) -> None:
        """Conditions on the rotation step's sub-chains (before it is taken)."""

    def finish(self, cl: "Classifier", chains: list[list[int]]) -> None:
        """Steps after the table's steps."""
