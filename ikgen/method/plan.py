"""A plan: the ordered basic problems that solve a robot's inverse kinematics, as data.

``Step`` is one basic problem; what its lowering needs is ``Step.data``, a frozen dataclass of
the problem's own (``ikgen.method.problems``: each problem names its ``Data`` class). A plan
round-trips through JSON (``Plan.to_dict`` / ``Plan.from_dict``, the ``ikgen classify --json``
output): a step's ``"data"`` holds its data class's fields, and ``Step.from_dict`` finds the
class through the registry from the step's problem id.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any

from .deviation import Deviation
from .structure import Tolerance

PLAN_FORMAT = 1


def _to_json(v: Any) -> Any:
    return [_to_json(x) for x in v] if isinstance(v, (tuple, list)) else v


def _from_json(v: Any) -> Any:
    return tuple(_from_json(x) for x in v) if isinstance(v, (tuple, list)) else v


@dataclass(frozen=True)
class StepData:
    """What a step's lowering needs: the base of every basic problem's data class.

    Joint indices in the data are 0-based (the lowering's own numbering); sequences are tuples.
    ``prismatic`` is set on every step of a robot with sliding joints: the step's joints (1-based)
    whose unknown is a length d, not an angle θ; it is left out of the JSON otherwise.
    """

    prismatic: tuple[int, ...] | None = field(default=None, kw_only=True)

    def to_dict(self) -> dict[str, Any]:
        """The fields as JSON values (tuples as lists), ``prismatic`` last and only when set."""
        out = {f.name: _to_json(getattr(self, f.name)) for f in fields(self) if f.name != "prismatic"}
        if self.prismatic is not None:
            out["prismatic"] = list(self.prismatic)
        return out

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "StepData":
        names = {f.name for f in fields(cls)}
        unknown = set(d) - names
        if unknown:
            raise ValueError(f"{cls.__name__}: unknown step data field{'s' if len(unknown) > 1 else ''} "
                             f"{', '.join(sorted(unknown))}")
        try:
            return cls(**{k: _from_json(v) for k, v in d.items()})
        except TypeError as e:  # a required field is missing
            raise ValueError(f"{cls.__name__}: {e}") from None


@dataclass(frozen=True)
class Step:
    """One basic problem of a plan.

    ``joints`` are the joints whose angles the step fixes (1-based, original numbering);
    ``sums`` are sub-chains whose angle sum it fixes (type 2). ``branches`` is how many
    solutions the step opens per incoming one (1 or 2). ``data`` carries what the lowering
    needs (the problem's ``Data``, see ``StepData``), ``facts`` the structural facts the step
    relied on, in words.
    """

    problem: str
    type: int
    joints: tuple[int, ...]
    branches: int
    sums: tuple[tuple[int, ...], ...] = ()
    facts: tuple[str, ...] = ()
    note: str = ""
    data: StepData | None = field(default=None, compare=False)

    def describe(self) -> str:
        """A one-line description such as "θ1 by 3.2.1 (translation, ...), 2 branches"."""
        kinds = {1: "translation", 2: "rotation", 3: "sub-chains"}
        groups = sorted([tuple(s) for s in self.sums] + [(j,) for j in self.joints])
        # a prismatic joint's unknown is its length d
        slides = set(self.data.prismatic or ()) if self.data is not None else set()
        head = ", ".join("+".join(f"{'d' if j in slides else 'θ'}{j}" for j in g) for g in groups)
        detail = kinds[self.type] + (f", {self.note}" if self.note else "")
        br = "1 branch" if self.branches == 1 else f"{self.branches} branches"
        return f"{head} by {self.problem} ({detail}), {br}"

    def to_dict(self) -> dict[str, Any]:
        return {
            "problem": self.problem,
            "type": self.type,
            "joints": list(self.joints),
            "sums": [list(s) for s in self.sums],
            "branches": self.branches,
            "facts": list(self.facts),
            "note": self.note,
            "data": self.data.to_dict() if self.data is not None else {},
        }

    @staticmethod
    def from_dict(d: dict[str, Any]) -> "Step":
        from .problems import PROBLEMS  # the problems import this module

        problem = d["problem"]
        if problem not in PROBLEMS:
            raise ValueError(f"unknown basic problem {problem!r}: the known ones are {', '.join(PROBLEMS)}")
        raw = d.get("data") or {}
        return Step(
            problem=problem,
            type=int(d["type"]),
            joints=tuple(d["joints"]),
            branches=int(d["branches"]),
            sums=tuple(tuple(s) for s in d.get("sums", ())),
            facts=tuple(d.get("facts", ())),
            note=d.get("note", ""),
            data=PROBLEMS[problem].Data.from_dict(raw) if raw else None,
        )


@dataclass(frozen=True)
class Plan:
    """An ordered list of basic problems that solves a robot's inverse kinematics."""

    robot: str
    dof: int
    steps: tuple[Step, ...]
    relations: str
    tolerance: Tolerance = Tolerance()
    # the robot's exact kinematics against the nominal structure (None: they are the same)
    deviation: Deviation | None = None
    # the steps solve the chain read from tool to base (``ikgen.method.reverse``): joint k of
    # the steps is the robot's joint dof + 1 - k, the pose inverted
    reversed: bool = False
    # joints (1-based, the robot's numbering) whose values are run-time inputs
    # (``ikgen.method.lock``): the steps solve the rest of the chain, whose joint k is the robot's
    # joint k + head
    locked: tuple[int, ...] = ()
    head: int = 0
    # the classifier chose the locked joint (a seven-joint robot classified without one): the
    # solver's ik_nearest then also chooses its value
    free: bool = False

    @property
    def refined(self) -> bool:
        """Whether the solver refines each closed-form solution on the exact kinematics."""
        return self.deviation is not None and self.deviation.refined

    @property
    def max_solutions(self) -> int:
        """The product of the branches: an upper bound on the number of distinct solutions."""
        return math.prod(s.branches for s in self.steps)

    def describe(self) -> str:
        """The plan as readable lines, as `ikgen classify` prints it."""
        lines = [f"{i + 1}. {s.describe()}" for i, s in enumerate(self.steps)]
        if self.reversed:
            lines.insert(0, f"read from tool to base (the chain as given has no plan): joint k below is "
                            f"joint {self.dof + 1} - k, axes {self.relations}")
        if self.locked:
            many = len(self.locked) > 1
            first, last = self.head + 1, self.head + self.dof
            which = (f"joint k below is the robot's joint k + {self.head}" if self.head
                     else "the joints below are the robot's")
            lines.insert(0, f"joint{'s' * many} {', '.join(map(str, self.locked))} locked (the solver takes "
                            f"{'their values' if many else 'its value'} at run time{'; ik_nearest chooses it' * self.free}"
                            f"): the steps solve joints {first}-{last}; {which}")
        lines.append(f"at most {self.max_solutions} solution{'s' if self.max_solutions != 1 else ''}")
        if self.deviation is not None:
            lines.append(self.deviation.text())
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        return {
            "format": PLAN_FORMAT,
            "closed_form": True,
            "robot": self.robot,
            "dof": self.dof,
            "relations": self.relations,
            "tolerance": {"angle": self.tolerance.angle, "length": self.tolerance.length},
            "max_solutions": self.max_solutions,
            "steps": [s.to_dict() for s in self.steps],
            **({"exact_model": self.deviation.to_dict()} if self.deviation is not None else {}),
            **({"reversed": True} if self.reversed else {}),
            **({"locked": list(self.locked), "head": self.head, "free": self.free} if self.locked else {}),
        }

    @staticmethod
    def from_dict(d: dict[str, Any]) -> "Plan":
        tol = d.get("tolerance", {})
        return Plan(
            robot=d["robot"],
            dof=int(d["dof"]),
            steps=tuple(Step.from_dict(s) for s in d["steps"]),
            relations=d.get("relations", ""),
            tolerance=Tolerance(angle=float(tol.get("angle", Tolerance().angle)),
                                length=float(tol.get("length", Tolerance().length))),
            deviation=Deviation.from_dict(d["exact_model"]) if d.get("exact_model") else None,
            reversed=bool(d.get("reversed", False)),
            locked=tuple(int(j) for j in d.get("locked", ())),
            head=int(d.get("head", 0)),
            free=bool(d.get("free", False)),
        )
