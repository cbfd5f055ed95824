"""The straight-line intermediate representation shared by the lowering and the emitters,
and the passes that tidy it: dead-code removal and common-subexpression elimination.

A program is a flat list of nodes. ``Branch`` opens a loop over a sign (+1, -1) that lasts to
the end of the program; ``Reject`` abandons the current branch (returns, outside any branch);
``Store`` emits one solution.

``usual_path`` derives from a program the one for the usual pose: the same solutions, none of the
rare cases' work (singular and degenerate poses, double roots), a ``Bail`` where one would begin.
A solver runs it first and the whole program only where it bailed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import ClassVar

import sympy as sp

from ..method.classify import Plan
from ..method.lock import Locked
from ..robot.model import Robot


class Wrap(sp.Function):
    """An angle brought back into [-π, π]; the argument is known to lie within (-3π, 3π)."""

    nargs = 1


class HalfTurn(sp.Function):
    """The angle opposite to one in [-π, π], in [-π, π] too: a − π where a ≥ 0, a + π below
    (a − copysign(π, a), which takes no branch)."""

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
    """``var = then if cond else other``. ``usual``: whether ``cond`` holds in the usual pose,
    where the other side is a rare case's (None: both sides are usual)."""

    kind: ClassVar[str] = "select"
    pure: ClassVar[bool] = True
    var: sp.Symbol = _defines()
    cond: sp.Basic
    then: sp.Expr
    other: sp.Expr
    comment: str = ""
    usual: bool | None = None


@dataclass
class Bail(Node):
    """Leave the usual pose's program where ``cond`` holds (with ``unless``, where it does not:
    so that a NaN leaves too): the pose is a rare one, which the whole program solves."""

    kind: ClassVar[str] = "bail"
    cond: sp.Basic
    unless: bool = False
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
    # the nodes for the usual pose (``usual_path``), run before ``nodes``; None: ``nodes`` alone
    usual: list | None = None
    # the floating-point type the solver computes in, whose tolerances the lowering used (a key
    # of ``ikgen.codegen.precision.REALS``)
    real: str = "double"
    # joints locked at run-time values (``ikgen.method.lock``): ``chain`` is the rest of the
    # chain, ``lock.robot`` the robot as given; None otherwise
    lock: "Locked | None" = None

    @property
    def chain(self) -> Robot:
        """The chain the solver's closed form solves, as given: ``original``, or ``robot``."""
        return self.original or self.robot

    @property
    def user(self) -> Robot:
        """The robot the solver's user sees: the locked robot's, else ``chain``."""
        return self.lock.robot if self.lock is not None else self.chain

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
    taken: set = set()  # (names an earlier pass already numbered: the usual path's are among them)
    for nd in nodes:
        taken |= _uses(nd) | {getattr(nd, "var", None)}
    temps = sp.numbered_symbols("t", exclude=taken)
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
    return _map_node(nd, lambda e: e.xreplace(repl))


def _map_node(nd, fn):
    """``nd`` with ``fn`` applied to every expression it reads."""
    changes = {}
    for name in _read_fields(nd):
        v = getattr(nd, name)
        changes[name] = [fn(e) for e in v] if isinstance(v, list) else fn(v)
    return replace(nd, **changes) if changes else nd


def unwrap(nodes: list) -> list:
    """Wraps that cannot change their argument dropped (its bound, from the atan2 angles, wraps
    and branch signs it is made of, is at most π), and a wrap inside a wrap's sum taken out
    where the sum stays within (-3π, 3π): Wrap(-a + Wrap(a + b)) is b for angles a, b."""
    bound: dict = {}
    out = []
    for nd in nodes:
        nd = _map_node(nd, lambda e: e.replace(Wrap, lambda u: _unwrapped(u, bound)))
        if isinstance(nd, Assign):
            bound[nd.var] = _bound(nd.expr, bound)
        elif isinstance(nd, Select):
            a, b = _bound(nd.then, bound), _bound(nd.other, bound)
            bound[nd.var] = None if a is None or b is None else max(a, b)
        elif isinstance(nd, Branch):
            bound[nd.sign] = 1.0
        out.append(nd)
    return out


