"""Forward-mode derivatives over the program emitted so far: how the values a later step reads
move when an earlier angle turns.

A later step that needs an earlier, loosely fixed angle turned a little (into its own reach)
must know how its inputs and the angles solved in between follow that turn. ``Tangent`` walks
back from those values through the definitions still in scope (assignments, selects, a guarded
block's outputs) to the turned angle's cos, sin and atan2 (the seeds) and emits the derivatives
as assignments of their own. A select's derivative is the derivative of the value it chose; a
guarded block's output is differentiated as its default (``guards`` lists those blocks'
conditions: the derivative holds only where they did not run).
"""

from __future__ import annotations

import sympy as sp

from .ir import Assign, Branch, EndGuard, Guard, HalfTurn, Select, Wrap


class NotSmooth(Exception):
    """A value on the way is not differentiable in closed form (the caller then does without)."""


def _visible(nodes: list) -> dict:
    """Every symbol in scope after ``nodes`` -> what defines it: an ``Assign`` or ``Select``, a
    ``Branch`` (its sign), or (guard, i) for the i-th output of a closed ``Guard``."""
    defs: dict = {}
    inside: list[list] = []
    for nd in nodes:
        if isinstance(nd, Guard):
            for i, o in enumerate(nd.outputs):
                defs[o] = (nd, i)
            inside.append([])
        elif isinstance(nd, EndGuard):
            for v in inside.pop():
                defs.pop(v, None)
        elif isinstance(nd, (Assign, Select)):
            defs[nd.var] = nd
            if inside:
                inside[-1].append(nd.var)
        elif isinstance(nd, Branch):
            defs[nd.sign] = nd
    return defs


def _smooth(expr):
    """``expr`` with Wrap (a shift by whole turns), Max, Min and Abs written as pieces sympy can
    differentiate."""
    expr = sp.sympify(expr).replace(Wrap, lambda u: u).replace(HalfTurn, lambda u: u)
    expr = expr.replace(sp.Abs, lambda u: sp.Piecewise((u, u >= 0), (-u, True)))
    return expr.replace(lambda e: isinstance(e, (sp.Max, sp.Min)), lambda e: e.rewrite(sp.Piecewise))


class Tangent:
    """Derivatives with respect to one parameter, given those of the seeds (symbol -> expression)."""

    def __init__(self, nodes: list, seeds: dict, suffix: str) -> None:
        self.defs = _visible(nodes)
        self.seeds = seeds
        self.suffix = suffix
        self._dep: dict = {}
        self._d: dict = {}
        self.guards: list = []

    def depends(self, expr) -> bool:
        """Whether ``expr`` moves with the seeds (no code emitted)."""
        return any(self._depends(x) for x in sp.sympify(expr).free_symbols)

    def _depends(self, sym) -> bool:
        if sym in self.seeds:
            return True
        if sym in self._dep:
            return self._dep[sym]
        self._dep[sym] = False  # (definitions come before their uses: no cycle)
        nd = self.defs.get(sym)
        if isinstance(nd, Assign):
            out = self.depends(nd.expr)
        elif isinstance(nd, Select):
            out = self.depends(nd.then) or self.depends(nd.other)
        elif isinstance(nd, tuple):
            guard, i = nd
            out = self.depends(guard.defaults[i])
            if out and guard.cond not in self.guards:
                self.guards.append(guard.cond)
        else:  # an input, a loop's sign
            out = False
        self._dep[sym] = out
        return out

    def of(self, lw, expr) -> sp.Expr:
        """The derivative of ``expr``, its parts assigned in ``lw``'s program where they are new."""
        expr = sp.sympify(expr)
        moving = [x for x in expr.free_symbols if self._depends(x)]
        if not moving:
            return sp.Integer(0)
        if expr.is_Symbol:
            return self._of_symbol(lw, expr)
        smooth = _smooth(expr)
        out = sp.Integer(0)
        for x in sorted(moving, key=str):
            part = sp.diff(smooth, x)
            if part.has(sp.Derivative, sp.Heaviside, sp.DiracDelta, sp.sign, sp.Subs):
                raise NotSmooth(str(expr))
            out = out + part * self._of_symbol(lw, x)
        return out

    def _of_symbol(self, lw, sym) -> sp.Expr:
        if sym in self.seeds:
            return self.seeds[sym]
        if sym in self._d:
            return self._d[sym]
        nd = self.defs.get(sym)
        if isinstance(nd, Assign) and nd.expr.is_Pow and nd.expr.exp == sp.S.Half:
            d = self.of(lw, nd.expr.base) / (2 * sym)  # (√u)' = u' / (2√u), √u at hand
        elif isinstance(nd, Assign):
            d = self.of(lw, nd.expr)
        elif isinstance(nd, Select):
            d1, d2 = self.of(lw, nd.then), self.of(lw, nd.other)
            if d1 == d2:
                d = d1
            else:
                d = sp.Symbol(f"{sym}_t{self.suffix}")
                lw.nodes.append(Select(d, nd.cond, d1, d2))
        elif isinstance(nd, tuple):
            guard, i = nd
            d = self.of(lw, guard.defaults[i])
        else:
            d = sp.Integer(0)
        if not (d.is_Symbol or d.is_Number or (-d).is_Symbol):
            d = lw.assign(f"{sym}_t{self.suffix}", d)
        self._d[sym] = d
        return d
