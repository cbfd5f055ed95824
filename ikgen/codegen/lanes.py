"""The usual pose's program for batches across SIMD lanes: its loops over signs unrolled into one
straight line, so that a compiler can run it on several poses at once, one per vector lane.

Each turn of a loop becomes a block of its own (``Scope``) that sets the loop's sign to a constant
and holds a copy of the nodes after the loop: the expressions stay exactly the scalar program's,
names and all (a name is defined once on any way through the blocks), and so do their roundings.
Each rejection becomes a flag that the nodes after it carry (a candidate is kept where every flag
on its way holds), each ``Bail`` a ``Rare`` flag that holds only where the candidate's way gets
there, and each ``Store`` a ``Candidate``: its flag and joint values, numbered in the order in
which the loops would have stored them. A pose with a rare flag set is one the whole solver takes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import sympy as sp

from .ir import Assign, Bail, Branch, Comment, Node, Reject, Select, Store, _defines, prune

# the most candidates a lane program writes (2 to the number of loops over a sign)
MAX_LEAVES = 16


@dataclass
class Flag(Node):
    """``var = cond``, a truth value (C: an int, 0 or 1)."""

    kind: ClassVar[str] = "flag"
    pure: ClassVar[bool] = True
    var: sp.Symbol = _defines()
    cond: sp.Basic = sp.true


@dataclass
class Scope(Node):
    """A block of its own, to the matching ``EndScope``: one turn of an unrolled loop."""

    kind: ClassVar[str] = "scope"
    opens: ClassVar[bool] = True
    comment: str = ""


@dataclass
class EndScope(Node):
    kind: ClassVar[str] = "endscope"
    closes: ClassVar[bool] = True


@dataclass
class Candidate(Node):
    """Candidate ``index``: a solution where ``keep`` holds, its joint values ``values``."""

    kind: ClassVar[str] = "candidate"
    keep: sp.Basic
    values: list
    index: int = 0


@dataclass
class Rare(Node):
    """Where ``cond`` holds, the pose is one the whole solver takes."""

    kind: ClassVar[str] = "rare"
    cond: sp.Basic


@dataclass
class Lanes:
    nodes: list  # straight-line nodes in nested scopes
    candidates: int  # how many Candidate nodes


def lanes(nodes: list) -> Lanes | None:
    """The lane program of the usual pose's ``nodes``; None where they hold anything but plain
    loops over a sign, or more than MAX_LEAVES candidates."""
    if any(isinstance(nd, Branch) and nd.trips is not None for nd in nodes):
        return None
    if 2 ** sum(isinstance(nd, Branch) for nd in nodes) > MAX_LEAVES:
        return None
    out: list = []
    count = {"flag": 0, "candidate": 0}

    def flag(cond) -> sp.Basic:
        if cond in (sp.true, sp.false) or cond.is_Symbol:
            return cond
        count["flag"] += 1
        f = sp.Symbol(f"ok{count['flag']}")
        out.append(Flag(f, cond))
        return f

    def walk(i: int, ok: sp.Basic) -> None:
        while i < len(nodes):
            nd = nodes[i]
            if isinstance(nd, Branch):
                for sign in (1, -1):
                    out.append(Scope(f"{nd.comment}: {nd.sign} = {sign:+d}" if nd.comment else ""))
                    out.append(Assign(nd.sign, sp.Integer(sign)))
                    walk(i + 1, ok)
                    out.append(EndScope())
                return
            if isinstance(nd, (Assign, Select, Comment)):
                out.append(nd)
            elif isinstance(nd, Reject):
                # (a flag of the test itself, then its negation: !(x > y) is not x <= y for a NaN)
                ok = flag(sp.And(ok, sp.Not(flag(nd.cond))))
            elif isinstance(nd, Bail):
                f = flag(nd.cond)
                out.append(Rare(sp.And(ok, sp.Not(f) if nd.unless else f)))
            elif isinstance(nd, Store):
                out.append(Candidate(ok, list(nd.values), count["candidate"]))
                count["candidate"] += 1
            else:
                raise ValueError(f"a lane program has no {type(nd).__name__}")
            i += 1

    walk(0, sp.true)
    return Lanes(prune(out), count["candidate"])
