"""The straight-line intermediate representation shared by the lowering and the emitters,
and the passes that tidy it: dead-code removal and common-subexpression elimination.

A program is a flat list of nodes. ``Branch`` opens a loop over a sign (+1, -1) that lasts to
the end of the program; ``Reject`` abandons the current branch (returns, outside any branch);
``Store`` emits one solution.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from typing import ClassVar

import sympy as sp

from ..method.classify import Plan
from ..robot.model import Robot


class Wrap(sp.Function):
    """An angle brought back into [-π, π]; the argument is known to lie within (-3π, 3π)."""

    nargs = 1


# The arrays the generated functions take: the pose (the solver's target, fk's result; 4x4,
# row-major), the hint (cos, sin of each joint's theta) and the joint values.
POSE = sp.IndexedBase("pose", shape=(4, 4))
HINT = sp.IndexedBase("hint")
Q = sp.IndexedBase("q")


def _defines(**kw):
    """A field naming what the node writes (a variable, an output element), not a value it reads."""
    return field(metadata={"defines": True}, **kw)


class Node:
    """What every node says of itself, so that the passes and the emitters need no list of node
    types: ``kind`` names the macro that prints it (``templates/<lang>/_nodes.j2``); ``opens``:
    it opens a scope (a ``Branch`` to the end of the program, a ``Guard`` to its ``EndGuard``,
    which ``closes`` it); ``pure``: its only effect is to define
    its ``var``, so it is dropped when nothing reads that. The expressions a node reads are its
    sympy-valued fields (or lists of them) not marked ``_defines``."""

    kind: ClassVar[str]
    opens: ClassVar[bool] = False
    closes: ClassVar[bool] = False  # it ends the block the last open ``Guard`` began
    pure: ClassVar[bool] = False


@dataclass
class Assign(Node):
    """``var = expr``."""

    kind: ClassVar[str] = "assign"
    pure: ClassVar[bool] = True
    var: sp.Symbol = _defines()
    expr: sp.Expr
    comment: str = ""


@dataclass
class Reject(Node):
    """Abandon this branch when ``cond`` holds."""

    kind: ClassVar[str] = "reject"
    cond: sp.Basic
    comment: str = ""


@dataclass
class Select(Node):
    """``var = then if cond else other``."""

    kind: ClassVar[str] = "select"
    pure: ClassVar[bool] = True
    var: sp.Symbol = _defines()
    cond: sp.Basic
    then: sp.Expr
    other: sp.Expr
    comment: str = ""


@dataclass
class Branch(Node):
    """Open a loop over ``sign`` in (+1, -1) that lasts to the end of the program; or, with
    ``trips``, a loop of that many turns (an expression) whose ``index`` (a name) gives the sign
    by ``sign_of``."""

    kind: ClassVar[str] = "branch"
    opens: ClassVar[bool] = True
    sign: sp.Symbol = _defines()
    comment: str = ""
    count: str = ""  # if set, the name of the solution count as it was before the loop
    trips: sp.Expr | None = None
    index: str = ""
    sign_of: sp.Expr | None = None


@dataclass
class Guard(Node):
    """Run the nodes up to the matching ``EndGuard`` only where ``cond`` holds: work that only rare
    poses need (singular and near-singular ones), behind one well-predicted test. ``outputs`` are
    defined before it with their ``defaults``; the block may change them (``Update``); all else it
    defines stays inside it."""

    kind: ClassVar[str] = "guard"
    opens: ClassVar[bool] = True
    cond: sp.Basic
    outputs: list[sp.Symbol] = _defines()
    defaults: list[sp.Expr] = field(default_factory=list)
    comment: str = ""


@dataclass
class EndGuard(Node):
    """The end of the last open ``Guard``'s block."""

    kind: ClassVar[str] = "endguard"
    closes: ClassVar[bool] = True


@dataclass
class Update(Node):
    """``var = expr`` inside a ``Guard``, for one of its outputs."""

    kind: ClassVar[str] = "update"
    pure: ClassVar[bool] = True
    var: sp.Symbol = _defines()
    expr: sp.Expr