def _unwrapped(u, bound: dict) -> sp.Expr:
    """Wrap(u), simplified as ``unwrap`` says."""
    inner = sp.Add(*[t.args[0] if isinstance(t, Wrap) else -t.args[1].args[0]
                     if t.is_Mul and len(t.args) == 2 and t.args[0] == -1 and isinstance(t.args[1], Wrap) else t
                     for t in sp.Add.make_args(u)])
    b = _bound(inner, bound)
    if inner != u and b is not None and b < 3 * math.pi:
        u = inner
    b = _bound(u, bound)
    return u if b is not None and b <= math.pi else Wrap(u)


def _bound(e, bound: dict) -> float | None:
    """An upper bound of |e| (None: unknown)."""
    if e.is_Number:
        return abs(float(e))
    if e.is_Symbol:
        return bound.get(e)
    if isinstance(e, (sp.atan2, Wrap, HalfTurn)):
        return math.pi
    if e.is_Add or e.is_Mul:
        parts = [_bound(a, bound) for a in e.args]
        if any(p is None for p in parts):
            return None
        return math.fsum(parts) if e.is_Add else math.prod(parts)
    return None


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
        if isinstance(nd, (Reject, Bail)) and nd.cond == (sp.true if getattr(nd, "unless", False) else sp.false):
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


def usual_path(nodes: list) -> list | None:
    """The program for the usual pose, from the optimised ``nodes``: each guarded block (work that
    only rare poses need) and each ``Select`` with a ``usual`` side become a ``Bail`` where they
    would run, and what they define takes its usual value (the block's defaults, the select's
    usual side), so that later flags and tests they decide fold away. None when ``nodes`` has no
    rare case."""
    repl: dict = {}
    out: list = []
    rare = False
    i = 0
    while i < len(nodes):
        nd = _subs_node(nodes[i], repl)
        if isinstance(nd, Guard):
            repl.update(zip(nd.outputs, nd.defaults))
            if nd.cond != sp.false:
                out.append(Bail(nd.cond, comment=nd.comment))
                repl.update({nd.cond: sp.false, sp.Not(nd.cond): sp.true})
            rare = True
            i = _block_end(nodes, i) + 1
            continue
        if isinstance(nd, Select) and nd.usual is not None:
            if nd.cond not in (sp.true, sp.false):
                out.append(Bail(nd.cond, unless=nd.usual, comment=nd.comment))
                repl.update({nd.cond: sp.sympify(nd.usual), sp.Not(nd.cond): sp.sympify(not nd.usual)})
            # (its comment is the rare case's)
            nd = Assign(nd.var, nd.then if (nd.cond == sp.true or (nd.cond != sp.false and nd.usual)) else nd.other)
            if nd.expr.is_Number:  # a flag: the guards and selects on it decided at once
                repl[nd.var] = nd.expr
            rare = True
        out.append(nd)
        i += 1
    if not rare:
        return None
    nodes = prune(unwrap(inline_trivial(out)))
    nodes = prune(inline_trivial(cse_blocks(nodes)))
    return _plain_branches(sink(nodes))


def _plain_branches(nodes: list) -> list:
    """Counted loops whose count the usual pose fixes at two roots, sign 1 - 2k, as loops over
    the sign; a loop's count of solutions before it dropped where nothing reads it."""
    used: set = set()
    for nd in nodes:
        used |= _uses(nd)
    out = []
    for nd in nodes:
        if isinstance(nd, Branch):
            if nd.trips == 2 and nd.sign_of == 1 - 2 * sp.Symbol(nd.index):
                nd = replace(nd, trips=None, index="", sign_of=None)
            if nd.count and sp.Symbol(nd.count) not in used:
                nd = replace(nd, count="")
        out.append(nd)
    return out


def optimize(program: Program) -> Program:
    """Prune, share subexpressions, prune again (cse can make a named value dead), then sink
    values below the rejections that can make them unneeded; derive the usual pose's program."""
    nodes = prune(inline_trivial(program.nodes))
    nodes = prune(inline_trivial(cse_blocks(nodes)))
    program.nodes = sink(nodes)
    program.usual = usual_path(program.nodes)
    return program
