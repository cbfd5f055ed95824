"""The basic problems: ``PROBLEMS``, the one registry, problem id -> problem (see ``base``).

One module per family: ``p321`` (3.2.1, also 3.2.3), ``p322`` (3.2.2), ``rotation`` (3.3.1,
3.3.2), ``planar`` (3.4.1, 3.4.2), ``projected`` (3.4.3-3.4.6), ``prismatic`` (P.1-P.3, beyond
the paper). Each holds its problems' rules, step data and lowering.

The order is the order in which classify tries them (type 1 first match wins; type 3 by the
table of remaining unknowns, in this order in the refusal's list). Adding a basic problem: its
module here, and one line below.
"""

from __future__ import annotations

from . import p321, p322, planar, prismatic, projected, rotation
from .base import Problem, SubChainProblem, Type3Entry

PROBLEMS: dict[str, Problem] = {p.id: p for p in (
    prismatic.P1,  # leading slides: tried before the sub-chains are counted
    prismatic.P2,  # z_s ⊥ z_{s+1} with a sliding s+1: before 3.2.1, which takes z_s ⊥ z_{s+1} otherwise
    p321.P321,
    p322.P322,
    rotation.P331,
    rotation.P332,
    planar.P341,
    planar.P342,
    projected.P343,
    projected.P344,
    projected.P345,
    projected.P346,
    prismatic.P3,
)}


def of_type(t: int) -> list[Problem]:
    """The registered problems of type t (1, 2, 3), in registry order."""
    return [p for p in PROBLEMS.values() if p.type == t]


def type3_table() -> dict[tuple[int, int, int], Type3Entry]:
    """Remaining unknowns of the sub-chains -> the type-3 problem for them, in registry order:
    the one table behind classify's choice, its refusal text and the projection checks."""
    table: dict[tuple[int, int, int], Type3Entry] = {}
    for p in PROBLEMS.values():
        if isinstance(p, SubChainProblem):
            for key, (solve, proj) in p.table.items():
                if key in table:
                    raise RuntimeError(f"{p.id} and {table[key].problem.id} both claim the sub-chain unknowns {list(key)}")
                table[key] = Type3Entry(key, p, solve, proj)
    return table


__all__ = ["PROBLEMS", "Problem", "Type3Entry", "of_type", "type3_table"]
