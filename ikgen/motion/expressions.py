"""Expressions in ``t`` from path files, read as data: ``parse_expression`` builds the sympy
expression, unevaluated, from checked tokens with sympy's constructors (nothing is run as Python),
bounded in length, depth and the size of every number, and ``numeric`` turns one into a vectorised
float function of its value and derivative for the arc-length quadrature of
``ikgen.motion.geometry.Curve``.
"""

from __future__ import annotations

import cmath
import difflib
import io
import math
import tokenize
import unicodedata
from typing import NoReturn

import numpy as np
import sympy as sp

from ..errors import MotionError

FUNCTIONS = {
    "sin": sp.sin, "cos": sp.cos, "tan": sp.tan, "asin": sp.asin, "acos": sp.acos, "atan": sp.atan,
    "atan2": sp.atan2, "sinh": sp.sinh, "cosh": sp.cosh, "tanh": sp.tanh, "exp": sp.exp, "log": sp.log,
    "sqrt": sp.sqrt, "abs": sp.Abs,
}
_T = sp.Symbol("t", real=True)
_NAMES = {"t": _T, "pi": sp.pi, "e": sp.E, **FUNCTIONS}
_OPS = {"+", "-", "*", "/", "**", "^", "(", ")", ","}
_LAYOUT = (tokenize.NEWLINE, tokenize.NL, tokenize.INDENT, tokenize.DEDENT)
_ARITY = {"atan2": (2,), "log": (1, 2)}  # every other function takes one argument
_UNDEFINED = (sp.zoo, sp.nan, sp.oo, -sp.oo)
_CMATH = {  # what sympy may make of a real constant, in floating point
    sp.exp: cmath.exp, sp.log: cmath.log, sp.sin: cmath.sin, sp.cos: cmath.cos, sp.tan: cmath.tan,
    sp.asin: cmath.asin, sp.acos: cmath.acos, sp.atan: cmath.atan, sp.sinh: cmath.sinh, sp.cosh: cmath.cosh,
    sp.tanh: cmath.tanh, sp.asinh: cmath.asinh, sp.acosh: cmath.acosh, sp.atanh: cmath.atanh,
    sp.cot: lambda x: 1 / cmath.tan(x), sp.sec: lambda x: 1 / cmath.cos(x), sp.csc: lambda x: 1 / cmath.sin(x),
    sp.coth: lambda x: 1 / cmath.tanh(x), sp.acot: lambda x: cmath.atan(1 / x), sp.Abs: abs, sp.atan2: math.atan2,
}
MAX_LENGTH = 1000   # characters in an expression
MAX_DEPTH = 30      # levels of nesting in an expression: sympy recurses some 15 frames deep per level
MAX_EXPONENT = 100  # the largest number as an exponent
MAX_BITS = 1024     # exact numbers: numerator and denominator below 2**1024, the float range


# -- expressions ---------------------------------------------------------------------------------
class _Refused(Exception):
    """Why an expression is refused (``parse_expression`` adds the field's name)."""


def _short(text: str, n: int = 60) -> str:
    return text if len(text) <= n else text[:n - 3] + "..."


def _show(src: str) -> str:
    """The expression as quoted in a message: short, one line, ASCII."""
    return ascii(_short(src))