@dataclass
class Comment(Node):
    """A line of explanation in the generated code."""

    kind: ClassVar[str] = "comment"
    text: str


@dataclass
class Store(Node):
    """Emit one solution: the joint values, in joint order."""

    kind: ClassVar[str] = "store"
    values: list[sp.Expr]


@dataclass
class Put(Node):
    """Write ``expr`` into an element of an output array: ``target`` is a sympy ``Indexed``."""

    kind: ClassVar[str] = "put"
    target: sp.Indexed = _defines()
    expr: sp.Expr


@dataclass
class Program:
    robot: Robot
    plan: Plan
    inputs: list[sp.Symbol]  # r11 r12 r13 px r21 ... pz: the target in the DH base frame
    nodes: list
    verify: bool
    rows: list[tuple[float, float, float]]  # (d, a, alpha) with alpha snapped as the plan assumes
    dup_eps: float
    joint_cs: list[tuple[sp.Expr, sp.Expr]] = field(default_factory=list)
    hints: list[tuple[sp.Symbol, sp.Symbol]] = field(default_factory=list)  # (cos, sin) of the hint θ_k
    # a plan on the chain read from tool to base: ``robot`` is that chain, ``original`` the robot
    # as given (the solver's interface); None otherwise
    original: Robot | None = None

    @property
    def user(self) -> Robot:
        """The robot the solver's user sees: ``original``, or ``robot``."""
        return self.original or self.robot

    @property
    def dof(self) -> int:
        return self.robot.dof

    @property
    def max_solutions(self) -> int:
        return self.plan.max_solutions

    def count_ops(self) -> int:
        """Arithmetic operations in the program (sympy's count), a size figure for the README."""
        total = 0
        for nd in self.nodes:
            for e in _node_exprs(nd):
                total += int(sp.count_ops(e))
        return total


def _read_fields(nd) -> list[str]:
    """The names of the fields of ``nd`` that hold what it reads: not its ``_defines`` fields,
    not its text."""
    return [f.name for f in fields(nd) if not f.metadata.get("defines")
            and isinstance(getattr(nd, f.name), (sp.Basic, list))]


def _node_exprs(nd) -> list:
    """The expressions node ``nd`` reads, in field order."""
    out: list = []
    for name in _read_fields(nd):
        v = getattr(nd, name)
        out.extend(v if isinstance(v, list) else [v])
    return out


def _uses(nd) -> set:
    out: set = set()
    for e in _node_exprs(nd):
        out |= e.free_symbols
    return out


def prune(nodes: list) -> list:
    """Drop assignments whose value nothing downstream uses, and guards left with nothing inside
    or whose outputs nothing uses."""
    live: set = set()
    kept = []
    for nd in reversed(nodes):
        if nd.pure and nd.var not in live:
            continue
        if isinstance(nd, Guard):
            used = [i for i, o in enumerate(nd.outputs) if o in live]
            nd = replace(nd, outputs=[nd.outputs[i] for i in used], defaults=[nd.defaults[i] for i in used])
            if isinstance(kept[-1], EndGuard) or not used:
                depth = 0  # drop the block: everything up to its EndGuard
                while kept:
                    x = kept.pop()
                    depth += x.opens - x.closes
                    if isinstance(x, EndGuard) and depth == -1:
                        break
                continue
        live |= _uses(nd)
        kept.append(nd)
    return kept[::-1]


def cse_blocks(nodes: list) -> list:
    """Share common subexpressions inside each run of consecutive assignments (sympy.cse)."""
    out: list = []
    temps = sp.numbered_symbols("t")
    block: list[Assign] = []

    def flush() -> None:
        if not block:
            return
        exprs = [a.expr for a in block]
        if not _repeats(exprs):  # (sympy.cse costs milliseconds even where it finds nothing)
            out.extend(block)
            block.clear()
            return
        repl, reduced = sp.cse(exprs, symbols=temps, order="none")
        for sym, e in repl:
            out.append(Assign(sym, e))
        for a, e in zip(block, reduced):
            out.append(Assign(a.var, e, a.comment))
        block.clear()

    defined: set = set()
    for nd in nodes:
        if isinstance(nd, Assign):
            # cse does not know the block is sequential: a value used in the block where it is
            # defined starts a new block, so no shared term is hoisted above its definition
            if nd.expr.free_symbols & defined:
                flush()
                defined.clear()
            block.append(nd)
            defined.add(nd.var)
        else:
            flush()
            defined.clear()
            out.append(nd)
    flush()
    return out