class _Builder:
    """Recursive descent over checked tokens (Python's grammar of sums, products, signs, powers
    right to left with ``^`` as ``**``, and atoms), building the expression with sympy's
    constructors. Each node is checked by ``guard`` as it is made; ``power`` and ``call`` check
    their operands first."""

    def __init__(self, tokens: list[tokenize.TokenInfo], show: str) -> None:
        self.toks = [k for k in tokens if k.type not in _LAYOUT]  # ends with ENDMARKER
        self.i, self.show = 0, show
        self.vals: dict[int, float | None] = {}  # the nodes checked, by id: their values (None: not constant)
        self.keep: list[sp.Basic] = []  # ... kept alive, so that no id is reused

    def fail(self, why: str) -> NoReturn:
        raise _Refused(f"cannot parse {self.show}: {why}")

    def peek(self) -> str:
        return self.toks[self.i].string

    def take(self, want: str | None = None) -> tokenize.TokenInfo:
        tok = self.toks[self.i]
        if want is not None and tok.string != want:
            self.fail(f"expected '{want}' at character {tok.start[1] + 1}, found "
                      + (f"'{tok.string}'" if tok.string else "the end"))
        self.i = min(self.i + 1, len(self.toks) - 1)
        return tok

    def deeper(self, depth: int) -> int:
        if depth >= MAX_DEPTH:
            raise _Refused(f"{self.show} is nested more than {MAX_DEPTH} levels deep (each parenthesis, function "
                           "call, sign and power is a level)")
        return depth + 1

    def parse(self) -> sp.Expr:
        node = self.sum(0)
        if self.peek() == ",":
            raise _Refused(f"{self.show} is not a single expression")
        if self.peek():
            self.fail(f"unexpected '{self.peek()}' at character {self.toks[self.i].start[1] + 1}")
        return node

    def sum(self, depth: int) -> sp.Expr:
        terms = [self.product(depth)]
        while self.peek() in ("+", "-"):
            op = self.take().string
            rhs = self.product(depth)
            terms.append(rhs if op == "+" else self.guard(sp.Mul(sp.S.NegativeOne, rhs)))
        return terms[0] if len(terms) == 1 else self.guard(sp.Add(*terms))  # flat: a long sum is not deep

    def product(self, depth: int) -> sp.Expr:
        factors = [self.signed(depth)]
        while self.peek() in ("*", "/"):
            op = self.take().string
            rhs = self.signed(depth)
            factors.append(rhs if op == "*" else self.guard(sp.Pow(rhs, sp.S.NegativeOne)))
        return factors[0] if len(factors) == 1 else self.guard(sp.Mul(*factors))

    def signed(self, depth: int) -> sp.Expr:
        if self.peek() in ("+", "-"):
            op = self.take().string
            arg = self.signed(self.deeper(depth))
            return arg if op == "+" else self.guard(sp.Mul(sp.S.NegativeOne, arg))
        base = self.atom(depth)
        if self.peek() not in ("**", "^"):
            return base
        self.take()
        return self.power(base, self.signed(self.deeper(depth)))

    def atom(self, depth: int) -> sp.Expr:
        tok = self.take()
        if tok.type == tokenize.NUMBER:
            return self.number(tok.string)
        if tok.string in FUNCTIONS:
            self.take("(")
            args = [self.sum(self.deeper(depth))]
            while self.peek() == ",":
                self.take()
                args.append(self.sum(depth + 1))
            self.take(")")
            return self.call(tok.string, args)
        if tok.type == tokenize.NAME:
            if self.peek() == "(":
                self.fail(f"'{tok.string}' is not a function")
            return self.guard(_NAMES[tok.string])
        if tok.string == "(":
            node = self.sum(self.deeper(depth))
            if self.peek() == ",":
                raise _Refused(f"{self.show} is not a single expression")
            self.take(")")
            return node
        self.fail(f"unexpected '{tok.string}' at character {tok.start[1] + 1}" if tok.string else "it ends too soon")

    def number(self, text: str) -> sp.Expr:
        is_float = "." in text or ("e" in text.lower() and not text.lower().startswith("0x"))
        try:
            value = float(text) if is_float else int(text, 0)
        except ValueError:
            self.fail(f"'{text}' is not a number")
        if math.isinf(value) if is_float else value.bit_length() > MAX_BITS:
            raise _Refused(f"the number {_show(text)} in {self.show} is beyond the float range")
        return self.guard(sp.Float(text) if is_float else sp.Integer(value))

    def power(self, base: sp.Expr, exp: sp.Expr) -> sp.Expr:
        if base is sp.E:
            return self.call("exp", [exp])
        if self.vals[id(exp)] is not None and abs(self.vals[id(exp)]) > MAX_EXPONENT:
            raise _Refused(f"the exponent {_show(f'{self.vals[id(exp)]:.12g}')} in {self.show} is too large "
                           f"(at most {MAX_EXPONENT})")
        return self.guard(sp.Pow(base, exp))

    def call(self, name: str, args: list[sp.Expr]) -> sp.Expr:
        arity = _ARITY.get(name, (1,))
        if len(args) not in arity:
            self.fail(f"{name} takes {' or '.join(map(str, arity))} argument{'s' * (arity[-1] > 1)}, got {len(args)}")
        return self.guard(FUNCTIONS[name](*args))

    def guard(self, node: sp.Expr) -> sp.Expr:
        """``node``, once each of its parts not seen before is checked by ``value``, innermost first."""
        todo = [node]
        while todo:
            n = todo[-1]
            if id(n) in self.vals:
                todo.pop()
            elif args := [a for a in n.args if id(a) not in self.vals]:
                todo.extend(args)
            else:
                self.vals[id(n)] = self.value(todo.pop())
                self.keep.append(n)
        return node

    def value(self, n: sp.Basic) -> float | None:
        """The value of a constant part of the expression (``None`` if it depends on t), computed in
        floating point, or ``_Refused`` if it is undefined, not real or beyond the float range: sympy
        reasons about constants numerically, which takes no time for these and forever for others."""
        if n.is_Rational and (n.p.bit_length() > MAX_BITS or n.q.bit_length() > MAX_BITS):
            raise _Refused(f"{self.show} makes an exact number beyond the float range (over {MAX_BITS} bits)")
        if any(n is u for u in _UNDEFINED):
            raise _Refused(f"{self.show} is undefined: it divides by zero (or takes log(0), ...)")
        args = [self.vals[id(a)] for a in n.args]
        if n.is_Symbol:
            return None
        if None in args:
            if n.is_Add or n.is_Mul:  # its constant terms (factors) taken together must be finite too
                known = [a for a in args if a is not None]
                with np.errstate(all="ignore"):
                    part = math.fsum(known) if n.is_Add else float(np.prod(known))
                if not math.isfinite(part):
                    raise _Refused(f"{self.show} makes a number beyond the float range")
            return None
        try:
            if n.is_Rational:
                v = n.p / n.q
            elif n.is_Float or n.is_NumberSymbol:
                v = float(n)
            elif n.is_Add or n.is_Mul:
                v = math.fsum(args) if n.is_Add else math.prod(args)
            elif n.is_Pow:
                v = complex(args[0]) ** args[1]
            elif type(n) in _CMATH:
                v = _CMATH[type(n)](*args)
            elif n is sp.I:
                raise _Refused(f"{self.show} is not real: it has an imaginary constant (like sqrt(-1) or asin(2))")
            else:
                raise _Refused(f"cannot evaluate {self.show}: sympy makes a {type(n).__name__} of a constant in it")
        except OverflowError:
            v = math.inf
        except (ZeroDivisionError, ValueError):
            raise _Refused(f"{self.show} is undefined: it divides by zero (or takes log(0), ...)") from None
        if not cmath.isfinite(v):
            raise _Refused(f"{self.show} makes a number beyond the float range")
        if abs(complex(v).imag) > 1e-12 * max(1.0, abs(v)):
            raise _Refused(f"{self.show} is not real: it has a constant {complex(v):.6g} (like sqrt(-1) or asin(2))")
        return complex(v).real


def parse_expression(text, field: str = "expression") -> sp.Expr:
    """A sympy expression in ``t`` from ``text`` (a string or a number), or a one-line
    ``MotionError`` naming ``field`` that says what is wrong with it.

    Path files are passed around, so their expressions are data, read by a whitelist in bounded
    time and memory: at most ``MAX_LENGTH`` (1000) ASCII characters (no look-alike letters or
    digits, which Python's NFKC normalisation would make names of) on one line; Python's
    tokenizer, then only numbers, ``t``, ``pi``, ``e``, the ``FUNCTIONS`` and ``+ - * / ** ^ ( ) ,``;
    then ``_Builder``, a recursive-descent parser that calls sympy's constructors unevaluated
    (``sympy.evaluate(False)``: sympy never simplifies it, which can take forever on short
    expressions; nothing is compiled or evaluated as Python), with at most ``MAX_DEPTH`` (30) levels
    of nesting, functions with their number of arguments, and no comma elsewhere. Every constant
    part must be real and within the float range, computed in floating point (exact numbers below
    2**1024), and an exponent that is a number at most ``MAX_EXPONENT`` (100). ``numeric`` evaluates
    the expression and its derivative in floating point, node by node.
    """
    if isinstance(text, bool) or not isinstance(text, (str, int, float)):
        raise MotionError(f"{field}: must be a string (an expression in t) or a number, got {_short(repr(text))}")
    if not isinstance(text, str):
        if not math.isfinite(text) if isinstance(text, float) else text.bit_length() > MAX_BITS:
            raise MotionError(f"{field}: must be a finite number, got {_short(repr(text))}")
        return sp.Float(text) if isinstance(text, float) else sp.Integer(text)
    if len(text) > MAX_LENGTH:
        raise MotionError(f"{field}: the expression is {len(text)} characters long, over the {MAX_LENGTH} allowed")
    src = text.strip()
    show = _show(src)
    if not src:
        raise MotionError(f"{field}: the expression is empty")
    for i, ch in enumerate(src):
        if not (" " <= ch <= "~" and ch != "\\" or ch == "\t"):
            alike, kind = unicodedata.normalize("NFKC", ch), "backslash" if ch == "\\" else "control character"
            what = (f"the non-ASCII character U+{ord(ch):04X} {unicodedata.name(ch, '')}".rstrip()
                    + (f" (not {alike!r})" if alike != ch and alike.isascii() else "")
                    if ord(ch) > 127 else f"the {kind} {ch!r}")
            raise MotionError(f"{field}: {show} has {what} at character {i + 1}: write it on one line in ASCII")
    try:
        tokens = list(tokenize.generate_tokens(io.StringIO(src).readline))
    except (tokenize.TokenError, SyntaxError) as e:
        raise MotionError(f"{field}: cannot parse {show}: {e.args[0] if e.args else e}") from None
    for tok in tokens:
        if tok.type == tokenize.NAME and tok.string not in _NAMES:
            close = difflib.get_close_matches(tok.string, list(_NAMES), n=1)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            raise MotionError(f"{field}: unknown name {_show(tok.string)} in {show}{hint} (allowed: t, pi, e, "
                              f"{', '.join(FUNCTIONS)})")
        if tok.type == tokenize.NUMBER and tok.string[-1] in "jJ":
            raise MotionError(f"{field}: imaginary number '{tok.string}' in {show}")
        if tok.type not in (tokenize.NAME, tokenize.NUMBER, tokenize.ENDMARKER, *_LAYOUT) and (
                tok.type != tokenize.OP or tok.string not in _OPS):
            raise MotionError(f"{field}: {_show(tok.string)} is not allowed in {show} (only numbers, t, pi, e, "
                              f"functions and + - * / ** ^ ( ))")
    try:
        with sp.evaluate(False):  # sympy's simplification on construction can take forever (atan2(pi, tanh(2**t)))
            return _Builder(tokens, show).parse()
    except _Refused as e:
        raise MotionError(f"{field}: {e}") from None
    except Exception as e:  # sympy's own refusals (TypeError, ...): one line all the same
        raise MotionError(f"{field}: cannot evaluate {show}: {_short(' '.join(str(e).split())) or type(e).__name__}"
                          ) from None