def _repeats(exprs: list) -> bool:
    """Whether sympy.cse could share something among ``exprs``: a compound subexpression that
    occurs twice, or two sums or two products with two terms or factors in common."""
    seen: set = set()
    groups: dict = {sp.Add: [], sp.Mul: []}
    for e in exprs:
        for sub in sp.preorder_traversal(e):
            if sub.is_Atom:
                continue
            if sub in seen:
                return True
            seen.add(sub)
            if type(sub) in groups:
                args = set(sub.args)
                if any(len(args & other) >= 2 for other in groups[type(sub)]):
                    return True
                groups[type(sub)].append(args)
    return False


def _subs_node(nd, repl: dict):
    """``nd`` with ``repl`` substituted in everything it reads."""
    changes = {}
    for name in _read_fields(nd):
        v = getattr(nd, name)
        changes[name] = [e.xreplace(repl) for e in v] if isinstance(v, list) else v.xreplace(repl)
    return replace(nd, **changes) if changes else nd


def inline_trivial(nodes: list) -> list:
    """Fold assignments of a constant or of another name into their uses: the generated code
    then reads ``c5 = m33`` as the expression it stands for, not as an alias."""
    repl: dict = {}
    out = []
    for nd in nodes:
        nd = _subs_node(nd, repl)
        # conditions that the robot's numbers already decide
        if isinstance(nd, Select) and nd.cond in (sp.true, sp.false):
            nd = Assign(nd.var, nd.then if nd.cond == sp.true else nd.other, nd.comment)
        if isinstance(nd, Reject) and nd.cond == sp.false:
            continue
        if isinstance(nd, Assign) and (nd.expr.is_Number or nd.expr.is_Symbol):
            repl[nd.var] = nd.expr
            if nd.comment:
                out.append(Comment(nd.comment))
            continue
        out.append(nd)
    return out


def sink(nodes: list) -> list:
    """Move each value that a rejection can make unneeded below the rejections before its first
    use (not into or out of a loop or a guarded block): a candidate that is rejected then never
    computes it (an atan2 of a joint only the stored solution reads)."""
    out = list(nodes)
    for i in range(len(out) - 1, -1, -1):
        nd = out[i]
        if not nd.pure or isinstance(nd, Update):
            continue
        j, rejects, last = i + 1, False, i
        while j < len(out) and nd.var not in _uses(out[j]):
            if isinstance(out[j], Guard):  # a guarded block that does not read it is passed whole
                end = _block_end(out, j)
                if any(nd.var in _uses(out[m]) for m in range(j, end + 1)):
                    break
                j = end + 1
                continue
            if out[j].opens or out[j].closes:
                break
            if isinstance(out[j], Reject):
                rejects, last = True, j
            j += 1
        if rejects:
            out.insert(last, out.pop(i))  # just below the last one
    return out


def _block_end(nodes: list, j: int) -> int:
    """The index of the ``EndGuard`` that closes the ``Guard`` at ``j``."""
    depth = 0
    for m in range(j, len(nodes)):
        if isinstance(nodes[m], Guard):
            depth += 1
        elif nodes[m].closes:
            depth -= 1
            if depth == 0:
                return m
    raise ValueError("a guarded block without its end")


def optimize(program: Program) -> Program:
    """Prune, share subexpressions, prune again (cse can make a named value dead), then sink
    values below the rejections that can make them unneeded."""
    nodes = prune(inline_trivial(program.nodes))
    nodes = prune(inline_trivial(cse_blocks(nodes)))
    program.nodes = sink(nodes)
    return program