# -- numbers from an expression ------------------------------------------------------------------
def _d_log2(x, dx, b, db):  # log(x, b) = ln x / ln b
    lb = np.log(b)
    return np.log(x) / lb, (dx / x * lb - np.log(x) * db / b) / lb**2


def _d_atan2(y, dy, x, dx):
    return np.arctan2(y, x), (x * dy - y * dx) / (x * x + y * y)


_RULES = {  # a function of one argument u: its value and its derivative with respect to u, from u
    sp.sin: lambda u: (np.sin(u), np.cos(u)), sp.cos: lambda u: (np.cos(u), -np.sin(u)),
    sp.tan: lambda u: (np.tan(u), 1 + np.tan(u)**2), sp.asin: lambda u: (np.arcsin(u), 1 / np.sqrt(1 - u * u)),
    sp.acos: lambda u: (np.arccos(u), -1 / np.sqrt(1 - u * u)), sp.atan: lambda u: (np.arctan(u), 1 / (1 + u * u)),
    sp.sinh: lambda u: (np.sinh(u), np.cosh(u)), sp.cosh: lambda u: (np.cosh(u), np.sinh(u)),
    sp.tanh: lambda u: (np.tanh(u), 1 - np.tanh(u)**2), sp.exp: lambda u: (np.exp(u), np.exp(u)),
    sp.log: lambda u: (np.log(u), 1 / u), sp.Abs: lambda u: (np.abs(u), np.sign(u)),
    sp.asinh: lambda u: (np.arcsinh(u), 1 / np.sqrt(u * u + 1)),
    sp.acosh: lambda u: (np.arccosh(u), 1 / np.sqrt(u * u - 1)),
    sp.atanh: lambda u: (np.arctanh(u), 1 / (1 - u * u)),
    sp.cot: lambda u: (1 / np.tan(u), -1 / np.sin(u)**2), sp.sec: lambda u: (1 / np.cos(u), np.tan(u) / np.cos(u)),
    sp.csc: lambda u: (1 / np.sin(u), -1 / (np.sin(u) * np.tan(u))),
    sp.coth: lambda u: (1 / np.tanh(u), -1 / np.sinh(u)**2), sp.acot: lambda u: (np.arctan(1 / u), -1 / (1 + u * u)),
}


_ZERO = np.float64(0.0)


def _constant(n: sp.Basic) -> float:
    try:
        return float(n)
    except OverflowError:  # an integer beyond the float range (2**1024 - 1): not finite
        return math.copysign(math.inf, n)


def _program(expr: sp.Expr) -> list | None:
    """``expr`` in post-order, each node as (kind, argument slots, payload), or ``None`` if it has a
    node that ``numeric`` does not know (a sympy expression given directly, not one parsed here)."""
    slots: dict[int, int] = {}
    prog: list = []
    todo = [(expr, False)]
    while todo:  # iterative: a parsed expression is shallow, one given directly need not be
        n, ready = todo.pop()
        if id(n) in slots:
            continue
        if not ready and n.args:
            todo.append((n, True))
            todo.extend((a, False) for a in n.args)
            continue
        args = [slots[id(a)] for a in n.args]
        if n.is_Symbol:
            if n.name != "t":
                return None
            step = ("t", args, None)
        elif n.is_Number or n.is_NumberSymbol:
            step = ("const", args, np.float64(_constant(n)))  # numpy's: 0/0 is NaN, not an exception
        elif n.is_Add or n.is_Mul or n.is_Pow:
            step = ("add" if n.is_Add else "mul" if n.is_Mul else "pow", args, None)
        elif type(n) is sp.atan2 or (type(n) is sp.log and len(args) == 2):
            step = (type(n).__name__, args, None)
        elif type(n) in _RULES and len(args) == 1:
            step = ("fn", args, _RULES[type(n)])
        else:
            return None
        slots[id(n)] = len(prog)
        prog.append(step)
    return prog


def numeric(expr: sp.Expr):
    """``expr`` as a vectorised float function ``f(t) -> (value, d value / dt)`` (arrays of t's
    shape), evaluated node by node with numpy in forward mode: no sympy simplification, no code
    compiled. A value outside the reals (sqrt of a negative, log of 0) is NaN or infinite."""
    prog = _program(expr)
    if prog is None:  # a sympy expression from the caller's own code with other functions
        return _symbolic(expr)

    def f(t):
        t = np.asarray(t, dtype=float)
        val: list = []
        der: list = []
        with np.errstate(all="ignore"):
            for kind, args, payload in prog:
                a = [val[k] for k in args]
                da = [der[k] for k in args]
                if kind == "t":
                    v, d = t, np.ones_like(t)
                elif kind == "const":
                    v, d = payload, _ZERO
                elif kind == "add":
                    v, d = sum(a), sum(da)
                elif kind == "mul":
                    v, d = a[0], da[0]
                    for x, dx in zip(a[1:], da[1:]):
                        v, d = v * x, d * x + v * dx
                elif kind == "pow":
                    (b, e), (db, de) = a, da
                    v = np.power(b, e)
                    # a constant exponent: e b^(e-1) b' (defined for b <= 0 too); otherwise b^e (e' ln b + e b'/b)
                    if np.all(de == 0):
                        d = _ZERO if np.all(db == 0) else e * np.power(b, e - 1) * db
                    else:
                        d = v * (de * np.log(b) + e * db / b)
                elif kind == "atan2":
                    v, d = _d_atan2(a[0], da[0], a[1], da[1])
                elif kind == "log":
                    v, d = _d_log2(a[0], da[0], a[1], da[1])
                else:
                    v, dfu = payload(a[0])
                    d = dfu * da[0] if np.any(da[0] != 0) else _ZERO
                val.append(v)
                der.append(d)
        return (np.broadcast_to(np.asarray(val[-1], dtype=float), t.shape),
                np.broadcast_to(np.asarray(der[-1], dtype=float), t.shape))

    f.size = len(prog)
    return f


def _symbolic(expr: sp.Expr):
    """``numeric`` by sympy's differentiation and lambdify, for expressions of other functions."""
    try:
        pair = (_numeric(_inexact(expr)), _numeric(_inexact(sp.diff(expr, _T))))
    except RecursionError:
        raise MotionError("the curve's expressions are nested too deeply to differentiate") from None

    def f(t):
        return pair[0](t), pair[1](t)

    f.size = 3 * sum(1 for _ in sp.preorder_traversal(expr))
    return f


def _inexact(expr: sp.Expr) -> sp.Expr:
    """``expr`` with its integers beyond 2**53 as floats, not re-evaluated: numpy makes an object of a
    larger integer, which its functions refuse (numpy.cos(10**300))."""
    big = {n: sp.Float(n) for n in expr.atoms(sp.Integer) if abs(n) > 2**53}
    if not big:
        return expr
    with sp.evaluate(False):
        return expr.xreplace(big)


def _numeric(expr: sp.Expr):
    f = sp.lambdify(_T, expr, modules="numpy")

    def g(t):
        t = np.asarray(t, dtype=float)
        with np.errstate(all="ignore"):
            try:
                out = np.asarray(f(t))
            except OverflowError:  # an integer beyond the float range in it (10**307 * 100): not finite
                out = np.full(t.shape, np.inf)
        if np.iscomplexobj(out):
            out = np.where(np.abs(out.imag) <= 1e-14 * np.maximum(np.abs(out.real), 1.0), out.real, np.nan)
        try:
            out = out.astype(float)
        except OverflowError:  # an integer beyond the float range (10**400): not finite
            out = np.full(out.shape, np.inf)
        return np.broadcast_to(out, t.shape)

    return g
